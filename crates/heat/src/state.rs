//! Thermal state of the particles, boundary conditions and the heat account.

use crate::links::fresh_generation;
use hotfrac_core::Real;
use hotfrac_network::CHUNK;
use serde::{Deserialize, Serialize};

/// Thermal boundary condition of one particle.
///
/// There are no edge conditions: every particle edge is insulated, and heat moves only along
/// [`ConductionLinks`](crate::ConductionLinks). A *prescribed* particle (`Fixed` or `Ramp`) is a
/// Dirichlet node: it takes its boundary temperature at the end of every step, whatever heat its
/// links carry; the heat it exchanges is booked as boundary input in the
/// [`HeatAccount`].
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub enum Boundary {
    /// Temperature evolves by conduction (Eq. 23). The default.
    #[default]
    Conducting,
    /// Held at this temperature, °C.
    Fixed(Real),
    /// Follows T(t) = from + rate·(t − start) for t ≥ start (°C, with t in s), T = from before
    /// `start`, and clamped to the interval between `from` and `to` (so it stops at `to`; a
    /// rate of the wrong sign for reaching `to` holds `from`). A negative rate cools.
    Ramp {
        /// Temperature at and before `start_s`, °C.
        from: Real,
        /// Final temperature, °C.
        to: Real,
        /// Rate, °C/s (negative for cooling).
        rate_c_per_s: Real,
        /// Start time of the ramp, s.
        start_s: Real,
    },
}

impl Boundary {
    /// The prescribed temperature at time `t` (s), °C, or `None` for a conducting particle.
    #[inline]
    pub fn temperature_at(&self, t: Real) -> Option<Real> {
        match *self {
            Boundary::Conducting => None,
            Boundary::Fixed(v) => Some(v),
            Boundary::Ramp {
                from,
                to,
                rate_c_per_s,
                start_s,
            } => {
                let v = from + rate_c_per_s * (t - start_s).max(0.0);
                Some(v.clamp(from.min(to), from.max(to)))
            }
        }
    }

    /// Whether the particle's temperature is prescribed (Fixed or Ramp).
    #[inline]
    pub fn is_prescribed(&self) -> bool {
        !matches!(self, Boundary::Conducting)
    }
}

/// Thermal state of the particles (structure of arrays, indexed like the particles).
///
/// The [`HeatSolver`](crate::HeatSolver) caches its stable-step bound, which depends on
/// `capacity` and on which particles are prescribed. [`set_boundary`](Self::set_boundary) marks
/// the state changed; after editing `capacity` or `boundary` directly, call
/// [`touch`](Self::touch).
#[derive(Clone, Debug, serde::Serialize, serde::Deserialize)]
pub struct HeatState {
    /// Temperature of each particle, °C.
    pub temperature: Vec<Real>,
    /// Heat capacity C_i = m_i c_g of each particle, J/K per metre of thickness (> 0 for
    /// conducting particles, ≥ 0 for prescribed ones).
    pub capacity: Vec<Real>,
    /// Boundary condition of each particle (default [`Boundary::Conducting`]).
    pub boundary: Vec<Boundary>,
    /// Thermal clock, s.
    pub time: Real,
    /// (A checkpoint restores a fresh revision: revisions are unique within a process only.)
    #[serde(skip, default = "crate::links::fresh_generation")]
    revision: u64,
    /// Per particle, the part of the last conduction increments that rounding left out of
    /// `temperature` (compensated update, |carry| ≤ ½ ulp of T), °C.
    pub(crate) carry: Vec<Real>,
}

impl HeatState {
    /// A state at time 0 with every particle conducting.
    ///
    /// # Panics
    /// If `temperature` and `capacity` differ in length.
    pub fn new(temperature: Vec<Real>, capacity: Vec<Real>) -> Self {
        assert_eq!(
            temperature.len(),
            capacity.len(),
            "one temperature and one capacity per particle"
        );
        let n = temperature.len();
        Self {
            temperature,
            capacity,
            boundary: vec![Boundary::Conducting; n],
            time: 0.0,
            revision: fresh_generation(),
            carry: vec![0.0; n],
        }
    }

