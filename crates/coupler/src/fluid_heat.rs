//! Heat exchange between the rock and the fluid during injection (MODEL §6–7), seen from the
//! coupler: what the heat crate's fluid kernels (`hotfrac_heat::fluid`) read of the hydraulics
//! and the particles, and the fluid's heat as state beside the hydraulics' fluid.
//!
//! [`FluidHeat`] keeps the fluid temperature of every domain slot ([`DomainHeat`]) and fills the
//! plain slices the kernels work on:
//!
//! - at every re-walk of the domains (in `FluidRun::step`, right after the hydraulics carried
//!   its fluid over), [`FluidHeat::remap`] carries the heat over the same groups of old and new
//!   faces: merges mix conserving energy, splits keep the temperature;
//! - after every fluid advance, [`FluidHeat::advect`] moves the heat with the fluid through the
//!   channels (Eq. 26–27: upstream temperature, the exact exponential exchange with the two
//!   channel particles, the injected fluid at T_f) over exactly the fluid's step, with the
//!   flows and volumes that step moved;
//! - on the heat cadence, [`FluidHeat::convect`] exchanges heat between every domain holding
//!   fluid and the particles of its ring (Eq. 25: h × the particle's arc length inside the
//!   domain × t).
//!
//! The heat the particles receive is booked in the particle account
//! (`HeatAccount::book_exchange`); [`FluidHeatAccount`] balances rock and fluid together.

use crate::thermal::ThermalRun;
use hotfrac_core::{Real, Vec2, THICKNESS};
use hotfrac_heat::{
    convect, Advector, Channels, DomainArcs, DomainHeat, ExchangeReport, FluidHeatAccount,
    FluidHeatParameters, FluidStep, Remap,
};
use hotfrac_hydraulics::{Hydraulics, TopologyChange};

/// The fluid's heat in a scene with heat and fluid.
#[derive(Clone, Debug, serde::Serialize, serde::Deserialize)]
pub struct FluidHeat {
    /// ρ_f, c_f, h, T_f (Table 4).
    pub params: FluidHeatParameters,
    /// Fluid temperature and booked volume per domain slot.
    pub domains: DomainHeat,
    /// Rock and fluid heat balance since injection started.
    pub account: FluidHeatAccount,
    /// Particle temperatures when injection started, °C.
    pub start_temperature: Vec<Real>,
    /// The borehole's ring particles when injection started.
    pub wall: Vec<u32>,
    /// A crack with no pressurised domain beside it is a cooling crack when its pair cooled by
    /// more than this since injection started, °C (`injection.cooling_crack_delta_c`).
    pub cooling_crack_delta_c: Real,
    /// The last advection's report.
    pub last_advection: ExchangeReport,
    /// The last convection's report.
    pub last_convection: ExchangeReport,
    /// Sub-steps of all advections and convections so far.
    pub substeps: (u64, u64),
    advector: Advector,
    arcs: DomainArcs,
    flow: Vec<Real>,
    area: Vec<Real>,
    pressure: Vec<Real>,
    volume: Vec<Real>,
    scratch: Vec<Real>,
    injected_before: Real,
    boundary0: Real,
}

/// Interior angle of the counter-clockwise ring at `v` between its neighbours `u` (before) and
/// `w` (after), in (0, 2π]: the angle turned counter-clockwise from v→w to v→u (a ring that
/// turns back at `v`, u = w, surrounds it: 2π).
fn interior_angle(u: Vec2, v: Vec2, w: Vec2) -> Real {
    let (a, b) = (w - v, u - v);
    let th = a.perp_dot(b).atan2(a.dot(b));
    if th <= 0.0 {
        th + std::f64::consts::TAU
    } else {
        th
    }
}

