//! The conductivity test of paper Fig. 3 and Eq. 30.
//!
//! A bottom band of particles is held at `hot_c` (without thermal expansion: the radii stay at
//! r⁰ and the mechanics never steps), the rest start at `initial_c`, and heat flows over the
//! bonds and touching contacts (Eq. 23–24) for `duration_s` of real time. The model's
//! conductivity is then measured by Eq. 30 between adjacent horizontal layers above the band,
//! k = −(dQ/dt) Δx/(A ΔT), and averaged over the layer pairs the heat has reached (mean rise of
//! both layers above 1 % of the imposed step).

use crate::lab::{particle_extent, Observer, Progress};
use crate::specimen::world_from_packing;
use crate::treatment::{temperature_frame, ThermalRun};
use crate::CouplerError;
use hotfrac_core::record::{RunRecord, ScalarSeries, Summary, ThermalRecord};
use hotfrac_core::Real;
use hotfrac_heat::{layer_conductivity, Boundary};
use hotfrac_mechanics::{MechanicsPipeline, WallControl};
use hotfrac_packing::Packing;
use hotfrac_scenario::{Conductivity, Scenario};
use std::time::Instant;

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
#[derive(Clone, Copy)]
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

/// Run the conductivity test on a packing.
pub fn run_conductivity(
    s: &Scenario,
    k: &Conductivity,
    packing: &Packing,
    obs: &mut dyn Observer,
) -> Result<RunRecord, CouplerError> {
    let h = s
        .heat
        .as_ref()
        .ok_or_else(|| CouplerError::Setup("the conductivity test needs `heat`".into()))?;
    let mut world = world_from_packing(
        packing,
        &s.material,
        &s.integration,
        [WallControl::Absent; 4],
    )?;
    let mut pipe = MechanicsPipeline::new(&world);
    // Fills the contact list (the network includes touching contacts); no step is taken.
    pipe.update_time_step(&mut world);
    let t0 = Instant::now();
    let mut th = ThermalRun::new(&world, h, s.seed, k.initial_c);
    let e = particle_extent(&world);
    let band_top = e[1] + k.hot_band_fraction * (e[3] - e[1]);
    let y: Vec<Real> = world.particles.pos.iter().map(|p| p.y).collect();
    let hot: Vec<bool> = y.iter().map(|&yy| yy < band_top).collect();
    for (i, &is_hot) in hot.iter().enumerate() {
        if is_hot {
            th.state.set_boundary(i, Boundary::Fixed(k.hot_c));
        }
    }
    let mut frames = vec![{
        let mut t = th.state.temperature.clone();
        for (v, &is_hot) in t.iter_mut().zip(&hot) {
            if is_hot {
                *v = k.hot_c;
            }
        }
        temperature_frame(&world, &t, 0.0)
    }];
    let mut series = ScalarSeries::new(CONDUCTIVITY_COLUMNS);
    let chunk = k.duration_s / CHUNKS as Real;
    let mut steps = 0u64;
    let mut dt = 0.0;
    let mut conductivity = None;
    let width = e[2] - e[0];
    for _ in 0..CHUNKS {
        let rep = th.solver.advance_with(
            &mut th.state,
            &th.links,
            chunk,
            &th.params,
            &th.scheme,
            &mut th.account,
        )?;
        steps += rep.steps;
        dt = rep.dt;
        let t = &th.state.temperature;
        let region = Region {
            band_top,
            top: e[3],
            width,
        };
        let (kt, reach) = measure(t, &y, &hot, &th.links, k, &region);
        conductivity = kt;
        let cold: Vec<Real> = (0..t.len()).filter(|&i| !hot[i]).map(|i| t[i]).collect();
        let mean = cold.iter().sum::<Real>() / cold.len().max(1) as Real;
        series.push(vec![
            th.state.time,
            mean,
            reach,
            th.account.boundary_in,
            th.account.balance_error(),
            kt.unwrap_or(Real::NAN),
        ]);
        obs.progress(&Progress {
            phase: "conduct",
            step: steps,
            max_steps: 0,
            time_s: th.state.time,
            cracks: 0,
            furnace_c: Some(k.hot_c),
            ..Default::default()
        });
    }
    let wall = t0.elapsed().as_secs_f64();
    let stable = th.solver.stable_step(&th.state, &th.links);
    frames.push(temperature_frame(
        &world,
        &th.state.temperature,
        th.state.time,
    ));
    let summary = Summary {
        scenario: s.name.clone(),
        seed: s.seed,
        test: s.test.kind().into(),
        particles: world.particles.len(),
        bonds: world.bonds.installed,
        steps,
        dt_s: dt,
        dt_stable_s: stable,
        simulated_time_s: th.state.time,
        wall_seconds: wall,
        particle_steps_per_second: steps as Real * world.particles.len() as Real / wall.max(1e-9),
        threads: rayon::current_num_threads(),
        conductivity_w_mk: conductivity,
        heat_balance_error: Some(th.account.balance_error()),
        stop_reason: format!("{} s of conduction", k.duration_s),
        ..Default::default()
    };
    Ok(RunRecord {
        scenario: s.name.clone(),
        schedule: crate::schedule::Schedule::for_scenario(s).lines(),
        series: series.clone(),
        frames: frames.clone(),
        cracks: Vec::new(),
        specimen_box: packing.bounds,
        summary,
        thermal: Some(ThermalRecord {
            series,
            stages: Vec::new(),
            frames,
        }),
    })
}
