//! What the fluid scenes measure (MODEL §8): injection into the borehole (borehole pressure,
//! breakdown, the fluid balance) and the constant-head permeability test (Eq. 29).
//!
//! **Breakdown** (paper §5): the borehole pressure rises while the rock holds, then falls as
//! fluid enters the cracks it opened. The breakdown pressure is the peak borehole pressure once
//! the pressure has fallen [`BREAKDOWN_DROP`] below it; a run whose pressure never fell has no
//! breakdown. **Stabilised** (the stop rule): after breakdown, every borehole pressure of the
//! series over the last `stable_window_s` (a window that starts after the peak) lies within a
//! band of `stable_tolerance` × the peak (max − min ≤ tolerance × peak: a saw-tooth whose
//! amplitude is larger has not stabilised, whatever its end points), and the lowest of them
//! is above 0 (a borehole draining into dry rock after breakdown has not stabilised). The
//! stabilised pressure reported is the mean of the window's pressures. A pressure that keeps
//! cycling wider than the band (a crack mouth opening past the cut-off gap and closing again:
//! docs/hydraulic-fracturing.md) has stabilised when the means of its last three windows, all
//! after the peak and all above 0, lie within `stable_mean_tolerance` × the peak of each other:
//! no trend left. Its stabilised pressure is the last window's mean; the stop line names the
//! rule and the band of the cycle.
//!
//! **The jacket**: with impermeable walls the fluid that reaches the walls stays in the rim
//! (`hotfrac_hydraulics::Hydraulics::rim_pressure`); each servo wall then pushes on the particles
//! it touches and on the rim fluid, so its target for the particles is its confining stress less
//! the rim pressure ([`FluidMeasure::hold_jacket`]) and the reported wall stresses add the rim
//! pressure back.

use crate::fluid::FluidRun;
use crate::progress::{Observer, Progress};
use hotfrac_core::record::{
    CellFrame, CrackCause, ParticleFrame, RecordClock, RecordPart, ScalarSeries,
};
use hotfrac_core::{Real, THICKNESS};
use hotfrac_hydraulics::hydraulic_conductivity;
use hotfrac_mechanics::{MechanicsWorld, Side, WallControl};

/// Name of the fluid's physics record (its domain snapshots; its series is the run's).
pub const FLUID: &str = "fluid";

/// The fluid's record as a part of the run (for the observer's record callbacks).
pub const FLUID_PART: RecordPart<'static> = RecordPart::Physics {
    name: FLUID,
    clock: RecordClock::Mechanical,
};

/// Fraction below the peak the borehole pressure must fall for the peak to count as the
/// breakdown pressure.
pub const BREAKDOWN_DROP: Real = 0.05;

/// Columns of the fluid series.
pub const FLUID_COLUMNS: &[(&str, &str)] = &[
    ("time_s", "s (fluid clock)"),
    ("step", "1 (mechanical steps)"),
    ("borehole_pressure_mpa", "MPa"),
    ("injected_m3", "m³ per metre of thickness"),
    ("stored_m3", "m³ per metre of thickness"),
    (
        "drained_m3",
        "m³ per metre (out through walls; negative: in)",
    ),
    ("fluid_balance_error", "1 (relative)"),
    ("domains", "1"),
    ("saturated_domains", "1"),
    ("cracks", "1 (all causes)"),
    (
        "hydraulic_cracks",
        "1 (a pressurised domain beside the bond when it broke)",
    ),
    (
        "sigma_x_mpa",
        "MPa (compression positive; mean of left and right walls)",
    ),
    (
        "sigma_y_mpa",
        "MPa (compression positive; mean of bottom and top walls)",
    ),
    (
        "inflow_bottom_m3_s",
        "m³/s per metre into the specimen through the bottom",
    ),
    (
        "outflow_top_m3_s",
        "m³/s per metre out of the specimen through the top",
    ),
    (
        "rim_pressure_mpa",
        "MPa (fluid between the outer ring and the walls)",
    ),
];

