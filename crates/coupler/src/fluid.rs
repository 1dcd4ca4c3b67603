//! Fluid in the rock, seen from the coupler (MODEL §5, §7): what the hydraulics crate reads of
//! the mechanics and what it writes back.
//!
//! [`FluidRun`] owns the hydraulic state ([`Hydraulics`]) and the plain slices it reads each
//! fluid step: the pairs, merged from the bonds and the contact candidates (both sorted by
//! `(i, j)`) into one sorted list with their kind (bonded, in contact, open broken bond), the
//! compressive normal force of closed pairs (bond and contact in parallel, MODEL §2), the gap
//! of open ones and each pair's contact stiffness k_n = E D t / (r_i + r_j) × the Eq. 10
//! factor (for F0 of Eq. 17). One fluid step ([`FluidRun::step`]):
//!
//! 1. the pairs are gathered and the domains re-derived where their edges changed (broken
//!    bonds, contacts made or lost, gaps crossing the cut-off): the gather writes the sorted
//!    keys of the pairs that are edges, and `update_topology` gets their symmetric difference
//!    with the last gather's, plus the wanted pairs the crossing rule keeps out of the graph
//!    (found by a full scan only after that rule acted) — the same pairs `sync_topology`'s
//!    scan of every pair would find (test `tracked_changes_match_a_full_scan`), in O(pairs)
//!    sequential work without a search per pair;
//! 2. the fluid advances by the step (explicit sub-steps under the computed bound, or backward
//!    Euler);
//! 3. the bonds broken since the last fluid step with a pressurised domain beside them are
//!    tagged [`CrackCause::Hydraulic`] (the coupler owns the crack cause); in a scene with
//!    heat, the others whose pair cooled by more than `injection.cooling_crack_delta_c` since
//!    injection started are tagged [`CrackCause::Cooling`]; the rest stay load cracks;
//! 4. the particles' `external_force` is zeroed and the pressure and channel-shear forces of
//!    Eq. 19–20 are added: the only contribution to it in an injection scene.
//!
//! In a scene with heat, the fluid's heat ([`FluidHeat`], `fluid_heat.rs`) follows the fluid:
//! it is carried over every re-walk of the domains in step 1, and after step 2
//! [`FluidRun::exchange_heat`] advects it over the step just taken (Eq. 26–27).

use crate::error::CouplerError;
use crate::fluid_heat::FluidHeat;
use crate::thermal::ThermalRun;
use hotfrac_core::record::CrackCause;
use hotfrac_core::{Real, Vec2, THICKNESS};
use hotfrac_hydraulics::{
    Borehole, BoreholeDrive, FluidStepReport, HydraulicInput, HydraulicParameters, Hydraulics,
    PairKind, PairView, WallBox, WallConditions,
};
use hotfrac_mechanics::contacts::touching;
use hotfrac_mechanics::{BreakCursor, MechanicsWorld, Side};
use std::time::Instant;

impl From<hotfrac_hydraulics::HydraulicError> for CouplerError {
    fn from(e: hotfrac_hydraulics::HydraulicError) -> Self {
        CouplerError::Fluid(e)
    }
}

/// The pair slices of one fluid step (structure of arrays, reused between steps).
#[derive(Clone, Debug, Default, serde::Serialize, serde::Deserialize)]
struct Pairs {
    i: Vec<u32>,
    j: Vec<u32>,
    kind: Vec<PairKind>,
    force: Vec<Real>,
    gap: Vec<Real>,
    kn: Vec<Real>,
}

/// Wall-clock time spent in each part of [`FluidRun::step`] so far, s (for profiling; read by
/// the `coupled` bench). Each part is timed with one `Instant` pair per step.
#[derive(Clone, Copy, Debug, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct FluidProfile {
    /// Fluid steps timed.
    pub steps: u64,
    /// Draining the break events, tagging crack causes, merging bonds and contacts into pairs.
    pub gather_s: f64,
    /// Re-deriving the domains where the pairs changed.
    pub topology_s: f64,
    /// `Hydraulics::advance` (geometry, channels, the solve, the fluid update).
    pub advance_s: f64,
    /// Zeroing the external force and adding Eq. 19–20.
    pub forces_s: f64,
}

