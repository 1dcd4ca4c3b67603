//! hotfrac-mechanics (work in progress).
