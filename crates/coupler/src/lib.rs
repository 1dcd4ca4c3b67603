//! hotfrac-coupler (work in progress).
