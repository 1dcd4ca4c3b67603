//! The sub-step schedule as data (MODEL §7): the program the executor runs.
//!
//! A scene declares which physics it needs; [`Schedule::for_scenario`] builds the ordered list
//! of [`Phase`]s, each with its boundary conditions ([`Boundary`]), the rule that ends it
//! ([`Until`]), its clock and the stages that run at every tick of that clock
//! ([`StageEntry`]: stage, cadence). The executor (`executor.rs`) only walks this list:
//! what is not in it does not run. The schedule is printed by `hotfrac check`, stored in the
//! recording, and tested. A lab test needs mechanics alone: no heat or fluid stage is ever
//! scheduled for it.

use hotfrac_core::Real;
use hotfrac_mechanics::WallControl;
use hotfrac_scenario::{InjectionSource, LabTest, Scenario};
use std::fmt;

/// A stage of the step loop. Each is run by a value implementing
/// `CouplingStage` (`stage.rs`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum Stage {
    /// One mechanical step (walls, neighbours, pair kernels, integration, breaks).
    Mechanics,
    /// Measure the scene's quantities and append a row to its series.
    Measure,
    /// Store a particle snapshot.
    Snapshot,
    /// Evaluate the phase's [`Until`] rule (on the mechanical clock).
    StopCheck,
    /// Advance the heat (conduction, Eq. 23–24) by one increment of the thermal clock.
    Heat,
    /// Apply the temperatures to the rock (Eq. 8–11): radii, strength and stiffness factors.
    Temperature,
    /// Relax the mechanics to the unbalanced-force tolerance.
    Relax,
    /// Fluid (MODEL §5): domains re-derived where the pairs changed, the fluid advanced on
    /// its cadence, crack causes tagged, pressure and channel-shear forces (Eq. 19–20) written
    /// into the particles' external force for the next mechanical step.
    Fluid,
}

impl Stage {
    /// Every stage, in declaration order (the index of the executor's counters).
    pub const ALL: [Stage; 8] = [
        Stage::Mechanics,
        Stage::Measure,
        Stage::Snapshot,
        Stage::StopCheck,
        Stage::Heat,
        Stage::Temperature,
        Stage::Relax,
        Stage::Fluid,
    ];

    /// Name used in printed schedules and counters.
    pub fn name(self) -> &'static str {
        match self {
            Stage::Mechanics => "mechanics",
            Stage::Measure => "measure",
            Stage::Snapshot => "snapshot",
            Stage::StopCheck => "stop_check",
            Stage::Heat => "heat",
            Stage::Temperature => "temperature",
            Stage::Relax => "relax",
            Stage::Fluid => "fluid",
        }
    }

    /// Position in [`Stage::ALL`].
    pub fn index(self) -> usize {
        self as usize
    }
}

/// Which clock a phase ticks on.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Clock {
    /// The mechanical step counter.
    Mechanical,
    /// The thermal clock of a treatment or a heat-only scene, counted in increments of real
    /// time.
    Thermal,
    /// The fluid's own clock with the rock frozen (the permeability test), counted in fluid
    /// steps.
    Fluid,
}

impl Clock {
    /// Name used in printed schedules.
    pub fn name(self) -> &'static str {
        match self {
            Clock::Mechanical => "mechanical",
            Clock::Thermal => "thermal",
            Clock::Fluid => "fluid",
        }
    }
}

/// One entry of a phase's stage list.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct StageEntry {
    /// The stage.
    pub stage: Stage,
    /// Its clock (the phase's).
    pub clock: Clock,
    /// Runs when the phase's tick count is a multiple of this.
    pub every: u64,
}

/// What the walls do in a phase.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum WallPlan {
    /// Keep the walls as they are.
    Keep,
    /// Set the controls (bottom, top, left, right, as [`hotfrac_mechanics::Side::ALL`]) and
    /// zero the recorded wall displacements.
    Set([WallControl; 4]),
    /// Place the walls on the particles' current extent with these controls, at rest, with
    /// zero displacement (after a treatment of the free specimen).
    PlaceOnSpecimen([WallControl; 4]),
}

