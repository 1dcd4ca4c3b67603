//! Parallel bonds with damage, softening and the brittle–ductile transition (MODEL §2–3).
//!
//! Kinematics (Eq. 1, 2): L = r_i + r_j, D = 4 r_i r_j/(r_i + r_j), A = D t, I = D³ t/12.
//! The normal displacement is total, u_n = d − (r_i^T + r_j^T + g0) (tension positive), so a
//! uniform expansion with a free boundary gives exactly zero force; the shear displacement and
//! the relative rotation accumulate incrementally, du_s = [(v_j − v_i)·t − (L/2)(ω_i + ω_j)] dt,
//! dθ = (ω_j − ω_i) dt (Eq. 1).
//!
//! Damage (Eq. 6): with ε_n = (u_n + β̄ |θ| D/2)/L (β̄ the moment contribution factor, 1 as
//! printed in MODEL §3, *calibrated* like PFC's `pb_mcf`), ε_s = |u_s|/L and the onset strains
//! ε_n^u = σ_c,T/E, ε_s^u = τ_c,T/(0.4 E),
//! D = 1 − exp(−(x_n + x_s)), x = max(0, (ε − ε^u)/ε^u); this is the four cases of Eq. 6 at once.
//! Brittle–ductile (Eq. 14–15): D̃ = γ_d D, γ_d = exp(−n_d σ3), never decreasing.
//! Forces (Eq. 7): stiffnesses × (1 − D̃); the tensile stress σ = F_n/A + β̄|M|(D/2)/I and the shear
//! stress τ = |F_s|/A are capped at σ_c,T(1 − D̃), τ_c,T(1 − D̃); the excess becomes plastic
//! displacement. The bond is removed when the raw damage D > 0.999, whatever γ_d (MODEL §3.6 as
//! corrected: the paper's Eq. 12 text breaks on D; confinement slows the loss of stiffness and
//! strength through D̃ in Eq. 7 but never makes a bond unbreakable).

pub use crate::pair::{PairInput, PairOut};
use hotfrac_core::{Real, Vec2, THICKNESS};
use wide::f64x2;

/// Raw damage D (Eq. 6, not D̃) above which a bond is removed (MODEL §3.6).
pub const DAMAGE_REMOVAL: Real = 0.999;

/// Hot per-bond state, updated together by the bond kernel.
///
/// NOTE PERF: the kernel reads and writes every field of a bond at once, so the mutable state of
/// one bond is one record, while the pair indices stay in their own arrays. The creation gap
/// (read only) and the plastic displacements (zero for most bonds and rarely written, read only
/// when [`BondState::plastic`] is set) live in arrays of their own ([`BondSet::gap0`],
/// [`BondSet::plastic`]): the record shrank from 104 to 72 bytes (11.5k bench specimen: 2.4 →
/// 1.7 MB read and written per step).
#[derive(Clone, Copy, Debug, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct BondState {
    /// Accumulated shear displacement u_s, m.
    pub us: Real,
    /// Accumulated relative rotation θ = θ_j − θ_i, rad.
    pub theta: Real,
    /// Normal force, N/m, tension positive.
    pub fn_: Real,
    /// Shear force on j along t, N/m.
    pub fs: Real,
    /// Moment on i (τ_i = +M, τ_j = −M), N·m/m.
    pub m: Real,
    /// Normal displacement of the previous step, m (energy account).
    pub un_prev: Real,
    /// Stored elastic energy of the previous step, J/m.
    pub energy: Real,
    /// Damage D̃ (history maximum).
    pub damage: Real,
    /// Whether the normal part dominated the last damage increase (crack mode).
    pub normal_dominated: bool,
    /// False once removed.
    pub alive: bool,
    /// True once the removal is recorded as a crack (the bond stays stored until the next
    /// compaction).
    pub recorded: bool,
    /// Whether the bond's plastic displacements ([`BondSet::plastic`]) may differ from +0.0;
    /// while false the kernel does not read them.
    pub plastic: bool,
}

/// Plastic displacements of a bond (zero until its strength cap is first reached).
#[derive(Clone, Copy, Debug, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct BondPlastic {
    /// Plastic normal displacement, m.
    pub un_p: Real,
    /// Plastic shear displacement, m.
    pub us_p: Real,
    /// Plastic rotation, rad.
    pub theta_p: Real,
}

/// The bonds: pair indices, creation geometry for crack widths, and hot state.
#[derive(Clone, Debug, Default, serde::Serialize, serde::Deserialize)]
pub struct BondSet {
    /// First particle (i < j).
    pub i: Vec<u32>,
    /// Second particle.
    pub j: Vec<u32>,
    /// Hot state.
    pub state: Vec<BondState>,
    /// Gap at bond creation g0, m (negative = overlap at creation).
    pub gap0: Vec<Real>,
    /// Plastic displacements (read only for bonds with [`BondState::plastic`] set).
    pub plastic: Vec<BondPlastic>,
    /// Body-frame angle of the bond direction in particle i at creation (crack width, Eq. 28), rad.
    pub angle_i: Vec<Real>,
    /// Body-frame angle of the reverse bond direction in particle j at creation, rad.
    pub angle_j: Vec<Real>,
    /// Number of bonds installed at the start.
    pub installed: usize,
}

