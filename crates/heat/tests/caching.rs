//! The CSR / bound rebuild rule.

use hotfrac_heat::*;

fn chain(n: usize) -> (HeatState, ConductionLinks) {
    let s = HeatState::new((0..n).map(|i| i as f64).collect(), vec![1.0; n]);
    let mut l = ConductionLinks::new();
    for i in 0..n as u32 - 1 {
        l.push(i, i + 1, 1.0);
    }
    (s, l)
}

/// Unchanged links do not rebuild; new links, direct edits + touch, and a different link set do;
/// conductance and boundary changes update the stable step without rebuilding the CSR; and the
/// result after a rebuild equals that of a fresh solver.
#[test]
fn rebuilds_when_and_only_when_links_change() {
    let (mut s, mut l) = chain(10);
    let mut solver = HeatSolver::new();
    let mut acc = HeatAccount::new(&s);
    for _ in 0..10 {
        solver.step(&mut s, &l, 0.1, &mut acc).unwrap();
    }
    assert_eq!(solver.csr_rebuilds(), 1);
    // Conductance change: bound recomputed, no CSR rebuild.
    let st0 = solver.stable_step(&s, &l);
    l.set_conductance(3, 4.0);
    let st1 = solver.stable_step(&s, &l);
    assert!(st1 < st0);
    assert_eq!(solver.csr_rebuilds(), 1);
    // A boundary change: bound recomputed.
    s.set_boundary(3, Boundary::Fixed(0.0));
    s.set_boundary(4, Boundary::Fixed(0.0));
    let st2 = solver.stable_step(&s, &l);
    assert!(st2 > st1);
    assert_eq!(solver.csr_rebuilds(), 1);
    // A new link: rebuild.
    l.push(0, 9, 1.0);
    solver.step(&mut s, &l, 0.1, &mut acc).unwrap();
    assert_eq!(solver.csr_rebuilds(), 2);
    // Direct edit then touch: rebuild, and the new topology is used.
    l.j[9] = 5;
    l.touch();
    let mut a = s.clone();
    let mut b = s.clone();
    let mut acc_b = HeatAccount::new(&b);
    solver.step(&mut a, &l, 0.1, &mut acc).unwrap();
    assert_eq!(solver.csr_rebuilds(), 3);
    HeatSolver::new().step(&mut b, &l, 0.1, &mut acc_b).unwrap();
    assert_eq!(a.temperature, b.temperature);
    // Another link set with the same count: rebuild (generations are process-unique).
    let (_, mut other) = chain(10);
    other.push(2, 7, 1.0);
    solver.stable_step(&a, &other);
    assert_eq!(solver.csr_rebuilds(), 4);
    // Clearing and refilling identically rebuilds once.
    other.clear();
    for i in 0..9 {
        other.push(i, i + 1, 1.0);
    }
    solver.stable_step(&a, &other);
    solver.stable_step(&a, &other);
    assert_eq!(solver.csr_rebuilds(), 5);
}
