//! The explicit conduction solver (Eq. 23) with its stable-step bound.
//!
//! One step, dt, from t to t + dt:
//! 1. (only when the links or the state's capacities/boundaries changed) the particle→link
//!    incidence (CSR) and the Gershgorin bound of the stable step are rebuilt;
//! 2. every link's heat flow into its first particle, Q_k = G_k (T_j − T_i), is written to its
//!    own slot of the flux buffer (parallel over fixed chunks of links);
//! 3. every particle gathers its links' flows in a fixed order (CSR, in link order) and is updated
//!    by forward Euler, T_i += dt Σ Q / C_i (compensated for rounding, see [`HeatState`]), or,
//!    if prescribed, takes its boundary temperature at t + dt (parallel over fixed chunks of
//!    particles);
//! 4. the total heat and the boundary input are reduced from per-chunk partial sums in chunk
//!    order and booked in the [`HeatAccount`].
//!
//! Because every sum has a fixed order and chunks have a fixed size, results are bit-identical
//! at any thread count.

use crate::error::HeatError;
use crate::links::ConductionLinks;
use crate::params::ThermalParameters;
use crate::state::{HeatAccount, HeatState};
use hotfrac_core::Real;
use hotfrac_network::{link_flux, stability_bound, stable_step, Incidence, LinkView, PARALLEL_MIN};
use rayon::prelude::*;

mod implicit;
pub use hotfrac_network::CHUNK;
pub use implicit::HeatScheme;

/// What [`HeatSolver::advance`], [`HeatSolver::advance_with`] or
/// [`HeatSolver::step_implicit`] did.
#[derive(Clone, Copy, Debug, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct StepReport {
    /// Number of equal sub-steps taken.
    pub steps: u64,
    /// Length of each sub-step, s (0 when no step was taken).
    pub dt: Real,
    /// Backward Euler only: conjugate-gradient iterations summed over the steps (one
    /// matrix–vector product each; every step adds two more CSR gathers, for the initial and the
    /// final true residual). 0 for the explicit scheme.
    pub cg_iterations: u64,
    /// Backward Euler only: the largest CG iteration count of one step.
    pub max_step_iterations: u64,
    /// Backward Euler only: the largest relative residual ‖b − A T^{n+1}‖₂ / ‖b‖₂ over the
    /// steps, recomputed from the final temperatures (not the CG recurrence). 0 for explicit.
    pub max_relative_residual: Real,
    /// Backward Euler only: the part of the booked boundary input that is the linear solve's
    /// residual rather than a boundary flux, J per metre of thickness, summed over the steps
    /// (see [`HeatAccount::solve_defect`]). 0 for explicit.
    pub solve_defect: Real,
}

/// Cache key of the prepared CSR and bound.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
struct Key {
    topology: u64,
    values: u64,
    revision: u64,
    particles: usize,
    links: usize,
}

/// Per-chunk partial sums of the particle pass.
#[derive(Clone, Copy, Debug, Default)]
struct Partial {
    heat: Real,
    boundary_in: Real,
    nonfinite: u32,
}

/// Scratch buffers of the explicit conduction step: CSR incidence of the links, flux buffer,
/// per-chunk partials and the cached stable step. It holds no simulation state and can always be
/// rebuilt.
///
/// **Rebuild rule.** The CSR is rebuilt when the links' topology generation, the link count or the
/// particle count differs from the cached one; the stable-step bound is recomputed when, in
/// addition, the links' values generation or the state's revision changed (see
/// [`ConductionLinks`] and [`HeatState`]). Buffers are reused, so nothing is allocated once they
/// have grown to the problem size.
#[derive(Clone, Debug, Default)]
pub struct HeatSolver {
    incidence: Incidence,
    flux: Vec<Real>,
    partials: Vec<Partial>,
    maxima: Vec<Real>,
    key: Option<Key>,
    csr_key: Option<(u64, usize, usize)>,
    bound: Real,
    stable: Real,
    cg: implicit::CgBuffers,
}

impl HeatSolver {
    /// A solver with empty scratch.
    pub fn new() -> Self {
        Self::default()
    }

