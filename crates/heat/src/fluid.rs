//! Heat exchange between the rock and the fluid in its pores and cracks (MODEL §6, Eq. 25–27).
//!
//! This module knows neither the hydraulics nor the mechanics: it works on plain slices that
//! the coupler fills from them.
//!
//! - **Per domain slot** ([`DomainHeat`]): the fluid temperature T_d (°C) and the fluid volume
//!   V_d (m³ per metre) it was booked with. The fluid's heat is ρ_f c_f V_d T_d (J/m, relative to
//!   0 °C). When the domains are re-walked, [`DomainHeat::remap`] carries the heat over: within
//!   each group of old and new faces the heat is pooled and every new domain of the group gets
//!   the group's mixed temperature (merges mix conserving energy, splits keep the temperature).
//! - **Convection** (Eq. 25, [`convect`]): each domain holding fluid exchanges heat with the
//!   particles of its ring through h × A, A = the particle's arc length inside the domain × t.
//!   Over a step the particles are frozen and the domain relaxes by the exact exponential of
//!   dT_d/dt = −(h ΣA/(ρ_f c_f V_d)) (T_d − T_env), T_env = Σ A_i T_i / Σ A_i; every particle
//!   receives h A_i (T̄_d − T_i) dt with T̄_d the exact time mean of T_d over the step, and the
//!   domain loses exactly what its particles received (so heat is conserved to round-off).
//! - **Advection** ([`Advector::advect`], Eq. 26–27): fluid crossing a channel carries
//!   ρ_f c_f Q T of its upstream domain; on its way it exchanges heat with the two channel
//!   particles by the exact exponential of Eq. 27 with T_env their mean:
//!   T_out = T_env + (T_up − T_env) exp(−h A/(ρ_f c_f |Q|)) (the residence time V_ch/|Q| times
//!   hA/(ρ_f c_f V_ch)), A the channel's wall area; the heat ρ_f c_f |Q| dt (T_up − T_out) goes
//!   to the two particles in halves. Each domain mixes what enters it implicitly (upwind,
//!   backward Euler): T_d' = (ρ_f c_f V_d T_d + Σ_in ρ_f c_f |Q| dt T_out) / (ρ_f c_f (V_d' +
//!   Σ_out |Q| dt)), V_d' the volume after the fluid step. Flows run down the pressure, so the
//!   domains are solved in order of decreasing pressure and every upstream temperature is
//!   already the new one: a direct solve, unconditionally stable, and with consistent volumes
//!   (V_d + inflow = V_d' + outflow, true of the hydraulics' backward-Euler step) a convex
//!   combination of the temperatures that meet (no over- or undershoot). Injected fluid enters
//!   at T_f.
//!
//! ## Stable step
//! The fluid side is exact (exponential) or implicit at any step. The particle side is
//! explicit: a particle receives at most Σ h A dt |T_d − T_i| (convection) or Σ (h A/2) dt
//! |T_up − T_env| (channels) per step, so both routines compute
//! dt_stable = min_i C_i / Σ_links h A_i (the step at which a particle's exchange could reach
//! its whole temperature difference) and split a longer step into equal sub-steps of at most
//! `safety_factor` × that bound ([`stable_convection_step`], [`Advector::stable_step`]).
//!
//! ## Heat balance
//! [`FluidHeatAccount`] keeps E = Σ C_i T_i + Σ ρ_f c_f V_d T_d against the heat injected with
//! the fluid, drained through wall reservoirs and spilled with fluid the hydraulics lost.

use crate::HeatError;
use hotfrac_core::{Real, THICKNESS};
use serde::{Deserialize, Serialize};

/// The fluid's thermal parameters (Table 4). Every field: meaning, unit, default.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct FluidHeatParameters {
    /// Fluid density ρ_f, kg/m³. Default 1000 (Table 4).
    pub density_kg_m3: Real,
    /// Specific heat capacity of the fluid c_f, J/(kg·K). Default 4200 (Table 4).
    pub specific_heat_j_kgk: Real,
    /// Surface heat transfer coefficient h of Eq. 25–27, W/(m²·K). Default 5000 (Table 4).
    pub heat_transfer_w_m2k: Real,
    /// Temperature of the injected fluid T_f, °C. Default 25 (Table 4).
    pub injection_temperature_c: Real,
    /// Fraction of the particle-side stable step a sub-step may use, (0, 1]. Default 0.9.
    pub safety_factor: Real,
}

impl Default for FluidHeatParameters {
    fn default() -> Self {
        Self {
            density_kg_m3: 1000.0,
            specific_heat_j_kgk: 4200.0,
            heat_transfer_w_m2k: 5000.0,
            injection_temperature_c: 25.0,
            safety_factor: 0.9,
        }
    }
}

impl FluidHeatParameters {
    /// ρ_f c_f, J/(m³·K).
    pub fn volumetric_capacity(&self) -> Real {
        self.density_kg_m3 * self.specific_heat_j_kgk
    }

