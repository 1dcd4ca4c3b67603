//! What `hotfrac check` prints beside the schedule: the stable time step, the disc count, the
//! steps the loading needs and an estimate of the memory of the run.
//!
//! The stable step is the one the mechanics computes (the Gershgorin bound of
//! `hotfrac_mechanics::timestep`, MODEL §2), obtained through the coupler's public
//! [`hotfrac_coupler::run_lab`] on a small patch: a hexagonal lattice of 12 × 12 discs of the
//! smallest radius with the scenario's material, integration and bond rule, run for one step.
//! Equal discs of the smallest radius, all bonded, are the stiffest neighbourhood per unit mass
//! a packing of that radius range holds, so the patch's step is a slight under-estimate of the
//! specimen's (`scenarios/ucs.ron`: patch 5.995e-8 s; the run's `dt_stable_s` is 6.67e-8 s
//! on its 2 916 discs, whose count the estimate gives as 2 962). Packings
//! read from files are loaded and stepped once whole, so their step is exact.

use anyhow::{Context, Result};
use hotfrac_coupler::{pack, run_lab, Silent};
use hotfrac_packing::Packing;
use hotfrac_scenario::{short_number, HexagonalPacking, LabTest, Loading, PackingSource, Scenario};
use std::path::Path;

/// Fixed part of the peak resident memory of a run, bytes. The three memory constants are the
/// exact fit of base + a·N + b·N·F to the peak RSS (`/usr/bin/time -v hotfrac run`, kB of
/// 1024 bytes) of three runs of `scenarios/ucs.ron`: stopped after 1000 loading steps on
/// 50 × 100 mm (N = 2 916 discs, F = 2 snapshots: 10 788 kB) and on 100 × 200 mm (11 790
/// discs, 3 snapshots: 24 532 kB), and run to its end (2 916 discs, 30 snapshots, 138 600
/// steps: 34 344 kB).
pub const MEMORY_BASE_BYTES: f64 = 7.57e6;

/// Peak resident memory per disc, bytes (a of the fit of [`MEMORY_BASE_BYTES`]): the packing,
/// the mechanical world and its pipeline and the output writers.
pub const MEMORY_BYTES_PER_DISC: f64 = 603.0;

/// Peak resident memory per disc and stored particle snapshot, bytes (b of the same fit): the
/// snapshot in the run record and its encodings in the output writers.
pub const MEMORY_BYTES_PER_DISC_SNAPSHOT: f64 = 295.0;

/// Discs per side of the patch the stable step is computed on.
const PATCH_DISCS: f64 = 12.0;

/// Smallest side of the patch, m (the smallest specimen side a scenario may have).
const MIN_PATCH_SIDE_M: f64 = 1e-4;

/// The quantities derived from a valid scenario.
#[derive(Clone, Debug, PartialEq)]
pub struct Derived {
    /// Computed stable step before the safety factor, s.
    pub dt_stable_s: f64,
    /// The mechanical step dt = safety × stable step, s.
    pub dt_s: f64,
    /// Number of discs: estimated for generated packings, counted for files.
    pub discs: f64,
    /// Whether `discs` was counted (a packing file) rather than estimated.
    pub discs_counted: bool,
    /// Mechanical steps of the loading to `stop.max_strain` at the wall speed (settling or
    /// consolidation included, capped at `stop.max_steps`); `None` without a loading wall.
    pub loading_steps: Option<f64>,
    /// Particle snapshots the run stores at most (initial, peak, final and one every
    /// `record.frame_every_rows` rows of `loading_steps`).
    pub snapshots: f64,
    /// Estimated peak resident memory of the run, bytes (an upper bound as `loading_steps` is,
    /// within the accuracy of the fit of [`MEMORY_BASE_BYTES`]).
    pub memory_bytes: f64,
    /// The rock's wave speed √(E/(ρ·density_scaling)), m/s.
    pub wave_speed_m_s: f64,
}