impl FluidHeat {
    /// The fluid's heat at the start of injection: every rock domain holding fluid at the mean
    /// temperature of its ring, the borehole full of injected fluid at T_f.
    pub fn new(hyd: &Hydraulics, th: &ThermalRun, params: FluidHeatParameters) -> Self {
        let d = hyd.domains();
        let slots = d.slots();
        let t = &th.state.temperature;
        let mut temperature = vec![0.0; slots];
        let mut volume = vec![0.0; slots];
        for f in 0..slots as u32 {
            let v = hyd.fluid_volume(f);
            if !d.is_domain(f) {
                continue;
            }
            let fu = f as usize;
            volume[fu] = v;
            temperature[fu] = if Some(f) == hyd.borehole() {
                params.injection_temperature_c
            } else {
                let c = d.cycle(f);
                c.iter().map(|&p| t[p as usize]).sum::<Real>() / c.len() as Real
            };
        }
        let domains = DomainHeat::new(temperature, volume);
        let e0 = th.state.total_heat() + domains.heat(params.volumetric_capacity());
        let wall = hyd
            .borehole()
            .map(|b| {
                let mut w = d.cycle(b).to_vec();
                w.sort_unstable();
                w.dedup();
                w
            })
            .unwrap_or_default();
        Self {
            params,
            domains,
            account: FluidHeatAccount::new(e0),
            start_temperature: t.clone(),
            wall,
            cooling_crack_delta_c: 10.0,
            last_advection: ExchangeReport::default(),
            last_convection: ExchangeReport::default(),
            substeps: (0, 0),
            advector: Advector::new(),
            arcs: DomainArcs::default(),
            flow: Vec::new(),
            area: Vec::new(),
            pressure: Vec::new(),
            volume: Vec::new(),
            scratch: Vec::new(),
            injected_before: hyd.account().injected,
            boundary0: th.account.boundary_in,
        }
    }

    fn fill_volumes(&mut self, hyd: &Hydraulics) {
        let slots = hyd.domains().slots() as u32;
        self.volume.clear();
        self.volume.extend((0..slots).map(|f| hyd.fluid_volume(f)));
    }

    /// Carry the fluid's heat over a re-walk of the domains (the hydraulics' `change`, after it
    /// carried its fluid over).
    pub fn remap(&mut self, hyd: &Hydraulics, change: &TopologyChange) {
        self.fill_volumes(hyd);
        let spilled = self.domains.remap(
            Remap {
                old: &change.old,
                old_group: &change.old_group,
                new: &change.new,
                new_group: &change.new_group,
                groups: change.groups,
            },
            &self.volume,
            self.params.volumetric_capacity(),
        );
        self.account.spilled += spilled;
    }

    /// Note the injected volume before a fluid advance.
    pub fn before_advance(&mut self, hyd: &Hydraulics) {
        self.injected_before = hyd.account().injected;
    }

    /// Advect the heat over the fluid step of `dt` s just taken (module docs).
    pub fn advect(
        &mut self,
        hyd: &Hydraulics,
        radius: &[Real],
        th: &mut ThermalRun,
        dt: Real,
    ) -> Result<(), hotfrac_heat::HeatError> {
        let d = hyd.domains();
        let slots = d.slots();
        self.fill_volumes(hyd);
        self.pressure.clear();
        self.pressure
            .extend((0..slots as u32).map(|f| hyd.pressure(f)));
        let ch = hyd.channels();
        self.flow.clear();
        self.area.clear();
        for k in 0..ch.a.len() {
            // The mean flow of the step: exactly the volumes the fluid moved.
            self.flow.push(hyd.channel_volume(k) / dt);
            let (p, q) = (ch.p[k] as usize, ch.q[k] as usize);
            // The channel's length as Eq. 16 takes it: the centroid distance capped at r_p + r_q.
            let cap = radius[p] + radius[q];
            let len = if (ch.b[k] as usize) < slots {
                let l = d.centroid(ch.a[k]).distance(d.centroid(ch.b[k]));
                if l > 0.0 {
                    l.min(cap)
                } else {
                    cap
                }
            } else {
                cap
            };
            // Both walls of the channel exchange heat (Eq. 27's A).
            self.area.push(2.0 * len * THICKNESS);
        }
        let injected = hyd.account().injected - self.injected_before;
        let source = hyd.borehole().map(|b| (b, injected));
        let step = FluidStep {
            channels: Channels {
                a: ch.a,
                b: ch.b,
                p: ch.p,
                q: ch.q,
                flow: &self.flow,
                area: &self.area,
            },
            pressure: &self.pressure,
            volume_after: &self.volume,
            source,
            dt,
        };
        let rep = self.advector.advect(
            &mut self.domains,
            &mut th.state.temperature,
            &th.state.capacity,
            &self.params,
            &step,
        )?;
        self.book(th, &rep);
        self.substeps.0 += rep.substeps;
        self.last_advection = rep;
        Ok(())
    }

