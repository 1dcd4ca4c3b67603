//! # hotfrac-packing
//!
//! Particle assemblies for hotfrac (MODEL §1, PFC-style after Potyondy & Cundall 2004):
//!
//! * [`random_dense`] — the PFC procedure: discs with radii uniform in `[R_min, ratio·R_min]`,
//!   generated at reduced size, grown inside frictionless rigid walls, relaxed to a small
//!   isotropic stress, floaters removed by small radius growth, bonds installed (see [`random`]).
//! * [`hex_lattice`] — a regular hexagonal lattice of equal touching discs (exact checks).
//! * [`from_discs`] — an imported table of discs `(x, y, r)`.
//!
//! All three install bonds with one gap rule, [`install_bonds`]: a bond at every pair whose gap
//! `g0 = |x_i − x_j| − r_i − r_j` is below `rel_tol · (r_i + r_j)/2` (overlaps, `g0 < 0`, are
//! always bonded). The gap at creation is kept ([`Packing::bond_gap`]) so a bond is unstressed in
//! the packed state (MODEL §2). The borehole is cut with [`Packing::cut_disc`].
//!
//! ```
//! use hotfrac_packing::{hex_lattice, random_dense, RandomPackingParams};
//!
//! // 2 mm x 2 mm of touching 0.1 mm discs.
//! let hex = hex_lattice(2e-3, 2e-3, 1e-4, 1e-6);
//! hex.assert_well_formed();
//! assert!(hex.bonds.len() > 2 * hex.pos.len());
//!
//! // A small random packing (a few hundred discs), relaxed to 1 MPa.
//! let p = RandomPackingParams { width: 10e-3, height: 10e-3, r_min: 0.25e-3, ..Default::default() };
//! let pk = random_dense(&p).unwrap();
//! pk.assert_well_formed();
//! assert!((pk.porosity - 0.16).abs() < 0.03);
//! ```

pub mod random;

use hotfrac_core::Vec2;
use hotfrac_neighbors::{BroadPhase, CellList};
use serde::{Deserialize, Serialize};

pub use random::{random_dense, random_dense_with_report, PackingReport, RandomPackingParams};

/// A bonded particle assembly.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct Packing {
    /// Disc centres (m).
    pub pos: Vec<Vec2>,
    /// Disc radii at room temperature (m).
    pub radius: Vec<f64>,
    /// Bonded pairs (i < j, sorted).
    pub bonds: Vec<(u32, u32)>,
    /// Gap at bond creation g0 = |x_i-x_j| - r_i - r_j (negative = overlap), same order as
    /// `bonds`.
    pub bond_gap: Vec<f64>,
    /// Specimen box [xmin, ymin, xmax, ymax] (walls during packing).
    pub bounds: [f64; 4],
    /// Porosity 1 - Σπr²/box area at the end of packing.
    pub porosity: f64,
    /// Seed the packing was made from (0 for deterministic constructions).
    pub seed: u64,
}

/// Errors of the packing constructors.
#[derive(thiserror::Error, Debug)]
pub enum PackingError {
    /// A parameter is out of its allowed range.
    #[error("invalid packing parameter `{field}` = {value}: {allowed}")]
    InvalidParam {
        /// The field of [`RandomPackingParams`].
        field: &'static str,
        /// Its value.
        value: f64,
        /// What is allowed.
        allowed: &'static str,
    },
    /// An imported disc is invalid.
    #[error("invalid disc #{index}: {reason}")]
    InvalidDisc {
        /// Index of the disc in the input.
        index: usize,
        /// What is wrong with it.
        reason: String,
    },
    /// A stage of the packing procedure did not reach its target.
    #[error("packing did not converge in stage `{stage}`: {detail}")]
    NotConverged {
        /// The stage (`"stress"`, …).
        stage: &'static str,
        /// How far from the target it ended.
        detail: String,
    },
}

/// The gap rule shared by every constructor: a bond at every pair (i < j) with
/// `|x_i − x_j| − r_i − r_j < rel_tol · (r_i + r_j)/2`. Returns the sorted pairs and their gaps
/// at creation.
pub fn install_bonds(pos: &[Vec2], radius: &[f64], rel_tol: f64) -> (Vec<(u32, u32)>, Vec<f64>) {
    assert_eq!(pos.len(), radius.len(), "pos and radius lengths differ");
    assert!(
        rel_tol.is_finite() && rel_tol >= 0.0,
        "rel_tol must be finite and ≥ 0"
    );
    let r_max = radius.iter().copied().fold(0.0f64, f64::max);
    // Candidates: |x_i - x_j| < r_i + r_j + rel_tol·r_max ⊇ the gap rule.
    let margin = 0.5 * rel_tol * r_max * (1.0 + 1e-9) + 1e-300;
    let mut cand = Vec::new();
    CellList::new().find_pairs(pos, radius, margin, &mut cand);
    let mut bonds = Vec::with_capacity(cand.len());
    let mut gaps = Vec::with_capacity(cand.len());
    for (i, j) in cand {
        let (ri, rj) = (radius[i as usize], radius[j as usize]);
        let gap = (pos[j as usize] - pos[i as usize]).length() - ri - rj;
        if gap < rel_tol * 0.5 * (ri + rj) {
            bonds.push((i, j));
            gaps.push(gap);
        }
    }
    (bonds, gaps)
}

