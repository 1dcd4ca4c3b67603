//! What the bond and the contact kernels share (neither module imports the other): the
//! per-pair inputs gathered from the two particles, the per-pair output record, and the sort
//! key of a pair.

use hotfrac_core::{Real, Vec2};

/// Sort key of a pair.
#[inline]
pub fn pair_key(i: u32, j: u32) -> u64 {
    ((i as u64) << 32) | j as u64
}

/// Per-particle inputs of one bond or contact evaluation.
#[derive(Clone, Copy, Debug)]
pub struct PairInput {
    /// Centre of i.
    pub xi: Vec2,
    /// Centre of j.
    pub xj: Vec2,
    /// Velocity of i.
    pub vi: Vec2,
    /// Velocity of j.
    pub vj: Vec2,
    /// Angular velocity of i.
    pub wi: Real,
    /// Angular velocity of j.
    pub wj: Real,
    /// Current radius of i.
    pub ri: Real,
    /// Current radius of j.
    pub rj: Real,
    /// Bond-strength factor of the pair (Eq. 9), the mean of the two particles' factors.
    pub strength: Real,
    /// Contact mass m_i m_j/(m_i + m_j).
    pub mc: Real,
    /// Contact inertia I_i I_j/(I_i + I_j).
    pub ic: Real,
}

/// Result of one pair evaluation: force on j (the force on i is its negative), torques, and the
/// pair's term of the particle stress.
///
/// NOTE PERF: the stress term n ⊗ F (the same for both particles, see the particle pass) is
/// formed once per pair here instead of twice in the gather, and the torques are indexed by
/// side; the gather then only adds (callgrind, 11.5k bench specimen: 24.3 → 22.9 M
/// instructions per step).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct PairOut {
    /// Force on j, N/m.
    pub f: Vec2,
    /// Torques [on i, on j], N·m/m.
    pub t: [Real; 2],
    /// Stress term [n_x F_x, n_y F_y, ½ (n_x F_y + n_y F_x)] with n the unit normal from i to j
    /// and F the force on j, N/m.
    pub s: [Real; 3],
}

impl PairOut {
    /// The output of a pair with force `f` on j along the unit normal `n` and torques `ti`, `tj`.
    #[inline(always)]
    pub fn new(f: Vec2, n: Vec2, ti: Real, tj: Real) -> Self {
        Self {
            f,
            t: [ti, tj],
            s: [n.x * f.x, n.y * f.y, 0.5 * (n.x * f.y + n.y * f.x)],
        }
    }
}
