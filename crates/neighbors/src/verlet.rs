//! Verlet (neighbour) list with a skin.
//!
//! Algorithm: at a rebuild the list stores every pair with
//! `|x_i − x_j| < r_i + r_j + skin` (a broad phase with margin `skin/2`) together with the
//! reference positions `x^ref` and radii `r^ref`. A later call rebuilds only if the particle count
//! changed or `max_i (|x_i − x_i^ref| + max(0, r_i − r_i^ref)) > skin/2`. Otherwise every pair
//! now in contact was in the list: for such a pair
//! `|x_i^ref − x_j^ref| ≤ |x_i − x_j| + |Δx_i| + |Δx_j| < r_i + r_j + |Δx_i| + |Δx_j|
//! ≤ r_i^ref + r_j^ref + skin` (each particle contributes at most `skin/2` of motion plus
//! growth). Shrinking radii never forces a rebuild.

use crate::BroadPhase;
use hotfrac_core::Vec2;

/// Verlet list with a skin.
#[derive(Clone, Debug, Default)]
pub struct VerletList {
    /// Skin distance (m): pairs are kept while their gap is below this at the last rebuild.
    pub skin: f64,
    /// Candidate pairs `(i, j)`, `i < j`, sorted.
    pub pairs: Vec<(u32, u32)>,
    /// Positions at the last rebuild.
    pub ref_pos: Vec<Vec2>,
    /// Radii at the last rebuild.
    pub ref_radius: Vec<f64>,
    /// Number of rebuilds so far.
    pub rebuilds: u64,
    built: bool,
}

impl VerletList {
    /// A new, empty list with the given skin (≥ 0).
    pub fn new(skin: f64) -> Self {
        assert!(
            skin >= 0.0 && skin.is_finite(),
            "skin must be finite and ≥ 0, got {skin}"
        );
        Self {
            skin,
            ..Self::default()
        }
    }

    /// A list as a rebuild left it: the candidate `pairs` (sorted, i < j) found at the
    /// reference positions and radii `ref_pos`, `ref_radius` (a run continued from a
    /// checkpoint rebuilds at the same later steps as the run it continues).
    pub fn restore(
        skin: f64,
        pairs: Vec<(u32, u32)>,
        ref_pos: Vec<Vec2>,
        ref_radius: Vec<f64>,
    ) -> Self {
        Self {
            skin,
            pairs,
            ref_pos,
            ref_radius,
            rebuilds: 0,
            built: true,
        }
    }

    /// The largest `|x_i − x_i^ref| + max(0, r_i − r_i^ref)` since the last rebuild
    /// (infinite before the first build or when the particle count changed).
    pub fn max_drift(&self, pos: &[Vec2], radius: &[f64]) -> f64 {
        if !self.built || pos.len() != self.ref_pos.len() || radius.len() != self.ref_radius.len() {
            return f64::INFINITY;
        }
        let mut m = 0.0f64;
        for i in 0..pos.len() {
            let d = (pos[i] - self.ref_pos[i]).length() + (radius[i] - self.ref_radius[i]).max(0.0);
            m = m.max(d);
        }
        m
    }

    /// Rebuild `pairs` (with margin = skin/2) if this is the first call, the particle count
    /// changed, or some particle moved more than skin/2 since the last rebuild (counting radius
    /// growth). Returns true if rebuilt. Guarantee: every pair in contact
    /// (|x_i-x_j| < r_i + r_j) at a call is in `pairs` after the call.
    pub fn update(&mut self, bp: &mut dyn BroadPhase, pos: &[Vec2], radius: &[f64]) -> bool {
        if self.max_drift(pos, radius) > 0.5 * self.skin {
            self.force_rebuild(bp, pos, radius);
            true
        } else {
            false
        }
    }

    /// Rebuild `pairs` now, whatever the drift.
    pub fn force_rebuild(&mut self, bp: &mut dyn BroadPhase, pos: &[Vec2], radius: &[f64]) {
        bp.find_pairs(pos, radius, 0.5 * self.skin, &mut self.pairs);
        self.ref_pos.clear();
        self.ref_pos.extend_from_slice(pos);
        self.ref_radius.clear();
        self.ref_radius.extend_from_slice(radius);
        self.built = true;
        self.rebuilds += 1;
    }
}