fn box_porosity(radius: &[f64], bounds: [f64; 4]) -> f64 {
    let area = (bounds[2] - bounds[0]) * (bounds[3] - bounds[1]);
    let solid: f64 = radius.iter().map(|r| std::f64::consts::PI * r * r).sum();
    if area > 0.0 {
        1.0 - solid / area
    } else {
        0.0
    }
}

/// A hexagonal lattice of equal touching discs of `radius` filling the box `[0, width] ×
/// [0, height]` (every disc lies inside), bonded with [`install_bonds`] at `gap_tolerance`
/// (must be > 0 for touching discs to bond: their gap is 0 up to round-off). Interior discs get
/// 6 bonds. Rows are `√3·radius` apart, odd rows shifted by `radius`.
pub fn hex_lattice(width: f64, height: f64, radius: f64, gap_tolerance: f64) -> Packing {
    assert!(radius > 0.0 && radius.is_finite(), "radius must be > 0");
    assert!(
        width >= 2.0 * radius && height >= 2.0 * radius,
        "box smaller than one disc"
    );
    let dy = 3f64.sqrt() * radius;
    let eps = 1e-9 * radius;
    let mut pos = Vec::new();
    let mut row = 0usize;
    loop {
        let y = radius + row as f64 * dy;
        if y > height - radius + eps {
            break;
        }
        let mut k = 0usize;
        loop {
            let x = radius + (row % 2) as f64 * radius + 2.0 * radius * k as f64;
            if x > width - radius + eps {
                break;
            }
            pos.push(Vec2::new(x, y));
            k += 1;
        }
        row += 1;
    }
    let radii = vec![radius; pos.len()];
    let (bonds, bond_gap) = install_bonds(&pos, &radii, gap_tolerance);
    // The box is the lattice's own extent (walls touch the outer discs), not the requested
    // size, so a loading wall starts in contact.
    let xmax = pos.iter().fold(0.0f64, |a, p| a.max(p.x)) + radius;
    let ymax = pos.iter().fold(0.0f64, |a, p| a.max(p.y)) + radius;
    let bounds = [0.0, 0.0, xmax.max(2.0 * radius), ymax.max(2.0 * radius)];
    Packing {
        porosity: box_porosity(&radii, bounds),
        pos,
        radius: radii,
        bonds,
        bond_gap,
        bounds,
        seed: 0,
    }
}

/// A packing from an imported table of discs. Validates every disc (finite centre, finite
/// radius > 0); the bounds are the bounding box of the discs (centre ± radius) and the porosity
/// is taken over that box. Bonds by [`install_bonds`] at `bond_gap_tolerance`.
pub fn from_discs(
    pos: Vec<Vec2>,
    radius: Vec<f64>,
    bond_gap_tolerance: f64,
    seed: u64,
) -> Result<Packing, PackingError> {
    if pos.len() != radius.len() {
        return Err(PackingError::InvalidDisc {
            index: pos.len().min(radius.len()),
            reason: format!(
                "{} positions but {} radii: the table must give both for each disc",
                pos.len(),
                radius.len()
            ),
        });
    }
    if !(bond_gap_tolerance.is_finite() && bond_gap_tolerance >= 0.0) {
        return Err(PackingError::InvalidParam {
            field: "bond_gap_tolerance",
            value: bond_gap_tolerance,
            allowed: "finite and >= 0",
        });
    }
    let mut bounds = [
        f64::INFINITY,
        f64::INFINITY,
        f64::NEG_INFINITY,
        f64::NEG_INFINITY,
    ];
    for (index, (x, &r)) in pos.iter().zip(&radius).enumerate() {
        if !x.is_finite() {
            return Err(PackingError::InvalidDisc {
                index,
                reason: format!("centre ({}, {}) is not finite", x.x, x.y),
            });
        }
        if !(r.is_finite() && r > 0.0) {
            return Err(PackingError::InvalidDisc {
                index,
                reason: format!("radius {r} must be finite and > 0"),
            });
        }
        bounds = [
            bounds[0].min(x.x - r),
            bounds[1].min(x.y - r),
            bounds[2].max(x.x + r),
            bounds[3].max(x.y + r),
        ];
    }
    if pos.is_empty() {
        bounds = [0.0; 4];
    }
    let (bonds, bond_gap) = install_bonds(&pos, &radius, bond_gap_tolerance);
    Ok(Packing {
        porosity: box_porosity(&radius, bounds),
        pos,
        radius,
        bonds,
        bond_gap,
        bounds,
        seed,
    })
}