impl Derived {
    /// Printed lines.
    pub fn lines(&self, s: &Scenario) -> Vec<String> {
        let mut v = Vec::new();
        if !matches!(s.test, LabTest::Conductivity(_)) {
            v.push(format!(
                "stable step {} s (Gershgorin bound, {}), dt = {} s (safety {})",
                short_number(self.dt_stable_s),
                if self.discs_counted {
                    "on the packing file"
                } else {
                    "on a 12 × 12 lattice patch of the smallest discs"
                },
                short_number(self.dt_s),
                short_number(s.integration.safety_factor)
            ));
        }
        v.push(format!(
            "discs {}{}",
            if self.discs_counted { "" } else { "≈ " },
            short_number(self.discs.round())
        ));
        if let (Some(n), Some(vel)) = (self.loading_steps, s.loading_velocity_m_s()) {
            v.push(format!(
                "loading at {} m/s = {} × the wave speed {} m/s; at most ≈ {} steps (to \
                 stop.max_strain, or stop.max_steps), ≈ {} particle-steps",
                short_number(vel),
                short_number(vel / self.wave_speed_m_s),
                short_number(self.wave_speed_m_s),
                short_number(n.round()),
                short_number((n * self.discs).round())
            ));
        }
        if let (LabTest::Injection(inj), Some(h), Some(f)) = (&s.test, &s.heat, &s.fluid) {
            // The particle side of the fluid exchange (Eq. 25–27) is explicit: its stable step
            // is min C_i / Σ h A_i, computed at run time from the arcs and channels; a disc of
            // the smallest radius with its whole circumference wetted bounds it from below.
            let r = match &s.specimen.packing {
                PackingSource::Random(r) => Some(r.r_min_m),
                PackingSource::Hexagonal(h) => Some(h.radius_m),
                // A packing file: its smallest disc is not known here.
                PackingSource::File(_) | PackingSource::Table(_) => None,
            };
            let bound = r.map_or(f64::INFINITY, |r| {
                s.material.density * r * h.specific_heat_j_kgk
                    / (2.0 * f.heat_transfer_w_m2k.max(f64::MIN_POSITIVE))
            });
            let dt_heat = inj.heat_every_steps as f64 * self.dt_s;
            v.push(format!(
                "heat every {} steps = {} s; fluid-exchange stable step ≥ {} s (ρ_g r c_g/(2h), smallest disc wetted all round){}",
                inj.heat_every_steps,
                short_number(dt_heat),
                short_number(bound),
                if dt_heat > 0.9 * bound {
                    "; the heat steps will be sub-stepped"
                } else {
                    ""
                }
            ));
        }
        v.push(format!(
            "memory at most ≈ {} MB with {} snapshots (fit of measured peak RSS: {} MB + {} B \
             per disc + {} B per disc and snapshot)",
            short_number((self.memory_bytes / 1e6 * 10.0).round() / 10.0),
            short_number(self.snapshots.round()),
            short_number(MEMORY_BASE_BYTES / 1e6),
            short_number(MEMORY_BYTES_PER_DISC),
            short_number(MEMORY_BYTES_PER_DISC_SNAPSHOT)
        ));
        v
    }
}

/// Derive the quantities of a scenario that already passed validation; packing files are read
/// relative to `base` (so a missing or bad packing file is refused here, as `run` would).
pub fn derive(s: &Scenario, base: &Path) -> Result<Derived> {
    let mut scale = 1.0;
    let (discs, counted, patch_packing, patch) = match &s.specimen.packing {
        PackingSource::File(_) | PackingSource::Table(_) => {
            let p = crate::packing_for(s, base)?;
            (p.radius.len() as f64, true, p, s.clone())
        }
        PackingSource::Random(_) | PackingSource::Hexagonal(_) => {
            let r = match &s.specimen.packing {
                PackingSource::Random(r) => r.r_min_m,
                PackingSource::Hexagonal(h) => h.radius_m,
                _ => unreachable!("matched above"),
            };
            // dt ∝ r for equal discs (k_n = E t and K_θ ∝ E r² t are fixed, m ∝ r² and
            // I ∝ r⁴), so a patch too small for the scenario's size limits is computed at a
            // larger radius and its step scaled back.
            let r_patch = r.max(MIN_PATCH_SIDE_M / (2.0 * PATCH_DISCS));
            scale = r / r_patch;
            let r = r_patch;
            let mut patch = s.clone();
            patch.specimen.width_m = 2.0 * r * PATCH_DISCS;
            patch.specimen.height_m = 2.0 * r + (PATCH_DISCS - 1.0) * 3f64.sqrt() * r;
            patch.specimen.packing = PackingSource::Hexagonal(HexagonalPacking { radius_m: r });
            patch.specimen.save_packing = None;
            let p: Packing = pack(&patch).context("packing the stable-step patch")?;
            (s.estimated_discs().unwrap_or(0.0), false, p, patch)
        }
    };
    // One loading step of a uniaxial test: the step is set up exactly as in the run.
    let mut one = patch;
    one.name = format!("{}-check", s.name);
    one.heat = None;
    one.treatment = None;
    one.test = LabTest::UniaxialCompression(Loading {
        velocity_m_s: 1e-6,
        settle_steps: 0,
    });
    one.stop.max_steps = 1;
    one.record.every_steps = 1;
    one.record.vtk = false;
    let rec = run_lab(&one, &patch_packing, &mut Silent).context("computing the stable step")?;
    let dt_stable_s = rec.summary.dt_stable_s * scale;
    let dt_s = rec.summary.dt_s * scale;
    let wave = s.wave_speed_m_s();
    let before = match &s.test {
        LabTest::UniaxialCompression(l) => l.settle_steps as f64,
        LabTest::BiaxialCompression(b) => b.consolidation_steps as f64,
        _ => 0.0,
    };
    let loading_steps = s.loading_velocity_m_s().map(|v| {
        let to_strain = s.stop.max_strain * s.specimen.height_m / (v * dt_s);
        before + to_strain.min(s.stop.max_steps as f64)
    });
    // Snapshots: initial, peak and final, and one every `frame_every_rows` rows of the
    // (upper bound of the) loading steps.
    let rows = loading_steps.unwrap_or(0.0) / s.record.every_steps as f64;
    let frames = 3.0 + rows / f64::from(s.record.frame_every_rows.max(1));
    let memory_bytes = MEMORY_BASE_BYTES
        + discs * (MEMORY_BYTES_PER_DISC + frames * MEMORY_BYTES_PER_DISC_SNAPSHOT);
    Ok(Derived {
        dt_stable_s,
        dt_s,
        discs,
        discs_counted: counted,
        loading_steps,
        snapshots: frames,
        memory_bytes,
        wave_speed_m_s: wave,
    })
}
