//! hotfrac-io (work in progress).
