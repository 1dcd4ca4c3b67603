//! Backward-Euler (implicit) conduction steps, solved by Jacobi-preconditioned conjugate
//! gradients over the solver's CSR incidence (the shared solver of `hotfrac-network`,
//! [`hotfrac_network::CgSolver`]; this file sets the Dirichlet values, calls it, and books the
//! heat).
//!
//! One step, dt, from t^n to t^{n+1} = t^n + dt:
//!
//! (C_i/dt) (T_i^{n+1} − T_i^n) = Σ_j G_ij (T_j^{n+1} − T_i^{n+1})   for conducting i,
//! T_p^{n+1} = boundary value of p at t^{n+1}                           for prescribed p,
//!
//! i.e. (C/dt + L) T^{n+1} = (C/dt) T^n + (Dirichlet terms), where L is the conductance-weighted
//! graph Laplacian restricted to the conducting particles (its diagonal Σ_j G_ij counts every
//! link, its off-diagonal −G_ij only links between conducting particles; links to prescribed
//! particles move G_ij T_p^{n+1} to the right-hand side). The matrix is symmetric positive
//! definite (C > 0), so CG applies; it is diagonally dominant with non-positive off-diagonals
//! (an M-matrix), so the exact solution obeys the discrete maximum principle for every dt.
//!
//! Passes over fixed chunks of [`CHUNK`] particles (parallel above a size threshold), each
//! writing only its own chunk and reducing per-chunk partial sums in chunk order, so every dot
//! product — and so every iterate — is bit-identical at any thread count.

use super::{check_duration, equal_steps, view, HeatSolver, StepReport, CHUNK, PARALLEL_MIN};
use crate::error::HeatError;
use crate::links::ConductionLinks;
use crate::params::ThermalParameters;
use crate::state::{HeatAccount, HeatState};
use hotfrac_core::Real;
use hotfrac_network::{chunked, reduce, BackwardEuler, CgSolver, Part};
use serde::{Deserialize, Serialize};

/// Time-stepping scheme of the conduction solver ([`HeatSolver::advance_with`]).
///
/// - `Explicit`: forward Euler (Eq. 23 as written), sub-steps ≤ safety × the stable step
///   (≈ C/(2G) per particle: 0.1–1 s for mm grains). Cheapest per step and second-order
///   accurate in nothing but its own small dt; use it for short durations, when the mechanics
///   needs the temperature at every small step anyway, or for fast transients.
/// - `Implicit`: backward Euler, (C/dt + L) T^{n+1} = (C/dt) T^n (+ Dirichlet terms),
///   unconditionally stable and monotone for any dt; each step costs one CG solve (tens to
///   hundreds of matrix–vector products). First-order accurate in dt: a transient of time scale
///   τ needs dt ≪ τ to be resolved, but a quasi-steady state — a profile that follows a linear
///   furnace ramp, T = a t + f(x) — is reproduced *exactly* at any dt. Use it to advance a
///   furnace increment of hundreds to thousands of seconds in a few steps.
///
/// Serialised in snake case: `"explicit"` or `{"implicit": {"max_step_s": 500.0,
/// "tolerance": 1e-10}}`.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum HeatScheme {
    /// Forward Euler with sub-steps ≤ `safety_factor` × the stable step (the default).
    #[default]
    Explicit,
    /// Backward Euler.
    Implicit {
        /// The largest backward-Euler step, s (> 0): a duration is split into equal steps ≤ it.
        max_step_s: Real,
        /// Relative residual of the linear solve, ‖b − A T‖₂ / ‖b‖₂ with b = (C/dt) T^n +
        /// Dirichlet terms (temperatures in °C), in [1e-15, 1). The temperature error of the
        /// solve is then of order tolerance × |T| (°C); [`HeatScheme::DEFAULT_TOLERANCE`] is
        /// 1e-10. Values below ≈ 1e-13 may be out of reach of double precision (the solve then
        /// stops at its iteration cap with [`HeatError::NotConverged`]).
        tolerance: Real,
    },
}

impl HeatScheme {
    /// Default relative residual of the backward-Euler solve.
    pub const DEFAULT_TOLERANCE: Real = 1e-10;