impl BondSet {
    /// Bonds between the given pairs, created at the current positions with gaps `gap0`. The
    /// bonds are stored sorted by (i, j), whatever the order of `pairs` (the step sweeps the
    /// pairs in the order of their first particle).
    pub fn new(pairs: &[(u32, u32)], gap0: &[Real], pos: &[Vec2], rot: &[Real]) -> Self {
        assert_eq!(pairs.len(), gap0.len());
        let mut order: Vec<usize> = (0..pairs.len()).collect();
        order.sort_by_key(|&k| crate::pair::pair_key(pairs[k].0, pairs[k].1));
        let mut s = Self::default();
        for (&(i, j), &g) in order.iter().map(|&k| (&pairs[k], &gap0[k])) {
            assert!(i < j, "bond pairs must have i < j");
            let d = pos[j as usize] - pos[i as usize];
            let a = d.y.atan2(d.x);
            s.i.push(i);
            s.j.push(j);
            s.angle_i.push(a - rot[i as usize]);
            s.angle_j.push(a + std::f64::consts::PI - rot[j as usize]);
            s.gap0.push(g);
            s.plastic.push(BondPlastic::default());
            s.state.push(BondState {
                un_prev: 0.0,
                alive: true,
                ..Default::default()
            });
        }
        s.installed = s.i.len();
        s
    }

    /// Number of bonds still stored (alive or awaiting compaction).
    pub fn len(&self) -> usize {
        self.i.len()
    }

    /// True when no bonds are stored.
    pub fn is_empty(&self) -> bool {
        self.i.is_empty()
    }

    /// Number of intact (alive) bonds.
    pub fn alive_count(&self) -> usize {
        self.state.iter().filter(|s| s.alive).count()
    }

    /// Whether the bonds are sorted by (i, j), as [`BondSet::new`] stores them.
    pub fn is_sorted(&self) -> bool {
        self.i
            .iter()
            .zip(&self.j)
            .map(|(&i, &j)| crate::pair::pair_key(i, j))
            .is_sorted()
    }

    /// Sort the bonds by (i, j) (for a set whose fields were filled by hand).
    pub fn sort(&mut self) {
        if self.is_sorted() {
            return;
        }
        let mut order: Vec<usize> = (0..self.len()).collect();
        order.sort_by_key(|&k| crate::pair::pair_key(self.i[k], self.j[k]));
        fn permute<T: Copy>(v: &mut Vec<T>, order: &[usize]) {
            *v = order.iter().map(|&k| v[k]).collect();
        }
        permute(&mut self.i, &order);
        permute(&mut self.j, &order);
        permute(&mut self.state, &order);
        permute(&mut self.gap0, &order);
        permute(&mut self.plastic, &order);
        permute(&mut self.angle_i, &order);
        permute(&mut self.angle_j, &order);
    }

    /// Drop removed bonds (keeps order, so lists stay sorted).
    pub fn compact(&mut self) {
        let mut w = 0;
        for r in 0..self.i.len() {
            if self.state[r].alive {
                self.i[w] = self.i[r];
                self.j[w] = self.j[r];
                self.state[w] = self.state[r];
                self.gap0[w] = self.gap0[r];
                self.plastic[w] = self.plastic[r];
                self.angle_i[w] = self.angle_i[r];
                self.angle_j[w] = self.angle_j[r];
                w += 1;
            }
        }
        self.i.truncate(w);
        self.j.truncate(w);
        self.state.truncate(w);
        self.gap0.truncate(w);
        self.plastic.truncate(w);
        self.angle_i.truncate(w);
        self.angle_j.truncate(w);
    }
}

/// Everything the bond kernel needs that is the same for all bonds.
#[derive(Clone, Copy, Debug)]
pub struct BondConstants {
    /// E, Pa.
    pub e: Real,
    /// k_s/k_n.
    pub ratio: Real,
    /// σ_c, Pa.
    pub sigma_c: Real,
    /// τ_c, Pa.
    pub tau_c: Real,
    /// n_d, 1/MPa.
    pub n_d: Real,
    /// Fixed σ3 in MPa, or negative to use the local stress.
    pub applied_sigma3_mpa: Real,
    /// 1/E, 1/Pa (NOTE PERF: the kernel multiplies by reciprocals; divisions were a quarter of
    /// its time).
    pub inv_e: Real,
    /// 1/(k_s/k_n).
    pub inv_ratio: Real,
    /// 1/σ_c, 1/Pa.
    pub inv_sigma_c: Real,
    /// 1/τ_c, 1/Pa.
    pub inv_tau_c: Real,
    /// Moment contribution factor β̄ to the bond's tensile stress and normal strain (PFC's
    /// `pb_mcf`; 1 = MODEL §3 as printed).
    pub moment_factor: Real,
    /// Normal onset strain per unit strength factor, σ_c/E, made smaller by a relative 10⁻⁶
    /// (a strain below it times the strength factor is certainly below the onset).
    pub onset_n: Real,
    /// Shear onset strain per unit strength factor, τ_c/(0.4 E), made smaller likewise.
    pub onset_s: Real,
    /// Whether the kernel may take its elastic shortcut below the damage onset (needs β̄ ≥ 0).
    pub elastic_shortcut: bool,
    /// Brittle law instead of damage.
    pub brittle: bool,
    /// Viscous damping ratio β (0 = none).
    pub beta: Real,
    /// Time step, s.
    pub dt: Real,
}