    /// Forget the cached CSR and bound (forces a rebuild at the next call).
    pub fn invalidate(&mut self) {
        self.key = None;
        self.csr_key = None;
    }

    /// Number of CSR rebuilds so far.
    pub fn csr_rebuilds(&self) -> u64 {
        self.incidence.rebuilds()
    }

    /// The stable explicit step, s: 2/λ̂ where λ̂ is the Gershgorin bound of the largest
    /// eigenvalue of C⁻¹L (L the conductance-weighted graph Laplacian) on the conducting particles,
    /// computed on the symmetric similar matrix C^{-1/2} L C^{-1/2}:
    ///
    /// λ_max ≤ λ̂ = max_i [ Σ_j G_ij / C_i + Σ_{j conducting} G_ij / √(C_i C_j) ], i conducting.
    ///
    /// Prescribed particles are Dirichlet nodes: their rows and columns drop out, but their links
    /// still count in the diagonal of their neighbours. Forward Euler is stable for dt ≤ 2/λ_max,
    /// so dt ≤ 2/λ̂ is stable. For a uniform chain λ̂ = 4G/C, the limit of λ_max for a long chain.
    /// Infinite when no conducting particle has a link; 0 when the input is invalid (then
    /// [`try_stable_step`](Self::try_stable_step) or [`step`](Self::step) says why).
    pub fn stable_step(&mut self, state: &HeatState, links: &ConductionLinks) -> Real {
        self.try_stable_step(state, links).unwrap_or(0.0)
    }

    /// [`stable_step`](Self::stable_step), reporting invalid input.
    pub fn try_stable_step(
        &mut self,
        state: &HeatState,
        links: &ConductionLinks,
    ) -> Result<Real, HeatError> {
        self.prepare(state, links)?;
        Ok(self.stable)
    }

    /// One explicit (forward Euler) conduction step of length `dt` (s) from `state.time`
    /// (Eq. 23): T_i(t+dt) = T_i + dt Σ_j G_ij (T_j − T_i) / C_i for conducting particles;
    /// prescribed particles take their boundary temperature at t + dt. Books the step in
    /// `account` (starting it first if needed).
    ///
    /// Refuses `dt` above [`stable_step`](Self::stable_step) with
    /// [`HeatError::StepAboveStable`] (the state is then untouched).
    pub fn step(
        &mut self,
        state: &mut HeatState,
        links: &ConductionLinks,
        dt: Real,
        account: &mut HeatAccount,
    ) -> Result<(), HeatError> {
        let t_new = state.time + dt;
        self.step_to(state, links, dt, t_new, account, true)
    }

    /// Advance by `duration` (s) in as many equal sub-steps dt ≤ safety × stable step as needed,
    /// ending exactly at t + duration (sub-step k ends at t + (k+1)·dt, the last at
    /// t + duration). `params.safety_factor` must be in (0, 1].
    pub fn advance(
        &mut self,
        state: &mut HeatState,
        links: &ConductionLinks,
        duration: Real,
        params: &ThermalParameters,
        account: &mut HeatAccount,
    ) -> Result<StepReport, HeatError> {
        let sf = params.safety_factor;
        if !(sf > 0.0 && sf <= 1.0) {
            return Err(HeatError::BadParameter {
                field: "safety_factor",
                value: sf,
                allowed: "0 < safety_factor ≤ 1",
            });
        }
        if !check_duration(duration)? {
            return Ok(StepReport::default());
        }
        let stable = self.try_stable_step(state, links)?;
        let (steps, dt) = equal_steps(duration, sf * stable);
        let t0 = state.time;
        for k in 0..steps {
            let t_new = if k + 1 == steps {
                t0 + duration
            } else {
                t0 + (k + 1) as Real * dt
            };
            self.step_to(state, links, dt, t_new, account, true)?;
        }
        Ok(StepReport {
            steps,
            dt,
            ..StepReport::default()
        })
    }