/// The boundary conditions of a phase, as data. The executor applies them when the phase
/// starts (`Scene::begin_phase` in `scene.rs`).
#[derive(Clone, Debug, PartialEq)]
pub enum Boundary {
    /// Walls (and grips) of a lab test.
    Mechanical {
        /// What the walls do.
        walls: WallPlan,
        /// Velocity of the top grip band of a tension test, m/s (`None`: grips unchanged).
        grip_velocity_m_s: Option<Real>,
        /// Whether the lab measures the loading phase from here (peak, sensors, snapshots).
        loading: bool,
    },
    /// A furnace heating the free specimen's outer particles (walls absent).
    Furnace {
        /// Furnace temperature the phase drives to, °C.
        to_c: Real,
        /// Furnace rate, °C/min (the ramp of every increment).
        rate_c_per_min: Real,
        /// Size of one increment of the thermal clock, °C (a hold lasts the time of one such
        /// increment at the rate).
        increment_c: Real,
        /// Hold the furnace at its temperature (soak) instead of ramping.
        hold: bool,
        /// The treatment stage report this phase adds to (`heat`, `soak`, `cool`).
        report: &'static str,
    },
    /// Fluid injected into the borehole (walls as the phase before).
    Injection {
        /// What feeds the borehole.
        source: InjectionSource,
    },
    /// Pressures held at the bottom and top walls, the rock frozen (Eq. 29).
    HeldPressures {
        /// Bottom reservoir pressure, Pa.
        bottom_pa: Real,
        /// Top reservoir pressure, Pa.
        top_pa: Real,
        /// Fluid step of one tick of the fluid clock, s.
        step_s: Real,
    },
    /// A band of particles held at a temperature without thermal expansion (conductivity
    /// test, Eq. 30).
    HeldBand {
        /// Band temperature, °C.
        hot_c: Real,
        /// Band height as a fraction of the specimen height.
        fraction: Real,
    },
}

/// What ends a phase, as data.
#[derive(Clone, Debug, PartialEq)]
pub enum Until {
    /// A number of ticks of the phase's clock.
    Ticks(u64),
    /// Every wall's stress within `tolerance × max(σ, 0.1 MPa)` of its target, or
    /// `max_steps`.
    Consolidated {
        /// Target stress of each wall (bottom, top, left, right), MPa.
        targets_mpa: [Real; 4],
        /// Relative tolerance.
        tolerance: Real,
        /// Step limit.
        max_steps: u64,
    },
    /// The lab stop rule: past the peak and below `post_peak_fraction` × peak (once the peak
    /// strain is at least `post_peak_min_strain`), the strain limit, or `max_steps`.
    LabStop {
        /// Fraction of the peak.
        post_peak_fraction: Real,
        /// Smallest peak strain for the post-peak rule.
        post_peak_min_strain: Real,
        /// Strain limit.
        max_strain: Real,
        /// Loading-step limit.
        max_steps: u64,
    },
    /// The furnace reached the phase's temperature.
    FurnaceReached,
    /// Every particle within `tolerance_c` of the furnace, or `max_ticks` holds.
    Soaked {
        /// Tolerance, °C.
        tolerance_c: Real,
        /// Hold limit.
        max_ticks: u64,
    },
    /// The injection stop rule: the borehole pressure stabilised after breakdown (changed by
    /// less than `tolerance` × the peak over `window_s`, or a cycling pressure whose means
    /// over the last three windows agree within `mean_tolerance` × the peak), or
    /// `max_time_s` of injection.
    Stabilised {
        /// Relative tolerance of the band.
        tolerance: Real,
        /// Relative tolerance of the three windows' means (0: not used).
        mean_tolerance: Real,
        /// Window, s.
        window_s: Real,
        /// Time limit, s.
        max_time_s: Real,
    },
    /// Steady flow: inflow and outflow within `tolerance` of each other, or `max_time_s`.
    SteadyFlow {
        /// Relative tolerance.
        tolerance: Real,
        /// Time limit, s.
        max_time_s: Real,
    },
}

impl Until {
    /// Whether the rule is checked before every tick (thermal phases: a furnace already at
    /// its target runs no increment) rather than at the stop-check cadence after the
    /// mechanical step.
    pub fn checked_before_tick(&self) -> bool {
        matches!(
            self,
            Until::FurnaceReached | Until::Soaked { .. } | Until::Ticks(_)
        )
    }