    /// Convection (Eq. 25) over `dt` s between every domain holding fluid and its ring.
    pub fn convect(
        &mut self,
        hyd: &Hydraulics,
        pos: &[Vec2],
        radius: &[Real],
        th: &mut ThermalRun,
        dt: Real,
    ) -> Result<(), hotfrac_heat::HeatError> {
        let d = hyd.domains();
        self.arcs.clear();
        for f in 0..d.slots() as u32 {
            let has_fluid = d.is_domain(f) && self.domains.volume.get(f as usize) > Some(&0.0);
            if has_fluid {
                let c = d.cycle(f);
                let l = c.len();
                for t in 0..l {
                    let (u, v, w) = (c[(t + l - 1) % l], c[t], c[(t + 1) % l]);
                    let ang = interior_angle(pos[u as usize], pos[v as usize], pos[w as usize]);
                    self.arcs.push(v, radius[v as usize] * ang);
                }
            }
            self.arcs.end_row();
        }
        let rep = convect(
            &self.arcs,
            &mut self.domains,
            &mut th.state.temperature,
            &th.state.capacity,
            &self.params,
            dt,
            &mut self.scratch,
        )?;
        self.book(th, &rep);
        self.substeps.1 += rep.substeps;
        self.last_convection = rep;
        Ok(())
    }

    fn book(&mut self, th: &mut ThermalRun, rep: &ExchangeReport) {
        th.account.book_exchange(rep.to_rock_j, &th.state);
        self.account.book(rep);
        self.refresh(th);
    }

    /// Bring the account's current heat and prescribed-particle input up to date.
    pub fn refresh(&mut self, th: &ThermalRun) {
        self.account.boundary = th.account.boundary_in - self.boundary0;
        self.account.current =
            th.state.total_heat() + self.domains.heat(self.params.volumetric_capacity());
    }

    /// Whether the bond (i, j) broken now, with no pressurised domain beside it, is a cooling
    /// crack: its two particles' mean temperature in `t` fell by more than
    /// [`cooling_crack_delta_c`](Self::cooling_crack_delta_c) since injection started.
    pub fn cooled(&self, t: &[Real], i: u32, j: u32) -> bool {
        let (i, j) = (i as usize, j as usize);
        let drop = 0.5 * ((self.start_temperature[i] - t[i]) + (self.start_temperature[j] - t[j]));
        drop > self.cooling_crack_delta_c
    }

    /// Mean temperature of the borehole's ring particles (as at the start of injection) in
    /// `t`, °C; none without a borehole.
    pub fn wall_mean(&self, t: &[Real]) -> Option<Real> {
        (!self.wall.is_empty()).then(|| {
            self.wall.iter().map(|&i| t[i as usize]).sum::<Real>() / self.wall.len() as Real
        })
    }

    /// Lowest temperature of the borehole's ring particles in `t`, °C.
    pub fn wall_min(&self, t: &[Real]) -> Option<Real> {
        self.wall.iter().map(|&i| t[i as usize]).reduce(Real::min)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn interior_angles_of_a_square_and_a_turn_back() {
        let q = [
            Vec2::new(0.0, 0.0),
            Vec2::new(1.0, 0.0),
            Vec2::new(1.0, 1.0),
            Vec2::new(0.0, 1.0),
        ];
        for t in 0..4 {
            let a = interior_angle(q[(t + 3) % 4], q[t], q[(t + 1) % 4]);
            assert!((a - std::f64::consts::FRAC_PI_2).abs() < 1e-15);
        }
        let tip = interior_angle(q[0], q[1], q[0]);
        assert_eq!(tip, std::f64::consts::TAU);
    }
}