    /// Check every field: ρ_f, c_f finite > 0, h finite ≥ 0, T_f finite, 0 < safety ≤ 1.
    pub fn validate(&self) -> Result<(), HeatError> {
        let bad = |field, value, allowed| {
            Err(HeatError::BadParameter {
                field,
                value,
                allowed,
            })
        };
        let pos = |v: Real| v > 0.0 && v.is_finite();
        if !pos(self.density_kg_m3) {
            return bad("density_kg_m3", self.density_kg_m3, "finite > 0 kg/m³");
        }
        if !pos(self.specific_heat_j_kgk) {
            return bad(
                "specific_heat_j_kgk",
                self.specific_heat_j_kgk,
                "finite > 0 J/(kg K)",
            );
        }
        if !(self.heat_transfer_w_m2k >= 0.0 && self.heat_transfer_w_m2k.is_finite()) {
            return bad(
                "heat_transfer_w_m2k",
                self.heat_transfer_w_m2k,
                "finite ≥ 0 W/(m² K)",
            );
        }
        if !(self.injection_temperature_c.is_finite() && self.injection_temperature_c > -273.15) {
            return bad(
                "injection_temperature_c",
                self.injection_temperature_c,
                "finite, above −273.15 °C",
            );
        }
        if !(self.safety_factor > 0.0 && self.safety_factor <= 1.0) {
            return bad("safety_factor", self.safety_factor, "0 < s ≤ 1");
        }
        Ok(())
    }
}

/// Fluid temperature and booked volume per domain slot (indexed like the hydraulics' slots).
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct DomainHeat {
    /// Fluid temperature of each slot, °C (0 for slots without fluid).
    pub temperature: Vec<Real>,
    /// Fluid volume each slot's heat is booked with, m³ per metre.
    pub volume: Vec<Real>,
    /// Reused per-group sums of [`remap`](Self::remap).
    scratch: (Vec<Real>, Vec<Real>),
}

/// The face groups of one re-walk of the domains (the hydraulics' topology change, as plain
/// slices): old slots with their group, new slots with their group.
#[derive(Clone, Copy, Debug)]
pub struct Remap<'a> {
    /// Old slots that were re-walked.
    pub old: &'a [u32],
    /// Group of each old slot.
    pub old_group: &'a [u32],
    /// New slots.
    pub new: &'a [u32],
    /// Group of each new slot.
    pub new_group: &'a [u32],
    /// Number of groups.
    pub groups: u32,
}

impl DomainHeat {
    /// Slots with the given temperatures and volumes.
    ///
    /// # Panics
    /// If the lengths differ.
    pub fn new(temperature: Vec<Real>, volume: Vec<Real>) -> Self {
        assert_eq!(
            temperature.len(),
            volume.len(),
            "one volume per temperature"
        );
        Self {
            temperature,
            volume,
            scratch: Default::default(),
        }
    }

    /// Number of slots.
    pub fn len(&self) -> usize {
        self.temperature.len()
    }

    /// Whether there are no slots.
    pub fn is_empty(&self) -> bool {
        self.temperature.is_empty()
    }

    /// Grow (or shrink) to `slots` slots; new slots hold no fluid.
    pub fn resize(&mut self, slots: usize) {
        self.temperature.resize(slots, 0.0);
        self.volume.resize(slots, 0.0);
    }

    /// Heat of the fluid Σ ρ_f c_f V_d T_d, J per metre (relative to 0 °C).
    pub fn heat(&self, rho_c: Real) -> Real {
        let mut s = 0.0;
        for (t, v) in self.temperature.iter().zip(&self.volume) {
            s += v * t;
        }
        rho_c * s
    }

    /// Carry the heat over a re-walk of the domains: in each group, the heat of the old slots
    /// (booked volumes × temperatures) is pooled and every new slot of the group gets the
    /// group's temperature E/(ρ_f c_f Σ V_new) with its volume `volume_after[slot]` (the
    /// hydraulics' V_f after the re-walk, which conserves each group's fluid). Slots in no new
    /// group keep their state. Returns the heat of groups left with no fluid (Σ V_new ≤ 0:
    /// spilled), J/m.
    pub fn remap(&mut self, change: Remap<'_>, volume_after: &[Real], rho_c: Real) -> Real {
        let g = change.groups as usize;
        let (mut heat, mut vol) = std::mem::take(&mut self.scratch);
        heat.clear();
        heat.resize(g, 0.0);
        vol.clear();
        vol.resize(g, 0.0);
        for (k, &f) in change.old.iter().enumerate() {
            let fu = f as usize;
            if fu < self.len() {
                heat[change.old_group[k] as usize] += self.volume[fu] * self.temperature[fu];
                self.volume[fu] = 0.0;
                self.temperature[fu] = 0.0;
            }
        }
        if volume_after.len() > self.len() {
            self.resize(volume_after.len());
        }
        for (k, &f) in change.new.iter().enumerate() {
            let fu = f as usize;
            vol[change.new_group[k] as usize] += volume_after.get(fu).copied().unwrap_or(0.0);
        }
        for (k, &f) in change.new.iter().enumerate() {
            let (fu, gk) = (f as usize, change.new_group[k] as usize);
            // Every new slot is booked with the volume the hydraulics gives it (even a
            // round-off negative one), so the group's heat is carried over exactly.
            self.volume[fu] = volume_after.get(fu).copied().unwrap_or(0.0);
            self.temperature[fu] = if vol[gk] > 0.0 {
                heat[gk] / vol[gk]
            } else {
                0.0
            };
        }
        let mut spilled = 0.0;
        for gk in 0..g {
            if vol[gk] <= 0.0 {
                spilled += heat[gk];
            }
        }
        self.scratch = (heat, vol);
        rho_c * spilled
    }
}

