//! Quick calibration probe: `cargo run --release -p hotfrac-coupler --example probe -- ucs 0.025 0.05 0.0005`.
use hotfrac_coupler::{pack, run_lab, Observer, Progress};
use hotfrac_scenario::*;

struct Print(u64);
impl Observer for Print {
    fn progress(&mut self, p: &Progress) {
        if p.step / 2000 != self.0 {
            self.0 = p.step / 2000;
            eprintln!(
                "{:>10} {:>8} t={:.3e} strain={:.5} stress={:.2} peak={:.2} cracks={}",
                p.phase, p.step, p.time_s, p.strain, p.stress_mpa, p.peak_mpa, p.cracks
            );
        }
    }
}

fn main() {
    let a: Vec<String> = std::env::args().collect();
    let kind = a.get(1).map(String::as_str).unwrap_or("ucs");
    let w: f64 = a.get(2).map_or(0.025, |v| v.parse().unwrap());
    let h: f64 = a.get(3).map_or(0.05, |v| v.parse().unwrap());
    let r: f64 = a.get(4).map_or(0.0005, |v| v.parse().unwrap());
    let mut s = Scenario::default();
    s.specimen.width_m = w;
    s.specimen.height_m = h;
    s.specimen.packing = PackingSource::Random(RandomPacking {
        r_min_m: r,
        ..Default::default()
    });
    s.test = match kind {
        "ucs" => LabTest::UniaxialCompression(Loading::default()),
        "tension" => LabTest::DirectTension(Tension::default()),
        b => LabTest::BiaxialCompression(Biaxial {
            confining_mpa: b.parse().unwrap(),
            ..Default::default()
        }),
    };
    for kv in a.iter().skip(5) {
        let (k, v) = kv.split_once('=').unwrap();
        let v: f64 = v.parse().unwrap();
        match k {
            "e" => s.material.youngs_modulus_pa = v,
            "sc" => s.material.bond_tensile_strength_pa = v,
            "tc" => s.material.bond_shear_strength_pa = v,
            "mu" => s.material.friction = v,
            "mcf" => s.material.bond_moment_factor = v,
            "nd" => s.material.degradation_n_d_per_mpa = v,
            "ds" => s.integration.density_scaling = v,
            "gt" => s.specimen.bond_gap_tolerance = v,
            "iso" => {
                if let PackingSource::Random(r) = &mut s.specimen.packing {
                    r.isotropic_stress_pa = v
                }
            }
            "ratio" => s.material.stiffness_ratio = v,
            "sf" => s.integration.safety_factor = v,
            "vel" => {
                if let LabTest::UniaxialCompression(l) = &mut s.test {
                    l.velocity_m_s = v
                }
            }
            "brittle" => s.material.bond_law = hotfrac_mechanics::BondLaw::Brittle,
            "visc" => s.integration.damping = hotfrac_mechanics::DampingModel::Viscous { ratio: v },
            "local" => {
                s.integration.damping = hotfrac_mechanics::DampingModel::Local { coefficient: v }
            }
            _ => panic!("unknown {k}"),
        }
    }
    let t = std::time::Instant::now();
    let p = pack(&s).unwrap();
    eprintln!(
        "packed {} discs, {} bonds in {:.2}s",
        p.pos.len(),
        p.bonds.len(),
        t.elapsed().as_secs_f64()
    );
    let rec = run_lab(&s, &p, &mut Print(u64::MAX)).unwrap();
    println!("{:#?}", rec.summary);
}