    /// The step or tick limit of the rule.
    pub fn limit(&self) -> u64 {
        match self {
            Until::Ticks(n) => *n,
            Until::Consolidated { max_steps, .. } | Until::LabStop { max_steps, .. } => {
                (*max_steps).max(1)
            }
            Until::FurnaceReached | Until::Stabilised { .. } | Until::SteadyFlow { .. } => u64::MAX,
            Until::Soaked { max_ticks, .. } => *max_ticks,
        }
    }
}

impl fmt::Display for Until {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Until::Ticks(n) => write!(f, "{n} ticks"),
            Until::Consolidated {
                tolerance,
                max_steps,
                ..
            } => write!(f, "every wall within {tolerance} of σ3, or {max_steps} steps"),
            Until::LabStop {
                post_peak_fraction,
                max_strain,
                max_steps,
                ..
            } => write!(
                f,
                "stress < {post_peak_fraction} × peak after the peak, |strain| ≥ {max_strain}, or {max_steps} steps"
            ),
            Until::FurnaceReached => write!(f, "the furnace reached its temperature"),
            Until::Soaked {
                tolerance_c,
                max_ticks,
            } => write!(
                f,
                "every particle within {tolerance_c} °C of the furnace, or {max_ticks} holds"
            ),
            Until::Stabilised {
                tolerance,
                mean_tolerance,
                window_s,
                max_time_s,
            } => write!(
                f,
                "the borehole pressure changed by < {tolerance} × its peak over {window_s} s after breakdown (or its means over three such windows by < {mean_tolerance} × its peak), or {max_time_s} s"
            ),
            Until::SteadyFlow {
                tolerance,
                max_time_s,
            } => write!(
                f,
                "inflow and outflow within {tolerance} of each other, or {max_time_s} s"
            ),
        }
    }
}

/// A phase of the scene: boundary conditions, the rule that ends it, its clock and stages.
#[derive(Clone, Debug, PartialEq)]
pub struct Phase {
    /// Name, e.g. `settle`, `consolidate`, `load`, `heat`, `soak`.
    pub name: &'static str,
    /// The boundary conditions (data).
    pub boundary: Boundary,
    /// What the boundary means, in words (printed).
    pub description: String,
    /// What ends the phase.
    pub until: Until,
    /// The clock the phase ticks on.
    pub clock: Clock,
    /// Stages run in this order at every tick (each at its cadence).
    pub stages: Vec<StageEntry>,
}

impl Phase {
    /// Whether `stage` runs at tick `tick` (1-based) of this phase.
    pub fn runs(&self, stage: Stage, tick: u64) -> bool {
        self.stages
            .iter()
            .any(|e| e.stage == stage && tick.is_multiple_of(e.every.max(1)))
    }
}

/// The ordered phases of a scene.
#[derive(Clone, Debug, PartialEq)]
pub struct Schedule {
    /// Phases in order.
    pub phases: Vec<Phase>,
}

fn entries(clock: Clock, list: &[(Stage, u64)]) -> Vec<StageEntry> {
    list.iter()
        .map(|&(stage, every)| StageEntry {
            stage,
            clock,
            every,
        })
        .collect()
}

/// The walls a scene's world is built with (bottom, top, left, right): the lab test's, the
/// injection's servo walls at σ_y (bottom, top) and σ_x (left, right), a rigid box for the
/// permeability test, none for tension and conductivity. The first mechanical phase sets them
/// again (on the treated specimen after a furnace treatment).
pub fn initial_walls(s: &Scenario) -> [WallControl; 4] {
    match &s.test {
        LabTest::UniaxialCompression(_) => [
            WallControl::Fixed,
            WallControl::Fixed,
            WallControl::Absent,
            WallControl::Absent,
        ],
        LabTest::BiaxialCompression(bx) => [WallControl::Servo(bx.confining_mpa * 1e6); 4],
        LabTest::Injection(inj) => {
            let (x, y) = (inj.sigma_x_mpa * 1e6, inj.sigma_y_mpa * 1e6);
            [
                WallControl::Servo(y),
                WallControl::Servo(y),
                WallControl::Servo(x),
                WallControl::Servo(x),
            ]
        }
        LabTest::Permeability(_) => [WallControl::Fixed; 4],
        LabTest::DirectTension(_) | LabTest::Conductivity(_) => [WallControl::Absent; 4],
    }
}

