//! Broad phase on parry2d-f64's bounding volume hierarchy (`parry2d_f64::partitioning::Bvh`).
//!
//! Algorithm: every disc becomes a leaf AABB `x_i ± (r_i + margin)` (slightly inflated against
//! rounding). On the first call, or when the particle count changes, the tree is built with
//! `Bvh::from_leaves` (binned SAH build); on later calls the leaves are updated in place and the
//! tree is rebuilt from them with `Bvh::rebuild` into the kept node and workspace buffers (a
//! refit alone would let the tree quality decay as particles move). The tree is then traversed
//! against itself (`traverse_bvtt_single_tree`, each overlapping leaf pair once), every
//! overlapping pair is filtered by the exact test [`within`], stored with `i < j`,
//! and the list is sorted. parry's `Vector` is glam 0.33's `DVec2`, the same type as
//! [`hotfrac_core::Vec2`], so no conversion is needed.

use crate::{within, BroadPhase, INFLATE};
use hotfrac_core::Vec2;
use parry2d_f64::bounding_volume::Aabb;
use parry2d_f64::partitioning::{Bvh, BvhBuildStrategy, BvhWorkspace};

/// parry2d-f64 BVH broad phase (rebuilt each call, self-traversal, exact filter, sort).
#[derive(Clone, Default)]
pub struct ParryBvh {
    tree: Bvh,
    workspace: BvhWorkspace,
    leaves: Vec<Aabb>,
    leaf_count: usize,
}

impl std::fmt::Debug for ParryBvh {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("ParryBvh")
            .field("leaf_count", &self.leaf_count)
            .finish_non_exhaustive()
    }
}

impl ParryBvh {
    /// A new, empty BVH broad phase.
    pub fn new() -> Self {
        Self::default()
    }
}

#[inline(always)]
fn leaf_aabb(x: Vec2, r: f64, margin: f64) -> Aabb {
    let e = (r + margin) * INFLATE;
    Aabb::new(x - Vec2::splat(e), x + Vec2::splat(e))
}

impl BroadPhase for ParryBvh {
    fn find_pairs(&mut self, pos: &[Vec2], radius: &[f64], margin: f64, out: &mut Vec<(u32, u32)>) {
        assert_eq!(pos.len(), radius.len(), "pos and radius lengths differ");
        out.clear();
        let n = pos.len();
        if n < 2 {
            return;
        }
        if n != self.leaf_count {
            self.leaves.clear();
            self.leaves.extend(
                pos.iter()
                    .zip(radius)
                    .map(|(&x, &r)| leaf_aabb(x, r, margin)),
            );
            self.tree = Bvh::from_leaves(BvhBuildStrategy::Binned, &self.leaves);
            self.leaf_count = n;
        } else {
            for (i, (&x, &r)) in pos.iter().zip(radius).enumerate() {
                let status =
                    self.tree
                        .update_partially_if_present(leaf_aabb(x, r, margin), i as u32, 0.0);
                debug_assert!(status.is_some());
            }
            self.tree
                .rebuild(&mut self.workspace, BvhBuildStrategy::Binned);
        }
        self.tree
            .traverse_bvtt_single_tree::<false>(&mut self.workspace, &mut |a, b| {
                let (i, j) = if a < b { (a, b) } else { (b, a) };
                let (iu, ju) = (i as usize, j as usize);
                if within(pos[iu], pos[ju], radius[iu], radius[ju], margin) {
                    out.push((i, j));
                }
            });
        out.sort_unstable();
    }

    fn name(&self) -> &'static str {
        "parry_bvh"
    }
}