/// What the fluid stages measure into.
#[derive(Clone, Debug, serde::Serialize, serde::Deserialize)]
pub struct FluidMeasure {
    /// The series.
    pub series: ScalarSeries,
    /// Peak borehole pressure so far, Pa, and its time, s.
    pub peak: (Real, Real),
    /// Whether the pressure fell [`BREAKDOWN_DROP`] below the peak.
    pub broke_down: bool,
    /// Particle snapshots of the fluid phase.
    pub frames: Vec<ParticleFrame>,
    /// Domain snapshots (polygons with pressure and saturation), at the same instants.
    pub cells: Vec<CellFrame>,
    /// Apparent volume of the borehole domain when the fluid started, m³ per metre.
    pub borehole_volume0: Option<Real>,
    /// The servo walls' confining stresses (bottom, top, left, right), Pa, taken from their
    /// servo targets at the first [`hold_jacket`](Self::hold_jacket); NaN for a wall that is
    /// not servo-controlled.
    pub jacket: Option<[Real; 4]>,
    /// The stabilised borehole pressure (the mean over the stop rule's window), Pa, once the
    /// rule held.
    #[serde(default)]
    pub stabilised: Option<Real>,
}

impl Default for FluidMeasure {
    fn default() -> Self {
        Self {
            series: ScalarSeries::new(FLUID_COLUMNS),
            peak: (0.0, 0.0),
            broke_down: false,
            frames: Vec::new(),
            cells: Vec::new(),
            borehole_volume0: None,
            jacket: None,
            stabilised: None,
        }
    }
}

/// The domains of `fluid` now as polygons (centre-line cycles) with `pressure_mpa` and
/// `saturation` (V_f / V_cap, ≥ 1 when saturated); the borehole included.
pub fn domain_cells(fluid: &FluidRun, w: &MechanicsWorld) -> CellFrame {
    let h = &fluid.hyd;
    let d = h.domains();
    let mut c = CellFrame {
        time_s: h.time(),
        step: w.step,
        offsets: vec![0],
        ..Default::default()
    };
    let (mut p, mut sat) = (Vec::new(), Vec::new());
    for f in 0..d.slots() as u32 {
        if !d.is_domain(f) {
            continue;
        }
        for &v in d.cycle(f) {
            let q = w.particles.pos[v as usize];
            c.x.push(q.x);
            c.y.push(q.y);
        }
        c.offsets.push(c.x.len() as u32);
        p.push(h.pressure(f) * 1e-6);
        // A domain squeezed shut (no pore volume left) is saturated by any fluid it holds.
        let (cap, vf) = (h.capacity(f), h.fluid_volume(f));
        sat.push(if cap > 0.0 {
            vf / cap
        } else if vf > 0.0 {
            1.0
        } else {
            0.0
        });
    }
    c.fields = vec![("pressure_mpa".into(), p), ("saturation".into(), sat)];
    c
}

impl FluidMeasure {
    /// The Measure stage of a fluid phase: a row of the series; the peak and breakdown.
    pub fn measure(
        &mut self,
        fluid: &FluidRun,
        w: &MechanicsWorld,
        phase: &'static str,
        obs: &mut dyn Observer,
    ) {
        let h = &fluid.hyd;
        let a = h.account();
        let p = h.borehole_pressure();
        let t = h.time();
        if p > self.peak.0 {
            self.peak = (p, t);
        }
        if self.peak.0 > 0.0 && p < (1.0 - BREAKDOWN_DROP) * self.peak.0 {
            self.broke_down = true;
        }
        let q = fluid.wall_inflows();
        let hydraulic = w
            .cracks
            .iter()
            .filter(|c| c.cause == CrackCause::Hydraulic)
            .count();
        let wl = &w.walls;
        let rim = h.rim_pressure();
        self.series.push(vec![
            t,
            w.step as Real,
            p * 1e-6,
            a.injected,
            a.stored,
            a.drained,
            a.balance_error(),
            h.domains().domain_count() as Real,
            fluid.last.saturated as Real,
            w.cracks.len() as Real,
            hydraulic as Real,
            (0.5 * (wl.stress(Side::Left) + wl.stress(Side::Right)) + rim) * 1e-6,
            (0.5 * (wl.stress(Side::Bottom) + wl.stress(Side::Top)) + rim) * 1e-6,
            q[Side::Bottom.index()],
            -q[Side::Top.index()],
            rim * 1e-6,
        ]);
        obs.row(RecordPart::Run, &self.series);
        obs.progress(&Progress {
            phase,
            step: w.step,
            max_steps: 0,
            time_s: t,
            stress_mpa: p * 1e-6,
            peak_mpa: self.peak.0 * 1e-6,
            strain: 0.0,
            cracks: w.cracks.len(),
            furnace_c: None,
        });
    }

