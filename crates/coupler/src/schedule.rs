//! The sub-step schedule as data (MODEL §7).
//!
//! A scene declares which physics it needs; [`Schedule::for_scenario`] builds the ordered list of
//! stages, each with its clock and cadence. The coupler's loop only walks this list, so the
//! schedule can be printed (`hotfrac check`), tested and stored in the recording. A lab test
//! needs mechanics alone: no heat or fluid stage is ever scheduled for it.

use hotfrac_scenario::{LabTest, Scenario};
use std::fmt;

/// A stage of the step loop.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Stage {
    /// One mechanical step (walls, neighbours, pair kernels, integration).
    Mechanics,
    /// Measure stresses, strains, energies and cracks; append a row to the series.
    Measure,
    /// Store a particle snapshot.
    Snapshot,
    /// Evaluate the stop conditions.
    StopCheck,
    /// Advance the heat (explicit conduction, Eq. 23–24) by one furnace increment.
    Heat,
    /// Apply the temperatures to the rock (Eq. 8–11): radii, strength and stiffness factors.
    Temperature,
    /// Relax the mechanics to the unbalanced-force tolerance.
    Relax,
}

impl Stage {
    /// Name used in printed schedules.
    pub fn name(self) -> &'static str {
        match self {
            Stage::Mechanics => "mechanics",
            Stage::Measure => "measure",
            Stage::Snapshot => "snapshot",
            Stage::StopCheck => "stop_check",
            Stage::Heat => "heat",
            Stage::Temperature => "temperature",
            Stage::Relax => "relax",
        }
    }
}

/// Which clock a stage runs on.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Clock {
    /// The mechanical step counter.
    Mechanical,
    /// The thermal clock of a treatment, counted in furnace increments (real time).
    Thermal,
}

/// One entry of the schedule.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct StageEntry {
    /// The stage.
    pub stage: Stage,
    /// Its clock.
    pub clock: Clock,
    /// Runs when the clock's step count is a multiple of this.
    pub every: u64,
}

/// A phase of the scene: a wall set-up and a condition that ends it.
#[derive(Clone, Debug, PartialEq)]
pub struct Phase {
    /// Name, e.g. `settle`, `consolidate`, `load`.
    pub name: &'static str,
    /// What the walls or grips do, in words.
    pub boundary: String,
    /// What ends the phase, in words.
    pub until: String,
}

/// The ordered phases and the per-step stage list.
#[derive(Clone, Debug, PartialEq)]
pub struct Schedule {
    /// Phases in order.
    pub phases: Vec<Phase>,
    /// Stages run in this order within every step of every phase.
    pub stages: Vec<StageEntry>,
}

