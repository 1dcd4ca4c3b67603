//! Fluid state, channels, the two integrators, boundaries and forces (MODEL §5, Eq. 16–22).
//!
//! ## State and pressure
//! Each domain keeps its fluid volume V_f (the conserved state), its pore capacity V_cap and its
//! apparent volume V_r = polygon area × t (t = 1 m). V_cap starts at V_p = φ_T V_r with
//! φ_T = (1 − γ_T3 (T − 25)) φ0 (Eq. 21–22; T the mean of the domain's particles; the borehole
//! has φ = 1) and changes by every dV_r (Eq. 18 integrated). The pressure is a function of
//! state: P = 0 while V_f < V_cap, else P = K_f (V_f − V_cap)/V_r.
//!
//! A domain squeezed by more than its pore volume (V_r fell by more than φ_T V_r: V_cap < 0)
//! has its pores shut: it holds fluid in max(V_cap, 0), so P = K_f (V_f − max(V_cap, 0))/V_r.
//! Without that floor a *dry* shut domain (V_f = 0 > V_cap) had a pressure K_f |V_cap|/V_r
//! without any fluid, and the step drove out fluid it did not hold: V_f fell to −1e-9 m³/m
//! in the Q 0.01 injections (MODEL §5: V_f ≥ 0). V_cap itself keeps following every dV_r, so
//! a domain that opens again has its pores back when its volume is back.
//!
//! ## Channels (Eq. 16–17)
//! Every edge between two domains is a channel with Q = C ΔP, C = w³/(12 μ L_c), L_c the
//! distance between the two domain centroids capped at r_i + r_j, and w by Eq. 17
//! ([`HydraulicParameters::aperture`]). An edge of the outer ring near a permeable wall is a
//! channel to that wall's reservoir (L_c the centroid's distance to the wall, same cap).
//!
//! ## The rim (impermeable walls close the outer face)
//! When the walls are given and every side is impermeable (MODEL §5: the default), the region
//! between the specimen's outer ring of particles and the walls is a fluid face like a domain:
//! the **rim**, the outer face of the largest component, with V_r = the wall box less the area
//! inside the ring, the rock's φ_T and channels through the ring's pairs. Without it, a crack
//! that reaches the outer ring merged its domains (and the borehole) into the unbounded outer
//! face and their fluid was booked as spilled: the borehole pressure fell to 0 and injection
//! stopped although no fluid can pass an impermeable wall. With it, fluid that reaches the walls
//! stays in the specimen; a borehole that opened to the outer face is the rim (it is still fed).
//! Eq. 19 acts on the ring's outer arcs (pushing the ring inwards); the walls' share of the rim
//! pressure is [`Hydraulics::rim_pressure`] (the coupler lets the servo walls feel it).
//! Fragments' outer faces inside the rim are not subtracted from its V_r.
//!
//! ## Integrators
//! Both are network steps of the shared solver (`hotfrac-network`) on the nodes = domain slots
//! + 4 wall reservoirs, capacity c = V_r/K_f:
//! - **explicit** (the paper's update): V_f += h (Σ Q + s) with P from the state, in equal
//!   sub-steps h ≤ safety × 2/λ̂ (Gershgorin bound of c⁻¹L, = min V_r/(K_f ΣC) for uniform
//!   domains), counting every free domain as saturated so the bound holds when one fills;
//!   [`Hydraulics::substep_explicit`] refuses h above the bound;
//! - **backward Euler** over the saturated domains:
//!   (c/dt)(P^{n+1} − P̃^n) = Σ C (P_j − P_i)^{n+1} + s with P̃^n = K_f (V_f − V_cap)/V_r, unsaturated domains as P = 0 nodes; an active-set
//!   loop adds a domain that the step would fill and drops one the step would drain below its
//!   capacity, re-solving (sparse Cholesky, symbolic part kept while the channels are unchanged).
//!
//! In both, V_f changes only by the channel flows dt · C ΔP (antisymmetric per channel) and
//! the sources, so fluid is conserved to round-off whatever the solver's error: the
//! [`FluidAccount`] books injected − stored − drained − spilled.

use crate::domains::{DomainSet, TopologyChange};
use crate::{
    BoreholeDrive, HydraulicError, HydraulicInput, HydraulicParameters, Integrator, WallConditions,
};
use hotfrac_core::{Real, Vec2, THICKNESS};
use hotfrac_network::{
    link_flux, stability_bound, stable_step, BackwardEuler, CgSolver, CholeskySolver, Incidence,
    LinkView,
};

/// The fluid balance, m³ per metre of thickness.
#[derive(Clone, Copy, Debug, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct FluidAccount {
    /// Fluid stored when the account started.
    pub initial: Real,
    /// Fluid injected through the borehole (rate or held pressure).
    pub injected: Real,
    /// Fluid that left through drained or fixed-pressure walls (negative if it came in).
    pub drained: Real,
    /// Fluid of domains that opened to the outside of the specimen (a boundary edge lost).
    pub spilled: Real,
    /// Fluid stored now, Σ V_f.
    pub stored: Real,
    /// Steps booked.
    pub steps: u64,
}

impl FluidAccount {
    /// Absolute imbalance stored − initial − injected + drained + spilled, m³/m.
    pub fn balance(&self) -> Real {
        self.stored - self.initial - self.injected + self.drained + self.spilled
    }

    /// Relative imbalance |balance| / max(initial, |injected|, stored, |drained|, tiny).
    pub fn balance_error(&self) -> Real {
        let scale = self
            .initial
            .abs()
            .max(self.injected.abs())
            .max(self.stored.abs())
            .max(self.drained.abs())
            .max(Real::MIN_POSITIVE);
        self.balance().abs() / scale
    }
}