/// The particles of each domain's ring and their arc length inside it (compressed rows):
/// slot `f` holds `particle[offsets[f]..offsets[f + 1]]` with `arc_m[..]` (m).
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct DomainArcs {
    /// Row starts, one per slot plus one.
    pub offsets: Vec<u32>,
    /// Ring particles.
    pub particle: Vec<u32>,
    /// Arc length of each particle inside the domain, m (the particle's radius × the interior
    /// angle of the ring polygon at its centre).
    pub arc_m: Vec<Real>,
}

impl DomainArcs {
    /// Remove every row.
    pub fn clear(&mut self) {
        self.offsets.clear();
        self.offsets.push(0);
        self.particle.clear();
        self.arc_m.clear();
    }

    /// Close the row of the next slot (after pushing its particles).
    pub fn end_row(&mut self) {
        self.offsets.push(self.particle.len() as u32);
    }

    /// Add particle `i` with arc length `arc` to the row being built.
    pub fn push(&mut self, i: u32, arc: Real) {
        self.particle.push(i);
        self.arc_m.push(arc);
    }

    /// Number of slots (rows).
    pub fn slots(&self) -> usize {
        self.offsets.len().saturating_sub(1)
    }

    /// The row of slot f: (particles, arcs).
    pub fn row(&self, f: usize) -> (&[u32], &[Real]) {
        let (a, b) = (self.offsets[f] as usize, self.offsets[f + 1] as usize);
        (&self.particle[a..b], &self.arc_m[a..b])
    }
}

/// What one exchange did.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct ExchangeReport {
    /// Heat the particles received from the fluid, J/m (negative: the fluid was heated).
    pub to_rock_j: Real,
    /// Heat that entered with injected fluid (or left with fluid taken out at the borehole), J/m.
    pub injected_j: Real,
    /// Heat that left through wall reservoirs (net), J/m.
    pub drained_j: Real,
    /// Round-off heat left in a domain that kept no fluid (booked with the spilled heat), J/m.
    pub stranded_j: Real,
    /// Sub-steps taken.
    pub substeps: u64,
    /// The particle-side stable step, s (infinite without exchange).
    pub stable_step_s: Real,
}

/// The particle-side stable step of convection, s: min over particles of
/// C_i / Σ_d h A_id over the domains holding fluid (A = arc × t). Infinite without exchange.
/// `scratch` receives Σ h A per particle.
pub fn stable_convection_step(
    arcs: &DomainArcs,
    domains: &DomainHeat,
    capacity: &[Real],
    h: Real,
    scratch: &mut Vec<Real>,
) -> Real {
    scratch.clear();
    scratch.resize(capacity.len(), 0.0);
    for f in 0..arcs.slots().min(domains.len()) {
        if domains.volume[f] <= 0.0 {
            continue;
        }
        let (ps, arc) = arcs.row(f);
        for (&p, &a) in ps.iter().zip(arc) {
            scratch[p as usize] += h * a * THICKNESS;
        }
    }
    let mut b = Real::INFINITY;
    for (g, c) in scratch.iter().zip(capacity) {
        if *g > 0.0 {
            b = b.min(c / g);
        }
    }
    b
}

/// Convection (Eq. 25) over `dt` s between every domain holding fluid and the particles of its
/// ring (module docs: exact exponential on the domain with frozen particles, the exact time
/// mean on the particles), in equal sub-steps of at most `safety` × the particle-side stable
/// step. Particle temperatures `t` (°C) with capacities `capacity` (J/K per metre, > 0) and the
/// domain temperatures are updated; `scratch` is reused.
pub fn convect(
    arcs: &DomainArcs,
    domains: &mut DomainHeat,
    t: &mut [Real],
    capacity: &[Real],
    params: &FluidHeatParameters,
    dt: Real,
    scratch: &mut Vec<Real>,
) -> Result<ExchangeReport, HeatError> {
    check_particles(t, capacity, arcs.particle.iter().copied())?;
    let h = params.heat_transfer_w_m2k;
    let rho_c = params.volumetric_capacity();
    let stable = stable_convection_step(arcs, domains, capacity, h, scratch);
    let n = substeps(dt, params.safety_factor * stable)?;
    let sub = dt / n as Real;
    let mut report = ExchangeReport {
        substeps: n,
        stable_step_s: stable,
        ..Default::default()
    };
    for _ in 0..n {
        scratch.clear();
        scratch.resize(t.len(), 0.0);
        for f in 0..arcs.slots().min(domains.len()) {
            let v = domains.volume[f];
            if v <= 0.0 {
                continue;
            }
            let (ps, arc) = arcs.row(f);
            let (mut ga, mut gt) = (0.0, 0.0);
            for (&p, &a) in ps.iter().zip(arc) {
                let g = h * a * THICKNESS;
                ga += g;
                gt += g * t[p as usize];
            }
            if ga <= 0.0 {
                continue;
            }
            let env = gt / ga;
            let td = domains.temperature[f];
            // Eq. 25 on the domain: τ = ρ_f c_f V / (h ΣA); the exact time mean of T_d.
            let x = sub * ga / (rho_c * v);
            // (1 − e^{−x})/x, accurate for small x.
            let frac = if x > 1e-8 {
                -(-x).exp_m1() / x
            } else {
                1.0 - 0.5 * x
            };
            let mean = env + (td - env) * frac;
            let mut lost = 0.0;
            for (&p, &a) in ps.iter().zip(arc) {
                let q = h * a * THICKNESS * (mean - t[p as usize]) * sub;
                scratch[p as usize] += q;
                lost += q;
            }
            domains.temperature[f] = td - lost / (rho_c * v);
            report.to_rock_j += lost;
        }
        for (i, q) in scratch.iter().enumerate() {
            if *q != 0.0 {
                t[i] += q / capacity[i];
            }
        }
    }
    Ok(report)
}

