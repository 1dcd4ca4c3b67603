//! Temperature in the rock (MODEL §4): where heat meets mechanics.
//!
//! The mechanics crate sees only radii, a contact-stiffness factor and a bond-strength factor
//! per particle; the heat crate sees only temperatures, capacities and conductances. This
//! module, in the coupler, holds the laws that turn one into the other:
//!
//! - Eq. 11: α̃_i = α_i + k_t (T_i − T_th) above T_th (α_i from the scenario's distribution);
//! - Eq. 8: r_i^T = r_i⁰ (1 + α̃_i (T_i − 25)); the mass stays constant;
//! - Eq. 9: bond strengths × (1 + γ_T1 (min(T, T_th) − 25)), with T the particle's *peak*
//!   temperature so far; the mechanics averages the two particles' factors, which is Eq. 9
//!   at the pair's mean temperature (the law is linear below T_th);
//! - Eq. 10: contact stiffness × max(0.05, 1 − γ_T2 (T − T_th)) above T_th, T again the peak
//!   temperature;
//! - Eq. 12: the extra gap of fully broken bonds is given by the mechanics to bonds that break
//!   while the coupler marks a thermal phase (`MechanicsWorld::crack_cause`).
//!
//! Eq. 9 and 10 use the peak temperature because the paper tests the specimens *after*
//! cooling (paper §4): strengthening and the loss of contact stiffness are treatment effects
//! that persist at room temperature; with the current temperature both would vanish on
//! cooling and Fig. 4's trends could not appear (docs/model.md).
//!
//! Heat flows over the bonds and touching contacts (Eq. 23–24): [`build_links`].

use hotfrac_core::rng::Stream;
use hotfrac_core::{Real, ROOM_TEMPERATURE_C, THICKNESS};
use hotfrac_heat::{conductance, ConductionLinks};
use hotfrac_mechanics::contacts::touching;
use hotfrac_mechanics::MechanicsWorld;
use hotfrac_scenario::{ExpansionDistribution, ExpansionReading, HeatSettings};

/// Smallest contact-stiffness factor of Eq. 10 (MODEL §4).
pub const MIN_STIFFNESS_FACTOR: Real = 0.05;

/// Per-particle α_i drawn from `dist` with the scenario seed (stream `"expansion"`), 1/K.
pub fn sample_expansion(dist: &ExpansionDistribution, n: usize, seed: u64) -> Vec<Real> {
    let mut rng = Stream::new(seed, "expansion");
    (0..n)
        .map(|_| match *dist {
            ExpansionDistribution::Uniform { min, max } => rng.uniform(min, max),
            ExpansionDistribution::TruncatedNormal { mean, sd, min, max } => {
                if sd <= 0.0 {
                    return mean.clamp(min, max);
                }
                // Resample until inside; bounded so a pathological (validated-away) range
                // cannot loop forever.
                for _ in 0..1000 {
                    let a = mean + sd * rng.normal();
                    if (min..=max).contains(&a) {
                        return a;
                    }
                }
                mean.clamp(min, max)
            }
        })
        .collect()
}

/// The temperature laws of the rock and the per-particle memory they need.
#[derive(Clone, Debug, serde::Serialize, serde::Deserialize)]
pub struct ThermoLaws {
    /// α_i at room temperature, 1/K.
    pub alpha: Vec<Real>,
    /// Highest temperature each particle has reached, °C.
    pub peak_temperature: Vec<Real>,
    /// k_t of Eq. 11, 1/K².
    pub slope: Real,
    /// The proportional reading of Eq. 11: k'_t = k_t / mean α_i, 1/K (`None`: additive).
    pub proportional: Option<Real>,
    /// γ_T1 of Eq. 9, 1/K.
    pub gain: Real,
    /// γ_T2 of Eq. 10, 1/K.
    pub loss: Real,
    /// T_th, °C.
    pub threshold: Real,
    /// Reused buffers of the new radii, stiffness factors and positions (no allocation per
    /// application once sized).
    #[serde(skip)]
    scratch: (Vec<Real>, Vec<Real>, Vec<hotfrac_core::Vec2>),
}

