//! hotfrac-scenario (work in progress).