fn substeps(dt: Real, h: Real) -> Result<u64, HeatError> {
    if !(dt > 0.0 && dt.is_finite()) {
        return Err(HeatError::BadParameter {
            field: "dt",
            value: dt,
            allowed: "a finite step > 0 s",
        });
    }
    if !h.is_finite() {
        return Ok(1);
    }
    let n = (dt / h).ceil().max(1.0);
    if n > 1e9 {
        return Err(HeatError::StepAboveStable { dt, stable: h });
    }
    let mut n = n as u64;
    while dt / n as Real > h {
        n += 1;
    }
    Ok(n)
}

fn check_particles(
    t: &[Real],
    capacity: &[Real],
    used: impl Iterator<Item = u32>,
) -> Result<(), HeatError> {
    if t.len() != capacity.len() {
        return Err(HeatError::Inconsistent {
            what: format!("{} temperatures, {} capacities", t.len(), capacity.len()),
        });
    }
    for p in used {
        match capacity.get(p as usize) {
            Some(&c) if c > 0.0 => {}
            _ => {
                return Err(HeatError::Inconsistent {
                    what: format!("fluid exchange with particle {p} of no capacity"),
                })
            }
        }
    }
    Ok(())
}

/// The channels of one fluid step, as plain slices (one entry per channel).
#[derive(Clone, Copy, Debug)]
pub struct Channels<'a> {
    /// First node (a domain slot).
    pub a: &'a [u32],
    /// Second node: a domain slot, or ≥ the slot count for a wall reservoir.
    pub b: &'a [u32],
    /// First particle of the channel.
    pub p: &'a [u32],
    /// Second particle of the channel.
    pub q: &'a [u32],
    /// Flow from `a` to `b` during the step, m³/s per metre (Eq. 16).
    pub flow: &'a [Real],
    /// Wall area of the channel A in Eq. 27, m² per metre (both walls).
    pub area: &'a [Real],
}

/// What one fluid step moved, beside the channels.
#[derive(Clone, Copy, Debug)]
pub struct FluidStep<'a> {
    /// The channels and their flows.
    pub channels: Channels<'a>,
    /// Per slot: the potential the flows run down (the domain pressures), Pa.
    pub pressure: &'a [Real],
    /// Per slot: the fluid volume after the step, m³ per metre.
    pub volume_after: &'a [Real],
    /// A slot fed by the pump and the volume it received during the step at T_f (negative:
    /// taken out at the slot's temperature), m³ per metre.
    pub source: Option<(u32, Real)>,
    /// Length of the step, s.
    pub dt: Real,
}

/// Advection through the channels (Eq. 26–27) with reused buffers (no allocation once sized).
#[derive(Clone, Debug, Default, Serialize, Deserialize)]
pub struct Advector {
    order: Vec<u32>,
    in_start: Vec<u32>,
    in_list: Vec<u32>,
    out_volume: Vec<Real>,
    gain: Vec<Real>,
    v0: Vec<Real>,
    fill: Vec<u32>,
    rank: Vec<u32>,
    lag_volume: Vec<Real>,
    t_old: Vec<Real>,
}

impl Advector {
    /// A new advector.
    pub fn new() -> Self {
        Self::default()
    }

    /// The particle-side stable step of the channel exchange, s: min over particles of
    /// C_i / Σ_channels h A/2 (each of the two particles takes half of a channel's exchange).
    pub fn stable_step(&mut self, ch: &Channels<'_>, capacity: &[Real], h: Real) -> Real {
        self.gain.clear();
        self.gain.resize(capacity.len(), 0.0);
        for k in 0..ch.a.len() {
            if ch.flow[k] != 0.0 {
                let g = 0.5 * h * ch.area[k];
                self.gain[ch.p[k] as usize] += g;
                self.gain[ch.q[k] as usize] += g;
            }
        }
        let mut b = Real::INFINITY;
        for (g, c) in self.gain.iter().zip(capacity) {
            if *g > 0.0 {
                b = b.min(c / g);
            }
        }
        b
    }