    /// Backward Euler with steps ≤ `max_step_s` and [`DEFAULT_TOLERANCE`](Self::DEFAULT_TOLERANCE).
    pub fn implicit(max_step_s: Real) -> Self {
        HeatScheme::Implicit {
            max_step_s,
            tolerance: Self::DEFAULT_TOLERANCE,
        }
    }

    /// Check the fields: max_step_s finite and > 0, 1e-15 ≤ tolerance < 1.
    pub fn validate(&self) -> Result<(), HeatError> {
        if let HeatScheme::Implicit {
            max_step_s,
            tolerance,
        } = *self
        {
            if !(max_step_s > 0.0 && max_step_s.is_finite()) {
                return Err(HeatError::BadParameter {
                    field: "max_step_s",
                    value: max_step_s,
                    allowed: "a finite step > 0 s",
                });
            }
            check_tolerance(tolerance)?;
        }
        Ok(())
    }
}

fn check_tolerance(tolerance: Real) -> Result<(), HeatError> {
    if !(1e-15..1.0).contains(&tolerance) {
        return Err(HeatError::BadParameter {
            field: "tolerance",
            value: tolerance,
            allowed: "1e-15 ≤ tolerance < 1 (relative residual of the CG solve)",
        });
    }
    Ok(())
}

// NOTE PERF: heat keeps Jacobi-preconditioned CG rather than the sparse Cholesky of
// `hotfrac_network::CholeskySolver`, by the rule that its results stay bit for bit (its tests
// compare CG iteration counts and residuals). Measured with
// `cargo run --release -p hotfrac-network --example solver_compare` (grid networks, best of
// 10/3 runs, one core): at 10k nodes CG takes 1.6 / 15 / 62 ms at dt = 1 / 100 / 10⁴ × the
// stable step against 5.3–5.9 ms for a Cholesky numeric factorisation + solve (symbolic 5 ms,
// once); at 100k, 17 / 157 / 2503 ms against 209–252 ms (symbolic 156 ms). Furnace steps of
// 30–500 s are 60–1000 × heat's stable step (≈ 0.5 s), where Cholesky would be 3–10× faster
// at 10k particles: switching is a measured gain left for a change that may move heat's bits.

/// Scratch of the backward-Euler solve, one entry per particle (grown, never shrunk).
#[derive(Clone, Debug, Default)]
pub(super) struct CgBuffers {
    /// T^n.
    told: Vec<Real>,
    /// In the last pass, the true residual.
    q: Vec<Real>,
    parts: Vec<Part>,
    /// The shared CG solve (diagonal, residual, direction, A p).
    cg: CgSolver,
}

impl HeatSolver {
    /// Advance by `duration` (s) with `scheme`: [`HeatScheme::Explicit`] is
    /// [`advance`](Self::advance) (sub-steps ≤ `params.safety_factor` × stable step);
    /// [`HeatScheme::Implicit`] takes n = ⌈duration / max_step_s⌉ equal backward-Euler steps
    /// ([`step_implicit`](Self::step_implicit)), ending exactly at t + duration (`params` is
    /// not used). The report sums the CG iterations and keeps the largest residual.
    pub fn advance_with(
        &mut self,
        state: &mut HeatState,
        links: &ConductionLinks,
        duration: Real,
        params: &ThermalParameters,
        scheme: &HeatScheme,
        account: &mut HeatAccount,
    ) -> Result<StepReport, HeatError> {
        let HeatScheme::Implicit {
            max_step_s,
            tolerance,
        } = *scheme
        else {
            return self.advance(state, links, duration, params, account);
        };
        scheme.validate()?;
        if !check_duration(duration)? {
            return Ok(StepReport::default());
        }
        let (steps, dt) = equal_steps(duration, max_step_s);
        let t0 = state.time;
        let mut report = StepReport {
            steps,
            dt,
            ..StepReport::default()
        };
        for k in 0..steps {
            let t_new = if k + 1 == steps {
                t0 + duration
            } else {
                t0 + (k + 1) as Real * dt
            };
            let one = self.implicit_step_to(state, links, dt, t_new, tolerance, account)?;
            report.cg_iterations += one.cg_iterations;
            report.max_step_iterations = report.max_step_iterations.max(one.cg_iterations);
            report.max_relative_residual =
                report.max_relative_residual.max(one.max_relative_residual);
            report.solve_defect += one.solve_defect;
        }
        Ok(report)
    }