/// What one [`Hydraulics::advance`] did.
#[derive(Clone, Copy, Debug, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct FluidStepReport {
    /// Sub-steps (explicit) or backward-Euler steps taken.
    pub steps: u64,
    /// Length of each, s.
    pub dt: Real,
    /// The explicit stable step at the start, s (∞ when nothing limits it).
    pub stable: Real,
    /// Backward Euler: active-set rounds (solves) summed over the steps.
    pub solves: u64,
    /// Number of saturated domains after the step.
    pub saturated: usize,
}

/// The hydraulic state and its scratch: domains, per-domain fluid, channels, the solvers and
/// the account. Built from a [`HydraulicInput`]; stepped with the same kind of input.
///
/// # Example
/// ```
/// use hotfrac_hydraulics::*;
/// use hotfrac_core::Vec2;
/// // Three touching discs: one triangular domain.
/// let r = 1e-3;
/// let pos = [Vec2::new(0.0, 0.0), Vec2::new(2.0 * r, 0.0), Vec2::new(r, 3f64.sqrt() * r)];
/// let radius = [r; 3];
/// let (i, j) = ([0u32, 0, 1], [1u32, 2, 2]);
/// let kind = [PairKind::Bonded; 3];
/// let zero = [0.0; 3];
/// let kn = [1e9; 3];
/// let input = HydraulicInput {
///     pos: &pos, radius: &radius, temperature: None,
///     pairs: PairView { i: &i, j: &j, kind: &kind, normal_force: &zero, gap: &zero, normal_stiffness: &kn },
///     walls: None, borehole: None,
/// };
/// let params = HydraulicParameters { initial_fill: 1.0, ..Default::default() };
/// let mut hyd = Hydraulics::new(params, WallConditions::default(), BoreholeDrive::Closed, &input).unwrap();
/// hyd.domains().assert_well_formed(&pos);
/// assert_eq!(hyd.domains().domain_count(), 1);
/// hyd.advance(&input, 1e-3).unwrap();
/// assert!(hyd.account().balance_error() < 1e-12);
/// ```
#[derive(Debug, serde::Serialize, serde::Deserialize)]
pub struct Hydraulics {
    /// Fluid parameters.
    pub params: HydraulicParameters,
    /// Fluid conditions of the walls.
    pub walls: WallConditions,
    /// How the borehole is driven.
    pub drive: BoreholeDrive,
    domains: DomainSet,
    v_f: Vec<Real>,
    v_cap: Vec<Real>,
    v_r: Vec<Real>,
    porosity: Vec<Real>,
    pressure: Vec<Real>,
    borehole: Option<u32>,
    /// Whether the walls close the outer face (walls given, every side impermeable).
    rim_on: bool,
    /// The rim: the outer face of the largest component, closed by the walls (module docs).
    rim: Option<u32>,
    // Channels: node ends, particle ends.
    ch_a: Vec<u32>,
    ch_b: Vec<u32>,
    ch_p: Vec<u32>,
    ch_q: Vec<u32>,
    ch_pair: Vec<u32>,
    pair_row: Vec<u32>,
    ch_w: Vec<Real>,
    ch_c: Vec<Real>,
    /// Volume each channel moved from its first to its second node during the last advance.
    ch_moved: Vec<Real>,
    channels_revision: u64,
    /// The CSR of the channels (rebuilt from them after a checkpoint is restored).
    #[serde(skip)]
    incidence: Incidence,
    /// Set when the state comes from a checkpoint: the next channel build rebuilds the CSR
    /// from the channels as they were kept (the channel list itself depends on the geometry
    /// at the topology change that made it, so it is state, not a cache).
    #[serde(skip, default = "restored")]
    restored: bool,
    /// Solver workspaces (no state between solves; the symbolic factorisation is redone).
    #[serde(skip)]
    cholesky: CholeskySolver,
    #[serde(skip)]
    cg: CgSolver,
    cg_solves: u64,
    // Scratch, one per node.
    cap: Vec<Real>,
    x: Vec<Real>,
    x_old: Vec<Real>,
    source: Vec<Real>,
    sat: Vec<bool>,
    fixed: Vec<bool>,
    fixed_now: Vec<bool>,
    flux: Vec<Real>,
    maxima: Vec<Real>,
    account: FluidAccount,
    time: Real,
    changed: Vec<(u32, u32)>,
}

/// The value of [`Hydraulics::restored`] in a deserialized state.
fn restored() -> bool {
    true
}

impl Hydraulics {
    /// Detect the domains of `input`, fill them (rock domains to `params.initial_fill` of
    /// V_cap, the borehole full at P = 0) and start the account.
    pub fn new(
        params: HydraulicParameters,
        walls: WallConditions,
        drive: BoreholeDrive,
        input: &HydraulicInput<'_>,
    ) -> Result<Self, HydraulicError> {
        params.validate()?;
        let domains = DomainSet::detect(input, &params)?;
        let mut h = Self {
            params,
            walls,
            drive,
            domains,
            v_f: Vec::new(),
            v_cap: Vec::new(),
            v_r: Vec::new(),
            porosity: Vec::new(),
            pressure: Vec::new(),
            borehole: None,
            rim_on: input.walls.is_some() && walls.sides().iter().all(|c| c.pressure().is_none()),
            rim: None,
            ch_a: Vec::new(),
            ch_b: Vec::new(),
            ch_p: Vec::new(),
            ch_q: Vec::new(),
            ch_pair: Vec::new(),
            pair_row: Vec::new(),
            ch_w: Vec::new(),
            ch_c: Vec::new(),
            ch_moved: Vec::new(),
            channels_revision: u64::MAX,
            incidence: Incidence::default(),
            restored: false,
            cholesky: CholeskySolver::default(),
            cg: CgSolver::default(),
            cg_solves: 0,
            cap: Vec::new(),
            x: Vec::new(),
            x_old: Vec::new(),
            source: Vec::new(),
            sat: Vec::new(),
            fixed: Vec::new(),
            fixed_now: Vec::new(),
            flux: Vec::new(),
            maxima: Vec::new(),
            account: FluidAccount::default(),
            time: 0.0,
            changed: Vec::new(),
        };
        h.rim = h.find_rim();
        h.borehole = h.locate_borehole(input);
        if h.borehole.is_none() && drive != BoreholeDrive::Closed {
            return Err(HydraulicError::Inconsistent {
                what: format!(
                    "borehole drive {drive:?} but no domain contains the borehole centre {:?}",
                    input.borehole.map(|b| b.centre)
                ),
            });
        }
        let slots = h.domains.slots();
        h.resize(slots);
        for f in 0..slots as u32 {
            if h.holds(f) {
                let vr = h.face_volume(input, f);
                let phi = h.face_porosity(input, f);
                let fu = f as usize;
                h.v_r[fu] = vr;
                h.porosity[fu] = phi;
                h.v_cap[fu] = phi * vr;
                h.v_f[fu] = if Some(f) == h.borehole {
                    h.v_cap[fu]
                } else {
                    params.initial_fill * h.v_cap[fu]
                };
            }
        }
        h.refresh_pressure();
        h.account.initial = h.stored();
        h.account.stored = h.account.initial;
        Ok(h)
    }