impl ThermoLaws {
    /// Laws for `n` particles starting at `initial_c`, with α drawn from the settings.
    pub fn new(h: &HeatSettings, n: usize, seed: u64, initial_c: Real) -> Self {
        let alpha = sample_expansion(&h.expansion, n, seed);
        let mean = alpha.iter().sum::<Real>() / alpha.len().max(1) as Real;
        let proportional = (h.expansion_reading == ExpansionReading::Proportional && mean > 0.0)
            .then(|| h.expansion_slope_per_k2 / mean);
        Self {
            alpha,
            peak_temperature: vec![initial_c; n],
            slope: h.expansion_slope_per_k2,
            proportional,
            gain: h.strength_gain_per_k,
            loss: h.stiffness_loss_per_k,
            threshold: h.threshold_c,
            scratch: Default::default(),
        }
    }

    /// Eq. 11: the effective expansion coefficient of particle `i` at `t` °C, 1/K, in the
    /// scenario's reading (additive: α_i + k_t (T − T_th); proportional: α_i (1 + k'_t (T −
    /// T_th)), the same mean gain).
    #[inline]
    pub fn effective_alpha(&self, i: usize, t: Real) -> Real {
        if t <= self.threshold {
            return self.alpha[i];
        }
        match self.proportional {
            None => self.alpha[i] + self.slope * (t - self.threshold),
            Some(k) => self.alpha[i] * (1.0 + k * (t - self.threshold)),
        }
    }

    /// Eq. 8: the radius of particle `i` with room-temperature radius `r0` at `t` °C, m.
    #[inline]
    pub fn radius(&self, i: usize, r0: Real, t: Real) -> Real {
        r0 * (1.0 + self.effective_alpha(i, t) * (t - ROOM_TEMPERATURE_C))
    }

    /// Eq. 9: the bond-strength factor after reaching `peak` °C.
    #[inline]
    pub fn strength_factor(&self, peak: Real) -> Real {
        1.0 + self.gain * (peak.min(self.threshold) - ROOM_TEMPERATURE_C)
    }

    /// Eq. 10: the contact-stiffness factor after reaching `peak` °C.
    #[inline]
    pub fn stiffness_factor(&self, peak: Real) -> Real {
        if peak > self.threshold {
            (1.0 - self.loss * (peak - self.threshold)).max(MIN_STIFFNESS_FACTOR)
        } else {
            1.0
        }
    }

    /// Apply temperatures `t` (°C) to the rock: update the peak temperatures, the radii
    /// (Eq. 8, 11) and the strength (Eq. 9) and stiffness (Eq. 10) factors. The radius and
    /// stiffness changes go through `MechanicsWorld::update_geometry`, which books their work in
    /// the energy account. Returns that work, J/m.
    pub fn apply(&mut self, t: &[Real], w: &mut MechanicsWorld) -> Real {
        self.prepare(t, w);
        let (radius, stiffness, pos) = std::mem::take(&mut self.scratch);
        let work = w.update_geometry(&radius, &stiffness);
        self.scratch = (radius, stiffness, pos);
        work
    }

    /// As [`apply`](Self::apply), and move the particles by the affine part of the expansion:
    /// positions are dilated about the centroid by the area-weighted mean radius change, the
    /// exact quasi-static displacement of a uniform expansion of a free specimen. Only the
    /// mismatch between grains is then left for the mechanics to relax, so a free specimen
    /// expands without the inertial waves a sudden size change sends through it (used by the
    /// furnace treatment, where the walls are absent).
    pub fn apply_affine(&mut self, t: &[Real], w: &mut MechanicsWorld) -> Real {
        self.prepare(t, w);
        let (radius, stiffness, mut pos) = std::mem::take(&mut self.scratch);
        let p = &w.particles;
        let (mut a, mut num) = (0.0, 0.0);
        let mut c = hotfrac_core::Vec2::ZERO;
        for ((&r0, &r), &x) in p.radius.iter().zip(&radius).zip(&p.pos) {
            let wgt = r0 * r0;
            a += wgt;
            num += wgt * (r / r0 - 1.0);
            c += x * wgt;
        }
        let work = if a <= 0.0 {
            w.update_geometry(&radius, &stiffness)
        } else {
            let (strain, c) = (num / a, c / a);
            pos.clear();
            pos.extend(p.pos.iter().map(|&x| c + (x - c) * (1.0 + strain)));
            w.update_geometry_moved(Some(&pos), &radius, &stiffness)
        };
        self.scratch = (radius, stiffness, pos);
        work
    }

