//! Linear contacts with Coulomb friction (Eq. 2, 3, MODEL §2).
//!
//! Overlap δ = r_i^T + r_j^T − g − d, with g the extra gap of Eq. 12 for pairs whose bond broke
//! (a pair with an extra gap touches only after closing it, paper §2.2). k_n = E D t/L (times
//! the Eq. 10 stiffness factor), k_s = 0.4 k_n. Normal force k_n δ, no tension; the shear force
//! accumulates incrementally, dF_s = −k_s [(v_j − v_i)·t − (r_i ω_i + r_j ω_j)] dt (Eq. 3), and is
//! capped at μ_f F_n.

pub use crate::pair::pair_key;
use crate::pair::{PairInput, PairOut};
use hotfrac_core::{Real, Vec2, THICKNESS};

/// Hot per-contact state.
#[derive(Clone, Copy, Debug, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct ContactState {
    /// Shear force on j along t, N/m.
    pub fs: Real,
    /// Normal force of the previous step (compression positive), N/m.
    pub fn_: Real,
    /// Overlap of the previous step, m.
    pub overlap: Real,
    /// Stored elastic energy of the previous step, J/m.
    pub energy: Real,
    /// Extra gap g of Eq. 12, m.
    pub gap: Real,
}

/// Candidate contact pairs (from the Verlet list) and their state; sorted by (i, j).
#[derive(Clone, Debug, Default, serde::Serialize, serde::Deserialize)]
pub struct ContactSet {
    /// First particle.
    pub i: Vec<u32>,
    /// Second particle.
    pub j: Vec<u32>,
    /// State.
    pub state: Vec<ContactState>,
    #[serde(skip)]
    scratch_i: Vec<u32>,
    #[serde(skip)]
    scratch_j: Vec<u32>,
    #[serde(skip)]
    scratch_s: Vec<ContactState>,
}

/// Sorted list of pairs with an extra gap (broken bonds, Eq. 12): `(key, gap)`.
pub type GapList = Vec<(u64, Real)>;

impl ContactSet {
    /// Replace the candidates by `pairs` (sorted, i < j), carrying over the state of pairs that
    /// stay and taking extra gaps from `gaps`. Allocation-free once the buffers are warm.
    pub fn rebuild(&mut self, pairs: &[(u32, u32)], gaps: &GapList) {
        self.scratch_i.clear();
        self.scratch_j.clear();
        self.scratch_s.clear();
        let mut a = 0;
        let mut g = 0;
        for &(i, j) in pairs {
            let k = pair_key(i, j);
            while a < self.i.len() && pair_key(self.i[a], self.j[a]) < k {
                a += 1;
            }
            while g < gaps.len() && gaps[g].0 < k {
                g += 1;
            }
            let mut st = if a < self.i.len() && pair_key(self.i[a], self.j[a]) == k {
                self.state[a]
            } else {
                ContactState::default()
            };
            st.gap = if g < gaps.len() && gaps[g].0 == k {
                gaps[g].1
            } else {
                0.0
            };
            self.scratch_i.push(i);
            self.scratch_j.push(j);
            self.scratch_s.push(st);
        }
        std::mem::swap(&mut self.i, &mut self.scratch_i);
        std::mem::swap(&mut self.j, &mut self.scratch_j);
        std::mem::swap(&mut self.state, &mut self.scratch_s);
    }

    /// Set the extra gap of one pair if it is a candidate.
    pub fn set_gap(&mut self, i: u32, j: u32, gap: Real) {
        let k = pair_key(i, j);
        let (mut lo, mut hi) = (0, self.i.len());
        while lo < hi {
            let mid = (lo + hi) / 2;
            if pair_key(self.i[mid], self.j[mid]) < k {
                lo = mid + 1;
            } else {
                hi = mid;
            }
        }
        if lo < self.i.len() && pair_key(self.i[lo], self.j[lo]) == k {
            self.state[lo].gap = gap;
        }
    }

    /// Number of candidates.
    pub fn len(&self) -> usize {
        self.i.len()
    }

    /// True when there are no candidates.
    pub fn is_empty(&self) -> bool {
        self.i.is_empty()
    }
}

/// Constants of the contact kernel.
#[derive(Clone, Copy, Debug)]
pub struct ContactConstants {
    /// E, Pa.
    pub e: Real,
    /// k_s/k_n.
    pub ratio: Real,
    /// μ_f.
    pub friction: Real,
    /// Viscous damping ratio β (0 = none).
    pub beta: Real,
    /// Time step, s.
    pub dt: Real,
}