    /// Whether slot f holds fluid: a live domain, or the rim.
    fn holds(&self, f: u32) -> bool {
        self.domains.is_domain(f) || Some(f) == self.rim
    }

    /// The rim when the walls close the outer face: the live outer face of the largest
    /// component (the most negative signed area; ties: the lower slot).
    fn find_rim(&self) -> Option<u32> {
        if !self.rim_on {
            return None;
        }
        let mut best: Option<(Real, u32)> = None;
        for f in 0..self.domains.slots() as u32 {
            if self.domains.is_alive(f) && !self.domains.is_domain(f) {
                let a = self.domains.area(f);
                if best.is_none_or(|(b, _)| a < b) {
                    best = Some((a, f));
                }
            }
        }
        best.map(|(_, f)| f)
    }

    /// The face holding the borehole centre: the smallest domain around it, else (the borehole
    /// opened to the outer face) the rim.
    fn locate_borehole(&self, input: &HydraulicInput<'_>) -> Option<u32> {
        let b = input.borehole?;
        self.domains.locate(input.pos, b.centre).or(self.rim)
    }

    /// V_r of a fluid face, m³/m: the polygon area × t for a domain; for the rim the wall box
    /// less the area inside the outer ring (the outer face's signed area is negative).
    fn face_volume(&self, input: &HydraulicInput<'_>, f: u32) -> Real {
        let a = self.domains.area(f);
        match (Some(f) == self.rim, input.walls) {
            (true, Some(b)) => self.floor((b.xmax - b.xmin) * (b.ymax - b.ymin) + a),
            _ => self.floor(a),
        }
    }

    /// Pressure of the rim (the fluid between the outer ring and the walls), Pa; 0 without one.
    pub fn rim_pressure(&self) -> Real {
        self.rim.map_or(0.0, |f| self.pressure[f as usize])
    }

    /// Slot of the rim, if the walls close the outer face.
    pub fn rim(&self) -> Option<u32> {
        self.rim
    }

    fn floor(&self, area: Real) -> Real {
        (area * THICKNESS).max(self.params.min_domain_area_m2 * THICKNESS)
    }

    fn face_porosity(&self, input: &HydraulicInput<'_>, f: u32) -> Real {
        if Some(f) == self.borehole {
            return 1.0;
        }
        let t = match input.temperature {
            Some(t) => {
                let c = self.domains.cycle(f);
                c.iter().map(|&v| t[v as usize]).sum::<Real>() / c.len() as Real
            }
            None => 25.0,
        };
        self.params.porosity_at(t)
    }

    fn resize(&mut self, slots: usize) {
        for v in [
            &mut self.v_f,
            &mut self.v_cap,
            &mut self.v_r,
            &mut self.porosity,
            &mut self.pressure,
        ] {
            v.resize(slots, 0.0);
        }
    }

    /// The domain structure.
    pub fn domains(&self) -> &DomainSet {
        &self.domains
    }

    /// The fluid account.
    pub fn account(&self) -> &FluidAccount {
        &self.account
    }

    /// Fluid clock, s.
    pub fn time(&self) -> Real {
        self.time
    }

    /// Slot of the borehole domain, if any.
    pub fn borehole(&self) -> Option<u32> {
        self.borehole
    }

    /// Borehole pressure, Pa (0 without a borehole).
    pub fn borehole_pressure(&self) -> Real {
        self.borehole.map_or(0.0, |b| self.pressure[b as usize])
    }

    /// Pressure of domain slot f, Pa (0 for a non-domain slot).
    pub fn pressure(&self, f: u32) -> Real {
        self.pressure[f as usize]
    }

    /// Fluid volume V_f of slot f, m³/m.
    pub fn fluid_volume(&self, f: u32) -> Real {
        self.v_f[f as usize]
    }

    /// Pore capacity V_cap of slot f, m³/m.
    pub fn capacity(&self, f: u32) -> Real {
        self.pore(f as usize)
    }

    /// The pore volume that holds fluid in slot f: V_cap, or 0 where the domain's volume
    /// fell by more than its pores (V_cap < 0: the pores are shut, module docs), m³/m.
    #[inline]
    fn pore(&self, f: usize) -> Real {
        self.v_cap[f].max(0.0)
    }

    /// Apparent volume V_r of slot f as last used, m³/m.
    pub fn apparent_volume(&self, f: u32) -> Real {
        self.v_r[f as usize]
    }

    /// Set the fluid volume of domain slot f (m³/m), e.g. to prepare a test; the account is
    /// restarted from the new stored volume.
    pub fn set_fluid_volume(&mut self, f: u32, v: Real) {
        self.v_f[f as usize] = v;
        self.refresh_pressure();
        self.account = FluidAccount {
            initial: self.stored(),
            stored: self.stored(),
            ..FluidAccount::default()
        };
    }