/// The furnace phases of a scene with heat and a treatment (MODEL §6): heat, soak and, when
/// the treatment cools, cool and cool_soak, all on the thermal clock. A `quasi_static`
/// treatment runs the heat, temperature, relax and measure stages at every increment; a
/// `cycled` one has no relax stage: its temperature stage spends the increment's share of the
/// budget of mechanical steps per furnace minute while the temperatures rise. None without
/// heat or treatment.
fn furnace_phases(s: &Scenario) -> Vec<Phase> {
    let mut phases = Vec::new();
    let (Some(_), Some(t)) = (&s.heat, &s.treatment) else {
        return phases;
    };
    let budget = t.mechanics.steps_per_minute();
    let thermal = match budget {
        None => entries(
            Clock::Thermal,
            &[
                (Stage::Heat, 1),
                (Stage::Temperature, 1),
                (Stage::Relax, 1),
                (Stage::Measure, 1),
            ],
        ),
        Some(_) => entries(
            Clock::Thermal,
            &[
                (Stage::Heat, 1),
                (Stage::Temperature, 1),
                (Stage::Measure, 1),
            ],
        ),
    };
    let mechanics = match budget {
        None => format!("mechanics relaxed after every {} °C", t.increment_c),
        Some(n) => format!(
            "mechanics cycled: {n} steps per furnace minute ({} steps per °C), spent over every {} °C, no relaxation",
            hotfrac_scenario::short_number(n / t.rate_c_per_min),
            t.increment_c
        ),
    };
    let furnace = |to_c, hold, report| Boundary::Furnace {
        to_c,
        rate_c_per_min: t.rate_c_per_min,
        increment_c: t.increment_c,
        hold,
        report,
    };
    let soaked = Until::Soaked {
        tolerance_c: t.soak_tolerance_c,
        max_ticks: crate::treatment::MAX_SOAK_CHUNKS as u64,
    };
    phases.push(Phase {
        name: "heat",
        boundary: furnace(t.target_c, false, "heat"),
        description: format!(
            "no walls; furnace heats the outer particles 25 → {} °C at {} °C/min; {mechanics}",
            t.target_c, t.rate_c_per_min
        ),
        until: Until::FurnaceReached,
        clock: Clock::Thermal,
        stages: thermal.clone(),
    });
    phases.push(Phase {
        name: "soak",
        boundary: furnace(t.target_c, true, "soak"),
        description: format!("furnace held at {} °C", t.target_c),
        until: soaked.clone(),
        clock: Clock::Thermal,
        stages: thermal.clone(),
    });
    if t.cool {
        let room = hotfrac_core::ROOM_TEMPERATURE_C;
        phases.push(Phase {
            name: "cool",
            boundary: furnace(room, false, "cool"),
            description: format!("furnace cools to {room} °C at {} °C/min", t.rate_c_per_min),
            until: Until::FurnaceReached,
            clock: Clock::Thermal,
            stages: thermal.clone(),
        });
        phases.push(Phase {
            name: "cool_soak",
            boundary: furnace(room, true, "cool"),
            description: format!("furnace held at {room} °C"),
            until: soaked,
            clock: Clock::Thermal,
            stages: thermal,
        });
    }
    phases
}

