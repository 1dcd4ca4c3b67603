//! What the thermal cracks of a heat-treated UCS run do after cooling and under load (issue 9,
//! fig4 and fig5; docs/calibration.md, "Thermal cracks after cooling and under load").
//!
//! `cargo run --release -p hotfrac-io --example thermal_cracks -- RUN.mcap [K_GAP]`
//!
//! Reads a run of `scenarios/heat_treated_ucs.ron` (or a copy) and prints, from its particle
//! frames (the thermal record's first and last frame: before heating and after cooling; the
//! mechanical record's first and last frame: the start of loading and the stop) and its crack
//! rows:
//! - the thermal cracks formed while heating, soaking and cooling (the stage reports);
//! - the change of each thermal crack pair's centre distance from before heating to after
//!   cooling, and how many pairs are contact-free then (d ≥ (r_i + r_j)(1 − K_gap), the reach of
//!   the Eq. 12 contact; K_GAP default 0.002, the scene's);
//! - how many loading cracks share a particle with a thermal crack, against the share expected
//!   if they fell on particles at random, and the D_s > D_n share (Eq. 28 at the stop, fig5's
//!   measure) of each group and by orientation of the pair normal to the load axis;
//! - over the loading (start → stop), the relative displacement of each crack pair's centres:
//!   its tangential part against its normal part (opening positive), for thermal and loading
//!   cracks;
//! - the loading curve's dead travel, peak strain from the seated start and closure index
//!   ([`hotfrac_io::curve_measures`], the measures of fig4 and fig19), and the D_s > D_n share of
//!   all cracks at the stop (fig5's measure).

use hotfrac_core::record::{CrackRow, ParticleFrame, RunRecord};
use hotfrac_io::curve_measures;

fn quantiles(mut v: Vec<f64>) -> String {
    if v.is_empty() {
        return "-".into();
    }
    v.sort_by(f64::total_cmp);
    let q: Vec<String> = [0.1, 0.25, 0.5, 0.75, 0.9]
        .iter()
        .map(|p| {
            let k = ((p * v.len() as f64) as usize).min(v.len() - 1);
            format!("{:.3}", v[k])
        })
        .collect();
    format!("[{}] (10/25/50/75/90 %)", q.join(", "))
}

fn rel(f: &ParticleFrame, i: u32, j: u32) -> (f64, f64) {
    let (i, j) = (i as usize, j as usize);
    (f.x[j] - f.x[i], f.y[j] - f.y[i])
}

fn dist(f: &ParticleFrame, i: u32, j: u32) -> f64 {
    let (dx, dy) = rel(f, i, j);
    dx.hypot(dy)
}

fn slip_share(v: &[&CrackRow]) -> f64 {
    v.iter().filter(|c| c.slipped()).count() as f64 / v.len().max(1) as f64
}