    /// Backward-Euler solves so far by CG (few saturated domains) and by Cholesky.
    pub fn solver_counts(&self) -> (u64, u64) {
        (self.cg_solves, self.cholesky.factorisations())
    }

    /// Number of channels (domain–domain and domain–wall) at the last step.
    pub fn channel_count(&self) -> usize {
        self.ch_a.len()
    }

    fn stored(&self) -> Real {
        let mut s = 0.0;
        for f in 0..self.domains.slots() as u32 {
            if self.holds(f) {
                s += self.v_f[f as usize];
            }
        }
        s
    }

    fn refresh_pressure(&mut self) {
        let kf = self.params.bulk_modulus_pa;
        for f in 0..self.domains.slots() {
            self.pressure[f] = if self.holds(f as u32) {
                let excess = self.v_f[f] - self.pore(f);
                if excess > 0.0 {
                    kf * excess / self.v_r[f]
                } else {
                    0.0
                }
            } else {
                0.0
            };
        }
        if let (Some(b), BoreholeDrive::Pressure(p)) = (self.borehole, self.drive) {
            self.pressure[b as usize] = p;
        }
    }

    /// Find the pairs whose edge status changed since the last update and re-derive the domains
    /// there ([`DomainSet::changed_pairs`] + [`update_topology`](Self::update_topology)).
    pub fn sync_topology(
        &mut self,
        input: &HydraulicInput<'_>,
    ) -> Result<TopologyChange, HydraulicError> {
        let mut changed = std::mem::take(&mut self.changed);
        self.domains
            .changed_pairs(input, &self.params, &mut changed);
        let r = self.update_topology(input, &changed);
        self.changed = changed;
        r
    }

    /// Re-derive the domains where the pairs `changed` (broken bonds, contacts made or lost,
    /// gaps crossing the cut-off) changed, and carry the fluid over: in each group of old and
    /// new faces, V_f and V_cap (plus the group's dV_r since the last step) are pooled; the new
    /// domains get V_cap in proportion to φ V_r and V_f so that their pressures match (merges
    /// add, splits share). Fluid of a group left with no domain is booked as spilled.
    pub fn update_topology(
        &mut self,
        input: &HydraulicInput<'_>,
        changed: &[(u32, u32)],
    ) -> Result<TopologyChange, HydraulicError> {
        let change = self.domains.update(input, &self.params, changed)?;
        if change.groups == 0 {
            return Ok(change);
        }
        let g = change.groups as usize;
        let (mut vf, mut vcap, mut vr_old) = (vec![0.0; g], vec![0.0; g], vec![0.0; g]);
        let mut had_borehole = false;
        for (k, &f) in change.old.iter().enumerate() {
            let (fu, gk) = (f as usize, change.old_group[k] as usize);
            if fu < self.v_f.len() {
                vf[gk] += self.v_f[fu];
                vcap[gk] += self.v_cap[fu];
                vr_old[gk] += self.v_r[fu];
                had_borehole |= Some(f) == self.borehole;
            }
        }
        self.resize(self.domains.slots());
        self.rim = self.find_rim();
        if had_borehole || change.full {
            self.borehole = self.locate_borehole(input);
        }
        let (mut wsum, mut vr_new) = (vec![0.0; g], vec![0.0; g]);
        for (k, &f) in change.new.iter().enumerate() {
            let fu = f as usize;
            let gk = change.new_group[k] as usize;
            if self.holds(f) {
                let vr = self.face_volume(input, f);
                let phi = self.face_porosity(input, f);
                self.v_r[fu] = vr;
                self.porosity[fu] = phi;
                wsum[gk] += phi * vr;
                vr_new[gk] += vr;
            } else {
                self.v_r[fu] = 0.0;
                self.porosity[fu] = 0.0;
            }
        }
        let kf = self.params.bulk_modulus_pa;
        for (k, &f) in change.new.iter().enumerate() {
            let fu = f as usize;
            let gk = change.new_group[k] as usize;
            if !self.holds(f) {
                self.v_f[fu] = 0.0;
                self.v_cap[fu] = 0.0;
                continue;
            }
            // The group's capacity follows its volume change since the last step (Eq. 18).
            // Its pores hold max(V_cap, 0) (module docs): a group squeezed shut is saturated
            // by any fluid and dry with none, so no part of it gets a negative V_f.
            let cap_total = vcap[gk] + (vr_new[gk] - vr_old[gk]);
            let share = self.porosity[fu] * self.v_r[fu] / wsum[gk];
            let cap = cap_total * share;
            self.v_cap[fu] = cap;
            self.v_f[fu] = if vf[gk] >= cap_total.max(0.0) {
                // Saturated: one pressure for the group.
                let p = kf * (vf[gk] - cap_total.max(0.0)) / vr_new[gk];
                cap.max(0.0) + p * self.v_r[fu] / kf
            } else {
                vf[gk] * share
            };
        }
        for gk in 0..g {
            if wsum[gk] == 0.0 && vf[gk] != 0.0 {
                self.account.spilled += vf[gk];
            }
        }
        for f in 0..self.domains.slots() as u32 {
            if !self.domains.is_alive(f) {
                let fu = f as usize;
                self.v_f[fu] = 0.0;
                self.v_cap[fu] = 0.0;
                self.v_r[fu] = 0.0;
            }
        }
        self.refresh_pressure();
        self.account.stored = self.stored();
        Ok(change)
    }