    /// Update the peak temperatures and strength factors, and fill the radius and stiffness
    /// buffers for temperatures `t`.
    fn prepare(&mut self, t: &[Real], w: &mut MechanicsWorld) {
        let p = &mut w.particles;
        assert_eq!(t.len(), p.len(), "one temperature per particle");
        let (mut radius, mut stiffness, pos) = std::mem::take(&mut self.scratch);
        radius.clear();
        stiffness.clear();
        for (i, &ti) in t.iter().enumerate() {
            let peak = self.peak_temperature[i].max(ti);
            self.peak_temperature[i] = peak;
            radius.push(self.radius(i, p.radius0[i], ti));
            p.strength_factor[i] = self.strength_factor(peak);
            stiffness.push(self.stiffness_factor(peak));
        }
        self.scratch = (radius, stiffness, pos);
    }
}

/// Heat capacity m_i c of every particle, J/K per metre of thickness, from the *real* grain
/// density (never the mechanical density scaling: MODEL §2) and the room-temperature radius.
pub fn capacities(w: &MechanicsWorld, specific_heat: Real) -> Vec<Real> {
    let rho = w.material.density;
    w.particles
        .radius0
        .iter()
        .map(|r| rho * std::f64::consts::PI * r * r * THICKNESS * specific_heat)
        .collect()
}