    /// One backward-Euler step of length `dt` (s) from `state.time`:
    /// (C/dt + L) T^{n+1} = (C/dt) T^n for the conducting particles, prescribed particles at
    /// their boundary temperature at t + dt (entering the right-hand side as Dirichlet values).
    ///
    /// Solved by conjugate gradients preconditioned with the diagonal, warm-started from T^n,
    /// until ‖b − A T‖₂ ≤ `tolerance` ‖b‖₂ (see [`HeatScheme::Implicit`]); at most 2N + 100
    /// iterations (N particles), after which the step is completed with the last iterate and
    /// [`HeatError::NotConverged`] returned. Nothing is allocated once the buffers have grown to
    /// the problem size, and the result is bit-identical at any thread count.
    ///
    /// **Heat account.** Books Q_in = (change of Σ C T over prescribed particles) + (change of
    /// Σ C T over conducting particles), so E_now = E_0 + Q_in to round-off whatever the solver
    /// tolerance. The boundary flux proper, Σ_p [C_p ΔT_p − dt Σ_links G (T_q − T_p)^{n+1}],
    /// differs from it by −dt Σ_i r_i (the solve's residual, 0 for an exact solve); that
    /// difference is returned in [`StepReport::solve_defect`] and summed in
    /// [`HeatAccount::solve_defect`]. The report also gives the CG iteration count and the true
    /// relative residual recomputed from T^{n+1}.
    pub fn step_implicit(
        &mut self,
        state: &mut HeatState,
        links: &ConductionLinks,
        dt: Real,
        tolerance: Real,
        account: &mut HeatAccount,
    ) -> Result<StepReport, HeatError> {
        check_tolerance(tolerance)?;
        let t_new = state.time + dt;
        self.implicit_step_to(state, links, dt, t_new, tolerance, account)
    }