impl Schedule {
    /// The schedule a scenario needs.
    pub fn for_scenario(s: &Scenario) -> Self {
        let every = s.record.every_steps.max(1);
        if let LabTest::Conductivity(k) = &s.test {
            return Self {
                phases: vec![Phase {
                    name: "conduct",
                    boundary: Boundary::HeldBand {
                        hot_c: k.hot_c,
                        fraction: k.hot_band_fraction,
                    },
                    description: format!(
                        "bottom {} of the height held at {} °C, the rest from {} °C, no thermal expansion, insulated sides; {} s of real time in {} increments",
                        k.hot_band_fraction, k.hot_c, k.initial_c, k.duration_s, crate::conduction::CHUNKS
                    ),
                    until: Until::Ticks(crate::conduction::CHUNKS as u64),
                    clock: Clock::Thermal,
                    stages: entries(Clock::Thermal, &[(Stage::Heat, 1), (Stage::Measure, 1)]),
                }],
            };
        }
        match &s.test {
            LabTest::Injection(inj) => return Self::injection(s, inj),
            LabTest::Permeability(k) => return Self::permeability(s, k),
            _ => {}
        }
        let mut phases = Vec::new();
        let lab_test = initial_walls(s);
        phases.extend(furnace_phases(s));
        let heated = s.heat.is_some() && s.treatment.is_some();
        let lab = entries(
            Clock::Mechanical,
            &[
                (Stage::Mechanics, 1),
                (Stage::Measure, every),
                (Stage::StopCheck, every),
            ],
        );
        let mut load = lab.clone();
        load.insert(
            2,
            StageEntry {
                stage: Stage::Snapshot,
                clock: Clock::Mechanical,
                every: every * s.record.frame_every_rows.max(1) as u64,
            },
        );
        let first_walls = if heated {
            WallPlan::PlaceOnSpecimen(lab_test)
        } else {
            WallPlan::Set(lab_test)
        };
        let stop = Until::LabStop {
            post_peak_fraction: s.stop.post_peak_fraction,
            post_peak_min_strain: s.stop.post_peak_min_strain,
            max_strain: s.stop.max_strain,
            max_steps: s.stop.max_steps,
        };
        let (first, second) = match &s.test {
            LabTest::UniaxialCompression(l) => (
                Phase {
                    name: "settle",
                    boundary: Boundary::Mechanical {
                        walls: first_walls,
                        grip_velocity_m_s: None,
                        loading: false,
                    },
                    description: "bottom and top walls fixed, lateral walls removed".into(),
                    until: Until::Ticks(l.settle_steps.max(1)),
                    clock: Clock::Mechanical,
                    stages: lab.clone(),
                },
                Phase {
                    name: "load",
                    boundary: Boundary::Mechanical {
                        walls: WallPlan::Set([
                            WallControl::Fixed,
                            WallControl::Velocity(l.velocity_m_s),
                            WallControl::Absent,
                            WallControl::Absent,
                        ]),
                        grip_velocity_m_s: None,
                        loading: true,
                    },
                    description: format!(
                        "bottom wall fixed, top wall moving down at {} m/s",
                        l.velocity_m_s
                    ),
                    until: stop,
                    clock: Clock::Mechanical,
                    stages: load,
                },
            ),
            LabTest::BiaxialCompression(b) => {
                let servo = WallControl::Servo(b.confining_mpa * 1e6);
                (
                    Phase {
                        name: "consolidate",
                        boundary: Boundary::Mechanical {
                            walls: first_walls,
                            grip_velocity_m_s: None,
                            loading: false,
                        },
                        description: format!(
                            "all four walls servo-controlled to {} MPa",
                            b.confining_mpa
                        ),
                        until: Until::Consolidated {
                            targets_mpa: [b.confining_mpa; 4],
                            tolerance: b.consolidation_tolerance,
                            max_steps: b.consolidation_steps,
                        },
                        clock: Clock::Mechanical,
                        stages: lab.clone(),
                    },
                    Phase {
                        name: "load",
                        boundary: Boundary::Mechanical {
                            walls: WallPlan::Set([
                                WallControl::Fixed,
                                WallControl::Velocity(b.velocity_m_s),
                                servo,
                                servo,
                            ]),
                            grip_velocity_m_s: None,
                            loading: true,
                        },
                        description: format!(
                            "bottom wall fixed, top wall moving down at {} m/s, lateral walls servo at {} MPa",
                            b.velocity_m_s, b.confining_mpa
                        ),
                        until: stop,
                        clock: Clock::Mechanical,
                        stages: load,
                    },
                )
            }
            LabTest::DirectTension(t) => (
                Phase {
                    name: "settle",
                    boundary: Boundary::Mechanical {
                        walls: first_walls,
                        grip_velocity_m_s: None,
                        loading: false,
                    },
                    description: "no walls; grips (bands of particles) held still".into(),
                    until: Until::Ticks(crate::lab::TENSION_SETTLE_STEPS),
                    clock: Clock::Mechanical,
                    stages: lab.clone(),
                },
                Phase {
                    name: "load",
                    boundary: Boundary::Mechanical {
                        walls: WallPlan::Keep,
                        grip_velocity_m_s: Some(t.velocity_m_s),
                        loading: true,
                    },
                    description: format!(
                        "bottom grip fixed, top grip moving up at {} m/s (grip bands {} of the height)",
                        t.velocity_m_s, t.grip_fraction
                    ),
                    until: stop,
                    clock: Clock::Mechanical,
                    stages: load,
                },
            ),
            LabTest::Conductivity(_) | LabTest::Injection(_) | LabTest::Permeability(_) => {
                unreachable!("returned above")
            }
        };
        phases.push(first);
        phases.push(second);
        Self { phases }
    }