    /// Build the CSR (if the topology changed) and the bound (if anything changed).
    fn prepare(&mut self, state: &HeatState, links: &ConductionLinks) -> Result<(), HeatError> {
        let n = state.len();
        let m = links.len();
        let key = Key {
            topology: links.topology_generation(),
            values: links.values_generation(),
            revision: state.revision(),
            particles: n,
            links: m,
        };
        if self.key == Some(key) {
            return Ok(());
        }
        self.key = None;
        if state.capacity.len() != n || state.boundary.len() != n {
            return Err(HeatError::Inconsistent {
                what: format!(
                    "{} temperatures, {} capacities, {} boundaries",
                    n,
                    state.capacity.len(),
                    state.boundary.len()
                ),
            });
        }
        if links.j.len() != m || links.conductance.len() != m {
            return Err(HeatError::Inconsistent {
                what: format!(
                    "links have {} i, {} j, {} conductances",
                    m,
                    links.j.len(),
                    links.conductance.len()
                ),
            });
        }
        if n > u32::MAX as usize || m > (u32::MAX >> 1) as usize {
            return Err(HeatError::Inconsistent {
                what: "too many particles or links for u32 indices".into(),
            });
        }
        for &g in &links.conductance {
            if !(g >= 0.0 && g.is_finite()) {
                return Err(HeatError::BadParameter {
                    field: "conductance",
                    value: g,
                    allowed: "a finite conductance ≥ 0 W/K",
                });
            }
        }
        for (&c, b) in state.capacity.iter().zip(&state.boundary) {
            let ok = if b.is_prescribed() {
                c >= 0.0 && c.is_finite()
            } else {
                c > 0.0 && c.is_finite()
            };
            if !ok {
                return Err(HeatError::BadParameter {
                    field: "capacity",
                    value: c,
                    allowed: "finite, > 0 J/K for conducting particles, ≥ 0 for prescribed ones",
                });
            }
        }
        let csr_key = (key.topology, n, m);
        if self.csr_key != Some(csr_key) {
            self.build_csr(links, n)?;
            self.csr_key = Some(csr_key);
        }
        self.compute_bound(state, links);
        self.key = Some(key);
        Ok(())
    }

    /// The particle→link incidence (shared network code, `hotfrac-network`).
    fn build_csr(&mut self, links: &ConductionLinks, n: usize) -> Result<(), HeatError> {
        // A failed build leaves the incidence empty: nothing cached may refer to it.
        self.csr_key = None;
        self.incidence
            .build(&links.i, &links.j, n)
            .map_err(|e| match e {
                hotfrac_network::NetworkError::BadLink { link, i, j, nodes } => {
                    HeatError::Inconsistent {
                        what: format!("link {link} joins {i} and {j} among {nodes} particles"),
                    }
                }
                other => HeatError::Inconsistent {
                    what: other.to_string(),
                },
            })
    }

    /// Gershgorin bound of λ_max(C⁻¹L) over the conducting particles, and 2/bound
    /// ([`hotfrac_network::stability_bound`]).
    fn compute_bound(&mut self, state: &HeatState, links: &ConductionLinks) {
        let bnd = &state.boundary;
        self.bound = stability_bound(
            &self.incidence,
            view(links),
            &state.capacity,
            |p| bnd[p].is_prescribed(),
            &mut self.maxima,
        );
        self.stable = stable_step(self.bound);
    }