    /// Advect the fluid's heat over one fluid step (module docs): domains in order of
    /// decreasing pressure, each mixing implicitly what enters it, channels exchanging with
    /// their particles by Eq. 27. `domains.volume` must hold the volumes before the step; it
    /// holds `step.volume_after` after. A step longer than `safety` × the particle-side stable
    /// step is split into equal sub-steps with the volumes interpolated linearly.
    pub fn advect(
        &mut self,
        domains: &mut DomainHeat,
        t: &mut [Real],
        capacity: &[Real],
        params: &FluidHeatParameters,
        step: &FluidStep<'_>,
    ) -> Result<ExchangeReport, HeatError> {
        let ch = &step.channels;
        let m = ch.a.len();
        if [
            ch.b.len(),
            ch.p.len(),
            ch.q.len(),
            ch.flow.len(),
            ch.area.len(),
        ]
        .iter()
        .any(|&l| l != m)
        {
            return Err(HeatError::Inconsistent {
                what: "channel slices of different lengths".into(),
            });
        }
        let slots = step.volume_after.len();
        if step.pressure.len() != slots {
            return Err(HeatError::Inconsistent {
                what: format!("{} pressures for {slots} slots", step.pressure.len()),
            });
        }
        check_particles(t, capacity, ch.p.iter().chain(ch.q).copied())?;
        domains.resize(slots);
        let h = params.heat_transfer_w_m2k;
        let rho_c = params.volumetric_capacity();
        let t_f = params.injection_temperature_c;
        let stable = self.stable_step(ch, capacity, h);
        let n = substeps(step.dt, params.safety_factor * stable)?;
        let sub = step.dt / n as Real;
        // Order: decreasing pressure, ties by slot (flows between equal pressures are zero).
        self.order.clear();
        self.order.extend(0..slots as u32);
        let pr = step.pressure;
        self.order
            .sort_unstable_by(|&x, &y| pr[y as usize].total_cmp(&pr[x as usize]).then(x.cmp(&y)));
        self.rank.clear();
        self.rank.resize(slots, 0);
        for (r, &d) in self.order.iter().enumerate() {
            self.rank[d as usize] = r as u32;
        }
        let node = |k: usize| {
            let f = ch.flow[k];
            if f > 0.0 {
                Some((ch.a[k], ch.b[k], f))
            } else if f < 0.0 {
                Some((ch.b[k], ch.a[k], -f))
            } else {
                None
            }
        };
        // A channel whose upstream domain comes after its downstream one in the order (possible
        // only when the step's mean flow runs against the final pressures) is lagged: it carries
        // the upstream temperature of the sub-step's start, booked alike at both ends.
        let rank = &self.rank;
        let lagged = |up: u32, down: u32| {
            (up as usize) < slots
                && (down as usize) < slots
                && rank[up as usize] > rank[down as usize]
        };
        // Incoming channels per downstream slot (compressed rows); outgoing volume per slot,
        // implicit (in the denominator) or lagged.
        self.in_start.clear();
        self.in_start.resize(slots + 1, 0);
        self.out_volume.clear();
        self.out_volume.resize(slots, 0.0);
        self.lag_volume.clear();
        self.lag_volume.resize(slots, 0.0);
        for k in 0..m {
            if let Some((up, down, f)) = node(k) {
                if (down as usize) < slots {
                    self.in_start[down as usize + 1] += 1;
                }
                if (up as usize) < slots {
                    if lagged(up, down) {
                        self.lag_volume[up as usize] += f * sub;
                    } else {
                        self.out_volume[up as usize] += f * sub;
                    }
                }
            }
        }
        for s in 0..slots {
            self.in_start[s + 1] += self.in_start[s];
        }
        self.in_list.clear();
        self.in_list.resize(self.in_start[slots] as usize, 0);
        self.fill.clear();
        self.fill.extend_from_slice(&self.in_start);
        for k in 0..m {
            if let Some((_, down, _)) = node(k) {
                if (down as usize) < slots {
                    let d = down as usize;
                    self.in_list[self.fill[d] as usize] = k as u32;
                    self.fill[d] += 1;
                }
            }
        }
        self.v0.clear();
        self.v0.extend_from_slice(&domains.volume);
        let mut report = ExchangeReport {
            substeps: n,
            stable_step_s: stable,
            ..Default::default()
        };
        let (src_slot, src_vol) = step.source.unwrap_or((u32::MAX, 0.0));
        let t_out = |tu: Real, k: usize, t: &[Real], f: Real| {
            let env = 0.5 * (t[ch.p[k] as usize] + t[ch.q[k] as usize]);
            // Eq. 27 over the residence time in the channel: exp(−h A/(ρ_f c_f |Q|)).
            env + (tu - env) * (-h * ch.area[k] / (rho_c * f)).exp()
        };
        for s in 0..n {
            let w0 = s as Real / n as Real;
            let w1 = (s + 1) as Real / n as Real;
            self.gain.clear();
            self.gain.resize(t.len(), 0.0);
            self.t_old.clear();
            self.t_old.extend_from_slice(&domains.temperature);
            for &d in &self.order {
                let du = d as usize;
                let va = self.v0[du] + (step.volume_after[du] - self.v0[du]) * w1;
                let vb = domains.volume[du];
                let mut e_in = rho_c * (vb - self.lag_volume[du]) * domains.temperature[du];
                let mut denom = va + self.out_volume[du];
                let rows = self.in_start[du] as usize..self.in_start[du + 1] as usize;
                for &k in &self.in_list[rows.clone()] {
                    let k = k as usize;
                    let (up, _, f) = node(k).expect("listed channels carry flow");
                    let tu = if (up as usize) >= slots {
                        t_f
                    } else if lagged(up, d) {
                        self.t_old[up as usize]
                    } else {
                        domains.temperature[up as usize]
                    };
                    let to = t_out(tu, k, t, f);
                    let vol = f * sub;
                    e_in += rho_c * vol * to;
                    let to_rock = rho_c * vol * (tu - to);
                    self.gain[ch.p[k] as usize] += 0.5 * to_rock;
                    self.gain[ch.q[k] as usize] += 0.5 * to_rock;
                    report.to_rock_j += to_rock;
                    if (up as usize) >= slots {
                        report.injected_j += rho_c * vol * tu;
                    }
                }
                if d == src_slot && src_vol != 0.0 {
                    let v = src_vol * (w1 - w0);
                    if v > 0.0 {
                        e_in += rho_c * v * t_f;
                        report.injected_j += rho_c * v * t_f;
                    } else {
                        // Taken out at the slot's temperature: counted on the outflow side.
                        denom -= v;
                    }
                }
                let td = if denom > 0.0 {
                    e_in / (rho_c * denom)
                } else {
                    // No fluid stays or leaves: the round-off heat of a domain that lost all
                    // its fluid (|E| of order ε × the heat that passed) is booked, not kept.
                    report.stranded_j += e_in;
                    0.0
                };
                if d == src_slot && src_vol < 0.0 {
                    report.injected_j += rho_c * src_vol * (w1 - w0) * td;
                }
                domains.temperature[du] = td;
                domains.volume[du] = va;
            }
            // Outflow into wall reservoirs leaves through the channel (after Eq. 27).
            for k in 0..m {
                if let Some((up, down, f)) = node(k) {
                    if (down as usize) >= slots && (up as usize) < slots {
                        let tu = domains.temperature[up as usize];
                        let to = t_out(tu, k, t, f);
                        let vol = f * sub;
                        let to_rock = rho_c * vol * (tu - to);
                        self.gain[ch.p[k] as usize] += 0.5 * to_rock;
                        self.gain[ch.q[k] as usize] += 0.5 * to_rock;
                        report.to_rock_j += to_rock;
                        report.drained_j += rho_c * vol * to;
                    }
                }
            }
            for (i, q) in self.gain.iter().enumerate() {
                if *q != 0.0 {
                    t[i] += q / capacity[i];
                }
            }
        }
        Ok(report)
    }
}