    /// Injection (paper §5): the furnace phases of a heated specimen (if any), consolidation
    /// of the walls to σ_y (bottom, top) and σ_x (left, right), then injection with the
    /// mechanics (left out for a rigid rock), the fluid on its cadence, in a scene with heat
    /// the heat and temperature stages every `heat_every_steps`, measuring and the stop rule.
    fn injection(s: &Scenario, inj: &hotfrac_scenario::Injection) -> Self {
        let every = s.record.every_steps.max(1);
        let mut phases = furnace_phases(s);
        let targets = [
            inj.sigma_y_mpa,
            inj.sigma_y_mpa,
            inj.sigma_x_mpa,
            inj.sigma_x_mpa,
        ];
        let walls = targets.map(|t| WallControl::Servo(t * 1e6));
        let heated = s.heat.is_some() && s.treatment.is_some();
        phases.push(Phase {
            name: "consolidate",
            boundary: Boundary::Mechanical {
                walls: if heated {
                    WallPlan::PlaceOnSpecimen(walls)
                } else {
                    WallPlan::Set(walls)
                },
                grip_velocity_m_s: None,
                loading: false,
            },
            description: format!(
                "walls servo-controlled to σ_x = {} MPa (left, right) and σ_y = {} MPa (bottom, top), borehole closed",
                inj.sigma_x_mpa, inj.sigma_y_mpa
            ),
            until: Until::Consolidated {
                targets_mpa: targets,
                tolerance: inj.consolidation_tolerance,
                max_steps: inj.consolidation_steps,
            },
            clock: Clock::Mechanical,
            stages: entries(
                Clock::Mechanical,
                &[(Stage::Mechanics, 1), (Stage::StopCheck, every)],
            ),
        });
        let mut stages = Vec::new();
        if !inj.rigid {
            stages.push((Stage::Mechanics, 1));
        }
        stages.push((Stage::Fluid, inj.fluid_every_steps.max(1)));
        if s.heat.is_some() {
            // The thermal clock follows the mechanical one (MODEL §6): conduction and
            // convection, then the temperatures reach the rock; advection runs in the fluid
            // stage over the fluid's own steps.
            let n = inj.heat_every_steps.max(1);
            stages.extend([(Stage::Heat, n), (Stage::Temperature, n)]);
        }
        stages.extend([
            (Stage::Measure, every),
            (
                Stage::Snapshot,
                every * s.record.frame_every_rows.max(1) as u64,
            ),
            (Stage::StopCheck, every),
        ]);
        let source = match inj.source {
            InjectionSource::Rate(q) => format!("fed at {q} m³/s per metre"),
            InjectionSource::Pressure(p) => format!("held at {p} Pa"),
        };
        phases.push(Phase {
            name: "inject",
            boundary: Boundary::Injection { source: inj.source },
            description: format!(
                "walls servo as before, borehole of radius {} m {source}{}",
                inj.borehole_radius_m,
                if inj.rigid {
                    "; the rock frozen (no mechanics stage)"
                } else {
                    ""
                }
            ),
            until: Until::Stabilised {
                tolerance: inj.stable_tolerance,
                mean_tolerance: inj.stable_mean_tolerance,
                window_s: inj.stable_window_s,
                max_time_s: inj.max_time_s,
            },
            clock: Clock::Mechanical,
            stages: entries(Clock::Mechanical, &stages),
        });
        Self { phases }
    }