impl Packing {
    /// Number of particles.
    pub fn len(&self) -> usize {
        self.pos.len()
    }

    /// True if there are no particles.
    pub fn is_empty(&self) -> bool {
        self.pos.is_empty()
    }

    /// Remove every particle whose centre is strictly inside the disc (`|x − centre| < radius`,
    /// the borehole), with its bonds; the remaining particles keep their order and the bond
    /// indices are remapped (the list stays sorted). Bounds and porosity are left as packed.
    pub fn cut_disc(&mut self, centre: Vec2, radius: f64) {
        let n = self.pos.len();
        let mut new_index = vec![u32::MAX; n];
        let mut k = 0u32;
        for (i, ni) in new_index.iter_mut().enumerate() {
            if (self.pos[i] - centre).length() >= radius {
                *ni = k;
                self.pos[k as usize] = self.pos[i];
                self.radius[k as usize] = self.radius[i];
                k += 1;
            }
        }
        self.pos.truncate(k as usize);
        self.radius.truncate(k as usize);
        let mut m = 0;
        for b in 0..self.bonds.len() {
            let (i, j) = self.bonds[b];
            let (ni, nj) = (new_index[i as usize], new_index[j as usize]);
            if ni != u32::MAX && nj != u32::MAX {
                self.bonds[m] = (ni, nj);
                self.bond_gap[m] = self.bond_gap[b];
                m += 1;
            }
        }
        self.bonds.truncate(m);
        self.bond_gap.truncate(m);
    }

    /// Number of bonds of each particle (every contact of a packed assembly is bonded, so this
    /// is the bond coordination number).
    pub fn contact_counts(&self) -> Vec<u32> {
        let mut c = vec![0u32; self.pos.len()];
        for &(i, j) in &self.bonds {
            c[i as usize] += 1;
            c[j as usize] += 1;
        }
        c
    }

    /// Mean bond coordination number `2·bonds / particles` (0 if empty).
    pub fn mean_coordination(&self) -> f64 {
        if self.pos.is_empty() {
            0.0
        } else {
            2.0 * self.bonds.len() as f64 / self.pos.len() as f64
        }
    }

    /// Panics with a description unless the packing is well formed: as many radii and positions,
    /// finite centres, finite radii > 0, bonds sorted with i < j, no duplicates, indices in range,
    /// one finite gap per bond, finite bounds with xmin < xmax and ymin < ymax (if not empty),
    /// finite porosity.
    pub fn assert_well_formed(&self) {
        let n = self.pos.len();
        assert_eq!(
            n,
            self.radius.len(),
            "{n} positions but {} radii",
            self.radius.len()
        );
        for i in 0..n {
            assert!(self.pos[i].is_finite(), "particle {i}: non-finite centre");
            let r = self.radius[i];
            assert!(
                r.is_finite() && r > 0.0,
                "particle {i}: radius {r} not finite > 0"
            );
        }
        assert_eq!(
            self.bonds.len(),
            self.bond_gap.len(),
            "{} bonds but {} gaps",
            self.bonds.len(),
            self.bond_gap.len()
        );
        for (b, &(i, j)) in self.bonds.iter().enumerate() {
            assert!(i < j, "bond {b}: ({i}, {j}) is not i < j");
            assert!(
                (j as usize) < n,
                "bond {b}: index {j} out of range (n = {n})"
            );
            assert!(self.bond_gap[b].is_finite(), "bond {b}: non-finite gap");
            if b > 0 {
                assert!(
                    self.bonds[b - 1] < (i, j),
                    "bonds not sorted/unique at {b}: {:?} then {:?}",
                    self.bonds[b - 1],
                    (i, j)
                );
            }
        }
        if n > 0 {
            let bb = self.bounds;
            assert!(bb.iter().all(|v| v.is_finite()), "non-finite bounds {bb:?}");
            assert!(bb[0] < bb[2] && bb[1] < bb[3], "empty bounds {bb:?}");
        }
        assert!(self.porosity.is_finite(), "non-finite porosity");
    }
}