/// The fluid of a scene and its view of the mechanics.
#[derive(serde::Serialize, serde::Deserialize)]
pub struct FluidRun {
    /// The hydraulic state.
    pub hyd: Hydraulics,
    pairs: Pairs,
    /// Broken bonds `(i, j)`, sorted: the pairs that may be open edges.
    broken: Vec<(u32, u32)>,
    /// Keys `i << 32 | j` of the pairs that were edges of the domain graph (closed, or open
    /// below the cut-off gap) at the last gather, sorted; and the same for this gather.
    edges: Vec<u64>,
    edges_new: Vec<u64>,
    /// Pairs whose edge status changed between the last two gathers (then the input to
    /// `update_topology`), sorted.
    changed: Vec<(u32, u32)>,
    /// Pairs that are edges by their status but were left out of the graph by the crossing
    /// rule (re-submitted at every step, as a full scan would find them), sorted.
    pending: Vec<(u32, u32)>,
    /// `DomainSet::crossing_events` after the last topology update.
    crossings_seen: u64,
    breaks: BreakCursor,
    /// The borehole, if the scene has one.
    pub borehole: Option<Borehole>,
    /// Whether the walls bound the domains (their box is passed to the hydraulics).
    walls: bool,
    /// Bonds broken by fluid pressure so far.
    pub hydraulic_cracks: usize,
    /// The last step's report.
    pub last: FluidStepReport,
    /// Time per part of the steps so far.
    pub profile: FluidProfile,
    /// The fluid's heat, in a scene with heat ([`FluidRun::start_heat`]).
    pub heat: Option<FluidHeat>,
    /// Length of the last fluid step, s (what [`FluidRun::exchange_heat`] advects over).
    last_dt: Real,
    /// The external forces before this step's (scratch).
    #[serde(skip, default)]
    old_force: Vec<Vec2>,
}

fn wall_box(w: &MechanicsWorld) -> WallBox {
    let b = w.walls.bounds();
    WallBox {
        xmin: b[0],
        ymin: b[1],
        xmax: b[2],
        ymax: b[3],
    }
}

impl FluidRun {
    /// The fluid of `w` with the given parameters, wall conditions, borehole drive and
    /// borehole; `walls` says whether the wall box bounds the domains.
    pub fn new(
        w: &MechanicsWorld,
        params: HydraulicParameters,
        conditions: WallConditions,
        drive: BoreholeDrive,
        borehole: Option<Borehole>,
        walls: bool,
        temperature: Option<&[Real]>,
    ) -> Result<Self, CouplerError> {
        let mut pairs = Pairs::default();
        let mut broken: Vec<(u32, u32)> = w
            .cracks
            .iter()
            .map(|c| (c.i.min(c.j), c.i.max(c.j)))
            .collect();
        broken.sort_unstable();
        broken.dedup();
        let mut edges = Vec::new();
        gather(w, &broken, params.cutoff_gap(), &mut pairs, &mut edges);
        let input = input_of(w, &pairs, borehole, walls, temperature);
        input.validate()?;
        let hyd = Hydraulics::new(params, conditions, drive, &input)?;
        let mut pending = Vec::new();
        hyd.domains()
            .changed_pairs(&input, &hyd.params, &mut pending);
        let crossings_seen = hyd.domains().crossing_events();
        Ok(Self {
            hyd,
            pairs,
            broken,
            edges,
            edges_new: Vec::new(),
            changed: Vec::new(),
            pending,
            crossings_seen,
            breaks: BreakCursor::at_end(w),
            borehole,
            walls,
            hydraulic_cracks: 0,
            last: FluidStepReport::default(),
            profile: FluidProfile::default(),
            heat: None,
            last_dt: 0.0,
            old_force: Vec::new(),
        })
    }

    /// Start the fluid's heat (a scene with heat): domains at their ring's temperature, the
    /// borehole's fluid at T_f.
    pub fn start_heat(&mut self, th: &ThermalRun, params: hotfrac_heat::FluidHeatParameters) {
        self.heat = Some(FluidHeat::new(&self.hyd, th, params));
    }

    /// Advect the fluid's heat over the last fluid step (Eq. 26–27), exchanging heat with the
    /// channel particles of `th`; nothing without fluid heat or before a step.
    pub fn exchange_heat(
        &mut self,
        w: &MechanicsWorld,
        th: &mut ThermalRun,
    ) -> Result<(), CouplerError> {
        if let (Some(h), true) = (self.heat.as_mut(), self.last_dt > 0.0) {
            h.advect(&self.hyd, &w.particles.radius, th, self.last_dt)?;
            self.last_dt = 0.0;
        }
        Ok(())
    }

