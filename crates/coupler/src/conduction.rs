//! The conductivity test of paper Fig. 3 and Eq. 30.
//!
//! A bottom band of particles is held at `hot_c` (without thermal expansion: the radii stay at
//! r⁰ and the mechanics never steps), the rest start at `initial_c`, and heat flows over the
//! bonds and touching contacts (Eq. 23–24) for `duration_s` of real time. The model's
//! conductivity is then measured by Eq. 30 between adjacent horizontal layers above the band,
//! k = −(dQ/dt) Δx/(A ΔT), and averaged over the layer pairs the heat has reached (mean rise of
//! both layers above 1 % of the imposed step).
//!
//! The schedule runs one phase of [`CHUNKS`] ticks of the thermal clock, each a **heat** stage
//! ([`CondState::heat`]: the heat advances by one chunk) and a **measure** stage
//! ([`CondState::measure`]: Eq. 30 and a row of the series).

use crate::error::CouplerError;
use crate::measure::{particle_extent, temperature_frame};
use crate::progress::{Observer, Progress};
use crate::thermal::ThermalRun;
use hotfrac_core::record::{
    ParticleFrame, PhysicsRecord, RecordClock, RecordPart, ScalarSeries, THERMAL,
};
use hotfrac_core::Real;
use hotfrac_heat::{layer_conductivity, Boundary};
use hotfrac_mechanics::MechanicsWorld;
use hotfrac_scenario::Conductivity;

/// Columns of the conductivity scene's series.
pub const CONDUCTIVITY_COLUMNS: &[(&str, &str)] = &[
    ("time_s", "s"),
    ("mean_c", "°C (particles outside the hot band)"),
    (
        "max_rise_height_m",
        "m above the band where the layer mean rose by 1 % of the step",
    ),
    ("heat_in_j", "J/m (supplied through the hot band)"),
    ("heat_balance_error", "1 (relative)"),
    (
        "conductivity_w_mk",
        "W/(m·K) (Eq. 30, mean over the reached layer pairs)",
    ),
];

/// Chunks the run is split into (one series row each).
pub const CHUNKS: u32 = 20;

/// The layered region above the hot band: `[band_top, top]` in height, `width` across.
#[derive(Clone, Copy, serde::Serialize, serde::Deserialize)]
struct Region {
    band_top: Real,
    top: Real,
    width: Real,
}

/// Eq. 30 over the layers above the band: per-layer assignment and centres, and the mean
/// conductivity over the reached layer pairs (None before the heat reached two layers).
fn measure(
    t: &[Real],
    y: &[Real],
    hot: &[bool],
    links: &hotfrac_heat::ConductionLinks,
    k: &Conductivity,
    region: &Region,
) -> (Option<Real>, Real) {
    let Region {
        band_top,
        top,
        width,
    } = *region;
    let nl = k.layers as usize;
    let h = (top - band_top) / nl as Real;
    let layer_of: Vec<Option<u32>> = (0..t.len())
        .map(|i| {
            if hot[i] || y[i] < band_top {
                return None;
            }
            Some((((y[i] - band_top) / h) as usize).min(nl - 1) as u32)
        })
        .collect();
    let (mut sy, mut st, mut n) = (vec![0.0; nl], vec![0.0; nl], vec![0usize; nl]);
    for i in 0..t.len() {
        if let Some(l) = layer_of[i] {
            sy[l as usize] += y[i];
            st[l as usize] += t[i];
            n[l as usize] += 1;
        }
    }
    let centre: Vec<Real> = (0..nl)
        .map(|l| {
            if n[l] > 0 {
                sy[l] / n[l] as Real
            } else {
                band_top + (l as Real + 0.5) * h
            }
        })
        .collect();
    let step = (k.hot_c - k.initial_c).abs();
    let reached: Vec<bool> = (0..nl)
        .map(|l| n[l] > 0 && (st[l] / n[l] as Real - k.initial_c).abs() > 0.01 * step)
        .collect();
    let reach_h = (0..nl)
        .filter(|&l| reached[l])
        .map(|l| centre[l] - band_top)
        .fold(0.0, Real::max);
    let vals: Vec<Real> = layer_conductivity(t, links, &layer_of, &centre, width)
        .iter()
        .filter(|c| reached[c.lower as usize] && reached[c.lower as usize + 1])
        .filter_map(|c| c.conductivity)
        .collect();
    let mean = (!vals.is_empty()).then(|| vals.iter().sum::<Real>() / vals.len() as Real);
    (mean, reach_h)
}