/// Energy bookkeeping of one contact evaluation.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ContactEvent {
    /// Stored energy now, J/m.
    pub stored: Real,
    /// Energy dissipated by sliding this step, J/m.
    pub friction: Real,
    /// Energy dissipated by the dashpots this step, J/m.
    pub damping: Real,
    /// Whether the pair touches.
    pub active: bool,
}

/// A candidate that does not touch: the shear history is lost and any stored energy is
/// released (it is zero at separation for the normal part; the shear part is counted as
/// friction).
#[inline]
pub fn release(s: &mut ContactState, ev: &mut ContactEvent) {
    ev.friction = s.energy;
    *s = ContactState {
        gap: s.gap,
        ..Default::default()
    };
}

/// Whether a candidate pair touches: |x_j − x_i| < r_i + r_j − g.
#[inline(always)]
pub fn touching(s: &ContactState, xi: Vec2, xj: Vec2, ri: Real, rj: Real) -> bool {
    let reach = ri + rj - s.gap;
    (xj - xi).length_squared() < reach * reach
}

/// Evaluate one contact (Eq. 3–5). `stiffness` is the Eq. 10 factor of the pair.
#[inline]
pub fn contact_kernel(
    s: &mut ContactState,
    p: &PairInput,
    c: &ContactConstants,
    stiffness: Real,
    out: &mut PairOut,
) -> ContactEvent {
    let d = p.xj - p.xi;
    let reach = p.ri + p.rj - s.gap;
    let d2 = d.length_squared();
    if d2 >= reach * reach {
        let mut ev = ContactEvent::default();
        release(s, &mut ev);
        *out = PairOut::default();
        return ev;
    }
    contact_kernel_touching(s, p, c, stiffness, out, d, d2)
}

/// [`contact_kernel`] for a pair known to touch, given d = x_j − x_i and d² = |d|² (as
/// [`touching`] computed them).
#[inline(always)]
pub fn contact_kernel_touching(
    s: &mut ContactState,
    p: &PairInput,
    c: &ContactConstants,
    stiffness: Real,
    out: &mut PairOut,
    d: Vec2,
    d2: Real,
) -> ContactEvent {
    let l = p.ri + p.rj;
    let reach = l - s.gap;
    let mut ev = ContactEvent::default();
    // NOTE PERF: two reciprocals replace the divisions of the textbook form.
    let dist = d2.sqrt();
    let n = d * (1.0 / dist);
    let t = Vec2::new(-n.y, n.x);
    let overlap = reach - dist;
    let rr = p.ri * p.rj;
    let kn = c.e * 4.0 * rr * THICKNESS / (l * l) * stiffness;
    let ks = c.ratio * kn;
    let dv = p.vj - p.vi;
    let vn = dv.dot(n);
    let vs = dv.dot(t) - (p.ri * p.wi + p.rj * p.wj);
    let fn_ = kn * overlap;
    let fs_old = s.fs;
    let mut fs = s.fs - ks * vs * c.dt;
    let cap = c.friction * fn_;
    if fs.abs() > cap {
        fs = fs.signum() * cap;
    }
    let stored = 0.5 * (kn * overlap * overlap + fs * fs / ks);
    // Work done on the contact springs (midpoint rule) minus the change of stored energy.
    let dov = if s.fn_ > 0.0 {
        overlap - s.overlap
    } else {
        overlap
    };
    let work = 0.5 * (s.fn_ + fn_) * dov - 0.5 * (fs_old + fs) * vs * c.dt;
    ev.friction = work - (stored - s.energy);
    ev.stored = stored;
    ev.active = true;
    s.fs = fs;
    s.fn_ = fn_;
    s.overlap = overlap;
    s.energy = stored;

    if c.beta > 0.0 {
        let mut fdn = -2.0 * c.beta * (kn * p.mc).sqrt() * vn;
        let fds = -2.0 * c.beta * (ks * p.mc).sqrt() * vs;
        // No tensile total normal force (a dashpot cannot pull a contact together).
        if fn_ + fdn < 0.0 {
            fdn = -fn_;
        }
        ev.damping = -(fdn * vn + fds * vs) * c.dt;
        let f_on_j = n * (fn_ + fdn) + t * (fs + fds);
        let ft = fs + fds;
        *out = PairOut::new(f_on_j, n, -p.ri * ft, -p.rj * ft);
    } else {
        // NOTE PERF: without dashpots the zero dashpot terms are left out; as in the bond
        // kernel, only the sign of a zero in the output can change, which the gather ignores.
        let f_on_j = n * fn_ + t * fs;
        *out = PairOut::new(f_on_j, n, -p.ri * fs, -p.rj * fs);
    }
    ev
}
