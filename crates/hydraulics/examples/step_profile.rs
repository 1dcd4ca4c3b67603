//! Prints what one backward-Euler fluid step does on a hex lattice with a fed borehole
//! (solves per step, saturated domains), for profiling:
//! `cargo run --release -p hotfrac-hydraulics --example step_profile -- [discs]`.

use hotfrac_core::Vec2;
use hotfrac_hydraulics::*;
use std::time::Instant;

fn main() {
    let n: usize = std::env::args()
        .nth(1)
        .and_then(|a| a.parse().ok())
        .unwrap_or(10_000);
    let r = 2.5e-4;
    let side = r * (2.0 * 3f64.sqrt() * n as f64).sqrt();
    let p = hotfrac_packing::hex_lattice(side, side, r, 1e-6);
    let centre = Vec2::new(0.5 * p.bounds[2], 0.5 * p.bounds[3]);
    let keep: Vec<bool> = p
        .pos
        .iter()
        .map(|q| q.distance(centre) >= 5.0 * r)
        .collect();
    let mut id = vec![u32::MAX; p.pos.len()];
    let mut m = 0;
    for (k, &kp) in keep.iter().enumerate() {
        if kp {
            id[k] = m;
            m += 1;
        }
    }
    let pos: Vec<Vec2> = (0..p.pos.len())
        .filter(|&k| keep[k])
        .map(|k| p.pos[k])
        .collect();
    let radius: Vec<f64> = vec![r; pos.len()];
    let mut pairs: Vec<(u32, u32)> = p
        .bonds
        .iter()
        .filter(|&&(a, b)| keep[a as usize] && keep[b as usize])
        .map(|&(a, b)| {
            (
                id[a as usize].min(id[b as usize]),
                id[a as usize].max(id[b as usize]),
            )
        })
        .collect();
    pairs.sort_unstable();
    let (i, j): (Vec<u32>, Vec<u32>) = pairs.iter().copied().unzip();
    let kind = vec![PairKind::Bonded; i.len()];
    let zero = vec![0.0; i.len()];
    let kn = vec![1e9; i.len()];
    let input = HydraulicInput {
        pos: &pos,
        radius: &radius,
        temperature: None,
        pairs: PairView {
            i: &i,
            j: &j,
            kind: &kind,
            normal_force: &zero,
            gap: &zero,
            normal_stiffness: &kn,
        },
        walls: None,
        borehole: Some(Borehole {
            centre,
            radius: 5.0 * r,
        }),
    };
    for fill in [1.0, 0.0] {
        let params = HydraulicParameters {
            initial_fill: fill,
            ..HydraulicParameters::default()
        };
        let mut h = Hydraulics::new(
            params,
            WallConditions::default(),
            BoreholeDrive::Rate(1e-3),
            &input,
        )
        .unwrap();
        for step in 0..5 {
            let t = Instant::now();
            let rep = h.advance(&input, 1e-6).unwrap();
            println!(
                "fill {fill}: step {step}: {:.2} ms, {} solves (CG, Cholesky so far: {:?}), {} saturated of {} domains, P_b = {:.3e} Pa, balance error {:.1e}",
                1e3 * t.elapsed().as_secs_f64(),
                rep.solves,
                h.solver_counts(),
                rep.saturated,
                h.domains().domain_count(),
                h.borehole_pressure(),
                h.account().balance_error()
            );
        }
    }
}
