//! What the hydraulics sees of the solid: plain slices, never the mechanics world.
//!
//! The coupler fills a [`HydraulicInput`] from the mechanics each fluid step: particle
//! positions and radii, the particle pairs with their kind ([`PairKind`]), the compressive
//! normal force of closed pairs and the gap of open ones, the normal stiffness of each pair
//! (for F0 of Eq. 17), the walls as an axis-aligned box and the borehole.

use crate::HydraulicError;
use hotfrac_core::{Real, Vec2};
use serde::{Deserialize, Serialize};

/// What a particle pair is, for the fluid.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum PairKind {
    /// An intact (possibly damaged) bond: closed, aperture by Eq. 17 from its compressive force.
    Bonded,
    /// An unbonded contact in touch: closed, aperture by Eq. 17.
    Contact,
    /// A broken bond or a near pair not in touch: open by its gap g, aperture w0 + g; an edge of
    /// the domain graph only while g < the cut-off gap.
    Open,
}

/// The particle pairs, structure of arrays, **sorted by (i, j) with i < j** (no duplicates).
#[derive(Clone, Copy, Debug)]
pub struct PairView<'a> {
    /// First particle of each pair.
    pub i: &'a [u32],
    /// Second particle (> i).
    pub j: &'a [u32],
    /// Kind of each pair.
    pub kind: &'a [PairKind],
    /// Compressive normal force of closed pairs, N per metre of thickness (≥ 0; a tensile
    /// force counts as 0); not read for open pairs.
    pub normal_force: &'a [Real],
    /// Gap of open pairs, m (≥ 0, centre distance minus the radii, Eq. 28's D_n); not read for
    /// closed pairs.
    pub gap: &'a [Real],
    /// Normal stiffness k_n of each pair, N/m per metre of thickness (F0 = k_n w0 / 2, Eq. 17).
    pub normal_stiffness: &'a [Real],
}

impl PairView<'_> {
    /// Number of pairs.
    pub fn len(&self) -> usize {
        self.i.len()
    }

    /// Whether there are no pairs.
    pub fn is_empty(&self) -> bool {
        self.i.is_empty()
    }

    /// Index of pair (a, b) (either order), by binary search.
    pub fn find(&self, a: u32, b: u32) -> Option<usize> {
        let key = if a < b { (a, b) } else { (b, a) };
        let mut lo = 0usize;
        let mut hi = self.i.len();
        while lo < hi {
            let mid = (lo + hi) / 2;
            let k = (self.i[mid], self.j[mid]);
            if k < key {
                lo = mid + 1;
            } else if k > key {
                hi = mid;
            } else {
                return Some(mid);
            }
        }
        None
    }
}

/// The walls as an axis-aligned box [xmin, xmax] × [ymin, ymax], m.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct WallBox {
    /// Left wall x, m.
    pub xmin: Real,
    /// Bottom wall y, m.
    pub ymin: Real,
    /// Right wall x, m.
    pub xmax: Real,
    /// Top wall y, m.
    pub ymax: Real,
}

/// The borehole: a circular hole at `centre` of `radius` (m). The caller removes the particles
/// inside it; the domain containing the centre is the borehole domain (porosity 1).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Borehole {
    /// Centre, m.
    pub centre: Vec2,
    /// Radius, m.
    pub radius: Real,
}

/// Everything the hydraulics reads from the solid for one step.
#[derive(Clone, Copy, Debug)]
pub struct HydraulicInput<'a> {
    /// Particle centres, m.
    pub pos: &'a [Vec2],
    /// Particle radii, m.
    pub radius: &'a [Real],
    /// Particle temperatures, °C (for φ_T of Eq. 22), or none (25 °C).
    pub temperature: Option<&'a [Real]>,
    /// The pairs.
    pub pairs: PairView<'a>,
    /// The walls, or none (then no wall boundary applies).
    pub walls: Option<WallBox>,
    /// The borehole, or none.
    pub borehole: Option<Borehole>,
}

impl HydraulicInput<'_> {
    /// Check lengths, indices, the (i, j) order of the pairs and finiteness.
    pub fn validate(&self) -> Result<(), HydraulicError> {
        let n = self.pos.len();
        let bad = |what: String| Err(HydraulicError::Inconsistent { what });
        if self.radius.len() != n {
            return bad(format!("{n} positions, {} radii", self.radius.len()));
        }
        if let Some(t) = self.temperature {
            if t.len() != n {
                return bad(format!("{n} positions, {} temperatures", t.len()));
            }
        }
        let p = &self.pairs;
        let m = p.i.len();
        if p.j.len() != m
            || p.kind.len() != m
            || p.normal_force.len() != m
            || p.gap.len() != m
            || p.normal_stiffness.len() != m
        {
            return bad(format!(
                "pairs: {} i, {} j, {} kinds, {} forces, {} gaps, {} stiffnesses",
                m,
                p.j.len(),
                p.kind.len(),
                p.normal_force.len(),
                p.gap.len(),
                p.normal_stiffness.len()
            ));
        }
        for k in 0..m {
            if p.i[k] >= p.j[k] || p.j[k] as usize >= n {
                return bad(format!(
                    "pair {k} = ({}, {}) among {n} particles (need i < j < n)",
                    p.i[k], p.j[k]
                ));
            }
            if k > 0 && (p.i[k - 1], p.j[k - 1]) >= (p.i[k], p.j[k]) {
                return bad(format!("pairs not sorted by (i, j) at {k}"));
            }
        }
        for (k, (q, r)) in self.pos.iter().zip(self.radius).enumerate() {
            if !(q.is_finite() && *r > 0.0 && r.is_finite()) {
                return bad(format!("particle {k}: position {q}, radius {r}"));
            }
        }
        Ok(())
    }
}