/// The cached per-bond constants of the kernel: those that cost a division or several
/// multiplications. Everything else the kernel needs (Eq. 2, 7, 9) follows from these, the two
/// radii and the pair's strength factor with a few operations, see [`BondGeometry::expand`].
///
/// NOTE PERF: computing the constants took ≈ 40 instructions and four divisions per bond and
/// step (callgrind: 21.9 → 21.0 M instructions per step of the 11.5k bench specimen), so the
/// pipeline caches them per bond and recomputes them (with [`BondGeometry::new`], so the values
/// are bit-identical) only when a radius, a strength factor, the material or the bond list
/// changes. The cache first held all 15 constants (120 bytes per bond, 2.8 MB streamed per step
/// of that specimen); it now holds eight (64 bytes, one cache line), and
/// [`BondGeometry::expand`] redoes the remaining multiplications of [`BondGeometry::new`] in the
/// same order, so the constants are bit-identical. Measured (fastest of 5 rounds, 1 thread,
/// with the hot/cold split of [`BondState`]): 100k lattice 23.1–23.3 → 19.6–20.8 ms per step;
/// on the 11.5k specimen, whose data mostly stay in the 4 MB L2, the kernel is bound by its
/// floating-point operations, and a 32-byte record (four constants, eleven more operations per
/// bond) was 20 µs per step slower than this one.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct BondGeometry {
    /// 1/L, L = r_i + r_j.
    pub inv_l: Real,
    /// 1/D, D = 4 r_i r_j/(r_i + r_j).
    pub inv_dia: Real,
    /// Undamaged normal stiffness k_n = E A/L.
    pub kn0: Real,
    /// Undamaged rotational stiffness k_θ = E I/L, I = D³ t/12.
    pub kt0: Real,
    /// 1/k_n.
    pub inv_kn0: Real,
    /// 1/k_θ.
    pub inv_kt0: Real,
    /// Bending stress per unit moment (D/2)/I = 6/(D² t).
    pub bend_per_m: Real,
    /// 1/strength factor.
    pub inv_strength: Real,
}

/// All per-bond constants of the kernel (from [`BondGeometry::expand`]).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct BondConstantsFull {
    /// L = r_i + r_j, m.
    pub l: Real,
    /// 1/L.
    pub inv_l: Real,
    /// D = 4 r_i r_j/(r_i + r_j), m.
    pub dia: Real,
    /// A = D t, m².
    pub area: Real,
    /// Undamaged normal stiffness k_n = E A/L.
    pub kn0: Real,
    /// Undamaged shear stiffness k_s = (k_s/k_n) k_n.
    pub ks0: Real,
    /// Undamaged rotational stiffness k_θ = E I/L, I = D³ t/12.
    pub kt0: Real,
    /// 1/k_n.
    pub inv_kn0: Real,
    /// 1/k_s.
    pub inv_ks0: Real,
    /// 1/k_θ.
    pub inv_kt0: Real,
    /// Bending stress per unit moment (D/2)/I = 6/(D² t).
    pub bend_per_m: Real,
    /// 1/A.
    pub inv_area: Real,
    /// Tensile strength σ_c,T = σ_c × strength factor (Eq. 9), Pa.
    pub sig_c: Real,
    /// Shear strength τ_c,T = τ_c × strength factor, Pa.
    pub tau_c: Real,
    /// 1/strength factor.
    pub inv_strength: Real,
}

impl BondGeometry {
    /// The cached constants of a bond between radii `ri`, `rj` with the pair's Eq. 9 factor
    /// `strength`.
    #[inline]
    pub fn new(ri: Real, rj: Real, strength: Real, c: &BondConstants) -> Self {
        // NOTE PERF: reciprocals instead of the divisions of the textbook form.
        let l = ri + rj;
        let inv_l = 1.0 / l;
        let rr = ri * rj;
        let dia = 4.0 * rr * inv_l;
        let inv_dia = 0.25 * l / rr;
        let area = dia * THICKNESS;
        let inert = dia * dia * dia * THICKNESS / 12.0;
        let inv_e = c.inv_e;
        // 1/k of the undamaged springs, and the bending stress per unit moment (D/2)/I = 6/D².
        Self {
            inv_l,
            inv_dia,
            kn0: c.e * area * inv_l,
            kt0: c.e * inert * inv_l,
            inv_kn0: l * inv_dia * inv_e / THICKNESS,
            inv_kt0: 12.0 * l * inv_dia * inv_dia * inv_dia * inv_e / THICKNESS,
            bend_per_m: 6.0 * inv_dia * inv_dia / THICKNESS,
            inv_strength: 1.0 / strength,
        }
    }

