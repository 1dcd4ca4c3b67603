//! Owned inputs for the tests: a particle set and its pairs.
#![allow(dead_code)]

use hotfrac_core::{Real, Vec2};
use hotfrac_hydraulics::*;

/// Particles and pairs owned, to borrow as a [`HydraulicInput`].
#[derive(Clone, Debug, Default)]
pub struct Scene {
    pub pos: Vec<Vec2>,
    pub radius: Vec<Real>,
    pub i: Vec<u32>,
    pub j: Vec<u32>,
    pub kind: Vec<PairKind>,
    pub force: Vec<Real>,
    pub gap: Vec<Real>,
    pub kn: Vec<Real>,
    pub walls: Option<WallBox>,
    pub borehole: Option<Borehole>,
}

impl Scene {
    pub fn input(&self) -> HydraulicInput<'_> {
        HydraulicInput {
            pos: &self.pos,
            radius: &self.radius,
            temperature: None,
            pairs: PairView {
                i: &self.i,
                j: &self.j,
                kind: &self.kind,
                normal_force: &self.force,
                gap: &self.gap,
                normal_stiffness: &self.kn,
            },
            walls: self.walls,
            borehole: self.borehole,
        }
    }

    /// Pairs from (a, b) with a kind, sorted.
    pub fn set_pairs(&mut self, mut pairs: Vec<(u32, u32, PairKind)>) {
        for p in pairs.iter_mut() {
            if p.0 > p.1 {
                std::mem::swap(&mut p.0, &mut p.1);
            }
        }
        pairs.sort_by_key(|p| (p.0, p.1));
        pairs.dedup_by_key(|p| (p.0, p.1));
        self.i = pairs.iter().map(|p| p.0).collect();
        self.j = pairs.iter().map(|p| p.1).collect();
        self.kind = pairs.iter().map(|p| p.2).collect();
        let m = pairs.len();
        self.force = vec![0.0; m];
        self.gap = vec![0.0; m];
        self.kn = vec![1e9; m];
    }

    /// Index of pair (a, b).
    pub fn pair(&self, a: u32, b: u32) -> usize {
        self.input().pairs.find(a, b).expect("pair exists")
    }

    /// Open pair k by gap g.
    pub fn open(&mut self, k: usize, g: Real) {
        self.kind[k] = PairKind::Open;
        self.gap[k] = g;
    }

    /// A hexagonal lattice of touching discs, all bonded, walls touching the outer discs.
    pub fn hex(width: Real, height: Real, r: Real) -> Self {
        let p = hotfrac_packing::hex_lattice(width, height, r, 1e-6);
        let mut s = Scene {
            pos: p.pos.clone(),
            radius: p.radius.clone(),
            walls: Some(WallBox {
                xmin: p.bounds[0],
                ymin: p.bounds[1],
                xmax: p.bounds[2],
                ymax: p.bounds[3],
            }),
            ..Scene::default()
        };
        s.set_pairs(
            p.bonds
                .iter()
                .map(|&(a, b)| (a, b, PairKind::Bonded))
                .collect(),
        );
        s
    }

    /// A square lattice of nx × ny touching discs of radius r, bonded to right and upper
    /// neighbours (square domains), walls touching the outer discs.
    pub fn square(nx: usize, ny: usize, r: Real) -> Self {
        let mut s = Scene::default();
        for y in 0..ny {
            for x in 0..nx {
                s.pos
                    .push(Vec2::new(r + 2.0 * r * x as Real, r + 2.0 * r * y as Real));
                s.radius.push(r);
            }
        }
        let mut pairs = Vec::new();
        for y in 0..ny {
            for x in 0..nx {
                let p = (y * nx + x) as u32;
                if x + 1 < nx {
                    pairs.push((p, p + 1, PairKind::Bonded));
                }
                if y + 1 < ny {
                    pairs.push((p, p + nx as u32, PairKind::Bonded));
                }
            }
        }
        s.set_pairs(pairs);
        s.walls = Some(WallBox {
            xmin: 0.0,
            ymin: 0.0,
            xmax: 2.0 * r * nx as Real,
            ymax: 2.0 * r * ny as Real,
        });
        s
    }

    /// Remove the particles whose centres lie within `radius` of `centre` (the caller's part of
    /// a borehole), renumber the pairs, and record the borehole.
    pub fn cut_borehole(&mut self, centre: Vec2, radius: Real) {
        let keep: Vec<bool> = self
            .pos
            .iter()
            .map(|p| p.distance(centre) >= radius)
            .collect();
        let mut new_id = vec![u32::MAX; self.pos.len()];
        let mut n = 0u32;
        for (k, &kp) in keep.iter().enumerate() {
            if kp {
                new_id[k] = n;
                n += 1;
            }
        }
        self.pos = self
            .pos
            .iter()
            .zip(&keep)
            .filter(|(_, &k)| k)
            .map(|(p, _)| *p)
            .collect();
        self.radius = self
            .radius
            .iter()
            .zip(&keep)
            .filter(|(_, &k)| k)
            .map(|(p, _)| *p)
            .collect();
        let pairs: Vec<(u32, u32, PairKind)> = (0..self.i.len())
            .filter(|&k| keep[self.i[k] as usize] && keep[self.j[k] as usize])
            .map(|k| {
                (
                    new_id[self.i[k] as usize],
                    new_id[self.j[k] as usize],
                    self.kind[k],
                )
            })
            .collect();
        self.set_pairs(pairs);
        self.borehole = Some(Borehole { centre, radius });
    }

    /// Open every pair crossing the horizontal line y = `y` with x in [x0, x1] by `gap`.
    pub fn open_crack(&mut self, y: Real, x0: Real, x1: Real, gap: Real) -> usize {
        let mut count = 0;
        for k in 0..self.i.len() {
            let (a, b) = (self.pos[self.i[k] as usize], self.pos[self.j[k] as usize]);
            let crosses = (a.y - y) * (b.y - y) < 0.0;
            let x = 0.5 * (a.x + b.x);
            if crosses && x >= x0 && x <= x1 {
                self.open(k, gap);
                count += 1;
            }
        }
        count
    }
}

/// Four discs of radius r: a rhombus of two equilateral triangles sharing edge 1–2.
pub fn rhombus(r: Real) -> Scene {
    let h = 3f64.sqrt() * r;
    let mut s = Scene {
        pos: vec![
            Vec2::new(0.0, 0.0),
            Vec2::new(2.0 * r, 0.0),
            Vec2::new(r, h),
            Vec2::new(3.0 * r, h),
        ],
        radius: vec![r; 4],
        ..Scene::default()
    };
    s.set_pairs(vec![
        (0, 1, PairKind::Contact),
        (0, 2, PairKind::Contact),
        (1, 2, PairKind::Contact),
        (1, 3, PairKind::Contact),
        (2, 3, PairKind::Contact),
    ]);
    s
}

/// The fluid of `scene` with `params`, default (impermeable, no-wall) conditions and a closed
/// borehole.
pub fn closed(params: HydraulicParameters, scene: &Scene) -> Hydraulics {
    Hydraulics::new(
        params,
        WallConditions::default(),
        BoreholeDrive::Closed,
        &scene.input(),
    )
    .expect("a valid scene")
}

/// The live domains of `h`, in slot order.
pub fn domains(h: &Hydraulics) -> Vec<u32> {
    (0..h.domains().slots() as u32)
        .filter(|&f| h.domains().is_domain(f))
        .collect()
}