    /// One fluid step of `dt` s (module docs: topology, fluid, crack causes, forces).
    pub fn step(
        &mut self,
        w: &mut MechanicsWorld,
        dt: Real,
        temperature: Option<&[Real]>,
    ) -> Result<(), CouplerError> {
        let t0 = Instant::now();
        // The bonds broken since the last step become candidate open edges; the ones next to
        // a pressurised domain were broken by the fluid.
        let first_new = w.cracks.len() - self.breaks.drain(w).len();
        for k in first_new..w.cracks.len() {
            let c = &w.cracks[k];
            let key = (c.i.min(c.j), c.i.max(c.j));
            if let Err(pos) = self.broken.binary_search(&key) {
                self.broken.insert(pos, key);
            }
            let d = self.hyd.domains();
            let wet = [d.face_of(c.i, c.j), d.face_of(c.j, c.i)]
                .into_iter()
                .flatten()
                .any(|f| self.hyd.pressure(f) > 0.0);
            if w.cracks[k].cause == CrackCause::Mechanical {
                if wet {
                    w.cracks[k].cause = CrackCause::Hydraulic;
                    self.hydraulic_cracks += 1;
                } else if let (Some(h), Some(t)) = (&self.heat, temperature) {
                    if h.cooled(t, c.i, c.j) {
                        w.cracks[k].cause = CrackCause::Cooling;
                    }
                }
            }
        }
        gather(
            w,
            &self.broken,
            self.hyd.params.cutoff_gap(),
            &mut self.pairs,
            &mut self.edges_new,
        );
        // The pairs whose edge status changed: the symmetric difference of the two sorted
        // edge-key lists, with the pairs the crossing rule keeps out (module docs, step 1).
        changed_between(
            &self.edges,
            &self.edges_new,
            &self.pending,
            &mut self.changed,
        );
        std::mem::swap(&mut self.edges, &mut self.edges_new);
        // The external force is written while the input borrows the rest of the world.
        let mut ext = std::mem::take(&mut w.particles.external_force);
        let t1 = Instant::now();
        let mut t = [t1; 3];
        let mut old_force = std::mem::take(&mut self.old_force);
        old_force.clear();
        let result = (|| {
            let input = input_of(w, &self.pairs, self.borehole, self.walls, temperature);
            if !self.changed.is_empty() {
                let change = self.hyd.update_topology(&input, &self.changed)?;
                if let Some(h) = self.heat.as_mut() {
                    h.remap(&self.hyd, &change);
                }
            }
            let crossings = self.hyd.domains().crossing_events();
            if crossings != self.crossings_seen || !self.pending.is_empty() {
                // The crossing rule acted (rare: open pairs within the cut-off crossing an
                // edge): find the wanted pairs it keeps out by a full scan.
                self.hyd
                    .domains()
                    .changed_pairs(&input, &self.hyd.params, &mut self.pending);
                self.crossings_seen = crossings;
            }
            t[0] = Instant::now();
            if let Some(h) = self.heat.as_mut() {
                h.before_advance(&self.hyd);
            }
            self.last = self.hyd.advance(&input, dt)?;
            self.last_dt = dt;
            t[1] = Instant::now();
            old_force.clear();
            old_force.extend_from_slice(&ext);
            for f in ext.iter_mut() {
                *f = Vec2::ZERO;
            }
            self.hyd.add_forces(&input, &mut ext);
            t[2] = Instant::now();
            Ok(())
        })();
        w.particles.external_force = ext;
        // The fluid forces were replaced between two steps: book the trapezoid rule's share.
        if old_force.len() == w.particles.len() {
            w.external_force_replaced(&old_force);
        }
        self.old_force = old_force;
        let pr = &mut self.profile;
        pr.steps += 1;
        pr.gather_s += (t1 - t0).as_secs_f64();
        pr.topology_s += (t[0].max(t1) - t1).as_secs_f64();
        pr.advance_s += (t[1].max(t[0]) - t[0]).as_secs_f64();
        pr.forces_s += (t[2].max(t[1]) - t[1]).as_secs_f64();
        result
    }

    /// Advance the fluid alone (the rock frozen: no re-gathering of pairs), by `dt` s.
    pub fn advance_frozen(
        &mut self,
        w: &MechanicsWorld,
        dt: Real,
        temperature: Option<&[Real]>,
    ) -> Result<(), CouplerError> {
        let input = input_of(w, &self.pairs, self.borehole, self.walls, temperature);
        self.last = self.hyd.advance(&input, dt)?;
        Ok(())
    }

