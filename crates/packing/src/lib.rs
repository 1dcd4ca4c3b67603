//! hotfrac-packing (work in progress).
