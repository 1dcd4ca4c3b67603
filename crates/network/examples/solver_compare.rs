//! Times one backward-Euler network step by Jacobi-preconditioned CG against faer's sparse
//! Cholesky (symbolic factorisation reused), on a square grid of nodes with jittered weights,
//! at several stiffnesses dt / (explicit stable step).
//!
//! `cargo run --release -p hotfrac-network --example solver_compare -- [N ...]`

use hotfrac_network::*;
use std::time::Instant;

fn main() {
    let sizes: Vec<usize> = std::env::args()
        .skip(1)
        .filter_map(|a| a.parse().ok())
        .collect();
    let sizes = if sizes.is_empty() {
        vec![10_000, 100_000]
    } else {
        sizes
    };
    for n_target in sizes {
        let side = (n_target as f64).sqrt().round() as usize;
        let n = side * side;
        let (mut i, mut j, mut g) = (Vec::new(), Vec::new(), Vec::new());
        for y in 0..side {
            for x in 0..side {
                let p = (y * side + x) as u32;
                let h = |k: u32| {
                    1.0 + 0.5 * (((k.wrapping_mul(2654435761)) >> 16) % 1000) as f64 / 1000.0
                };
                if x + 1 < side {
                    i.push(p);
                    j.push(p + 1);
                    g.push(h(2 * p));
                }
                if y + 1 < side {
                    i.push(p);
                    j.push(p + side as u32);
                    g.push(h(2 * p + 1));
                }
            }
        }
        let mut inc = Incidence::default();
        inc.build(&i, &j, n).unwrap();
        let cap = vec![1.0; n];
        let links = LinkView {
            i: &i,
            j: &j,
            weight: &g,
        };
        // Fixed pressure on the first row (a drained wall).
        let fixed = |p: usize| p < side;
        let bound = stability_bound(&inc, links, &cap, fixed, &mut Vec::new());
        let st = stable_step(bound);
        let x_old: Vec<f64> = (0..n)
            .map(|p| {
                if p < side {
                    0.0
                } else {
                    1.0 + (p % 7) as f64 * 0.01
                }
            })
            .collect();
        let mut chol = CholeskySolver::default();
        let t = Instant::now();
        chol.analyse(&inc, &i, &j).unwrap();
        let t_sym = t.elapsed().as_secs_f64();
        println!(
            "n = {n}: links {}, factor entries {}, symbolic {:.2} ms",
            i.len(),
            chol.factor_entries(),
            1e3 * t_sym
        );
        for ratio in [1.0, 100.0, 1e4] {
            let dt = ratio * st;
            let sys = BackwardEuler {
                incidence: &inc,
                links,
                capacity: &cap,
                fixed,
                source: None,
                dt,
            };
            let mut cg = CgSolver::default();
            let reps = if n > 50_000 { 3 } else { 10 };
            let (mut best_cg, mut best_ch) = (f64::INFINITY, f64::INFINITY);
            let (mut iters, mut diff) = (0, 0.0f64);
            for _ in 0..reps {
                let mut x1 = x_old.clone();
                let t = Instant::now();
                let rep = cg.solve(&sys, &x_old, &mut x1, 1e-10, 2 * n as u64 + 100);
                best_cg = best_cg.min(t.elapsed().as_secs_f64());
                iters = rep.iterations;
                let mut x2 = x_old.clone();
                let t = Instant::now();
                chol.solve(&sys, &x_old, &mut x2).unwrap();
                best_ch = best_ch.min(t.elapsed().as_secs_f64());
                diff = x1
                    .iter()
                    .zip(&x2)
                    .fold(0.0, |a, (p, q)| a.max((p - q).abs()));
            }
            println!(
                "  dt = {ratio:>7} x stable: CG {:8.2} ms ({iters} iterations), Cholesky numeric+solve {:8.2} ms, max |x_cg - x_chol| {diff:.1e}",
                1e3 * best_cg,
                1e3 * best_ch
            );
        }
        assert_eq!(chol.analyses(), 1);
    }
}