    /// The step proper; `check` = false skips the stability check (tests of divergence only).
    pub(crate) fn step_to(
        &mut self,
        state: &mut HeatState,
        links: &ConductionLinks,
        dt: Real,
        t_new: Real,
        account: &mut HeatAccount,
        check: bool,
    ) -> Result<(), HeatError> {
        self.prepare(state, links)?;
        if !(dt > 0.0 && dt.is_finite()) {
            return Err(HeatError::BadParameter {
                field: "dt",
                value: dt,
                allowed: "a finite step > 0 s",
            });
        }
        if check && dt > self.stable {
            return Err(HeatError::StepAboveStable {
                dt,
                stable: self.stable,
            });
        }
        account.start_if_needed(state);
        let n = state.len();
        let m = links.len();
        let parallel = n + m >= PARALLEL_MIN;

        // Link pass: Q_k = G_k (T_j − T_i), the flow into i.
        link_flux(view(links), &state.temperature, &mut self.flux, parallel);

        // Particle pass.
        self.partials.clear();
        self.partials.resize(n.div_ceil(CHUNK), Partial::default());
        if state.carry.len() != n {
            state.carry.resize(n, 0.0);
        }
        {
            let (inc, flux) = (&self.incidence, &self.flux);
            let (cap, bnd) = (&state.capacity, &state.boundary);
            let particle_kernel =
                |ci: usize, temp: &mut [Real], carry: &mut [Real], part: &mut Partial| {
                    let base = ci * CHUNK;
                    let mut p = Partial::default();
                    for (k, (tk, ck)) in temp.iter_mut().zip(carry.iter_mut()).enumerate() {
                        let i = base + k;
                        let s = inc.net_inflow(i, flux);
                        let c = cap[i];
                        let t_next = match bnd[i].temperature_at(t_new) {
                            None => {
                                // Compensated update (TwoSum): the rounding error of T + δ is
                                // carried to the next step instead of being lost.
                                // NOTE PERF: five extra flops and one more stream per particle; the
                                // pass is bound by the CSR gather.
                                let inc = dt * s / c + *ck;
                                let sum = *tk + inc;
                                let bp = sum - *tk;
                                *ck = (*tk - (sum - bp)) + (inc - bp);
                                sum
                            }
                            Some(tb) => {
                                // Reservoir supplies the particle's own change plus what it gave.
                                p.boundary_in += c * (tb - *tk) - dt * s;
                                *ck = 0.0;
                                tb
                            }
                        };
                        if !t_next.is_finite() {
                            p.nonfinite += 1;
                        }
                        *tk = t_next;
                        p.heat += c * t_next;
                    }
                    *part = p;
                };
            if parallel {
                state
                    .temperature
                    .par_chunks_mut(CHUNK)
                    .zip(state.carry.par_chunks_mut(CHUNK))
                    .zip(self.partials.par_iter_mut())
                    .enumerate()
                    .for_each(|(ci, ((temp, carry), part))| particle_kernel(ci, temp, carry, part));
            } else {
                for (ci, ((temp, carry), part)) in state
                    .temperature
                    .chunks_mut(CHUNK)
                    .zip(state.carry.chunks_mut(CHUNK))
                    .zip(self.partials.iter_mut())
                    .enumerate()
                {
                    particle_kernel(ci, temp, carry, part);
                }
            }
        }

        // Reductions in chunk order.
        let mut heat = 0.0;
        let mut boundary_in = 0.0;
        let mut nonfinite = 0usize;
        for q in &self.partials {
            heat += q.heat;
            boundary_in += q.boundary_in;
            nonfinite += q.nonfinite as usize;
        }
        state.time = t_new;
        account.book(boundary_in, heat);
        if nonfinite > 0 {
            return Err(HeatError::NonFinite {
                time: t_new,
                count: nonfinite,
            });
        }
        Ok(())
    }
}

/// The links as the network layer sees them.
pub(crate) fn view(links: &ConductionLinks) -> LinkView<'_> {
    LinkView {
        i: &links.i,
        j: &links.j,
        weight: &links.conductance,
    }
}

/// Whether there is anything to advance: `Ok(false)` for a zero duration, an error for a
/// negative or non-finite one.
pub(crate) fn check_duration(duration: Real) -> Result<bool, HeatError> {
    if !(duration >= 0.0 && duration.is_finite()) {
        return Err(HeatError::BadParameter {
            field: "duration",
            value: duration,
            allowed: "a finite duration ≥ 0 s",
        });
    }
    Ok(duration > 0.0)
}

