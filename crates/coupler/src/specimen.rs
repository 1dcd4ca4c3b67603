//! From a scenario's specimen to a packing (random or hexagonal), and from a packing to the
//! mechanical world. Packings read from files come in through `hotfrac-io`; this crate reads no
//! file.

use hotfrac_mechanics::{
    BondSet, IntegrationParameters, MaterialParameters, MechanicsWorld, ParticleSet, WallControl,
    WallSet,
};
use hotfrac_packing::{hex_lattice, random_dense, Packing, RandomPackingParams};
use hotfrac_scenario::{PackingSource, Scenario};

use crate::error::CouplerError;

/// Generate the packing of a scenario whose packing is `random` or `hexagonal`.
pub fn pack(s: &Scenario) -> Result<Packing, CouplerError> {
    let sp = &s.specimen;
    match &sp.packing {
        PackingSource::Random(r) => {
            let p = RandomPackingParams {
                width: sp.width_m,
                height: sp.height_m,
                r_min: r.r_min_m,
                radius_ratio: r.radius_ratio,
                target_porosity: r.target_porosity,
                isotropic_stress_pa: r.isotropic_stress_pa,
                youngs_modulus_pa: s.material.youngs_modulus_pa,
                density: s.material.density,
                bond_gap_tolerance: sp.bond_gap_tolerance,
                seed: s.seed,
                ..Default::default()
            };
            Ok(random_dense(&p)?)
        }
        PackingSource::Hexagonal(h) => Ok(hex_lattice(
            sp.width_m,
            sp.height_m,
            h.radius_m,
            sp.bond_gap_tolerance,
        )),
        PackingSource::File(_) | PackingSource::Table(_) => Err(CouplerError::Setup(
            "packings from files are loaded by hotfrac-io (hotfrac run / load_packing), not generated".into(),
        )),
    }
}

/// A mechanical world from a packing: particles at rest, the packing's bonds, walls on its box.
pub fn world_from_packing(
    p: &Packing,
    material: &MaterialParameters,
    integration: &IntegrationParameters,
    controls: [WallControl; 4],
) -> Result<MechanicsWorld, CouplerError> {
    let particles = ParticleSet::new(
        p.pos.clone(),
        p.radius.clone(),
        material.density,
        p.porosity,
    );
    let bonds = BondSet::new(&p.bonds, &p.bond_gap, &particles.pos, &particles.rot);
    let walls = WallSet::new(p.bounds, controls);
    Ok(MechanicsWorld::new(
        particles,
        bonds,
        walls,
        material.clone(),
        integration.clone(),
    )?)
}