    /// All constants of the bond, for the same radii and strength factor as [`Self::new`] was
    /// given (a few multiplications, in the order of [`Self::new`]'s textbook form).
    #[inline(always)]
    pub fn expand(
        &self,
        ri: Real,
        rj: Real,
        strength: Real,
        c: &BondConstants,
    ) -> BondConstantsFull {
        let l = ri + rj;
        let rr = ri * rj;
        let dia = 4.0 * rr * self.inv_l;
        let kn0 = self.kn0;
        let inv_kn0 = self.inv_kn0;
        BondConstantsFull {
            l,
            inv_l: self.inv_l,
            dia,
            area: dia * THICKNESS,
            kn0,
            ks0: c.ratio * kn0,
            kt0: self.kt0,
            inv_kn0,
            inv_ks0: inv_kn0 * c.inv_ratio,
            inv_kt0: self.inv_kt0,
            bend_per_m: self.bend_per_m,
            inv_area: self.inv_dia / THICKNESS,
            sig_c: c.sigma_c * strength,
            tau_c: c.tau_c * strength,
            inv_strength: self.inv_strength,
        }
    }
}

/// What one bond evaluation did besides forces.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct BondEvent {
    /// Stored elastic energy now, J/m.
    pub stored: Real,
    /// Energy dissipated this step by plasticity and damage (including release at removal), J/m.
    pub dissipated: Real,
    /// Energy dissipated by the bond's dashpots this step, J/m.
    pub damping: Real,
    /// The bond was removed this step.
    pub broke: bool,
}

/// Remove a bond (MODEL §3.6): its stored energy is released as fracture energy and it carries
/// no force from now on.
#[inline]
fn remove(s: &mut BondState, out: &mut PairOut) -> BondEvent {
    let ev = BondEvent {
        broke: true,
        dissipated: s.energy,
        ..Default::default()
    };
    s.alive = false;
    s.energy = 0.0;
    s.fn_ = 0.0;
    s.fs = 0.0;
    s.m = 0.0;
    *out = PairOut::default();
    ev
}