impl Schedule {
    /// The schedule a scenario needs.
    pub fn for_scenario(s: &Scenario) -> Self {
        let every = s.record.every_steps.max(1);
        if let LabTest::Conductivity(k) = &s.test {
            return Self {
                phases: vec![Phase {
                    name: "conduct",
                    boundary: format!(
                        "bottom {} of the height held at {} °C, the rest from {} °C, no thermal expansion, insulated sides",
                        k.hot_band_fraction, k.hot_c, k.initial_c
                    ),
                    until: format!("{} s of real time", k.duration_s),
                }],
                stages: vec![StageEntry {
                    stage: Stage::Heat,
                    clock: Clock::Thermal,
                    every: 1,
                }],
            };
        }
        let mut stages = Vec::new();
        if s.heat.is_some() && s.treatment.is_some() {
            for stage in [Stage::Heat, Stage::Temperature, Stage::Relax] {
                stages.push(StageEntry {
                    stage,
                    clock: Clock::Thermal,
                    every: 1,
                });
            }
        }
        stages.extend([
            StageEntry {
                stage: Stage::Mechanics,
                clock: Clock::Mechanical,
                every: 1,
            },
            StageEntry {
                stage: Stage::Measure,
                clock: Clock::Mechanical,
                every,
            },
            StageEntry {
                stage: Stage::Snapshot,
                clock: Clock::Mechanical,
                every: every * s.record.frame_every_rows.max(1) as u64,
            },
            StageEntry {
                stage: Stage::StopCheck,
                clock: Clock::Mechanical,
                every,
            },
        ]);
        let stop = format!(
            "stress < {} × peak after the peak, |strain| ≥ {}, or {} steps",
            s.stop.post_peak_fraction, s.stop.max_strain, s.stop.max_steps
        );
        let mut phases = match &s.test {
            LabTest::UniaxialCompression(l) => vec![
                Phase {
                    name: "settle",
                    boundary: "bottom and top walls fixed, lateral walls removed".into(),
                    until: format!("{} steps", l.settle_steps),
                },
                Phase {
                    name: "load",
                    boundary: format!(
                        "bottom wall fixed, top wall moving down at {} m/s",
                        l.velocity_m_s
                    ),
                    until: stop,
                },
            ],
            LabTest::BiaxialCompression(b) => vec![
                Phase {
                    name: "consolidate",
                    boundary: format!("all four walls servo-controlled to {} MPa", b.confining_mpa),
                    until: format!(
                        "every wall within {} of σ3, or {} steps",
                        b.consolidation_tolerance, b.consolidation_steps
                    ),
                },
                Phase {
                    name: "load",
                    boundary: format!(
                        "bottom wall fixed, top wall moving down at {} m/s, lateral walls servo at {} MPa",
                        b.velocity_m_s, b.confining_mpa
                    ),
                    until: stop,
                },
            ],
            LabTest::DirectTension(t) => vec![
                Phase {
                    name: "settle",
                    boundary: "no walls; grips (bands of particles) held still".into(),
                    until: "2000 steps".into(),
                },
                Phase {
                    name: "load",
                    boundary: format!(
                        "bottom grip fixed, top grip moving up at {} m/s (grip bands {} of the height)",
                        t.velocity_m_s, t.grip_fraction
                    ),
                    until: stop,
                },
            ],
            LabTest::Conductivity(_) => unreachable!("handled above"),
        };
        if let (Some(_), Some(t)) = (&s.heat, &s.treatment) {
            phases.insert(
                0,
                Phase {
                    name: "treatment",
                    boundary: format!(
                        "no walls; furnace heats the outer particles 25 → {} °C at {} °C/min, soak{}; mechanics relaxed after every {} °C",
                        t.target_c,
                        t.rate_c_per_min,
                        if t.cool {
                            format!(", cool to 25 °C at {} °C/min", t.rate_c_per_min)
                        } else {
                            String::new()
                        },
                        t.increment_c
                    ),
                    until: format!(
                        "every particle within {} °C of the furnace after the last stage",
                        t.soak_tolerance_c
                    ),
                },
            );
        }
        Self { phases, stages }
    }

    /// The printed form, one line per phase and per stage.
    pub fn lines(&self) -> Vec<String> {
        let mut v = Vec::new();
        for (k, p) in self.phases.iter().enumerate() {
            v.push(format!(
                "phase {}: {:<12} {}; until {}",
                k + 1,
                p.name,
                p.boundary,
                p.until
            ));
        }
        for e in &self.stages {
            v.push(format!(
                "stage {:<11} clock {:<10} every {} step(s)",
                e.stage.name(),
                match e.clock {
                    Clock::Mechanical => "mechanical",
                    Clock::Thermal => "thermal",
                },
                e.every
            ));
            if e.clock == Clock::Thermal {
                v.last_mut()
                    .expect("just pushed")
                    .push_str(" (furnace increments)");
            }
        }
        v
    }

    /// Whether `stage` runs at mechanical step count `step`.
    pub fn runs(&self, stage: Stage, step: u64) -> bool {
        self.stages
            .iter()
            .any(|e| e.stage == stage && e.clock == Clock::Mechanical && step % e.every == 0)
    }
}

impl fmt::Display for Schedule {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        for l in self.lines() {
            writeln!(f, "{l}")?;
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_lab_test_schedules_mechanics_and_measuring_only() {
        let s = Scenario::default();
        let sch = Schedule::for_scenario(&s);
        let names: Vec<&str> = sch.stages.iter().map(|e| e.stage.name()).collect();
        assert_eq!(names, ["mechanics", "measure", "snapshot", "stop_check"]);
        assert!(sch.runs(Stage::Mechanics, 7));
        assert!(!sch.runs(Stage::Measure, 7));
        assert!(sch.runs(Stage::Measure, 2 * s.record.every_steps));
        let text = sch.to_string();
        assert!(text.contains("phase 2: load"), "{text}");
    }
}