    /// Flows through the four wall reservoirs now, m³/s per metre, into the specimen
    /// positive, in [`Side::ALL`] order (bottom, top, left, right).
    pub fn wall_inflows(&self) -> [Real; 4] {
        let slots = self.hyd.domains().slots() as u32;
        // The hydraulics numbers wall nodes left, right, bottom, top after the slots.
        let side_of = [Side::Left, Side::Right, Side::Bottom, Side::Top];
        let mut q = [0.0; 4];
        for (a, b, flow) in self.hyd.channel_flows() {
            if b >= slots {
                q[side_of[(b - slots) as usize].index()] -= flow;
            } else if a >= slots {
                q[side_of[(a - slots) as usize].index()] += flow;
            }
        }
        q
    }
}

/// The hydraulic input of `w` with the gathered `pairs`.
fn input_of<'a>(
    w: &'a MechanicsWorld,
    pairs: &'a Pairs,
    borehole: Option<Borehole>,
    walls: bool,
    temperature: Option<&'a [Real]>,
) -> HydraulicInput<'a> {
    HydraulicInput {
        pos: &w.particles.pos,
        radius: &w.particles.radius,
        temperature,
        pairs: PairView {
            i: &pairs.i,
            j: &pairs.j,
            kind: &pairs.kind,
            normal_force: &pairs.force,
            gap: &pairs.gap,
            normal_stiffness: &pairs.kn,
        },
        walls: walls.then(|| wall_box(w)),
        borehole,
    }
}

/// Sorted union of the symmetric difference of the sorted key lists `old` and `new` and the
/// sorted pairs `pending`, into `out` (pairs `(i, j)`, i < j, sorted, no duplicates).
fn changed_between(old: &[u64], new: &[u64], pending: &[(u32, u32)], out: &mut Vec<(u32, u32)>) {
    out.clear();
    let (mut a, mut b, mut c) = (0usize, 0usize, 0usize);
    let pair = |k: u64| ((k >> 32) as u32, k as u32);
    let key = |p: (u32, u32)| ((p.0 as u64) << 32) | p.1 as u64;
    loop {
        // The smallest key of the difference still to come.
        let next = loop {
            match (old.get(a), new.get(b)) {
                (Some(&x), Some(&y)) if x == y => {
                    a += 1;
                    b += 1;
                }
                (Some(&x), Some(&y)) => {
                    let k = x.min(y);
                    if x < y {
                        a += 1;
                    } else {
                        b += 1;
                    }
                    break Some(k);
                }
                (Some(&x), None) => {
                    a += 1;
                    break Some(x);
                }
                (None, Some(&y)) => {
                    b += 1;
                    break Some(y);
                }
                (None, None) => break None,
            }
        };
        // Pending pairs before (or equal to) it.
        while c < pending.len() && next.is_none_or(|k| key(pending[c]) <= k) {
            if next != Some(key(pending[c])) {
                out.push(pending[c]);
            }
            c += 1;
        }
        match next {
            Some(k) => out.push(pair(k)),
            None => break,
        }
    }
}