    /// Rebuild the channel list if the topology changed.
    fn build_channels(&mut self, input: &HydraulicInput<'_>) -> Result<(), HydraulicError> {
        if std::mem::take(&mut self.restored) && self.channels_revision == self.domains.revision() {
            self.incidence
                .build(&self.ch_a, &self.ch_b, self.domains.slots() + 4)?;
        }
        if self.channels_revision == self.domains.revision()
            && self.incidence.nodes() == self.domains.slots() + 4
        {
            return Ok(());
        }
        let sides = self.walls.sides();
        let walls = input.walls;
        let slots = self.domains.slots() as u32;
        let (ch_a, ch_b, ch_p, ch_q) = (
            &mut self.ch_a,
            &mut self.ch_b,
            &mut self.ch_p,
            &mut self.ch_q,
        );
        ch_a.clear();
        ch_b.clear();
        ch_p.clear();
        ch_q.clear();
        let d = &self.domains;
        let rim = self.rim;
        d.for_each_edge(|a, b, fa, fb| {
            let (da, db) = (
                d.is_domain(fa) || Some(fa) == rim,
                d.is_domain(fb) || Some(fb) == rim,
            );
            if da && db && fa != fb {
                ch_a.push(fa.min(fb));
                ch_b.push(fa.max(fb));
                ch_p.push(a);
                ch_q.push(b);
            } else if da != db {
                if let Some(wb) = walls {
                    let f = if da { fa } else { fb };
                    let m = 0.5 * (input.pos[a as usize] + input.pos[b as usize]);
                    let reach = input.radius[a as usize] + input.radius[b as usize];
                    let dist = [m.x - wb.xmin, wb.xmax - m.x, m.y - wb.ymin, wb.ymax - m.y];
                    let (side, dmin) =
                        dist.iter()
                            .enumerate()
                            .fold(
                                (0, Real::INFINITY),
                                |acc, (s, &v)| if v < acc.1 { (s, v) } else { acc },
                            );
                    if dmin <= reach && sides[side].pressure().is_some() {
                        ch_a.push(f);
                        ch_b.push(slots + side as u32);
                        ch_p.push(a);
                        ch_q.push(b);
                    }
                }
            }
        });
        self.ch_pair.clear();
        self.ch_pair.resize(self.ch_a.len(), u32::MAX);
        self.ch_w.resize(self.ch_a.len(), 0.0);
        self.ch_c.resize(self.ch_a.len(), 0.0);
        self.incidence
            .build(&self.ch_a, &self.ch_b, slots as usize + 4)?;
        self.channels_revision = self.domains.revision();
        Ok(())
    }

    /// Apertures (Eq. 17) and conductances (Eq. 16) of every channel from the current pairs.
    fn conductances(&mut self, input: &HydraulicInput<'_>) {
        let slots = self.domains.slots() as u32;
        let pr = &input.pairs;
        let mut rows_built = false;
        for k in 0..self.ch_a.len() {
            let (p, q) = (self.ch_p[k], self.ch_q[k]);
            // NOTE PERF: the pair index of each channel is cached and checked in O(1); the
            // binary search over the pairs (a cache miss per probe) cost ≈ 5 ms per step at 10k
            // discs and runs only when the pair list was renumbered.
            let cached = self.ch_pair[k] as usize;
            let found = if cached < pr.len() && pr.i[cached] == p.min(q) && pr.j[cached] == p.max(q)
            {
                Some(cached)
            } else {
                // NOTE PERF: after the channels were rebuilt (every topology change) every
                // cache entry misses; the pairs of each first particle are found through a row
                // index built once per call (O(pairs)) instead of a binary search per channel
                // (measured ≈ 2 ms per such step at 10k discs).
                if !rows_built {
                    pair_rows(pr.i, input.pos.len(), &mut self.pair_row);
                    rows_built = true;
                }
                let (a, b) = (p.min(q), p.max(q));
                let (lo, hi) = (
                    self.pair_row[a as usize] as usize,
                    self.pair_row[a as usize + 1] as usize,
                );
                let f = (lo..hi.min(pr.len())).find(|&t| pr.i[t] == a && pr.j[t] == b);
                self.ch_pair[k] = f.map_or(u32::MAX, |t| t as u32);
                f
            };
            let w = match found {
                Some(t) => {
                    let closed = !matches!(pr.kind[t], crate::PairKind::Open);
                    self.params.aperture(
                        closed,
                        pr.normal_force[t],
                        pr.gap[t],
                        pr.normal_stiffness[t],
                    )
                }
                None => self.params.initial_aperture_m,
            };
            let cap_len = input.radius[p as usize] + input.radius[q as usize];
            let ca = self.domains.centroid(self.ch_a[k]);
            let b = self.ch_b[k];
            let dist = if b >= slots {
                let wb = input.walls.expect("wall channels only with walls");
                match b - slots {
                    0 => ca.x - wb.xmin,
                    1 => wb.xmax - ca.x,
                    2 => ca.y - wb.ymin,
                    _ => wb.ymax - ca.y,
                }
                .abs()
            } else {
                ca.distance(self.domains.centroid(b))
            };
            let len = if dist > 0.0 {
                dist.min(cap_len)
            } else {
                cap_len
            };
            self.ch_w[k] = w;
            self.ch_c[k] = self.params.conductance(w, len) * THICKNESS;
        }
    }

    /// Geometry of the step: V_r from the current positions, V_cap += dV_r (Eq. 18).
    fn update_volumes(&mut self, input: &HydraulicInput<'_>) {
        self.domains.update_geometry(input.pos);
        for f in 0..self.domains.slots() as u32 {
            if self.holds(f) {
                let fu = f as usize;
                let vr = self.face_volume(input, f);
                self.v_cap[fu] += vr - self.v_r[fu];
                self.v_r[fu] = vr;
            }
        }
    }

    /// Per node: capacity V_r/K_f and whether fixed (non-domain slot, wall, held borehole).
    fn nodes(&mut self) {
        let slots = self.domains.slots();
        let n = slots + 4;
        self.cap.clear();
        self.cap.resize(n, 0.0);
        self.sat.clear();
        self.sat.resize(n, false);
        self.source.clear();
        self.source.resize(n, 0.0);
        let kf = self.params.bulk_modulus_pa;
        for f in 0..slots {
            self.cap[f] = self.v_r[f] / kf;
        }
        if let (Some(b), BoreholeDrive::Rate(q)) = (self.borehole, self.drive) {
            self.source[b as usize] = q;
        }
        let mut fixed = std::mem::take(&mut self.fixed);
        fixed.clear();
        fixed.extend((0..n).map(|p| self.is_fixed_node(p)));
        self.fixed = fixed;
    }