/// Evaluate one bond (Eq. 1, 2, 6, 7, 14, 15) with hot state `s`, plastic displacements `pl`
/// and creation gap `gap0`. `g` holds the bond's constants (Eq. 2 geometry
/// and stiffnesses, Eq. 9 strengths; see [`BondGeometry::new`]), `sigma3_pa` gives the local
/// minor principal compressive stress on demand (used unless `c.applied_sigma3_mpa ≥ 0`; it is
/// asked for only when the bond is past its damage onset).
#[inline]
#[allow(clippy::too_many_arguments)]
pub fn bond_kernel(
    s: &mut BondState,
    pl: &mut BondPlastic,
    gap0: Real,
    p: &PairInput,
    g: &BondGeometry,
    c: &BondConstants,
    sigma3_pa: impl FnOnce() -> Real,
    out: &mut PairOut,
) -> BondEvent {
    let mut ev = BondEvent::default();
    if !s.alive {
        *out = PairOut::default();
        return ev;
    }
    // NOTE PERF: one reciprocal replaces the divisions by the distance.
    let d = p.xj - p.xi;
    let dist = d.length();
    let inv_dist = 1.0 / dist;
    let n = d * inv_dist;
    let t = Vec2::new(-n.y, n.x);
    let BondConstantsFull {
        l,
        inv_l,
        dia,
        area,
        kn0,
        ks0,
        kt0,
        inv_kn0,
        inv_ks0,
        inv_kt0,
        bend_per_m,
        inv_area,
        sig_c,
        tau_c,
        inv_strength,
    } = g.expand(p.ri, p.rj, p.strength, c);

    // Kinematics (Eq. 1).
    let dv = p.vj - p.vi;
    let vn = dv.dot(n);
    let vs = dv.dot(t) - 0.5 * l * (p.wi + p.wj);
    let vr = p.wj - p.wi;
    let un = dist - (l + gap0);
    let dun = un - s.un_prev;
    let dus = vs * c.dt;
    let dth = vr * c.dt;
    s.us += dus;
    s.theta += dth;
    s.un_prev = un;

    let (fn_old, fs_old, m_old) = (s.fn_, s.fs, s.m);
    // NOTE PERF: x − (+0.0) = x for every x, so skipping the read of zero plastic displacements
    // is bit-identical.
    let (un_p, us_p, theta_p) = if s.plastic {
        (pl.un_p, pl.us_p, pl.theta_p)
    } else {
        (0.0, 0.0, 0.0)
    };

    if c.brittle {
        let fnv = kn0 * (un - un_p);
        let mv = kt0 * (s.theta - theta_p);
        let fsv = -ks0 * (s.us - us_p);
        let sigma = fnv * inv_area + c.moment_factor * mv.abs() * bend_per_m;
        let tau = fsv.abs() * inv_area;
        if sigma >= sig_c || tau >= tau_c {
            s.damage = 1.0;
            s.normal_dominated = sigma / sig_c >= tau / tau_c;
            return remove(s, out);
        }
        s.fn_ = fnv;
        s.fs = fsv;
        s.m = mv;
    } else {
        // Damage (Eq. 6) with γ_d (Eq. 14–15).
        let eps_n = (un + c.moment_factor * s.theta.abs() * 0.5 * dia) * inv_l;
        let eps_s = s.us.abs() * inv_l;
        // x = (ε − ε^u)/ε^u = ε/ε^u − 1 with ε_n^u = σ_c,T/E, ε_s^u = τ_c,T/(0.4 E).
        // NOTE PERF: the kernel is bound by its floating-point operations (≈ 150 per bond);
        // a bond well below both onsets (strains below the onset strains × (1 − 10⁻⁶), which
        // bounds the rounding of the exact form by far) has x_n = x_s = 0 exactly, and skips
        // the eleven operations that compute them.
        let onset_n = c.onset_n * p.strength;
        let below = eps_n < onset_n && eps_s < c.onset_s * p.strength;
        // NOTE PERF: an undamaged bond without plastic displacement below both onsets is
        // elastic: its tensile and shear stresses are E ε_n < σ_c,T and (k_s/k_n) E ε_s < τ_c,T
        // (the rounding of either side is bounded by far by the 10⁻⁶ margin of the onset test
        // while the compression stays below 10⁶ onset strains and β̄ ≥ 0), so neither cap
        // applies and the trial forces are the forces: the same operations as the general path
        // with D̃ = 0 and zero plastic displacements, without the cap tests (11.5k bench
        // specimen, fastest of 30 rounds: pairs 1090–1115 → 1030–1065 µs per step).
        if below && c.elastic_shortcut && s.damage == 0.0 && !s.plastic && un > -1e6 * onset_n * l {
            s.fn_ = kn0 * un;
            s.fs = -ks0 * s.us;
            s.m = kt0 * s.theta;
        } else {
            let (xn, xs) = if below {
                (0.0, 0.0)
            } else {
                (
                    (eps_n * c.e * c.inv_sigma_c * inv_strength - 1.0).max(0.0),
                    (eps_s * c.ratio * c.e * c.inv_tau_c * inv_strength - 1.0).max(0.0),
                )
            };
            if xn + xs > 0.0 {
                let dmg = 1.0 - (-(xn + xs)).exp();
                let s3 = if c.applied_sigma3_mpa >= 0.0 {
                    c.applied_sigma3_mpa
                } else {
                    (sigma3_pa() * 1e-6).max(0.0)
                };
                let dt_ = dmg * (-c.n_d * s3).exp();
                if dt_ > s.damage {
                    s.damage = dt_;
                    s.normal_dominated = xn >= xs;
                }
                // MODEL §3.6 (the paper's Eq. 12 text): the bond is removed when the raw
                // damage D of Eq. 6 exceeds 0.999, whatever γ_d; the crack's mode is that of
                // the strains that make up D now. D̃ is the largest γ_d D so far and γ_d ≤ 1,
                // so D̃ > 0.999 implies a step with D > 0.999: this one test covers both.
                if dmg > DAMAGE_REMOVAL {
                    s.normal_dominated = xn >= xs;
                    return remove(s, out);
                }
            }
            let keep = 1.0 - s.damage;
            let kn = kn0 * keep;
            let ks = ks0 * keep;
            let kt = kt0 * keep;
            // Elastic trial forces (Eq. 7 stiffnesses).
            let mut fnv = kn * (un - un_p);
            let mut mv = kt * (s.theta - theta_p);
            let mut fsv = -ks * (s.us - us_p);
            // Tensile cap σ ≤ σ_c,T (1 − D̃) (Eq. 7); compression is not capped.
            let cap_s = sig_c * keep;
            let bend = c.moment_factor * mv.abs() * bend_per_m;
            let sigma = fnv * inv_area + bend;
            if sigma > cap_s {
                if fnv > 0.0 {
                    let f = cap_s / sigma;
                    fnv *= f;
                    mv *= f;
                } else {
                    let mabs = (cap_s - fnv * inv_area).max(0.0)
                        / (bend_per_m * c.moment_factor.max(1e-12));
                    mv = mv.signum() * mabs.min(mv.abs());
                }
                let inv_keep = 1.0 / keep;
                if !s.plastic {
                    *pl = BondPlastic::default();
                    s.plastic = true;
                }
                pl.un_p = un - fnv * inv_kn0 * inv_keep;
                pl.theta_p = s.theta - mv * inv_kt0 * inv_keep;
            }
            let cap_t = tau_c * keep * area;
            if fsv.abs() > cap_t {
                fsv = fsv.signum() * cap_t;
                if !s.plastic {
                    *pl = BondPlastic::default();
                    s.plastic = true;
                }
                pl.us_p = s.us + fsv * inv_ks0 / keep;
            }
            s.fn_ = fnv;
            s.fs = fsv;
            s.m = mv;
        }
    }

    // Energy account: work done on the bond by the particles (midpoint rule) minus the change
    // of stored energy is what plasticity and damage dissipated.
    let keep = 1.0 - s.damage;
    let stored =
        0.5 * (s.fn_ * s.fn_ * inv_kn0 + s.fs * s.fs * inv_ks0 + s.m * s.m * inv_kt0) / keep;
    let work =
        0.5 * (fn_old + s.fn_) * dun - 0.5 * (fs_old + s.fs) * dus + 0.5 * (m_old + s.m) * dth;
    ev.dissipated = work - (stored - s.energy);
    ev.stored = stored;
    s.energy = stored;

    // Dashpots (Eq. 4–5, with a rotational one, C = 2β√(k m_c)).
    if c.beta > 0.0 {
        let fdn = -2.0 * c.beta * (kn0 * keep * p.mc).sqrt() * vn;
        let fds = -2.0 * c.beta * (ks0 * keep * p.mc).sqrt() * vs;
        let md = -2.0 * c.beta * (kt0 * keep * p.ic).sqrt() * vr;
        ev.damping = -(fdn * vn + fds * vs + md * vr) * c.dt;
        let f_on_j = n * (-s.fn_ + fdn) + t * (s.fs + fds);
        let ft = f_on_j.dot(t);
        *out = PairOut::new(
            f_on_j,
            n,
            -0.5 * l * ft + s.m - md,
            -0.5 * l * ft - s.m + md,
        );
    } else {
        // NOTE PERF: without dashpots the zero dashpot terms are left out (four operations per
        // bond). This can change only the sign of a zero in the output record, and the gather
        // sums start from +0.0, which no signed zero changes, so the results are bit-identical.
        let f_on_j = n * (-s.fn_) + t * s.fs;
        let ft = f_on_j.dot(t);
        *out = PairOut::new(f_on_j, n, -0.5 * l * ft + s.m, -0.5 * l * ft - s.m);
    }
    ev
}