/// The conduction network now (Eq. 23–24): every intact bond (A_c = D t) and every touching
/// contact that is not bonded (A_c = r_i r_j/(r_i + r_j) t), sorted by pair. Contacts must be
/// current (the pipeline refreshes them every step).
pub fn build_links(w: &MechanicsWorld, k_t: Real, links: &mut ConductionLinks) {
    links.clear();
    let p = &w.particles;
    let b = &w.bonds;
    let c = &w.contacts;
    let key = |i: u32, j: u32| ((i as u64) << 32) | j as u64;
    let g = |i: u32, j: u32, bonded: bool| {
        let (iu, ju) = (i as usize, j as usize);
        let dist = (p.pos[ju] - p.pos[iu]).length();
        conductance(k_t, p.radius[iu], p.radius[ju], dist, bonded)
    };
    // Both lists are sorted by pair; merge them.
    let alive: Vec<usize> = (0..b.len()).filter(|&k| b.state[k].alive).collect();
    let (mut a, mut k) = (0usize, 0usize);
    while a < alive.len() || k < c.len() {
        let kb = alive.get(a).map(|&q| key(b.i[q], b.j[q]));
        let kc = (k < c.len()).then(|| key(c.i[k], c.j[k]));
        match (kb, kc) {
            (Some(x), Some(y)) if x == y => {
                let q = alive[a];
                links.push(b.i[q], b.j[q], g(b.i[q], b.j[q], true));
                a += 1;
                k += 1;
            }
            (Some(x), y) if y.is_none_or(|y| x < y) => {
                let q = alive[a];
                links.push(b.i[q], b.j[q], g(b.i[q], b.j[q], true));
                a += 1;
            }
            _ => {
                let (i, j) = (c.i[k], c.j[k]);
                let (iu, ju) = (i as usize, j as usize);
                if touching(
                    &c.state[k],
                    p.pos[iu],
                    p.pos[ju],
                    p.radius[iu],
                    p.radius[ju],
                ) {
                    links.push(i, j, g(i, j, false));
                }
                k += 1;
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_two_readings_of_eq_11_have_the_same_mean_gain_and_only_proportional_spreads_it() {
        let mut h = HeatSettings::default();
        let n = 2000;
        let add = ThermoLaws::new(&h, n, 5, ROOM_TEMPERATURE_C);
        h.expansion_reading = ExpansionReading::Proportional;
        let pro = ThermoLaws::new(&h, n, 5, ROOM_TEMPERATURE_C);
        assert_eq!(add.alpha, pro.alpha);
        let mean = |l: &ThermoLaws, t: Real| {
            (0..n).map(|i| l.effective_alpha(i, t)).sum::<Real>() / n as Real
        };
        let t = 800.0;
        let gain = h.expansion_slope_per_k2 * (t - h.threshold_c);
        for l in [&add, &pro] {
            let rel = (mean(l, t) - (mean(l, 25.0) + gain)).abs() / (mean(l, 25.0) + gain);
            assert!(rel < 1e-12, "mean gain off by {rel:e}");
            // Below the threshold both readings are α_i itself.
            assert_eq!(l.effective_alpha(7, 299.0), l.alpha[7]);
        }
        // Additive: every grain gains the same; proportional: each grain in proportion.
        let spread = |l: &ThermoLaws, t: Real| {
            let a: Vec<Real> = (0..n).map(|i| l.effective_alpha(i, t)).collect();
            let m = a.iter().sum::<Real>() / n as Real;
            (a.iter().map(|x| (x - m) * (x - m)).sum::<Real>() / n as Real).sqrt()
        };
        assert!((spread(&add, t) - spread(&add, 25.0)).abs() < 1e-18);
        let ratio = spread(&pro, t) / spread(&pro, 25.0);
        let expected = 1.0 + h.expansion_slope_per_k2 / mean(&pro, 25.0) * (t - h.threshold_c);
        assert!((ratio - expected).abs() < 1e-9, "{ratio} vs {expected}");
    }

    fn laws() -> ThermoLaws {
        let h = HeatSettings {
            expansion: ExpansionDistribution::Uniform {
                min: 1e-6,
                max: 5e-6,
            },
            ..Default::default()
        };
        ThermoLaws::new(&h, 4, 3, ROOM_TEMPERATURE_C)
    }

    #[test]
    fn expansion_samples_stay_in_range_and_follow_the_seed() {
        let d = ExpansionDistribution::TruncatedNormal {
            mean: 3e-6,
            sd: 2e-6,
            min: 1e-7,
            max: 6e-6,
        };
        let a = sample_expansion(&d, 5000, 9);
        assert!(a.iter().all(|&x| (1e-7..=6e-6).contains(&x)));
        let mean = a.iter().sum::<Real>() / a.len() as Real;
        assert!((mean - 3e-6).abs() < 0.2e-6, "mean {mean}");
        assert_eq!(a, sample_expansion(&d, 5000, 9));
        assert_ne!(a, sample_expansion(&d, 5000, 10));
    }

    #[test]
    fn eq8_and_eq11_radius() {
        let l = laws();
        let a = l.alpha[0];
        // Below the threshold: linear (Eq. 8).
        assert_eq!(l.radius(0, 1e-3, 125.0), 1e-3 * (1.0 + a * 100.0));
        // Above: α̃ = α + k_t (T − T_th) (Eq. 11).
        let at = a + 0.75e-8 * 500.0;
        assert!((l.radius(0, 1e-3, 800.0) - 1e-3 * (1.0 + at * 775.0)).abs() < 1e-18);
        assert_eq!(l.radius(0, 1e-3, ROOM_TEMPERATURE_C), 1e-3);
    }

    #[test]
    fn eq9_strength_rises_to_the_threshold_and_eq10_stiffness_falls_above_it() {
        let l = laws();
        assert_eq!(l.strength_factor(25.0), 1.0);
        assert!((l.strength_factor(300.0) - (1.0 + 0.0005 * 275.0)).abs() < 1e-15);
        assert_eq!(l.strength_factor(800.0), l.strength_factor(300.0));
        assert_eq!(l.stiffness_factor(300.0), 1.0);
        // Linear above the threshold until the clamp (with the default γ_T2 0.003 the factor
        // reaches 0.05 at 617 °C).
        assert!(1.0 - l.loss * 200.0 > MIN_STIFFNESS_FACTOR);
        assert!((l.stiffness_factor(500.0) - (1.0 - l.loss * 200.0)).abs() < 1e-15);
        assert!(l.stiffness_factor(400.0) > l.stiffness_factor(500.0));
        let mut steep = l.clone();
        steep.loss = 0.01;
        assert_eq!(steep.stiffness_factor(800.0), MIN_STIFFNESS_FACTOR);
    }

    #[test]
    fn apply_keeps_the_peak_temperature() {
        let mut l = laws();
        let pos = (0..4)
            .map(|k| hotfrac_core::Vec2::new(k as Real * 0.01, 0.0))
            .collect();
        let p = hotfrac_mechanics::ParticleSet::new(pos, vec![1e-3; 4], 2630.0, 0.1);
        let mut w = MechanicsWorld::new(
            p,
            hotfrac_mechanics::BondSet::default(),
            hotfrac_mechanics::WallSet::new(
                [-1.0, -1.0, 1.0, 1.0],
                [hotfrac_mechanics::WallControl::Absent; 4],
            ),
            Default::default(),
            Default::default(),
        )
        .unwrap();
        l.apply(&[500.0; 4], &mut w);
        l.apply(&[25.0; 4], &mut w);
        let p = &w.particles;
        // Radius back to r⁰ on cooling; strength and stiffness keep the treatment.
        assert!(p.radius.iter().all(|&r| r == 1e-3));
        assert!(p.strength_factor.iter().all(|&s| s > 1.13));
        assert!(p.stiffness_factor.iter().all(|&s| s < 0.9));
    }
}