    fn is_fixed_node(&self, p: usize) -> bool {
        let slots = self.domains.slots();
        p >= slots
            || !self.holds(p as u32)
            || (matches!(self.drive, BoreholeDrive::Pressure(_)) && Some(p as u32) == self.borehole)
    }

    /// Node values: domain pressures, wall reservoir pressures.
    fn node_pressures(&mut self) {
        let slots = self.domains.slots();
        self.x.clear();
        self.x.extend_from_slice(&self.pressure[..slots]);
        for s in self.walls.sides() {
            self.x.push(s.pressure().unwrap_or(0.0));
        }
    }

    /// The stable explicit step for the current state and channels, s.
    pub fn stable_step(&mut self, input: &HydraulicInput<'_>) -> Result<Real, HydraulicError> {
        self.prepare(input)?;
        Ok(self.bound())
    }

    fn bound(&mut self) -> Real {
        let fixed = &self.fixed;
        let links = LinkView {
            i: &self.ch_a,
            j: &self.ch_b,
            weight: &self.ch_c,
        };
        let b = stability_bound(
            &self.incidence,
            links,
            &self.cap,
            |p| fixed[p],
            &mut self.maxima,
        );
        stable_step(b)
    }

    fn prepare(&mut self, input: &HydraulicInput<'_>) -> Result<(), HydraulicError> {
        let pr = &input.pairs;
        let m = pr.i.len();
        if input.radius.len() != input.pos.len()
            || [
                pr.j.len(),
                pr.kind.len(),
                pr.normal_force.len(),
                pr.gap.len(),
                pr.normal_stiffness.len(),
            ]
            .iter()
            .any(|&l| l != m)
        {
            return Err(HydraulicError::Inconsistent {
                what: "slice lengths differ (HydraulicInput::validate says which)".into(),
            });
        }
        if input.pos.len() != self.domains.vertex_count() {
            return Err(HydraulicError::Inconsistent {
                what: format!(
                    "{} particles for domains over {}",
                    input.pos.len(),
                    self.domains.vertex_count()
                ),
            });
        }
        self.update_volumes(input);
        self.build_channels(input)?;
        self.conductances(input);
        self.nodes();
        self.refresh_pressure();
        Ok(())
    }

    /// Advance the fluid by `dt` (s) with the configured integrator on the current geometry and
    /// pairs (call [`sync_topology`](Self::sync_topology) or
    /// [`update_topology`](Self::update_topology) first if the pairs changed).
    ///
    /// Explicit: equal sub-steps ≤ safety × the stable step; refuses with
    /// [`HydraulicError::TooManySubsteps`] when more than `max_substeps` would be needed (the
    /// state is then untouched). Implicit: one backward-Euler step of `dt`.
    pub fn advance(
        &mut self,
        input: &HydraulicInput<'_>,
        dt: Real,
    ) -> Result<FluidStepReport, HydraulicError> {
        if !(dt > 0.0 && dt.is_finite()) {
            return Err(HydraulicError::BadParameter {
                field: "dt",
                value: dt,
                allowed: "a finite step > 0 s",
            });
        }
        self.prepare(input)?;
        self.reset_moved();
        let stable = self.bound();
        let mut report = FluidStepReport {
            stable,
            ..FluidStepReport::default()
        };
        match self.params.integrator {
            Integrator::Explicit => {
                let h = self.params.safety_factor * stable;
                let needed = if h.is_finite() {
                    (dt / h).ceil().max(1.0) as u64
                } else {
                    1
                };
                if needed > self.params.max_substeps {
                    return Err(HydraulicError::TooManySubsteps {
                        duration: dt,
                        needed,
                        max: self.params.max_substeps,
                        stable,
                    });
                }
                let mut steps = needed;
                while dt / steps as Real > h {
                    steps += 1;
                }
                let sub = dt / steps as Real;
                for _ in 0..steps {
                    self.explicit_kernel(sub);
                }
                report.steps = steps;
                report.dt = sub;
            }
            Integrator::Implicit => {
                report.solves = self.implicit_kernel(dt)?;
                report.steps = 1;
                report.dt = dt;
            }
        }
        self.time += dt;
        self.account.steps += 1;
        self.account.stored = self.stored();
        report.saturated = (0..self.domains.slots() as u32)
            .filter(|&f| self.holds(f) && self.v_f[f as usize] >= self.pore(f as usize))
            .count();
        self.check_finite()?;
        Ok(report)
    }

    /// One explicit step of `h` (s); refuses h above the stable step
    /// ([`HydraulicError::StepAboveStable`], state untouched).
    pub fn substep_explicit(
        &mut self,
        input: &HydraulicInput<'_>,
        h: Real,
    ) -> Result<(), HydraulicError> {
        self.prepare(input)?;
        let stable = self.bound();
        if !(h > 0.0 && h <= stable) {
            return Err(HydraulicError::StepAboveStable { dt: h, stable });
        }
        self.reset_moved();
        self.explicit_kernel(h);
        self.time += h;
        self.account.steps += 1;
        self.account.stored = self.stored();
        self.check_finite()
    }