    /// Number of particles.
    pub fn len(&self) -> usize {
        self.temperature.len()
    }

    /// Whether there are no particles.
    pub fn is_empty(&self) -> bool {
        self.temperature.is_empty()
    }

    /// Set the boundary condition of particle `i`. A newly prescribed particle keeps its
    /// temperature until the end of the next step (which books the jump as boundary input); call
    /// [`apply_boundaries`](Self::apply_boundaries) before starting a [`HeatAccount`] to set it
    /// at once.
    pub fn set_boundary(&mut self, i: usize, b: Boundary) {
        self.boundary[i] = b;
        self.touch();
    }

    /// Set every prescribed particle to its boundary temperature at the current time. This heat
    /// is not booked anywhere: call it before the account starts.
    pub fn apply_boundaries(&mut self) {
        let t = self.time;
        for (temp, b) in self.temperature.iter_mut().zip(&self.boundary) {
            if let Some(v) = b.temperature_at(t) {
                *temp = v;
            }
        }
    }

    /// Mark capacities or boundaries changed after a direct edit.
    pub fn touch(&mut self) {
        self.revision = fresh_generation();
    }

    /// Revision stamp (changes with [`touch`](Self::touch) and [`set_boundary`](Self::set_boundary)).
    pub fn revision(&self) -> u64 {
        self.revision
    }

    /// Total heat Σ C_i T_i over all particles, J per metre of thickness, relative to 0 °C.
    ///
    /// Summed over fixed chunks of [`CHUNK`] particles in order, exactly as
    /// [`HeatSolver::step`](crate::HeatSolver::step) sums it, so both give the same bits.
    pub fn total_heat(&self) -> Real {
        chunked_heat(&self.temperature, &self.capacity)
    }
}

pub(crate) fn chunked_heat(temperature: &[Real], capacity: &[Real]) -> Real {
    let mut total = 0.0;
    for (t, c) in temperature.chunks(CHUNK).zip(capacity.chunks(CHUNK)) {
        let mut part = 0.0;
        for k in 0..t.len() {
            part += c[k] * t[k];
        }
        total += part;
    }
    total
}

/// The heat account (MODEL §8 heat balance), J per metre of thickness.
///
/// **Definition.** E = Σ C_i T_i over *all* particles (conducting and prescribed), relative to
/// 0 °C ([`HeatState::total_heat`]). The boundary input Q_in is the heat a reservoir behind the
/// prescribed particles supplies: in each step, for every prescribed particle p,
/// C_p (T_p(t+dt) − T_p(t)) − dt Σ_links Q_into_p, i.e. its own change of stored heat plus what
/// it gave to its neighbours. Conduction between two particles moves heat without creating it, so
/// E_now = E_0 + Q_in up to round-off, whatever boundaries are switched on or off between steps.
///
/// **Backward-Euler steps** ([`HeatSolver::step_implicit`](crate::HeatSolver::step_implicit))
/// book Q_in = Σ_p C_p (T_p^{n+1} − T_p^n) + Σ_i C_i (T_i^{n+1} − T_i^n), the change of stored
/// heat of the prescribed particles p plus that of the conducting particles i. With an exact
/// solve the second sum equals the heat the prescribed particles gave, dt Σ_p Σ_links
/// G (T_p − T_q)^{n+1}, so this is the explicit definition evaluated at t^{n+1}; with the inexact
/// (tolerance-limited) CG solve the two differ by dt Σ_i r_i (r the solve's residual, W/m), and
/// that difference is kept in [`solve_defect`](Self::solve_defect) so that the account still
/// balances to round-off and the solver error stays visible.
#[derive(Clone, Debug, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct HeatAccount {
    /// E_0: total heat when the account started, J/m.
    pub initial: Real,
    /// Q_in: cumulative heat supplied through prescribed (Fixed/Ramp) particles, J/m
    /// (negative when they drew heat out).
    pub boundary_in: Real,
    /// E_now: total heat after the last step, J/m.
    pub current: Real,
    /// Steps booked.
    pub steps: u64,
    /// The part of `boundary_in` that backward-Euler steps booked for the residual of their
    /// inexact linear solve rather than for a boundary flux, J/m (0 for explicit steps): per
    /// step, (ΔE over all particles) − Σ_p [C_p ΔT_p − dt Σ_links G (T_q − T_p)]^{n+1}.
    /// It shrinks with the solver tolerance; see
    /// [`HeatSolver::step_implicit`](crate::HeatSolver::step_implicit).
    pub solve_defect: Real,
    /// Heat the particles received from outside the conduction network (the fluid's
    /// convection and channel exchange, Eq. 25–27), J/m, booked by
    /// [`book_exchange`](Self::book_exchange).
    pub exchanged: Real,
    started: bool,
}

