//! # hotfrac-neighbors
//!
//! Broad-phase neighbour search for the 2D discs of hotfrac (MODEL §0–§2: every contact and bond
//! force loop starts from a list of candidate pairs).
//!
//! * [`BroadPhase`] — the trait: all pairs `(i, j)`, `i < j`, of discs whose radii inflated by a
//!   margin overlap, `|x_i − x_j| < r_i + r_j + 2·margin`, sorted ascending.
//! * [`CellList`] — uniform grid with a counting sort (the default, see [`cell_list`]).
//! * [`ParryBvh`] — parry2d-f64's bounding volume hierarchy with a self-traversal
//!   (see [`parry_bvh`]).
//! * [`VerletList`] — a pair list with a skin, rebuilt only when some particle has moved (or
//!   grown) by more than half the skin (see [`verlet`]).
//! * [`brute_force_pairs`] — the O(n²) reference.
//!
//! Every broad phase applies the same exact distance test ([`within`]), so all of them return
//! bit-identical pair lists.
//!
//! ```
//! use hotfrac_core::Vec2;
//! use hotfrac_neighbors::{BroadPhase, BroadPhaseKind, VerletList};
//!
//! let pos = vec![Vec2::new(0.0, 0.0), Vec2::new(1.9, 0.0), Vec2::new(5.0, 0.0)];
//! let radius = vec![1.0, 1.0, 1.0];
//! let mut bp = BroadPhaseKind::CellList.build();
//! let mut pairs = Vec::new();
//! bp.find_pairs(&pos, &radius, 0.0, &mut pairs);
//! assert_eq!(pairs, vec![(0, 1)]);
//!
//! // A Verlet list with a skin of 0.5 keeps pairs with gaps below 0.5: (1, 2) has a gap of 1.1.
//! let mut verlet = VerletList::new(0.5);
//! assert!(verlet.update(bp.as_mut(), &pos, &radius));
//! assert_eq!(verlet.pairs, vec![(0, 1)]);
//! // Nothing moved: no rebuild.
//! assert!(!verlet.update(bp.as_mut(), &pos, &radius));
//! ```

pub mod cell_list;
pub mod parry_bvh;
pub mod verlet;

use hotfrac_core::Vec2;
use serde::{Deserialize, Serialize};

pub use cell_list::CellList;
pub use parry_bvh::ParryBvh;
pub use verlet::VerletList;

/// Finds candidate pairs of discs.
pub trait BroadPhase: Send {
    /// Replace `out` by every pair (i, j), i < j, whose discs inflated by `margin` each overlap,
    /// i.e. |x_i - x_j| < r_i + r_j + 2*margin. Sorted ascending by (i, j). Does not allocate
    /// once warmed up where avoidable (internal buffers are reused).
    fn find_pairs(&mut self, pos: &[Vec2], radius: &[f64], margin: f64, out: &mut Vec<(u32, u32)>);
    /// Short name for reports.
    fn name(&self) -> &'static str;
}

/// Which broad phase to use (a scenario choice).
#[derive(Serialize, Deserialize, Clone, Copy, Debug, PartialEq, Eq, Default)]
#[serde(rename_all = "snake_case")]
pub enum BroadPhaseKind {
    /// Uniform grid with counting sort ([`CellList`]).
    #[default]
    CellList,
    /// parry2d-f64 BVH ([`ParryBvh`]).
    Parry,
}

impl BroadPhaseKind {
    /// A new broad phase of this kind.
    pub fn build(self) -> Box<dyn BroadPhase> {
        match self {
            BroadPhaseKind::CellList => Box::new(CellList::new()),
            BroadPhaseKind::Parry => Box::new(ParryBvh::new()),
        }
    }
}

/// The exact pair test shared by every broad phase: `|x_i − x_j| < r_i + r_j + 2·margin`,
/// evaluated as a squared comparison in a fixed order so all broad phases agree bit for bit.
#[inline(always)]
pub fn within(xi: Vec2, xj: Vec2, ri: f64, rj: f64, margin: f64) -> bool {
    let s = ri + rj + 2.0 * margin;
    (xi - xj).length_squared() < s * s
}

/// O(n²) reference: replaces `out` by the same pairs a [`BroadPhase`] returns.
pub fn brute_force_pairs(pos: &[Vec2], radius: &[f64], margin: f64, out: &mut Vec<(u32, u32)>) {
    assert_eq!(pos.len(), radius.len(), "pos and radius lengths differ");
    out.clear();
    for i in 0..pos.len() {
        for j in i + 1..pos.len() {
            if within(pos[i], pos[j], radius[i], radius[j], margin) {
                out.push((i as u32, j as u32));
            }
        }
    }
}

/// Relative inflation of search radii and cell sizes so that floating-point rounding in the
/// coarse stage never drops a pair the exact test [`within`] accepts.
pub(crate) const INFLATE: f64 = 1.0 + 1e-9;