/// Merge the alive bonds and the contact candidates (both sorted by `(i, j)`) into `out`:
/// bonded pairs (with the contact's compressive force added when the pair also touches),
/// touching contacts, and broken bonds not in touch as open pairs with their gap. `edges`
/// gets the keys `i << 32 | j` of the pairs that are edges of the domain graph (closed, or
/// open by less than `cutoff`), sorted.
fn gather(
    w: &MechanicsWorld,
    broken: &[(u32, u32)],
    cutoff: Real,
    out: &mut Pairs,
    edges: &mut Vec<u64>,
) {
    edges.clear();
    let p = &w.particles;
    let e = w.material.youngs_modulus_pa;
    let kn = |i: usize, j: usize| {
        let (ri, rj) = (p.radius[i], p.radius[j]);
        let factor = 0.5 * (p.stiffness_factor[i] + p.stiffness_factor[j]);
        e * 4.0 * ri * rj / (ri + rj) * THICKNESS / (ri + rj) * factor
    };
    let Pairs {
        i: oi,
        j: oj,
        kind: ok,
        force: of,
        gap: og,
        kn: okn,
    } = out;
    for v in [&mut *of, &mut *og, &mut *okn] {
        v.clear();
    }
    oi.clear();
    oj.clear();
    ok.clear();
    let b = &w.bonds;
    let c = &w.contacts;
    let (mut x, mut y) = (0usize, 0usize);
    let bond_key = |k: usize| (b.i[k].min(b.j[k]), b.i[k].max(b.j[k]));
    let contact_key = |k: usize| (c.i[k].min(c.j[k]), c.i[k].max(c.j[k]));
    loop {
        while x < b.len() && !b.state[x].alive {
            x += 1;
        }
        let kb = (x < b.len()).then(|| bond_key(x));
        let kc = (y < c.len()).then(|| contact_key(y));
        let (key, bond, contact) = match (kb, kc) {
            (None, None) => break,
            (Some(u), None) => (u, Some(x), None),
            (None, Some(v)) => (v, None, Some(y)),
            (Some(u), Some(v)) if u < v => (u, Some(x), None),
            (Some(u), Some(v)) if v < u => (v, None, Some(y)),
            (Some(u), Some(_)) => (u, Some(x), Some(y)),
        };
        if bond.is_some() {
            x += 1;
        }
        if contact.is_some() {
            y += 1;
        }
        let (i, j) = (key.0 as usize, key.1 as usize);
        let touch = contact.map(|k| {
            let s = &c.state[k];
            (
                touching(s, p.pos[i], p.pos[j], p.radius[i], p.radius[j]),
                s.fn_.max(0.0),
            )
        });
        let (kind, force, gap) = match (bond, touch) {
            (Some(k), t) => {
                let contact_force = t.filter(|t| t.0).map_or(0.0, |t| t.1);
                (
                    PairKind::Bonded,
                    (-b.state[k].fn_).max(0.0) + contact_force,
                    0.0,
                )
            }
            (None, Some((true, f))) => (PairKind::Contact, f, 0.0),
            (None, Some((false, _))) => {
                if broken.binary_search(&key).is_err() {
                    continue;
                }
                let d = (p.pos[j] - p.pos[i]).length() - p.radius[i] - p.radius[j];
                (PairKind::Open, 0.0, d.max(0.0))
            }
            (None, None) => unreachable!("a key comes from a bond or a contact"),
        };
        if kind != PairKind::Open || gap < cutoff {
            edges.push(((key.0 as u64) << 32) | key.1 as u64);
        }
        oi.push(key.0);
        oj.push(key.1);
        ok.push(kind);
        of.push(force);
        og.push(gap);
        okn.push(kn(i, j));
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::specimen::world_from_packing;
    use hotfrac_mechanics::{
        IntegrationParameters, MaterialParameters, MechanicsPipeline, WallControl,
    };

    /// The pairs passed to `update_topology` (edge-status changes plus the pairs kept out by
    /// the crossing rule) leave the graph exactly as the full scan of `sync_topology` would:
    /// after every step, a scan finds no pair whose edge status differs from the graph's. The
    /// borehole is fed fast into weak rock so that bonds break and contacts are made and lost.
    #[test]
    fn tracked_changes_match_a_full_scan() {
        let mut p = hotfrac_packing::hex_lattice(0.02, 0.02, 5e-4, 1e-6);
        let centre = Vec2::new(0.01, 0.01);
        p.cut_disc(centre, 2e-3);
        let material = MaterialParameters {
            bond_tensile_strength_pa: 2e5,
            bond_shear_strength_pa: 2e6,
            ..MaterialParameters::default()
        };
        let mut w = world_from_packing(
            &p,
            &material,
            &IntegrationParameters::default(),
            [WallControl::Servo(1e5); 4],
        )
        .unwrap();
        let mut pipe = MechanicsPipeline::new(&w);
        pipe.update_time_step(&mut w);
        let params = HydraulicParameters {
            viscosity_pa_s: 1e-4,
            ..HydraulicParameters::default()
        };
        let borehole = Borehole {
            centre,
            radius: 2e-3,
        };
        let mut f = FluidRun::new(
            &w,
            params,
            WallConditions::default(),
            BoreholeDrive::Rate(1e-2),
            Some(borehole),
            true,
            None,
        )
        .unwrap();
        let mut scan = Vec::new();
        let mut updates = 0;
        for _ in 0..600 {
            pipe.step(&mut w).unwrap();
            let dt = w.dt;
            f.step(&mut w, dt, None).unwrap();
            updates += usize::from(!f.changed.is_empty());
            let input = input_of(&w, &f.pairs, f.borehole, f.walls, None);
            f.hyd
                .domains()
                .changed_pairs(&input, &f.hyd.params, &mut scan);
            assert!(
                scan.is_empty(),
                "step {}: untracked changes {scan:?}",
                w.step
            );
        }
        assert!(!w.cracks.is_empty(), "the test must break bonds");
        assert!(updates > 0, "the test must change the topology");
    }
}
