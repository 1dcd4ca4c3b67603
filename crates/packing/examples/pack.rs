//! Times `random_dense` on a few specimen sizes: `cargo run --release --example pack`.
use hotfrac_packing::{random_dense_with_report, RandomPackingParams};
use std::time::Instant;

fn main() {
    let args: Vec<f64> = std::env::args()
        .skip(1)
        .filter_map(|a| a.parse().ok())
        .collect();
    let cases: Vec<(f64, f64, f64)> = if args.len() == 3 {
        vec![(args[0], args[1], args[2])]
    } else {
        vec![(25e-3, 50e-3, 0.5e-3), (50e-3, 100e-3, 0.25e-3)]
    };
    for (w, h, r) in cases {
        let p = RandomPackingParams {
            width: w,
            height: h,
            r_min: r,
            ..Default::default()
        };
        let t = Instant::now();
        match random_dense_with_report(&p) {
            Ok((_, rep)) => println!(
                "{:.0}x{:.0} mm r_min {:.2} mm: {:.2} s  {rep:?}",
                w * 1e3,
                h * 1e3,
                r * 1e3,
                t.elapsed().as_secs_f64()
            ),
            Err(e) => println!("error after {:.2} s: {e}", t.elapsed().as_secs_f64()),
        }
    }
}