/// The conductivity test's state: the held band, the layers and the series.
#[derive(serde::Serialize, serde::Deserialize)]
pub struct CondState {
    k: Conductivity,
    y: Vec<Real>,
    hot: Vec<bool>,
    region: Region,
    chunk: Real,
    series: ScalarSeries,
    frames: Vec<ParticleFrame>,
    /// Heat steps so far.
    pub steps: u64,
    /// Length of the last heat step, s.
    pub dt: Real,
    /// The last measured conductivity, W/(m·K).
    pub conductivity: Option<Real>,
}

impl CondState {
    /// The test on `w` with the heat state `th`: the bottom band is held at `hot_c`.
    pub fn new(w: &MechanicsWorld, th: &mut ThermalRun, k: &Conductivity) -> Self {
        let e = particle_extent(w);
        let band_top = e[1] + k.hot_band_fraction * (e[3] - e[1]);
        let y: Vec<Real> = w.particles.pos.iter().map(|p| p.y).collect();
        let hot: Vec<bool> = y.iter().map(|&yy| yy < band_top).collect();
        for (i, &is_hot) in hot.iter().enumerate() {
            if is_hot {
                th.state.set_boundary(i, Boundary::Fixed(k.hot_c));
            }
        }
        let mut t = th.state.temperature.clone();
        for (v, &is_hot) in t.iter_mut().zip(&hot) {
            if is_hot {
                *v = k.hot_c;
            }
        }
        let frames = vec![temperature_frame(w, &t, 0.0)];
        Self {
            k: k.clone(),
            y,
            hot,
            region: Region {
                band_top,
                top: e[3],
                width: e[2] - e[0],
            },
            chunk: k.duration_s / CHUNKS as Real,
            series: ScalarSeries::new(CONDUCTIVITY_COLUMNS),
            frames,
            steps: 0,
            dt: 0.0,
            conductivity: None,
        }
    }

    /// Heat stage: advance the heat by one chunk of the duration.
    pub fn heat(&mut self, th: &mut ThermalRun) -> Result<(), CouplerError> {
        let rep = th.solver.advance_with(
            &mut th.state,
            &th.links,
            self.chunk,
            &th.params,
            &th.scheme,
            &mut th.account,
        )?;
        self.steps += rep.steps;
        self.dt = rep.dt;
        Ok(())
    }

    /// Measure stage: Eq. 30 over the reached layers, a row of the series.
    pub fn measure(&mut self, th: &ThermalRun, obs: &mut dyn Observer) {
        let t = &th.state.temperature;
        let (kt, reach) = measure(t, &self.y, &self.hot, &th.links, &self.k, &self.region);
        self.conductivity = kt;
        let cold: Vec<Real> = (0..t.len())
            .filter(|&i| !self.hot[i])
            .map(|i| t[i])
            .collect();
        let mean = cold.iter().sum::<Real>() / cold.len().max(1) as Real;
        self.series.push(vec![
            th.state.time,
            mean,
            reach,
            th.account.boundary_in,
            th.account.balance_error(),
            kt.unwrap_or(Real::NAN),
        ]);
        // The run's series is the thermal record's (see `run.rs`).
        obs.row(RecordPart::Run, &self.series);
        obs.row(crate::thermal::THERMAL_PART, &self.series);
        obs.progress(&Progress {
            phase: "conduct",
            step: self.steps,
            max_steps: 0,
            time_s: th.state.time,
            cracks: 0,
            furnace_c: Some(self.k.hot_c),
            ..Default::default()
        });
    }

    /// Report the frames recorded so far (the start frame of [`CondState::new`]) to `obs`, as
    /// frames of the run and of the thermal record (the run's frames are the thermal ones).
    pub fn report_frames(&self, obs: &mut dyn Observer) {
        for f in &self.frames {
            obs.frame(RecordPart::Run, f);
            obs.frame(crate::thermal::THERMAL_PART, f);
        }
    }

    /// The record of the test so far (its series and frames; a resumed run's outputs start
    /// from it).
    pub fn record_so_far(&self) -> PhysicsRecord {
        PhysicsRecord {
            series: self.series.clone(),
            frames: self.frames.clone(),
            ..PhysicsRecord::new(THERMAL, RecordClock::Thermal)
        }
    }

    /// The record of the test (its series, start and end frames).
    pub fn finish(mut self, w: &MechanicsWorld, th: &ThermalRun) -> PhysicsRecord {
        self.frames
            .push(temperature_frame(w, &th.state.temperature, th.state.time));
        PhysicsRecord {
            series: self.series,
            frames: self.frames,
            ..PhysicsRecord::new(THERMAL, RecordClock::Thermal)
        }
    }
}