/// The per-particle inputs of two bonds, lane k for bond k (as [`PairInput`], without the
/// contact mass and inertia, which only the dashpots use).
///
/// NOTE PERF: gathered straight from the particle records into the lanes; building two
/// [`PairInput`]s on the stack and loading lanes from them stalled on store forwarding (pairs
/// 1.00 → 1.23 ms per step on the 11.5k specimen).
#[derive(Clone, Copy, Debug)]
pub struct PairInput2 {
    /// Centre of i, [x, y].
    pub xi: [f64x2; 2],
    /// Centre of j, [x, y].
    pub xj: [f64x2; 2],
    /// Velocity of i, [x, y].
    pub vi: [f64x2; 2],
    /// Velocity of j, [x, y].
    pub vj: [f64x2; 2],
    /// Angular velocity of i.
    pub wi: f64x2,
    /// Angular velocity of j.
    pub wj: f64x2,
    /// Current radius of i.
    pub ri: f64x2,
    /// Current radius of j.
    pub rj: f64x2,
    /// Bond-strength factor of the pair, ½ (s_i + s_j).
    pub strength: f64x2,
}

/// One bond of a [`bond_kernel_pair`] evaluation: its state, gap at creation, inputs, cached
/// geometry and output record.
pub struct BondLane<'a> {
    /// Hot state.
    pub s: &'a mut BondState,
    /// Gap at creation g0, m.
    pub gap0: Real,
    /// Cached per-bond constants.
    pub g: &'a BondGeometry,
    /// Output record.
    pub out: &'a mut PairOut,
}

/// Whether [`bond_kernel_pair`] may be used at all with the constants `c`: the damage law
/// with the elastic shortcut and without dashpots.
#[inline]
// `!(β > 0)` is the scalar kernel's no-dashpot branch exactly, NaN included.
#[allow(clippy::neg_cmp_op_on_partial_ord)]
pub fn pair_kernel_applies(c: &BondConstants) -> bool {
    !c.brittle && c.elastic_shortcut && !(c.beta > 0.0)
}

