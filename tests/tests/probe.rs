use hotfrac_tests::*;
use std::time::Instant;

fn show(name: &str, s: &hotfrac_scenario::Scenario) {
    let t = Instant::now();
    let (p, r) = run(s);
    println!("{name}: {} discs, {:.2}s, {:#?}", p.len(), t.elapsed().as_secs_f64(), r.summary);
}

#[test]
fn probe() {
    show("ucs", &quick_ucs(6000));
    show("tension", &quick_tension(6000));
    let mut b = small_random(biaxial(150.0, 0.5, 5000), 8000, 50);
    b.name = "bx".into();
    show("biax", &b);
}
