//! Results do not depend on the thread count.

mod common;

use common::thread_test_network;
use hotfrac_heat::*;

fn run(threads: usize) -> (Vec<u64>, [u64; 3], u64) {
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .unwrap();
    pool.install(|| {
        let (mut s, links) = thread_test_network(5.0);
        let mut solver = HeatSolver::new();
        let mut acc = HeatAccount::new(&s);
        let p = ThermalParameters::default();
        let rep = solver.advance(&mut s, &links, 40.0, &p, &mut acc).unwrap();
        assert!(rep.steps > 20);
        let stable = solver.stable_step(&s, &links);
        (
            s.temperature.iter().map(|t| t.to_bits()).collect(),
            [
                acc.current.to_bits(),
                acc.boundary_in.to_bits(),
                stable.to_bits(),
            ],
            rep.steps,
        )
    })
}

/// 21 000 particles and ≈ 57 000 links (≥ 20 chunks each way), with Fixed and Ramp particles:
/// temperatures, account and stable step are bit-identical with 1, 2 and 4 threads.
#[test]
fn bit_identical_across_thread_counts() {
    let one = run(1);
    let two = run(2);
    let four = run(4);
    assert_eq!(one.0, two.0, "temperatures differ between 1 and 2 threads");
    assert_eq!(one.1, two.1, "account differs between 1 and 2 threads");
    assert_eq!(one.0, four.0);
    assert_eq!(one.1, four.1);
    eprintln!("{} steps, bit-identical at 1, 2, 4 threads", one.2);
}