/// The heat balance of rock and fluid together, J per metre of thickness.
///
/// E = Σ C_i T_i + Σ ρ_f c_f V_d T_d (relative to 0 °C); E_now = E_0 + injected − drained −
/// spilled + boundary, where `boundary` is what prescribed particles (furnace, held bands)
/// supplied (the particle [`HeatAccount`](crate::HeatAccount)'s `boundary_in` since this
/// account started).
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct FluidHeatAccount {
    /// E_0, J/m.
    pub initial: Real,
    /// Heat entered with the injected fluid, J/m.
    pub injected: Real,
    /// Heat left through wall reservoirs, J/m.
    pub drained: Real,
    /// Heat of fluid the hydraulics lost in re-walks (groups left without a domain), and the
    /// round-off heat of domains an advection left without fluid, J/m.
    pub spilled: Real,
    /// Heat supplied by prescribed particles since the start, J/m.
    pub boundary: Real,
    /// Heat the particles received from the fluid so far, J/m (for reports; internal).
    pub to_rock: Real,
    /// E_now at the last update, J/m.
    pub current: Real,
}

impl FluidHeatAccount {
    /// An account starting at total heat `e0`.
    pub fn new(e0: Real) -> Self {
        Self {
            initial: e0,
            current: e0,
            ..Default::default()
        }
    }

    /// Book an exchange report.
    pub fn book(&mut self, r: &ExchangeReport) {
        self.injected += r.injected_j;
        self.drained += r.drained_j;
        self.spilled += r.stranded_j;
        self.to_rock += r.to_rock_j;
    }

    /// Absolute imbalance E_now − E_0 − injected + drained + spilled − boundary, J/m.
    pub fn balance(&self) -> Real {
        self.current - self.initial - self.injected + self.drained + self.spilled - self.boundary
    }