/// Two bonds at once in 2-lane SIMD when both take [`bond_kernel`]'s elastic shortcut (alive,
/// undamaged, not plastic, below both onsets, compression within bounds) and `c` passes
/// [`pair_kernel_applies`]: the same IEEE operations in the same order per bond as the scalar
/// kernel, so the results are bit-identical. Returns `None`, having written nothing, when
/// either bond is not on that path; the caller then runs [`bond_kernel`] on both.
///
/// NOTE PERF: the pair kernels are bound by floating-point operations; two bonds per SSE2
/// instruction (11.5k bench specimen, fastest of 15 rounds, 1 thread: pairs 1000–1010 →
/// 840–860 µs per step, whole step 1.40–1.43 → 1.24–1.26 ms; callgrind 18.0 → 15.7 M
/// instructions per step).
#[inline]
pub fn bond_kernel_pair<'a>(
    a: &mut BondLane<'a>,
    b: &mut BondLane<'a>,
    p: &PairInput2,
    c: &BondConstants,
) -> Option<[BondEvent; 2]> {
    let quick = |s: &BondState| s.alive && s.damage == 0.0 && !s.plastic;
    if !quick(a.s) || !quick(b.s) {
        return None;
    }
    let v = |x: Real, y: Real| f64x2::new([x, y]);
    let splat = f64x2::splat;
    let dx = p.xj[0] - p.xi[0];
    let dy = p.xj[1] - p.xi[1];
    let dist = (dx * dx + dy * dy).sqrt();
    let inv_dist = splat(1.0) / dist;
    let nx = dx * inv_dist;
    let ny = dy * inv_dist;
    let (tx, ty) = (-ny, nx);
    // The constants of `BondGeometry::expand` that the elastic path uses.
    let (ri, rj) = (p.ri, p.rj);
    let l = ri + rj;
    let rr = ri * rj;
    let inv_l = v(a.g.inv_l, b.g.inv_l);
    let dia = splat(4.0) * rr * inv_l;
    let kn0 = v(a.g.kn0, b.g.kn0);
    let ks0 = splat(c.ratio) * kn0;
    let kt0 = v(a.g.kt0, b.g.kt0);
    let inv_kn0 = v(a.g.inv_kn0, b.g.inv_kn0);
    let inv_ks0 = inv_kn0 * splat(c.inv_ratio);
    let inv_kt0 = v(a.g.inv_kt0, b.g.inv_kt0);
    let strength = p.strength;

    // Kinematics (Eq. 1).
    let dvx = p.vj[0] - p.vi[0];
    let dvy = p.vj[1] - p.vi[1];
    let vs = (dvx * tx + dvy * ty) - splat(0.5) * l * (p.wi + p.wj);
    let vr = p.wj - p.wi;
    let un = dist - (l + v(a.gap0, b.gap0));
    let dun = un - v(a.s.un_prev, b.s.un_prev);
    let dt = splat(c.dt);
    let dus = vs * dt;
    let dth = vr * dt;
    let us = v(a.s.us, b.s.us) + dus;
    let theta = v(a.s.theta, b.s.theta) + dth;
    let eps_n = (un + splat(c.moment_factor) * theta.abs() * splat(0.5) * dia) * inv_l;
    let eps_s = us.abs() * inv_l;
    let onset_n = splat(c.onset_n) * strength;
    let onset_s = splat(c.onset_s) * strength;
    let floor = splat(-1e6) * onset_n * l;
    let (en, es, on, os, u, fl) = (
        eps_n.to_array(),
        eps_s.to_array(),
        onset_n.to_array(),
        onset_s.to_array(),
        un.to_array(),
        floor.to_array(),
    );
    let elastic = |k: usize| en[k] < on[k] && es[k] < os[k] && u[k] > fl[k];
    if !elastic(0) || !elastic(1) {
        return None;
    }
    let fn_ = kn0 * un;
    let fs = -ks0 * us;
    let m = kt0 * theta;

    // Energy account as in `bond_kernel`; 1 − D̃ = 1 exactly, and x/1 = x.
    let half = splat(0.5);
    let stored = half * (fn_ * fn_ * inv_kn0 + fs * fs * inv_ks0 + m * m * inv_kt0);
    let fn_old = v(a.s.fn_, b.s.fn_);
    let fs_old = v(a.s.fs, b.s.fs);
    let m_old = v(a.s.m, b.s.m);
    let work = half * (fn_old + fn_) * dun - half * (fs_old + fs) * dus + half * (m_old + m) * dth;
    let dissipated = work - (stored - v(a.s.energy, b.s.energy));

    // Output without dashpots.
    let fx = nx * -fn_ + tx * fs;
    let fy = ny * -fn_ + ty * fs;
    let ft = fx * tx + fy * ty;
    let lt = splat(-0.5) * l * ft;
    let ti = lt + m;
    let tj = lt - m;
    let sxx = nx * fx;
    let syy = ny * fy;
    let sxy = half * (nx * fy + ny * fx);

    // NOTE PERF: `[…].map(f64x2::to_array)` was not inlined (a call and a copy through the
    // stack per pair of bonds).
    let (un, us, theta) = (un.to_array(), us.to_array(), theta.to_array());
    let (fn_, fs, m) = (fn_.to_array(), fs.to_array(), m.to_array());
    let (stored, dissipated) = (stored.to_array(), dissipated.to_array());
    let (fx, fy, ti, tj) = (fx.to_array(), fy.to_array(), ti.to_array(), tj.to_array());
    let (sxx, syy, sxy) = (sxx.to_array(), syy.to_array(), sxy.to_array());
    for (k, lane) in [a, b].into_iter().enumerate() {
        let s = &mut *lane.s;
        s.us = us[k];
        s.theta = theta[k];
        s.un_prev = un[k];
        s.fn_ = fn_[k];
        s.fs = fs[k];
        s.m = m[k];
        s.energy = stored[k];
        *lane.out = PairOut {
            f: Vec2::new(fx[k], fy[k]),
            t: [ti[k], tj[k]],
            s: [sxx[k], syy[k], sxy[k]],
        };
    }
    let ev = |k: usize| BondEvent {
        stored: stored[k],
        dissipated: dissipated[k],
        ..BondEvent::default()
    };
    Some([ev(0), ev(1)])
}

#[cfg(test)]
mod tests {
    use super::*;

    const R: Real = 1e-3;
    const E: Real = 45e9;
    const SIG: Real = 11.5e6;
    const TAU: Real = 20e6;
    const N_D: Real = 0.02;

    /// Kernel constants as `MechanicsPipeline` builds them, with σ3 from the local stress.
    fn constants(dt: Real) -> BondConstants {
        let ratio = 0.4;
        BondConstants {
            e: E,
            ratio,
            sigma_c: SIG,
            tau_c: TAU,
            n_d: N_D,
            applied_sigma3_mpa: -1.0,
            inv_e: 1.0 / E,
            inv_ratio: 1.0 / ratio,
            inv_sigma_c: 1.0 / SIG,
            inv_tau_c: 1.0 / TAU,
            moment_factor: 1.0,
            onset_n: (1.0 - 1e-6) / (E / SIG),
            onset_s: (1.0 - 1e-6) / (ratio * E / TAU),
            elastic_shortcut: true,
            brittle: false,
            beta: 0.0,
            dt,
        }
    }

    struct Sheared {
        /// Per step before the break: (x_s, D̃, |F_s|).
        steps: Vec<(Real, Real, Real)>,
        /// x_s at the step the bond broke.
        x_break: Real,
        /// D̃ at the break and the crack mode (normal dominated?).
        damage_at_break: Real,
        normal_dominated: bool,
        /// Shear displacement per step, m.
        du: Real,
    }