    /// Let the servo walls feel the rim (module docs, "the jacket"): each servo wall's target
    /// contact stress becomes its confining stress less the rim pressure, so that contact and
    /// fluid together hold the confining stress. A rim pressure above it makes the target
    /// negative: the wall backs off (the jacket lifts) and the rim grows.
    ///
    /// The rim fluid is a spring on the walls: moving the walls by dx (all four, inward)
    /// changes the rim's V_r by −perimeter × dx × t and its pressure by K_f × that / V_r, so a
    /// wall of length L bounds a stiffness k_f = K_f L × perimeter × t / V_r (N/m²), which
    /// joins the contacts' in the servo gain ([`hotfrac_mechanics::Wall::extra_stiffness`]),
    /// times `fluid_every` (the rim pressure the walls see is refreshed only every
    /// `fluid_every` mechanical steps, which the servo spends on one error). Without it a
    /// lifted jacket (no disc touching) had the gain of k = 0: the walls moved at the servo's
    /// maximum speed, in and out every fluid step, and the rim pressure swung by about ±11 %
    /// around σ (25 °C, 5 MPa injection: docs/hydraulic-fracturing.md).
    pub fn hold_jacket(&mut self, fluid: &FluidRun, w: &mut MechanicsWorld, fluid_every: u64) {
        let base = *self.jacket.get_or_insert_with(|| {
            w.walls.walls.map(|wl| match wl.control {
                WallControl::Servo(t) => t,
                _ => Real::NAN,
            })
        });
        let h = &fluid.hyd;
        let p = h.rim_pressure();
        let b = w.walls.bounds();
        let (lx, ly) = (b[2] - b[0], b[3] - b[1]);
        let perimeter = 2.0 * (lx + ly);
        // Only a saturated rim (P > 0) is stiff; a partly filled one takes volume at P = 0.
        let k_per_length = match h.rim() {
            Some(r) if p > 0.0 => {
                h.params.bulk_modulus_pa * perimeter * THICKNESS / h.apparent_volume(r)
                    * fluid_every.max(1) as Real
            }
            _ => 0.0,
        };
        for (wl, &s) in w.walls.walls.iter_mut().zip(&base) {
            if s.is_finite() {
                wl.control = WallControl::Servo(s - p);
                let length = if wl.side.is_horizontal() { lx } else { ly };
                wl.extra_stiffness = k_per_length * length;
            }
        }
    }