    /// Relative imbalance |balance| / max(|E_0|, |injected|, |boundary|, tiny).
    pub fn balance_error(&self) -> Real {
        let scale = self
            .initial
            .abs()
            .max(self.injected.abs())
            .max(self.boundary.abs())
            .max(Real::MIN_POSITIVE);
        self.balance().abs() / scale
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn params() -> FluidHeatParameters {
        FluidHeatParameters::default()
    }

    #[test]
    fn defaults_are_table_4_and_validated() {
        let p = params();
        assert_eq!(
            (
                p.density_kg_m3,
                p.specific_heat_j_kgk,
                p.heat_transfer_w_m2k,
                p.injection_temperature_c
            ),
            (1000.0, 4200.0, 5000.0, 25.0)
        );
        p.validate().unwrap();
        for bad in [
            FluidHeatParameters {
                specific_heat_j_kgk: 0.0,
                ..p
            },
            FluidHeatParameters {
                heat_transfer_w_m2k: -1.0,
                ..p
            },
            FluidHeatParameters {
                injection_temperature_c: Real::NAN,
                ..p
            },
            FluidHeatParameters {
                safety_factor: 1.5,
                ..p
            },
        ] {
            assert!(bad.validate().is_err());
        }
    }

    /// Fluid crossing one channel between two particles held at T (huge capacity) leaves at
    /// T + (T_in − T) exp(−hA/(ρ_f c_f Q)) exactly (Eq. 26–27), whatever the step.
    #[test]
    fn one_channel_between_held_particles_leaves_at_the_exponential() {
        let p = params();
        let rho_c = p.volumetric_capacity();
        let (t_rock, t_in) = (600.0, 25.0);
        let area = 2.0 * 1e-3;
        for (q, dt) in [(1e-3, 1e-6), (1e-6, 1e-3), (1e-2, 1e-7)] {
            // Upstream domain 0 at T_in (kept full by the source), downstream domain 1 empty
            // at the start: all it holds after the step is what crossed the channel.
            let mut dom = DomainHeat::new(vec![t_in, 0.0], vec![1e-6, 0.0]);
            let mut t = vec![t_rock; 2];
            let cap = vec![1e30; 2];
            let ch = Channels {
                a: &[0],
                b: &[1],
                p: &[0],
                q: &[1],
                flow: &[q],
                area: &[area],
            };
            let step = FluidStep {
                channels: ch,
                pressure: &[1.0, 0.0],
                volume_after: &[1e-6, q * dt],
                source: Some((0, q * dt)),
                dt,
            };
            let rep = Advector::new()
                .advect(&mut dom, &mut t, &cap, &p, &step)
                .unwrap();
            let expected =
                t_rock + (t_in - t_rock) * (-p.heat_transfer_w_m2k * area / (rho_c * q)).exp();
            assert!(
                (dom.temperature[1] - expected).abs() < 1e-12 * expected,
                "Q {q}: {} vs {expected}",
                dom.temperature[1]
            );
            // The upstream domain kept its temperature (what enters equals what it holds).
            assert!((dom.temperature[0] - t_in).abs() < 1e-12 * t_in);
            assert_eq!(rep.substeps, 1);
            // What the fluid gained the rock gave.
            let gained = rho_c * q * dt * (expected - t_in);
            assert!((rep.to_rock_j + gained).abs() < 1e-9 * gained.abs());
        }
    }

    /// A closed saturated domain relaxes to the temperature of its (held) particles at the
    /// rate of Eq. 25: T_d(t) = T + (T_0 − T) exp(−h A t/(ρ_f c_f V)), exactly at any step.
    #[test]
    fn a_closed_domain_relaxes_at_the_rate_of_eq_25() {
        let p = params();
        let rho_c = p.volumetric_capacity();
        let mut arcs = DomainArcs::default();
        arcs.clear();
        let r = 1e-3;
        // Three particles around a triangular pore: arcs π/3 r each.
        for i in 0..3 {
            arcs.push(i, std::f64::consts::FRAC_PI_3 * r);
        }
        arcs.end_row();
        let v = 4e-9;
        let a: Real = arcs.arc_m.iter().sum::<Real>() * THICKNESS;
        let tau = rho_c * v / (p.heat_transfer_w_m2k * a);
        for dt in [tau * 1e-3, tau * 0.5, tau * 7.0] {
            let mut dom = DomainHeat::new(vec![25.0], vec![v]);
            let mut t = vec![400.0; 3];
            let cap = vec![1e30; 3];
            let mut s = Vec::new();
            let steps = 20;
            for _ in 0..steps {
                convect(&arcs, &mut dom, &mut t, &cap, &p, dt, &mut s).unwrap();
            }
            let time = steps as Real * dt;
            let expected = 400.0 + (25.0 - 400.0) * (-time / tau).exp();
            assert!(
                (dom.temperature[0] - expected).abs() < 1e-9 * 400.0,
                "dt/τ {}: {} vs {expected}",
                dt / tau,
                dom.temperature[0]
            );
        }
    }

    /// With free particles, convection conserves heat to round-off and the pair tends to the
    /// capacity-weighted mean; a step above the stable one is sub-stepped.
    #[test]
    fn convection_with_free_particles_conserves_heat_and_sub_steps() {
        let p = params();
        let rho_c = p.volumetric_capacity();
        let mut arcs = DomainArcs::default();
        arcs.clear();
        arcs.push(0, 1e-3);
        arcs.push(1, 2e-3);
        arcs.end_row();
        let mut dom = DomainHeat::new(vec![25.0], vec![1e-7]);
        let mut t = vec![600.0, 300.0];
        let cap = vec![2.0, 3.0];
        let e0 = cap[0] * t[0] + cap[1] * t[1] + dom.heat(rho_c);
        let mut s = Vec::new();
        let stable = stable_convection_step(&arcs, &dom, &cap, p.heat_transfer_w_m2k, &mut s);
        let rep = convect(&arcs, &mut dom, &mut t, &cap, &p, 10.0 * stable, &mut s).unwrap();
        assert!(rep.substeps >= 11, "{}", rep.substeps);
        for _ in 0..2000 {
            convect(&arcs, &mut dom, &mut t, &cap, &p, stable, &mut s).unwrap();
        }
        let e1 = cap[0] * t[0] + cap[1] * t[1] + dom.heat(rho_c);
        assert!((e1 - e0).abs() < 1e-13 * e0, "{e0} → {e1}");
        let mean = e0 / (cap[0] + cap[1] + rho_c * 1e-7);
        for x in [t[0], t[1], dom.temperature[0]] {
            assert!((x - mean).abs() < 1e-6 * mean, "{x} vs {mean}");
        }
    }

    /// Merges mix conserving heat; splits keep the temperature; a group left without fluid is
    /// spilled.
    #[test]
    fn remap_merges_and_splits() {
        let rho_c = params().volumetric_capacity();
        let mut d = DomainHeat::new(vec![100.0, 300.0, 50.0], vec![1.0, 3.0, 2.0]);
        let e0 = d.heat(rho_c);
        // Merge slots 0 and 1 into slot 0 (group 0), split slot 2 into 2 and 3 (group 1).
        let after = [4.0, 0.0, 0.5, 1.5];
        let spilled = d.remap(
            Remap {
                old: &[0, 1, 2],
                old_group: &[0, 0, 1],
                new: &[0, 1, 2, 3],
                new_group: &[0, 0, 1, 1],
                groups: 2,
            },
            &after,
            rho_c,
        );
        assert_eq!(spilled, 0.0);
        assert_eq!(d.temperature[0], 250.0);
        assert_eq!(d.volume[1], 0.0);
        assert_eq!((d.temperature[2], d.temperature[3]), (50.0, 50.0));
        assert!((d.heat(rho_c) - e0).abs() < 1e-15 * e0);
        // The merged domain vanishes (no domain left in its group): its heat is spilled.
        let e1 = d.heat(rho_c);
        let spilled = d.remap(
            Remap {
                old: &[0],
                old_group: &[0],
                new: &[0],
                new_group: &[0],
                groups: 1,
            },
            &[0.0, 0.0, 0.5, 1.5],
            rho_c,
        );
        assert!((spilled + d.heat(rho_c) - e1).abs() < 1e-15 * e1);
        assert_eq!(spilled, rho_c * 4.0 * 250.0);
    }

    /// A chain of domains fed at T_f with free particles: every temperature stays between the
    /// coldest and the hottest present (monotone), and heat balances to round-off.
    #[test]
    fn advection_down_a_chain_is_monotone_and_conserves_heat() {
        let p = params();
        let rho_c = p.volumetric_capacity();
        let n = 6;
        let v = 1e-8;
        let mut dom = DomainHeat::new(vec![600.0; n], vec![v; n]);
        dom.temperature[0] = 25.0;
        let np = n + 1;
        let mut t = vec![600.0; np];
        let cap = vec![2.0; np];
        let q = 1e-3;
        let (a, b): (Vec<u32>, Vec<u32>) = (0..n as u32 - 1).map(|k| (k, k + 1)).unzip();
        let pp: Vec<u32> = (0..n as u32 - 1).collect();
        let qq: Vec<u32> = (1..n as u32).collect();
        let flow = vec![q; n - 1];
        let area = vec![2e-3; n - 1];
        // The last domain drains into a reservoir (slot count n): channel n−1 → n.
        let (mut a, mut b, mut pp, mut qq, mut flow, mut area) = (a, b, pp, qq, flow, area);
        a.push(n as u32 - 1);
        b.push(n as u32);
        pp.push(n as u32 - 1);
        qq.push(n as u32);
        flow.push(q);
        area.push(2e-3);
        let pressure: Vec<Real> = (0..n).map(|k| (n - k) as Real).collect();
        let mut acc =
            FluidHeatAccount::new(dom.heat(rho_c) + t.iter().map(|x| 2.0 * x).sum::<Real>());
        let mut adv = Advector::new();
        for _ in 0..200 {
            let dt = 1e-4;
            let step = FluidStep {
                channels: Channels {
                    a: &a,
                    b: &b,
                    p: &pp,
                    q: &qq,
                    flow: &flow,
                    area: &area,
                },
                pressure: &pressure,
                volume_after: &vec![v; n],
                source: Some((0, q * dt)),
                dt,
            };
            let r = adv.advect(&mut dom, &mut t, &cap, &p, &step).unwrap();
            acc.book(&r);
            for x in dom.temperature.iter().chain(&t) {
                assert!((25.0 - 1e-9..=600.0 + 1e-9).contains(x), "{x}");
            }
        }
        acc.current = dom.heat(rho_c) + t.iter().map(|x| 2.0 * x).sum::<Real>();
        assert!(acc.balance_error() < 1e-13, "{:e}", acc.balance_error());
        assert!(acc.drained > 0.0 && acc.injected > 0.0 && acc.to_rock < 0.0);
        // Downstream is warmer than upstream: the fluid heats on its way.
        assert!(dom.temperature.windows(2).all(|w| w[0] <= w[1]));
    }
}