/// (tangential, normal) relative displacement of the pair's centres from frame `a` to `b`, in
/// the pair frame at `a`, m (normal: opening positive).
fn moved(a: &ParticleFrame, b: &ParticleFrame, c: &CrackRow) -> (f64, f64) {
    let (ax, ay) = rel(a, c.i, c.j);
    let (bx, by) = rel(b, c.i, c.j);
    let l = ax.hypot(ay);
    let (nx, ny) = (ax / l, ay / l);
    let (dx, dy) = (bx - ax, by - ay);
    ((dx * -ny + dy * nx).abs(), dx * nx + dy * ny)
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut args = std::env::args().skip(1);
    let path = args
        .next()
        .ok_or("usage: thermal_cracks RUN.mcap [K_GAP]")?;
    let k_gap: f64 = args.next().map(|v| v.parse()).transpose()?.unwrap_or(0.002);
    let r: RunRecord = hotfrac_io::read_run_mcap(std::path::Path::new(&path))?;
    let thermal: Vec<&CrackRow> = r.cracks.iter().filter(|c| c.is_thermal()).collect();
    let loading: Vec<&CrackRow> = r.cracks.iter().filter(|c| !c.is_thermal()).collect();
    let (Some(load0), Some(stop)) = (r.frames.first(), r.frames.last()) else {
        return Err("the run has no particle frames".into());
    };
    println!(
        "{path}: UCS {:.1} MPa, E {:.1} GPa; {} thermal cracks, {} loading cracks",
        r.summary.peak_stress_mpa.unwrap_or(f64::NAN),
        r.summary.youngs_modulus_gpa.unwrap_or(f64::NAN),
        thermal.len(),
        loading.len()
    );
    let curve = hotfrac_io::outputs::stress_strain_curve(&r, "");
    let travel = curve_measures::dead_travel(&curve);
    let slipped = r.cracks.iter().filter(|c| c.slipped()).count();
    println!(
        "loading curve: dead travel {travel:.3} %, peak strain from the seated start {:.3} %, closure index {:.3}; D_s > D_n at the stop, all cracks: {:.3} ({slipped} of {})",
        r.summary.peak_strain.unwrap_or(f64::NAN) * 100.0 - travel,
        curve_measures::closure_index(&curve),
        slipped as f64 / r.cracks.len().max(1) as f64,
        r.cracks.len()
    );
    let th = r.thermal();
    if let Some(th) = th {
        let stages: Vec<String> = th
            .stages
            .iter()
            .map(|s| format!("{} {}", s.name, s.cracks))
            .collect();
        println!("thermal cracks by stage: {}", stages.join(", "));
    }
    let frames = th.map(|t| &t.frames[..]).unwrap_or(&[]);
    if let (Some(before), Some(after), false) = (frames.first(), frames.last(), thermal.is_empty())
    {
        let change: Vec<f64> = thermal
            .iter()
            .map(|c| (dist(after, c.i, c.j) - dist(before, c.i, c.j)) * 1e6)
            .collect();
        let free = thermal
            .iter()
            .filter(|c| {
                let l = after.radius[c.i as usize] + after.radius[c.j as usize];
                dist(after, c.i, c.j) >= l * (1.0 - k_gap)
            })
            .count();
        let wide: Vec<&CrackRow> = thermal
            .iter()
            .zip(&change)
            .filter(|(_, &d)| d > 10.0)
            .map(|(c, _)| *c)
            .collect();
        let ys: Vec<f64> = wide.iter().map(|c| c.y * 1e3).collect();
        println!(
            "thermal crack pairs, centre distance after cooling − before heating (µm): {}; contact-free after cooling (d ≥ (r_i + r_j)(1 − {k_gap})): {free} of {}; opened by > 10 µm: {} (y of their midpoints, mm: {})",
            quantiles(change),
            thermal.len(),
            wide.len(),
            quantiles(ys)
        );
    }
    // Loading cracks next to thermal cracks.
    let n = load0.x.len();
    let mut marked = vec![false; n];
    for c in &thermal {
        marked[c.i as usize] = true;
        marked[c.j as usize] = true;
    }
    let p = marked.iter().filter(|&&m| m).count() as f64 / n.max(1) as f64;
    let (adj, apart): (Vec<&CrackRow>, Vec<&CrackRow>) = loading
        .iter()
        .partition(|c| marked[c.i as usize] || marked[c.j as usize]);
    println!(
        "particles in a thermal crack pair {:.3}; loading cracks sharing one {:.3} (at random {:.3}); D_s > D_n at the stop: all loading {:.3}, sharing {:.3}, not sharing {:.3}, thermal {:.3}",
        p,
        adj.len() as f64 / loading.len().max(1) as f64,
        1.0 - (1.0 - p) * (1.0 - p),
        slip_share(&loading),
        slip_share(&adj),
        slip_share(&apart),
        slip_share(&thermal)
    );
    // By orientation of the pair normal to the load (y) axis at the start of loading.
    let mut bins: [Vec<&CrackRow>; 3] = Default::default();
    for c in &loading {
        let (dx, dy) = rel(load0, c.i, c.j);
        let cos = dy.abs() / dx.hypot(dy);
        bins[((cos * 3.0) as usize).min(2)].push(c);
    }
    let b: Vec<String> = bins
        .iter()
        .zip(["0–1/3", "1/3–2/3", "2/3–1"])
        .map(|(v, name)| format!("{name}: {} ({:.3})", v.len(), slip_share(v)))
        .collect();
    println!(
        "loading cracks by |cos| of the pair normal to the load axis (count, D_s > D_n): {}",
        b.join("; ")
    );
    // Over the loading.
    for (name, v) in [("thermal", &thermal), ("loading", &loading)] {
        if v.is_empty() {
            continue;
        }
        let m: Vec<(f64, f64)> = v.iter().map(|c| moved(load0, stop, c)).collect();
        let slid = m.iter().filter(|(t, o)| *t > o.max(0.0)).count();
        println!(
            "{name} cracks over the loading: tangential > normal displacement of the centres {:.3}; tangential (µm) {}; normal (µm, opening +) {}",
            slid as f64 / v.len() as f64,
            quantiles(m.iter().map(|x| x.0 * 1e6).collect()),
            quantiles(m.iter().map(|x| x.1 * 1e6).collect())
        );
    }
    Ok(())
}