impl HeatAccount {
    /// An account starting from `state` now. (A [`Default`] account starts at its first step.)
    pub fn new(state: &HeatState) -> Self {
        let e = state.total_heat();
        Self {
            initial: e,
            boundary_in: 0.0,
            current: e,
            steps: 0,
            solve_defect: 0.0,
            exchanged: 0.0,
            started: true,
        }
    }

    /// Whether the account has started.
    pub fn started(&self) -> bool {
        self.started
    }

    pub(crate) fn start_if_needed(&mut self, state: &HeatState) {
        if !self.started {
            *self = Self::new(state);
        }
    }

    pub(crate) fn book_defect(&mut self, defect: Real) {
        self.solve_defect += defect;
    }

    pub(crate) fn book(&mut self, boundary_in: Real, current: Real) {
        self.boundary_in += boundary_in;
        self.current = current;
        self.steps += 1;
    }

    /// Book `heat` J/m that the particles of `state` received from outside the network (the
    /// fluid), after it was added to their temperatures: E_now is re-summed.
    pub fn book_exchange(&mut self, heat: Real, state: &HeatState) {
        self.start_if_needed(state);
        self.exchanged += heat;
        self.current = state.total_heat();
    }

    /// Absolute imbalance E_now − E_0 − Q_in − exchanged, J/m.
    pub fn balance(&self) -> Real {
        self.current - self.initial - self.boundary_in - self.exchanged
    }

    /// Relative imbalance |E_now − E_0 − Q_in − exchanged| / max(|E_0|, |Q_in|, |exchanged|,
    /// tiny) (0 before any step that changed anything).
    pub fn balance_error(&self) -> Real {
        let scale = self
            .initial
            .abs()
            .max(self.boundary_in.abs())
            .max(self.exchanged.abs())
            .max(Real::MIN_POSITIVE);
        self.balance().abs() / scale
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ramp_follows_rate_and_clamps() {
        let b = Boundary::Ramp {
            from: 25.0,
            to: 100.0,
            rate_c_per_s: 0.5,
            start_s: 10.0,
        };
        assert_eq!(b.temperature_at(0.0), Some(25.0));
        assert_eq!(b.temperature_at(10.0), Some(25.0));
        assert_eq!(b.temperature_at(20.0), Some(30.0));
        assert_eq!(b.temperature_at(1e6), Some(100.0));
        let c = Boundary::Ramp {
            from: 100.0,
            to: 25.0,
            rate_c_per_s: -1.0,
            start_s: 0.0,
        };
        assert_eq!(c.temperature_at(50.0), Some(50.0));
        assert_eq!(c.temperature_at(500.0), Some(25.0));
        assert_eq!(Boundary::Fixed(7.0).temperature_at(3.0), Some(7.0));
        assert_eq!(Boundary::Conducting.temperature_at(3.0), None);
        assert!(!Boundary::default().is_prescribed());
    }

    #[test]
    fn total_heat_and_revision() {
        let mut s = HeatState::new(vec![10.0, 20.0], vec![2.0, 3.0]);
        assert_eq!(s.total_heat(), 80.0);
        let r = s.revision();
        s.set_boundary(1, Boundary::Fixed(30.0));
        assert_ne!(s.revision(), r);
        s.apply_boundaries();
        assert_eq!(s.temperature, vec![10.0, 30.0]);
        let a = HeatAccount::new(&s);
        assert_eq!(a.initial, 110.0);
        assert_eq!(a.balance_error(), 0.0);
    }
}