    fn implicit_step_to(
        &mut self,
        state: &mut HeatState,
        links: &ConductionLinks,
        dt: Real,
        t_new: Real,
        tolerance: Real,
        account: &mut HeatAccount,
    ) -> Result<StepReport, HeatError> {
        self.prepare(state, links)?;
        if !(dt > 0.0 && dt.is_finite()) {
            return Err(HeatError::BadParameter {
                field: "dt",
                value: dt,
                allowed: "a finite step > 0 s",
            });
        }
        account.start_if_needed(state);
        let n = state.len();
        let par = n + links.len() >= PARALLEL_MIN;
        let CgBuffers { told, q, parts, cg } = &mut self.cg;
        for v in [&mut *told, &mut *q] {
            v.clear();
            v.resize(n, 0.0);
        }
        parts.clear();
        parts.resize(n.div_ceil(CHUNK), Part::default());
        if state.carry.len() != n {
            state.carry.resize(n, 0.0);
        }
        let inc = &self.incidence;
        let links_v = view(links);
        let g = &links.conductance[..];
        let (cap, bnd) = (&state.capacity[..], &state.boundary[..]);

        // Pass 0: keep T^n, set the prescribed particles to their value at t^{n+1} (the
        // conducting ones start from T^n), clear the explicit scheme's rounding carry.
        chunked!(
            par,
            n,
            parts,
            [state.temperature, state.carry, told],
            |_ci, lo, [temp, carry, old], _part| {
                for k in 0..temp.len() {
                    old[k] = temp[k];
                    carry[k] = 0.0;
                    if let Some(tb) = bnd[lo + k].temperature_at(t_new) {
                        temp[k] = tb;
                    }
                }
            }
        );

        // The solve: (C/dt + L) T^{n+1} = (C/dt) T^n + Dirichlet terms, by Jacobi-preconditioned
        // CG warm-started from T^n, at most 2N + 100 iterations.
        let sys = BackwardEuler {
            incidence: inc,
            links: links_v,
            capacity: cap,
            fixed: |p: usize| bnd[p].is_prescribed(),
            source: None,
            dt,
        };
        let max_iterations = 2 * n as u64 + 100;
        let solved = cg.solve(
            &sys,
            told,
            &mut state.temperature,
            tolerance,
            max_iterations,
        );
        let (iterations, converged, bb) = (solved.iterations, solved.converged, solved.bb);

        // Last pass: heat, its change, the boundary flux proper and the true residual.
        {
            let (temp, told) = (&state.temperature[..], &told[..]);
            chunked!(par, n, parts, [q], |_ci, lo, [res], part| {
                let mut s = [0.0; 4];
                let mut bad = 0u32;
                for (k, out) in res.iter_mut().enumerate() {
                    let i = lo + k;
                    let (c, x) = (cap[i], temp[i]);
                    let mut flow = 0.0;
                    for &it in inc.links_of(i) {
                        let (l, o) = links_v.other(it);
                        flow += g[l] * (temp[o] - x);
                    }
                    let change = c * (x - told[i]);
                    s[0] += c * x;
                    s[1] += change;
                    if bnd[i].is_prescribed() {
                        *out = 0.0;
                        s[2] += change - dt * flow;
                    } else {
                        *out = c * (told[i] - x) / dt + flow;
                        s[3] += *out * *out;
                    }
                    if !x.is_finite() {
                        bad += 1;
                    }
                }
                *part = Part { s, bad };
            });
        }
        let last = reduce(parts);
        let (heat, boundary_in, flux_in, rr_true) = (last.s[0], last.s[1], last.s[2], last.s[3]);
        let defect = boundary_in - flux_in;
        let relative_residual = if bb > 0.0 {
            (rr_true / bb).sqrt()
        } else if rr_true > 0.0 {
            Real::INFINITY
        } else {
            0.0
        };
        state.time = t_new;
        account.book(boundary_in, heat);
        account.book_defect(defect);
        if last.bad > 0 {
            return Err(HeatError::NonFinite {
                time: t_new,
                count: last.bad as usize,
            });
        }
        if !converged {
            return Err(HeatError::NotConverged {
                time: t_new,
                iterations,
                relative_residual,
                tolerance,
            });
        }
        Ok(StepReport {
            steps: 1,
            dt,
            cg_iterations: iterations,
            max_step_iterations: iterations,
            max_relative_residual: relative_residual,
            solve_defect: defect,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::state::Boundary;

    #[test]
    fn scheme_default_and_validation() {
        assert_eq!(HeatScheme::default(), HeatScheme::Explicit);
        HeatScheme::Explicit.validate().unwrap();
        HeatScheme::implicit(500.0).validate().unwrap();
        for (dt, tol) in [
            (0.0, 1e-10),
            (Real::INFINITY, 1e-10),
            (1.0, 0.0),
            (1.0, 1.0),
        ] {
            let s = HeatScheme::Implicit {
                max_step_s: dt,
                tolerance: tol,
            };
            assert!(s.validate().is_err(), "{s:?}");
        }
    }

    /// One conducting particle between two Fixed ones: the step is the scalar
    /// (C/dt + 2G) x = C T^n / dt + G (T_a + T_b), solved in one CG iteration.
    #[test]
    fn single_unknown_is_exact() {
        let mut s = HeatState::new(vec![0.0, 10.0, 0.0], vec![1.0, 2.0, 1.0]);
        s.set_boundary(0, Boundary::Fixed(100.0));
        s.set_boundary(2, Boundary::Fixed(40.0));
        let mut l = ConductionLinks::new();
        l.push(0, 1, 0.5);
        l.push(1, 2, 1.5);
        let mut solver = HeatSolver::new();
        let mut acc = HeatAccount::new(&s);
        let dt = 4.0;
        let rep = solver
            .step_implicit(&mut s, &l, dt, 1e-14, &mut acc)
            .unwrap();
        let exact = (2.0 / dt * 10.0 + 0.5 * 100.0 + 1.5 * 40.0) / (2.0 / dt + 2.0);
        assert!((s.temperature[1] - exact).abs() < 1e-13 * exact);
        assert_eq!(rep.cg_iterations, 1);
        assert!(rep.max_relative_residual < 1e-14);
        assert!(acc.balance_error() < 1e-15);
        assert_eq!((s.temperature[0], s.temperature[2]), (100.0, 40.0));
        assert!((s.time - dt).abs() < 1e-15);
    }
}