    /// The constant-head permeability test (Eq. 29): one phase on the fluid clock with the
    /// rock frozen.
    fn permeability(s: &Scenario, k: &hotfrac_scenario::Permeability) -> Self {
        let every = s.record.every_steps.max(1);
        Self {
            phases: vec![Phase {
                name: "flow",
                boundary: Boundary::HeldPressures {
                    bottom_pa: k.bottom_pressure_pa,
                    top_pa: k.top_pressure_pa,
                    step_s: k.step_s,
                },
                description: format!(
                    "bottom held at {} Pa, top at {} Pa, sides impermeable, the rock frozen; fluid steps of {} s",
                    k.bottom_pressure_pa, k.top_pressure_pa, k.step_s
                ),
                until: Until::SteadyFlow {
                    tolerance: k.steady_tolerance,
                    max_time_s: k.max_time_s,
                },
                clock: Clock::Fluid,
                stages: entries(
                    Clock::Fluid,
                    &[(Stage::Fluid, 1), (Stage::Measure, every), (Stage::StopCheck, every)],
                ),
            }],
        }
    }

    /// Whether any phase schedules `stage`.
    pub fn has(&self, stage: Stage) -> bool {
        self.phases
            .iter()
            .any(|p| p.stages.iter().any(|e| e.stage == stage))
    }

    /// A copy without `stage` in any phase (for tests and experiments: what is not scheduled
    /// does not run).
    pub fn without(&self, stage: Stage) -> Self {
        let mut s = self.clone();
        for p in &mut s.phases {
            p.stages.retain(|e| e.stage != stage);
        }
        s
    }

    /// The printed form: a line per phase, then a line per stage of it.
    pub fn lines(&self) -> Vec<String> {
        let mut v = Vec::new();
        for (k, p) in self.phases.iter().enumerate() {
            v.push(format!(
                "phase {}: {:<12} {}; until {} (clock {})",
                k + 1,
                p.name,
                p.description,
                p.until,
                p.clock.name()
            ));
            for e in &p.stages {
                v.push(format!(
                    "  stage {:<11} every {} {} tick(s)",
                    e.stage.name(),
                    e.every,
                    e.clock.name()
                ));
            }
        }
        v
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
        assert_eq!(sch.phases.len(), 2);
        let names: Vec<&str> = sch.phases[1]
            .stages
            .iter()
            .map(|e| e.stage.name())
            .collect();
        assert_eq!(names, ["mechanics", "measure", "snapshot", "stop_check"]);
        for st in [Stage::Heat, Stage::Temperature, Stage::Relax] {
            assert!(!sch.has(st), "{} scheduled in a lab test", st.name());
        }
        let load = &sch.phases[1];
        assert!(load.runs(Stage::Mechanics, 7));
        assert!(!load.runs(Stage::Measure, 7));
        assert!(load.runs(Stage::Measure, 2 * s.record.every_steps));
        let text = sch.to_string();
        assert!(text.contains("phase 2: load"), "{text}");
    }

    #[test]
    fn a_treated_scene_schedules_the_furnace_phases_first_on_the_thermal_clock() {
        let s = Scenario {
            heat: Some(Default::default()),
            treatment: Some(hotfrac_scenario::Treatment {
                cool: true,
                ..Default::default()
            }),
            ..Scenario::default()
        };
        let sch = Schedule::for_scenario(&s);
        let names: Vec<&str> = sch.phases.iter().map(|p| p.name).collect();
        assert_eq!(
            names,
            ["heat", "soak", "cool", "cool_soak", "settle", "load"]
        );
        assert!(sch.phases[..4].iter().all(|p| p.clock == Clock::Thermal));
        assert!(matches!(
            sch.phases[4].boundary,
            Boundary::Mechanical {
                walls: WallPlan::PlaceOnSpecimen(_),
                ..
            }
        ));
        assert!(!sch.without(Stage::Relax).has(Stage::Relax));
    }
}