    /// Book the flows of the node values in `self.x` over `h`: V_f of free domains, the walls'
    /// drained volume and the injected volume. Returns nothing; pressures are refreshed.
    fn apply_flows(&mut self, h: Real) {
        let links = LinkView {
            i: &self.ch_a,
            j: &self.ch_b,
            weight: &self.ch_c,
        };
        link_flux(links, &self.x, &mut self.flux, false);
        // `flux[k]` is channel k's flow into its first node.
        for (m, f) in self.ch_moved.iter_mut().zip(&self.flux) {
            *m -= h * f;
        }
        let slots = self.domains.slots();
        for p in 0..slots + 4 {
            let inflow = self.incidence.net_inflow(p, &self.flux);
            if p >= slots {
                self.account.drained += h * inflow;
            } else if self.holds(p as u32) {
                if self.is_fixed_node(p) {
                    // Held borehole: the pump supplies what flows out.
                    self.account.injected -= h * inflow;
                } else {
                    let s = self.source[p];
                    self.v_f[p] += h * (inflow + s);
                    self.account.injected += h * s;
                }
            }
        }
        if let (Some(b), BoreholeDrive::Pressure(pb)) = (self.borehole, self.drive) {
            // Keep the held borehole's state consistent with its pressure.
            let bu = b as usize;
            let v = self.pore(bu) + pb.max(0.0) * self.v_r[bu] / self.params.bulk_modulus_pa;
            self.account.injected += v - self.v_f[bu];
            self.v_f[bu] = v;
        }
        self.refresh_pressure();
    }

    fn explicit_kernel(&mut self, h: Real) {
        self.node_pressures();
        self.apply_flows(h);
    }

    /// Backward Euler with the active set of saturated domains; returns the number of solves.
    fn implicit_kernel(&mut self, dt: Real) -> Result<u64, HydraulicError> {
        let slots = self.domains.slots();
        let n = slots + 4;
        let kf = self.params.bulk_modulus_pa;
        // P̃^n and the initial active set.
        self.node_pressures();
        self.x_old.clear();
        self.x_old.extend_from_slice(&self.x);
        for f in 0..slots {
            if !self.is_fixed_node(f) {
                let excess = self.v_f[f] - self.pore(f);
                self.x_old[f] = kf * excess / self.v_r[f];
                self.sat[f] = excess >= 0.0;
            }
        }
        let fixed_base = &self.fixed;
        let fixed_now = &mut self.fixed_now;
        fixed_now.clear();
        fixed_now.resize(n, false);
        let mut solves = 0u64;
        for _round in 0..50 {
            for p in 0..n {
                fixed_now[p] = fixed_base[p] || !self.sat[p];
                if !fixed_base[p] {
                    self.x[p] = if self.sat[p] {
                        self.x_old[p].max(0.0)
                    } else {
                        0.0
                    };
                }
            }
            let links = LinkView {
                i: &self.ch_a,
                j: &self.ch_b,
                weight: &self.ch_c,
            };
            let sys = BackwardEuler {
                incidence: &self.incidence,
                links,
                capacity: &self.cap,
                fixed: |p: usize| fixed_now[p],
                source: Some(&self.source),
                dt,
            };
            // NOTE PERF: sparse Cholesky, not CG: the fluid step is stiff (dt is 10²–10⁴ ×
            // the explicit limit once cracks open), where CG needs hundreds to thousands of
            // iterations and a factorisation costs the same at any stiffness; measured in
            // hotfrac-network's `solver_compare` example (10k nodes at 10⁴ × stable: CG 62 ms,
            // Cholesky 5.9 ms; 100k: 2503 ms against 215 ms). The symbolic factorisation is
            // kept while the channels are unchanged (the saturated set changes only values).
            //
            // While few domains are saturated (the start of an injection: the borehole and a
            // few neighbours), the factorisation still runs over every node (identity rows), so
            // CG — whose work per iteration on fixed nodes is one test — is tried first with a
            // small iteration cap, falling back to Cholesky if it does not converge (fluid is
            // conserved either way: V_f moves only by the antisymmetric channel flows).
            let saturated = (0..slots).filter(|&q| !fixed_now[q]).count();
            let mut done = false;
            if saturated * 10 < slots {
                let rep = self.cg.solve(&sys, &self.x_old, &mut self.x, 1e-12, 200);
                done = rep.converged;
                self.cg_solves += 1;
            }
            if !done {
                self.cholesky.solve(&sys, &self.x_old, &mut self.x)?;
            }
            solves += 1;
            // Active-set check.
            let links = LinkView {
                i: &self.ch_a,
                j: &self.ch_b,
                weight: &self.ch_c,
            };
            link_flux(links, &self.x, &mut self.flux, false);
            let mut changed = false;
            for (p, _) in fixed_base
                .iter()
                .enumerate()
                .take(slots)
                .filter(|(_, &f)| !f)
            {
                if self.sat[p] {
                    if self.x[p] < 0.0 {
                        self.sat[p] = false;
                        changed = true;
                    }
                } else {
                    let inflow = self.incidence.net_inflow(p, &self.flux) + self.source[p];
                    if self.v_f[p] + dt * inflow > self.v_cap[p].max(0.0) {
                        self.sat[p] = true;
                        changed = true;
                    }
                }
            }
            if !changed {
                break;
            }
        }
        for (p, &f) in fixed_base.iter().enumerate().take(slots) {
            if !f && !self.sat[p] {
                self.x[p] = 0.0;
            }
        }
        self.apply_flows(dt);
        Ok(solves)
    }

    fn check_finite(&self) -> Result<(), HydraulicError> {
        let count = (0..self.domains.slots())
            .filter(|&f| !(self.v_f[f].is_finite() && self.pressure[f].is_finite()))
            .count();
        if count > 0 {
            return Err(HydraulicError::NonFinite { count });
        }
        Ok(())
    }