    /// Shear one bond between two fixed equal discs (no normal strain, no rotation) at a
    /// constant rate, with the local σ3 = `sigma3_pa`, until it breaks.
    fn shear(sigma3_pa: Real) -> Sheared {
        let dt = 1e-6;
        let v = 4e-4; // du = 4e-10 m per step: the break strain 8.8e-3 × 2 mm is ≈ 44 000 steps
        let c = constants(dt);
        let g = BondGeometry::new(R, R, 1.0, &c);
        let p = PairInput {
            xi: Vec2::ZERO,
            xj: Vec2::new(2.0 * R, 0.0),
            vi: Vec2::ZERO,
            vj: Vec2::new(0.0, v),
            wi: 0.0,
            wj: 0.0,
            ri: R,
            rj: R,
            strength: 1.0,
            mc: 1.0,
            ic: 1.0,
        };
        let mut s = BondState {
            alive: true,
            ..Default::default()
        };
        let mut pl = BondPlastic::default();
        let mut out = PairOut::default();
        let mut steps = Vec::new();
        let eu = TAU / (0.4 * E);
        let l = 2.0 * R;
        for _ in 0..200_000 {
            let ev = bond_kernel(&mut s, &mut pl, 0.0, &p, &g, &c, || sigma3_pa, &mut out);
            let x = s.us.abs() / l / eu - 1.0;
            if ev.broke {
                return Sheared {
                    steps,
                    x_break: x,
                    damage_at_break: s.damage,
                    normal_dominated: s.normal_dominated,
                    du: v * dt,
                };
            }
            steps.push((x, s.damage, s.fs.abs()));
        }
        panic!("the bond never broke (σ3 = {sigma3_pa} Pa)");
    }

    #[test]
    fn a_bond_sheared_under_100_mpa_breaks_where_d_reaches_0_999() {
        let run = shear(100e6);
        let gamma = (-N_D * 100.0).exp();
        let area = 2.0 * R; // D = 2r for equal discs, t = 1 m
        let eu = TAU / (0.4 * E);
        let dx = run.du / (2.0 * R) / eu; // x per step
                                          // Removed at the first step past D = 0.999, i.e. x = ln 1000, not at D̃ = 0.999
                                          // (which γ_d = 0.135 would never reach).
        let x0 = 1000f64.ln();
        assert!(
            run.x_break > x0 - 1e-9 && run.x_break <= x0 + 1.0001 * dx,
            "broke at x = {} (ln 1000 = {x0}, step {dx})",
            run.x_break
        );
        assert!((run.damage_at_break - gamma * 0.999).abs() < 1e-4 * gamma);
        assert!(!run.normal_dominated, "a sheared bond gives a shear crack");
        // Until then it carries (1 − D̃) of its capacity: |F_s| = τ_c A (1 − γ_d D) past onset.
        let mut checked = 0;
        for &(x, dmg, f) in run.steps.iter().filter(|s| s.0 > 1e-3) {
            let d = 1.0 - (-x).exp();
            assert!(
                (dmg - gamma * d).abs() < 1e-9,
                "D̃ {dmg} vs γ D {}",
                gamma * d
            );
            let expected = TAU * area * (1.0 - gamma * d);
            assert!(
                (f / expected - 1.0).abs() < 1e-9,
                "x {x}: |F_s| {f} vs {expected}"
            );
            checked += 1;
        }
        assert!(checked > 10_000, "only {checked} post-onset steps");
        // The last step before the break still held ≥ 86 % of the peak capacity.
        let last = run.steps.last().unwrap();
        assert!(last.2 > 0.86 * TAU * area, "{}", last.2 / (TAU * area));
    }

    #[test]
    fn a_bond_at_zero_confinement_softens_and_breaks_as_before() {
        // σ3 = 0: γ_d = 1, D̃ = D, and the old rule (D̃ > 0.999) and the new one (D > 0.999)
        // are the same test on the same number. The kernel's damage and force are compared
        // bit for bit with the Eq. 6–7 operations as the kernel orders them.
        let run = shear(0.0);
        let c = constants(1e-6);
        let area = 2.0 * R;
        let mut us = 0.0;
        let l = 2.0 * R;
        let mut prev_damage = 0.0;
        for &(_, dmg, f) in &run.steps {
            us += run.du;
            let xs = (us * (1.0 / l) * c.ratio * c.e * c.inv_tau_c * 1.0 - 1.0).max(0.0);
            let d = if xs > 0.0 { 1.0 - (-xs).exp() } else { 0.0 };
            let d = if d > prev_damage { d } else { prev_damage };
            prev_damage = d;
            assert_eq!(dmg, d, "D̃ must equal D exactly at σ3 = 0");
            if xs > 0.0 {
                assert!((f / (TAU * area * (1.0 - d)) - 1.0).abs() < 1e-9);
            }
        }
        let x0 = 1000f64.ln();
        let dx = run.du / l / (TAU / (0.4 * E));
        assert!(run.x_break > x0 - 1e-9 && run.x_break <= x0 + 1.0001 * dx);
        assert!(run.damage_at_break > 0.999 && run.damage_at_break < 0.999 + 1e-5);
        assert!(!run.normal_dominated);
    }
}
