//! hotfrac-neighbors (work in progress).