    /// Add the fluid forces to `force` (N per metre of thickness, one per particle; added, not
    /// overwritten):
    /// - Eq. 19: each particle of a domain's ring gets P × the chord of its arc inside the
    ///   domain, normal to the chord, into the particle. The chord of particle v between its
    ///   ring neighbours u and w runs between the points dividing the edges u–v and v–w in the
    ///   ratio of the radii (the contact points of touching discs), so the chords of a ring
    ///   close and the forces of one domain sum to zero;
    /// - Eq. 20: each channel with pressure drop ΔP pushes both of its particles by
    ///   f = (w/2) ΔP along the channel (from the higher to the lower pressure).
    ///
    /// Uses the geometry and pressures of the last step.
    pub fn add_forces(&self, input: &HydraulicInput<'_>, force: &mut [Vec2]) {
        let (pos, rad) = (input.pos, input.radius);
        let split = |a: u32, b: u32| {
            let (pa, pb) = (pos[a as usize], pos[b as usize]);
            let (ra, rb) = (rad[a as usize], rad[b as usize]);
            pa + (pb - pa) * (ra / (ra + rb))
        };
        for f in 0..self.domains.slots() as u32 {
            let p = self.pressure[f as usize];
            if !(self.holds(f) && p > 0.0) {
                continue;
            }
            let c = self.domains.cycle(f);
            let l = c.len();
            for t in 0..l {
                let (u, v, w) = (c[(t + l - 1) % l], c[t], c[(t + 1) % l]);
                let d = split(v, w) - split(u, v);
                force[v as usize] += p * THICKNESS * Vec2::new(d.y, -d.x);
            }
        }
        let slots = self.domains.slots() as u32;
        for k in 0..self.ch_a.len() {
            let (a, b) = (self.ch_a[k], self.ch_b[k]);
            let pa = self.pressure[a as usize];
            let (pb, dir) = if b >= slots {
                let wb = input.walls.expect("wall channels only with walls");
                let ca = self.domains.centroid(a);
                let side = (b - slots) as usize;
                let pw = self.walls.sides()[side].pressure().unwrap_or(0.0);
                let target = match side {
                    0 => Vec2::new(wb.xmin, ca.y),
                    1 => Vec2::new(wb.xmax, ca.y),
                    2 => Vec2::new(ca.x, wb.ymin),
                    _ => Vec2::new(ca.x, wb.ymax),
                };
                (pw, (target - ca).normalize_or_zero())
            } else {
                let d = self.domains.centroid(b) - self.domains.centroid(a);
                (self.pressure[b as usize], d.normalize_or_zero())
            };
            let f = 0.5 * self.ch_w[k] * (pa - pb) * THICKNESS * dir;
            force[self.ch_p[k] as usize] += f;
            force[self.ch_q[k] as usize] += f;
        }
    }

    /// The channels of the last step (rebuilt at every topology change), one entry each:
    /// node ends `a` (a domain slot) and `b` (a domain slot, or ≥ the slot count for a wall
    /// reservoir: left, right, bottom, top) and the two particles `p`, `q` whose gap the
    /// channel is.
    pub fn channels(&self) -> ChannelView<'_> {
        ChannelView {
            a: &self.ch_a,
            b: &self.ch_b,
            p: &self.ch_p,
            q: &self.ch_q,
        }
    }

    /// Volume channel k moved from its first to its second node during the last
    /// [`advance`](Self::advance) (or explicit sub-step), m³ per metre: the sum over its
    /// sub-steps of the flow of Eq. 16 × the sub-step, exactly the volumes by which V_f of the
    /// domains changed (so a domain's V_f after = before + Σ in − Σ out + source).
    pub fn channel_volume(&self, k: usize) -> Real {
        self.ch_moved.get(k).copied().unwrap_or(0.0)
    }

    fn reset_moved(&mut self) {
        self.ch_moved.clear();
        self.ch_moved.resize(self.ch_a.len(), 0.0);
    }

    /// Flow through channel k from its first to its second node at the current pressures,
    /// m³/s per metre (Eq. 16); the same value [`channel_flows`](Self::channel_flows) lists,
    /// without allocating. After a backward-Euler step these are the flows the step moved.
    pub fn channel_flow(&self, k: usize) -> Real {
        let slots = self.domains.slots();
        let (a, b) = (self.ch_a[k] as usize, self.ch_b[k] as usize);
        let pb = if b >= slots {
            self.walls.sides()[b - slots].pressure().unwrap_or(0.0)
        } else {
            self.pressure[b]
        };
        self.ch_c[k] * (self.pressure[a] - pb)
    }

    /// Flow through each channel from its first to its second node at the current pressures,
    /// m³/s per metre (Eq. 16), with the channel's node ends (second end ≥ slot count: a wall
    /// reservoir, left, right, bottom, top).
    pub fn channel_flows(&self) -> Vec<(u32, u32, Real)> {
        let slots = self.domains.slots();
        (0..self.ch_a.len())
            .map(|k| {
                let (a, b) = (self.ch_a[k] as usize, self.ch_b[k] as usize);
                let pb = if b >= slots {
                    self.walls.sides()[b - slots].pressure().unwrap_or(0.0)
                } else {
                    self.pressure[b]
                };
                (a as u32, b as u32, self.ch_c[k] * (self.pressure[a] - pb))
            })
            .collect()
    }
}

/// The channels' ends as slices ([`Hydraulics::channels`]).
#[derive(Clone, Copy, Debug)]
pub struct ChannelView<'a> {
    /// First node: a domain slot.
    pub a: &'a [u32],
    /// Second node: a domain slot, or ≥ the slot count for a wall reservoir.
    pub b: &'a [u32],
    /// First particle of the channel's pair.
    pub p: &'a [u32],
    /// Second particle of the channel's pair.
    pub q: &'a [u32],
}

/// Row index of a pair list sorted by first particle: the pairs with i = v are
/// `row[v]..row[v + 1]` (`n` particles).
fn pair_rows(i: &[u32], n: usize, row: &mut Vec<u32>) {
    row.clear();
    row.resize(n + 1, 0);
    for &a in i {
        // An index out of range (an input that `validate` refuses) is left out of the rows.
        if (a as usize) < n {
            row[a as usize + 1] += 1;
        }
    }
    for v in 0..n {
        row[v + 1] += row[v];
    }
}