/// The number n ≥ 1 of equal steps of `duration` with duration / n ≤ `h`, and duration / n.
pub(crate) fn equal_steps(duration: Real, h: Real) -> (u64, Real) {
    let mut n = if h.is_finite() {
        (duration / h).ceil().max(1.0)
    } else {
        1.0
    };
    while duration / n > h {
        n += 1.0;
    }
    (n as u64, duration / n)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::state::Boundary;

    /// Free–free uniform chain of `n` particles, capacity c, conductance g, and a rough start
    /// that contains the highest mode.
    fn chain(n: usize, c: Real, g: Real) -> (HeatState, ConductionLinks) {
        let temps = (0..n)
            .map(|i| 25.0 + if i % 2 == 0 { 1.0 } else { -1.0 } + 0.1 * (i as Real).sin())
            .collect();
        let state = HeatState::new(temps, vec![c; n]);
        let mut links = ConductionLinks::new();
        for i in 0..n as u32 - 1 {
            links.push(i, i + 1, g);
        }
        (state, links)
    }

    fn deviation(s: &HeatState) -> Real {
        let mean = s.temperature.iter().sum::<Real>() / s.len() as Real;
        s.temperature
            .iter()
            .fold(0.0, |a: Real, &t| a.max((t - mean).abs()))
    }

    /// dt = 1.05 × the true limit 2/λ_max diverges, 0.95 × it stays bounded (the public `step`
    /// refuses the former, so this runs the unchecked kernel).
    #[test]
    fn explicit_limit_is_where_divergence_starts() {
        let (n, c, g) = (50, 7.6, 3.0);
        // λ_max of C⁻¹L for the free–free path: (2G/C)(1 + cos(π/n)).
        let lambda = 2.0 * g / c * (1.0 + (std::f64::consts::PI / n as Real).cos());
        let limit = 2.0 / lambda;
        for (factor, diverges) in [(1.05, true), (0.95, false)] {
            let (mut s, links) = chain(n, c, g);
            let mut solver = HeatSolver::new();
            let mut acc = HeatAccount::default();
            let d0 = deviation(&s);
            let dt = factor * limit;
            let mut growth = 0.0;
            for _ in 0..2000 {
                let t_new = s.time + dt;
                if solver
                    .step_to(&mut s, &links, dt, t_new, &mut acc, false)
                    .is_err()
                {
                    growth = Real::INFINITY;
                    break;
                }
                growth = deviation(&s) / d0;
            }
            eprintln!("dt = {factor} × limit: deviation grew by {growth:e}");
            if diverges {
                assert!(growth > 1e30, "should diverge, grew {growth:e}");
            } else {
                assert!(growth <= 1.0, "should stay bounded, grew {growth:e}");
            }
        }
    }

    #[test]
    fn gershgorin_is_tight_for_uniform_chain() {
        let (c, g) = (7.6, 3.0);
        for n in [10usize, 100, 1000] {
            let (s, links) = chain(n, c, g);
            let mut solver = HeatSolver::new();
            let st = solver.stable_step(&s, &links);
            // Gershgorin bound 4G/C exactly.
            assert!((st - c / (2.0 * g)).abs() < 1e-15 * st);
            let lambda = 2.0 * g / c * (1.0 + (std::f64::consts::PI / n as Real).cos());
            let ratio = st / (2.0 / lambda);
            eprintln!("n = {n}: stable_step / true limit = {ratio}");
            assert!(ratio <= 1.0);
            assert!(ratio > 1.0 - 5.0 / (n * n) as Real);
        }
    }

    #[test]
    fn prescribed_neighbours_count_in_the_diagonal_only() {
        // Particle 1 conducting between two Fixed particles: row = 2G/C, no off-diagonal.
        let mut s = HeatState::new(vec![0.0; 3], vec![2.0; 3]);
        s.set_boundary(0, Boundary::Fixed(0.0));
        s.set_boundary(2, Boundary::Fixed(0.0));
        let mut l = ConductionLinks::new();
        l.push(0, 1, 1.0);
        l.push(1, 2, 1.0);
        let mut solver = HeatSolver::new();
        assert_eq!(solver.stable_step(&s, &l), 2.0 / (2.0 * 1.0 / 2.0));
        // All prescribed: nothing to limit the step.
        s.set_boundary(1, Boundary::Fixed(0.0));
        assert_eq!(solver.stable_step(&s, &l), Real::INFINITY);
    }
}
