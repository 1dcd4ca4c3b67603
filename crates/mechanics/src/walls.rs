//! Rigid frictionless walls with velocity or servo stress control (MODEL §2, §8).
//!
//! A wall is an axis-aligned line. A disc touching it gets a linear normal force
//! k_w δ with k_w = 2 E t (the stiffness of a disc of radius r against a rigid plane at
//! L = r, D = 2r in k = E D t / L), δ = r − distance. The servo moves the wall with
//! v = G (σ_measured − σ_target), G = α A/(k_total dt) with α = 0.5 (PFC's servo), clamped to
//! a maximum speed, so that σ_measured follows σ_target. k_total is the touching discs'
//! stiffness plus [`Wall::extra_stiffness`] (what else the wall bounds: the rim fluid of an
//! injection scene). Without it a wall that touches no disc had the gain of k = 0 and moved at
//! the maximum speed, in and out, against a fluid whose pressure it changes by K_f dV/V.

use hotfrac_core::Real;
use serde::{Deserialize, Serialize};

/// Which side of the specimen a wall bounds.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Side {
    /// y = ymin, particles above.
    Bottom,
    /// y = ymax, particles below.
    Top,
    /// x = xmin, particles to the right.
    Left,
    /// x = xmax, particles to the left.
    Right,
}

impl Side {
    /// All four sides in the fixed order used for reports.
    pub const ALL: [Side; 4] = [Side::Bottom, Side::Top, Side::Left, Side::Right];

    /// Index 0..4.
    pub fn index(self) -> usize {
        match self {
            Side::Bottom => 0,
            Side::Top => 1,
            Side::Left => 2,
            Side::Right => 3,
        }
    }

    /// +1 if particles lie on the positive side of the wall coordinate.
    pub fn inward(self) -> Real {
        match self {
            Side::Bottom | Side::Left => 1.0,
            Side::Top | Side::Right => -1.0,
        }
    }

    /// True for walls whose coordinate is y.
    pub fn is_horizontal(self) -> bool {
        matches!(self, Side::Bottom | Side::Top)
    }
}

/// How a wall moves.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum WallControl {
    /// The wall is not there.
    Absent,
    /// Fixed in place.
    Fixed,
    /// Moves with a constant velocity along its normal, m/s, positive = inward (compressing).
    Velocity(Real),
    /// Servo-controlled to hold a normal stress, Pa, compression positive.
    Servo(Real),
}

/// One wall's state.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Wall {
    /// Side.
    pub side: Side,
    /// Control.
    pub control: WallControl,
    /// Coordinate (y for top/bottom, x for left/right), m.
    pub position: Real,
    /// Velocity along the coordinate axis, m/s.
    pub velocity: Real,
    /// Total force the wall exerts on the particles along its inward normal, N/m (≥ 0).
    pub force: Real,
    /// Number of discs touching the wall at the last step.
    pub contacts: u32,
    /// Sum of the touching discs' wall stiffnesses at the last step, N/m².
    pub stiffness: Real,
    /// Total displacement along its inward normal since the start, m.
    pub displacement: Real,
    /// Stiffness of what else the wall bounds besides the discs (the fluid of a rim between
    /// the specimen and the walls, set by the coupler), N/m²: added to the contacts' in the
    /// servo gain, so that a wall held by a stiff fluid moves by α × the force error / the
    /// whole stiffness per step instead of at the maximum speed (module docs).
    #[serde(default)]
    pub extra_stiffness: Real,
}

/// The four walls and the servo settings.
#[derive(Clone, Debug, serde::Serialize, serde::Deserialize)]
pub struct WallSet {
    /// Walls indexed by [`Side::index`].
    pub walls: [Wall; 4],
    /// Servo relaxation factor α of PFC's servo, dimensionless. Default 0.5.
    pub servo_alpha: Real,
    /// Maximum servo speed, m/s. Default 1 (20× the loading speed of the lab scenes).
    pub servo_max_speed: Real,
}

impl WallSet {
    /// Walls at the box `[xmin, ymin, xmax, ymax]` with the given controls.
    pub fn new(bounds: [Real; 4], controls: [WallControl; 4]) -> Self {
        let pos = [bounds[1], bounds[3], bounds[0], bounds[2]];
        let walls = std::array::from_fn(|k| Wall {
            side: Side::ALL[k],
            control: controls[k],
            position: pos[k],
            velocity: 0.0,
            force: 0.0,
            contacts: 0,
            stiffness: 0.0,
            displacement: 0.0,
            extra_stiffness: 0.0,
        });
        Self {
            walls,
            servo_alpha: 0.5,
            servo_max_speed: 1.0,
        }
    }

    /// The wall on `side`.
    pub fn get(&self, side: Side) -> &Wall {
        &self.walls[side.index()]
    }

    /// Mutable wall on `side`.
    pub fn get_mut(&mut self, side: Side) -> &mut Wall {
        &mut self.walls[side.index()]
    }

    /// Current specimen box from the walls `[xmin, ymin, xmax, ymax]`.
    pub fn bounds(&self) -> [Real; 4] {
        [
            self.walls[2].position,
            self.walls[0].position,
            self.walls[3].position,
            self.walls[1].position,
        ]
    }

    /// Set wall velocities from their controls (servo law), before moving them.
    pub fn control(&mut self, dt: Real) {
        let b = self.bounds();
        for w in &mut self.walls {
            let length = if w.side.is_horizontal() {
                b[2] - b[0]
            } else {
                b[3] - b[1]
            };
            let inward_v = match w.control {
                WallControl::Absent | WallControl::Fixed => 0.0,
                WallControl::Velocity(v) => v,
                WallControl::Servo(target) => {
                    let sigma = w.force / length.max(1e-12);
                    let k = (w.stiffness + w.extra_stiffness).max(1e-30);
                    let g = self.servo_alpha * length / (k * dt);
                    (g * (target - sigma)).clamp(-self.servo_max_speed, self.servo_max_speed)
                }
            };
            w.velocity = inward_v * w.side.inward();
        }
    }

    /// Move walls by one step.
    pub fn advance(&mut self, dt: Real) {
        for w in &mut self.walls {
            w.position += w.velocity * dt;
            w.displacement += w.velocity * w.side.inward() * dt;
        }
    }

    /// Normal stress on the wall (force / current length), Pa, compression positive.
    pub fn stress(&self, side: Side) -> Real {
        let b = self.bounds();
        let w = self.get(side);
        let length = if side.is_horizontal() {
            b[2] - b[0]
        } else {
            b[3] - b[1]
        };
        w.force / length
    }
}