    /// The injection stop rule: the time limit (`elapsed_s` of the phase), or a stabilised
    /// pressure after breakdown (module docs): every pressure of the last `window_s` within
    /// `tolerance` × the peak of each other, all above 0, or (with `mean_tolerance` > 0) the
    /// means of the last three windows within `mean_tolerance` × the peak of each other, every
    /// pressure of them above 0. The mean of the last window is then kept as
    /// [`stabilised`](Self::stabilised).
    pub fn injection_done(
        &mut self,
        elapsed_s: Real,
        max_time_s: Real,
        window_s: Real,
        tolerance: Real,
        mean_tolerance: Real,
    ) -> Option<String> {
        if elapsed_s >= max_time_s {
            return Some(format!("{max_time_s} s of injection"));
        }
        if !self.broke_down {
            return None;
        }
        let k = self.series.column_index("borehole_pressure_mpa")?;
        let rows = &self.series.rows;
        let now = rows.last()?[0];
        let peak_mpa = self.peak.0 * 1e-6;
        // The rows of window n (0 the last): times in (now − (n+1) W, now − n W]; `None`
        // while the series does not yet reach back over it, or it starts before the peak (a
        // pressure still rising towards it, or falling from it, is not stabilised).
        let window = |n: usize| -> Option<(Real, Real, Real)> {
            let start = now - (n + 1) as Real * window_s;
            let first = rows.iter().rposition(|r| r[0] <= start)?;
            if rows[first][0] < self.peak.1 {
                return None;
            }
            let end = now - n as Real * window_s;
            let (mut lo, mut hi, mut sum, mut count) =
                (Real::INFINITY, Real::NEG_INFINITY, 0.0, 0usize);
            for r in rows[first..].iter().take_while(|r| r[0] <= end) {
                if !r[k].is_finite() {
                    return None;
                }
                lo = lo.min(r[k]);
                hi = hi.max(r[k]);
                sum += r[k];
                count += 1;
            }
            Some((lo, hi, sum / count.max(1) as Real))
        };
        let (lo, hi, mean) = window(0)?;
        // (A NaN pressure in a window made it `None`, so `lo` is a number.)
        if lo <= 0.0 {
            return None;
        }
        let rule = if hi - lo <= tolerance * peak_mpa {
            "stabilised"
        } else {
            // (Validated: 0 ≤ mean_tolerance < 1; 0 turns the branch off.)
            if mean_tolerance <= 0.0 {
                return None;
            }
            let (w1, w2) = (window(1)?, window(2)?);
            let means = [mean, w1.2, w2.2];
            let spread = means.iter().fold(Real::NEG_INFINITY, |a, &b| a.max(b))
                - means.iter().fold(Real::INFINITY, |a, &b| a.min(b));
            if !(w1.0 > 0.0 && w2.0 > 0.0 && spread <= mean_tolerance * peak_mpa) {
                return None;
            }
            "stabilised (cycling, no trend over three windows)"
        };
        self.stabilised = Some(mean * 1e6);
        Some(format!(
            "pressure {rule} at {mean:.3} MPa ({lo:.3}–{hi:.3} MPa over the last {window_s} s) after breakdown at {peak_mpa:.3} MPa"
        ))
    }

    /// The permeability stop rule: flow in and flow out within `tolerance` of each other
    /// (with flow), or the time limit (`elapsed_s` of the phase).
    pub fn steady(&self, elapsed_s: Real, max_time_s: Real, tolerance: Real) -> Option<String> {
        if elapsed_s >= max_time_s {
            return Some(format!("{max_time_s} s of flow"));
        }
        let r = self.series.rows.last()?;
        let (qin, qout) = (r[13], r[14]);
        (qin > 0.0 && (qin - qout).abs() <= tolerance * qin)
            .then(|| format!("steady: inflow {qin:e}, outflow {qout:e} m³/s per metre"))
    }

