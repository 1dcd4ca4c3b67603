//! Measures of a loading curve (strain %, stress MPa, compression positive; the curve of
//! [`crate::outputs::stress_strain_curve`]): where it starts to carry load, the travel before
//! that, and how non-linear its start is (the crack closure the paper reads in Fig. 4, §4).
//! fig4 and fig19 of the figure suite and the `thermal_cracks` example use them.

use crate::plot::Curve;

/// The row from which a loading curve carries load: the one after the last row before the
/// peak whose stress is below 1 % of the peak (0 if none), and the peak row. A specimen that
/// came out of the furnace split, or with loose grains at its ends, first travels with next to
/// no load, sometimes after a brief contact spike; that travel is not crack closure.
pub fn seated(c: &Curve) -> Option<(usize, usize)> {
    let peak = c.y.iter().copied().fold(0.0, f64::max);
    let k_pk = (0..c.y.len()).find(|&k| c.y[k] >= peak && peak > 0.0)?;
    let k_seat = (0..k_pk)
        .rev()
        .find(|&k| c.y[k] < 0.01 * peak)
        .map_or(0, |k| k + 1);
    Some((k_seat, k_pk))
}

/// Strain travelled before the curve carries load (see [`seated`]), %; NaN without a peak.
pub fn dead_travel(c: &Curve) -> f64 {
    seated(c).map_or(f64::NAN, |(k, _)| {
        c.x[k] - c.x.first().copied().unwrap_or(0.0)
    })
}

/// How non-linear the start of one loading curve (strain %, stress MPa) is. The linear part is
/// the least-squares line through the rows, from the seated start ([`seated`]) to the peak,
/// whose stress lies between 20 % and 60 % of the peak; the index is the strain from the seated
/// start to where that line reaches zero stress, as a fraction of the strain from the seated
/// start to 60 % of the peak. 0 for a straight start; > 0 when the start is softer than the
/// linear part (cracks closing first: concave up); < 0 when it is stiffer (damage from the
/// start). It reads every row of the start: the previous index, 1 − secant(5 → 15 %) /
/// secant(15 → 45 %), went from −0.03 to 0.51 between two 800 °C curves that look alike,
/// on a 0.05 MPa dip of one row (docs/calibration.md, "The closure index, split specimens and the budget").
pub fn closure_index(c: &Curve) -> f64 {
    let Some((k_seat, k_pk)) = seated(c) else {
        return f64::NAN;
    };
    let peak = c.y[k_pk];
    let rows: Vec<(f64, f64)> = (k_seat..=k_pk)
        .map(|k| (c.x[k], c.y[k]))
        .filter(|&(_, y)| (0.2 * peak..=0.6 * peak).contains(&y))
        .collect();
    let Some(k60) = (k_seat..=k_pk).find(|&k| c.y[k] >= 0.6 * peak) else {
        return f64::NAN;
    };
    if rows.len() < 3 {
        return f64::NAN;
    }
    let n = rows.len() as f64;
    let mx = rows.iter().map(|r| r.0).sum::<f64>() / n;
    let my = rows.iter().map(|r| r.1).sum::<f64>() / n;
    let sxx: f64 = rows.iter().map(|r| (r.0 - mx).powi(2)).sum();
    let sxy: f64 = rows.iter().map(|r| (r.0 - mx) * (r.1 - my)).sum();
    let x_seat = c.x[k_seat];
    let span = c.x[k60] - x_seat;
    if sxx <= 0.0 || sxy <= 0.0 || span <= 0.0 {
        return f64::NAN;
    }
    // Zero-stress intercept of the linear part.
    let x0 = mx - my * sxx / sxy;
    (x0 - x_seat) / span
}

#[cfg(test)]
mod tests {
    use super::*;

    fn curve(x: Vec<f64>, y: Vec<f64>) -> Curve {
        Curve {
            label: String::new(),
            x,
            y,
        }
    }

