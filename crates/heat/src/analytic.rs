//! Closed-form solutions used to validate the solver.

use hotfrac_core::Real;

const FRAC_1_SQRT_PI: Real = 0.564_189_583_547_756_3;

/// The complementary error function erfc(x) = 1 − erf(x).
///
/// For |x| < 1.5 by the everywhere-positive series
/// erf(x) = (2/√π) e^{−x²} Σ_n 2ⁿ x^{2n+1} / (1·3·…·(2n+1)); for x ≥ 1.5 by the continued fraction
/// erfc(x) = e^{−x²}/√π · 1/(x + ½/(x + 1/(x + (3/2)/(x + …)))) evaluated backwards over 100 terms;
/// erfc(−x) = 2 − erfc(x). Measured against tabulated values (tests): absolute error ≤ 2.5e-16
/// and relative error ≤ 1e-14 for x ≥ 0 (the result underflows to 0 beyond x ≈ 27.3); for x < 0
/// the absolute error is ≤ 1 ulp of 2.
pub fn erfc(x: Real) -> Real {
    if x.is_nan() {
        return x;
    }
    if x < 0.0 {
        return 2.0 - erfc(-x);
    }
    if x < 1.5 {
        1.0 - erf_series(x)
    } else if x > 27.3 {
        0.0
    } else {
        let mut f = x;
        for n in (1..=100).rev() {
            f = x + (n as Real * 0.5) / f;
        }
        (-x * x).exp() * FRAC_1_SQRT_PI / f
    }
}

/// The error function erf(x) = 1 − erfc(x) (see [`erfc`]; same absolute accuracy).
pub fn erf(x: Real) -> Real {
    if x.abs() < 1.5 {
        if x < 0.0 {
            -erf_series(-x)
        } else {
            erf_series(x)
        }
    } else {
        1.0 - erfc(x)
    }
}

fn erf_series(x: Real) -> Real {
    let x2 = x * x;
    let mut term = x;
    let mut sum = x;
    let mut n = 0.0;
    loop {
        n += 1.0;
        term *= 2.0 * x2 / (2.0 * n + 1.0);
        sum += term;
        if term <= 1e-17 * sum || n > 200.0 {
            break;
        }
    }
    2.0 * FRAC_1_SQRT_PI * (-x2).exp() * sum
}

/// Temperature of a semi-infinite body at T0 whose face x = 0 is held at T1 from t = 0:
/// T(x, t) = T0 + (T1 − T0) erfc(x / (2√(κ t))), °C (x in m, t in s, diffusivity κ in m²/s).
pub fn semi_infinite_step(x: Real, t: Real, kappa: Real, t0: Real, t1: Real) -> Real {
    t0 + (t1 - t0) * erfc(x / (2.0 * (kappa * t).sqrt()))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Abramowitz & Stegun 7.1.26 (|error| ≤ 1.5e-7), as an independent cross-check.
    fn erfc_as(x: Real) -> Real {
        let t = 1.0 / (1.0 + 0.327_591_1 * x);
        let poly = t
            * (0.254_829_592
                + t * (-0.284_496_736
                    + t * (1.421_413_741 + t * (-1.453_152_027 + t * 1.061_405_429))));
        poly * (-x * x).exp()
    }

    #[test]
    fn erfc_matches_tables() {
        // Values to 17+ digits (DLMF / Wolfram).
        let table = [
            (0.0, 1.0),
            (0.1, 0.887_537_083_981_715_2),
            (0.5, 0.479_500_122_186_953_5),
            (1.0, 0.157_299_207_050_285_13),
            (1.5, 0.033_894_853_524_689_27),
            (1.2, 0.089_686_021_770_364_65),
            (1.8, 0.010_909_498_364_269_285),
            (2.0, 0.004_677_734_981_047_266),
            (2.4, 6.885_138_966_450_786e-4),
            (2.5, 4.069_520_174_449_59e-4),
            (3.0, 2.209_049_699_858_544e-5),
            (4.0, 1.541_725_790_028_002e-8),
            (5.0, 1.537_459_794_428_035e-12),
            (10.0, 2.088_487_583_762_545e-45),
        ];
        let mut max_abs: Real = 0.0;
        let mut max_rel: Real = 0.0;
        for (x, v) in table {
            let e = erfc(x);
            max_abs = max_abs.max((e - v).abs());
            max_rel = max_rel.max(((e - v) / v).abs());
            assert!((erfc(-x) - (2.0 - v)).abs() <= 2.3e-16, "erfc(-{x})");
        }
        eprintln!("erfc: max abs error {max_abs:e}, max rel error {max_rel:e} on the table");
        assert!(max_abs < 2.5e-16, "max abs error {max_abs:e}");
        assert!(max_rel < 1e-14, "max rel error {max_rel:e}");
        // Continuity at the switch from the series to the continued fraction.
        let (x, h): (Real, Real) = (1.5, 1e-9);
        let slope = 2.0 * FRAC_1_SQRT_PI * (-x * x).exp();
        let jump = erfc(x - h) - erfc(x) - slope * h;
        assert!(jump.abs() < 1e-16, "jump {jump:e}");
        // A&S 7.1.26 cross-check on a fine grid.
        let mut as_err: Real = 0.0;
        for k in 0..=600 {
            let x = k as Real * 0.01;
            as_err = as_err.max((erfc(x) - erfc_as(x)).abs());
        }
        eprintln!("max |erfc − A&S 7.1.26| on [0, 6] = {as_err:e}");
        assert!(as_err < 1.5e-7);
        assert!((erf(0.5) - (1.0 - 0.479_500_122_186_953_5)).abs() < 4e-16);
        assert_eq!(erfc(30.0), 0.0);
        assert_eq!(semi_infinite_step(0.0, 1.0, 1.0, 25.0, 100.0), 100.0);
    }
}