    /// Eq. 29 from the last row: (hydraulic conductivity m/s, inflow, outflow), for a
    /// specimen of `length` along the flow and `width` across, with `drop_pa` between the
    /// held pressures.
    pub fn conductivity(
        &self,
        length: Real,
        width: Real,
        drop_pa: Real,
        density: Real,
    ) -> Option<(Real, Real, Real)> {
        let r = self.series.rows.last()?;
        let (qin, qout) = (r[13], r[14]);
        let q = 0.5 * (qin + qout);
        Some((
            hydraulic_conductivity(q, drop_pa, length, width, density),
            qin,
            qout,
        ))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A measure fed a borehole pressure history `p(t)` (MPa) at rows every `dt` s until `t_end`,
    /// asked for the stop rule after every row (as the scene does); the first stop line and
    /// its time, or `None`.
    fn first_stop(
        p: impl Fn(Real) -> Real,
        dt: Real,
        t_end: Real,
        mean_tolerance: Real,
    ) -> Option<(Real, String, Real)> {
        let mut m = FluidMeasure::default();
        let k = m.series.column_index("borehole_pressure_mpa").unwrap();
        let width = m.series.columns.len();
        let mut t = 0.0;
        while t <= t_end {
            let pa = p(t) * 1e6;
            if pa > m.peak.0 {
                m.peak = (pa, t);
            }
            if pa < (1.0 - BREAKDOWN_DROP) * m.peak.0 {
                m.broke_down = true;
            }
            let mut row = vec![0.0; width];
            row[0] = t;
            row[k] = p(t);
            m.series.push(row);
            if let Some(line) = m.injection_done(t, 1.0, 5e-4, 0.01, mean_tolerance) {
                return Some((t, line, m.stabilised.unwrap() * 1e-6));
            }
            t += dt;
        }
        None
    }

    /// A breakdown at 1 ms (peak 100 MPa, then a fall to 30 MPa by 1.2 ms), after which
    /// the pressure `after(t)` holds.
    fn history(after: impl Fn(Real) -> Real) -> impl Fn(Real) -> Real {
        move |t| {
            if t < 1e-3 {
                1e5 * t
            } else if t < 1.2e-3 {
                100.0 - 70.0 * (t - 1e-3) / 2e-4
            } else {
                after(t)
            }
        }
    }

    /// A saw-tooth of ±3 MPa (6 % of the peak: wider than the 1 % band) with a period of
    /// 0.1 ms around 30 MPa has stabilised by the mean rule once three windows after the
    /// peak have passed, at its mean; with the mean rule off it never stabilises.
    #[test]
    fn a_cycling_pressure_without_trend_stabilises_at_its_mean() {
        let saw = |t: Real| 30.0 + 3.0 * (2.0 * ((t / 1e-4).fract()) - 1.0);
        let (t, line, p) = first_stop(history(saw), 4e-6, 5e-3, 0.0025).unwrap();
        assert!(line.contains("cycling"), "{line}");
        assert!((t - (1e-3 + 1.5e-3)).abs() < 0.3e-3, "stopped at {t}");
        // (25 rows per tooth: the sampled tooth's mean is 30 − 6/50 MPa.)
        assert!((p - (30.0 - 0.12)).abs() < 0.03, "stabilised at {p}");
        assert!(first_stop(history(saw), 4e-6, 5e-3, 0.0).is_none());
    }

    /// The same saw-tooth on a pressure still falling by 1 MPa per ms (the three windows'
    /// means 1 MPa apart, against the 0.25 MPa allowed) has not stabilised; a flat pressure
    /// stops by the band rule, one window after the peak.
    #[test]
    fn a_trend_is_not_stabilised_and_a_flat_pressure_stops_by_the_band() {
        let falling = |t: Real| 40.0 - 1e3 * t + 3.0 * (2.0 * ((t / 1e-4).fract()) - 1.0);
        assert!(first_stop(history(falling), 4e-6, 5e-3, 0.0025).is_none());
        let (t, line, p) = first_stop(history(|_| 30.0), 4e-6, 5e-3, 0.0025).unwrap();
        assert!(!line.contains("cycling"), "{line}");
        assert!(t < 1.2e-3 + 5e-4 + 1e-5, "stopped at {t}");
        assert_eq!(p, 30.0);
    }

    /// A NaN pressure never stabilises.
    #[test]
    fn a_nan_pressure_never_stabilises() {
        let nan = |t: Real| if t > 1.3e-3 { Real::NAN } else { 30.0 };
        assert!(first_stop(history(nan), 4e-6, 5e-3, 0.0025).is_none());
    }
}