    /// 0.28 % of dead travel (no load), then a straight rise to a 100 MPa peak.
    fn travel_then_straight() -> Curve {
        let x: Vec<f64> = (0..=100).map(|k| 0.01 * k as f64).collect();
        let y: Vec<f64> = x
            .iter()
            .map(|&e| (200.0 * (e - 0.28)).clamp(0.0, 100.0))
            .collect();
        curve(x, y)
    }

    #[test]
    fn the_index_ignores_the_travel_before_the_specimen_is_seated() {
        let nl = closure_index(&travel_then_straight());
        assert!(nl.abs() < 0.05, "straight seated start gave {nl}");
    }

    #[test]
    fn a_contact_spike_before_the_travel_does_not_start_the_curve() {
        // A spike to 8 % of the peak at 0.01 %, free travel to 0.29 %, then a straight rise.
        let x: Vec<f64> = (0..=100).map(|k| 0.01 * k as f64).collect();
        let y: Vec<f64> = x
            .iter()
            .enumerate()
            .map(|(k, &e)| {
                if k == 1 {
                    8.0
                } else {
                    (200.0 * (e - 0.29)).clamp(0.0, 100.0)
                }
            })
            .collect();
        let nl = closure_index(&curve(x, y));
        assert!(nl.abs() < 0.05, "straight start after a spike gave {nl}");
    }

    #[test]
    fn the_index_grows_with_a_concave_up_start() {
        // σ = 100 (e/0.5)^2 up to the peak: stiffening from the start (crack closure).
        let x: Vec<f64> = (0..=100).map(|k| 0.005 * k as f64).collect();
        let y: Vec<f64> = x.iter().map(|&e| 100.0 * (e / 0.5).powi(2)).collect();
        let nl = closure_index(&curve(x.clone(), y));
        assert!(nl > 0.2, "concave-up start gave {nl}");
        let straight: Vec<f64> = x.iter().map(|&e| 200.0 * e).collect();
        assert!(closure_index(&curve(x.clone(), straight)).abs() < 0.05);
        // Softening from the start (concave down): negative.
        let down: Vec<f64> = x
            .iter()
            .map(|&e| 100.0 * (1.0 - (1.0 - e / 0.5).powi(2)))
            .collect();
        let nd = closure_index(&curve(x, down));
        assert!(nd < -0.1, "concave-down start gave {nd}");
    }

    #[test]
    fn one_row_near_the_threshold_does_not_move_the_index() {
        // A straight rise to 40 MPa with ±0.3 MPa of ripple, one row of it dipping at 5 % of the
        // peak: the index of three rows (5 / 15 / 45 %) read −0.03 or 0.51 on two such curves.
        let x: Vec<f64> = (0..=200).map(|k| 0.001 * k as f64).collect();
        let ripple = |k: usize| 0.3 * ((k as f64) * 2.1).sin();
        let y: Vec<f64> = x
            .iter()
            .enumerate()
            .map(|(k, &e)| (400.0 * e + ripple(k)).min(40.0))
            .collect();
        let base = closure_index(&curve(x.clone(), y.clone()));
        let mut dipped = y;
        dipped[5] = 1.7;
        let d = closure_index(&curve(x.clone(), dipped));
        assert!(base.abs() < 0.05 && d.abs() < 0.05, "{base} {d}");
        assert!((base - d).abs() < 0.02, "{base} {d}");
    }

    #[test]
    fn dead_travel_is_the_strain_before_the_curve_carries_load() {
        let t = dead_travel(&travel_then_straight());
        let x: Vec<f64> = (0..=100).map(|k| 0.01 * k as f64).collect();
        assert!((t - 0.29).abs() < 1e-9, "{t}");
        let seated_at_once: Vec<f64> = x.iter().map(|&e| (200.0 * e).min(100.0)).collect();
        assert!(dead_travel(&curve(x, seated_at_once)) < 0.011);
    }
}
