//! Colour maps and crack geometry shared by the PNG figures and the Foxglove scene.

use hotfrac_core::record::{CrackRow, ParticleFrame};

/// An RGB colour, each channel 0–255.
pub(crate) type Rgb = (u8, u8, u8);

/// Anchor colours of matplotlib's viridis at t = 0, 1/8, …, 1.
const VIRIDIS: [Rgb; 9] = [
    (68, 1, 84),
    (71, 44, 122),
    (59, 81, 139),
    (44, 113, 142),
    (33, 144, 141),
    (39, 173, 129),
    (92, 200, 99),
    (170, 220, 50),
    (253, 231, 37),
];

/// Anchor colours of a yellow–orange–red ramp (ColorBrewer YlOrRd), for thermal cracks.
const YL_OR_RD: [Rgb; 5] = [
    (254, 217, 118),
    (253, 141, 60),
    (240, 59, 32),
    (189, 0, 38),
    (128, 0, 38),
];

/// Anchor colours of matplotlib's inferno at t = 0, 1/8, …, 1: black through purple and red to
/// pale yellow, perceptually ordered (lightness rises monotonically), for temperatures.
const INFERNO: [Rgb; 9] = [
    (0, 0, 4),
    (31, 12, 72),
    (85, 15, 109),
    (136, 34, 106),
    (186, 54, 85),
    (227, 89, 51),
    (249, 140, 10),
    (249, 201, 50),
    (252, 255, 164),
];

/// Anchor colours of ColorBrewer's Blues from its third class on (pale to dark blue), for fluid
/// pressure: its pale end stays distinct from the light grey of dry domains, and it shares no
/// hue with the viridis and yellow–red cracks drawn over it.
const BLUES: [Rgb; 7] = [
    (198, 219, 239),
    (158, 202, 225),
    (107, 174, 214),
    (66, 146, 198),
    (33, 113, 181),
    (8, 81, 156),
    (8, 48, 107),
];

/// Piecewise-linear interpolation through equally spaced anchors; `t` is clamped to [0, 1]
/// (NaN maps to 0).
fn ramp(anchors: &[Rgb], t: f64) -> Rgb {
    let t = if t.is_nan() { 0.0 } else { t.clamp(0.0, 1.0) };
    let s = t * (anchors.len() - 1) as f64;
    let k = (s.floor() as usize).min(anchors.len() - 2);
    let f = s - k as f64;
    let mix = |a: u8, b: u8| (f64::from(a) + f * (f64::from(b) - f64::from(a))).round() as u8;
    let (a, b) = (anchors[k], anchors[k + 1]);
    (mix(a.0, b.0), mix(a.1, b.1), mix(a.2, b.2))
}

/// The viridis colour of `t` ∈ [0, 1].
pub(crate) fn viridis(t: f64) -> Rgb {
    ramp(&VIRIDIS, t)
}

/// The inferno colour of `t` ∈ [0, 1] (cold black–purple to hot yellow).
pub(crate) fn inferno(t: f64) -> Rgb {
    ramp(&INFERNO, t)
}

/// The pressure colour of `t` ∈ [0, 1] (pale blue, low, to dark blue, high).
pub(crate) fn blues(t: f64) -> Rgb {
    ramp(&BLUES, t)
}

/// The thermal-crack colour of `t` ∈ [0, 1] (light orange to dark red).
pub(crate) fn thermal(t: f64) -> Rgb {
    ramp(&YL_OR_RD, t)
}

/// The colour of a crack of width `width` given the largest width `max_width`.
pub(crate) fn crack_colour(crack: &CrackRow, max_width: f64) -> Rgb {
    let t = if max_width > 0.0 {
        crack.width_m / max_width
    } else {
        0.0
    };
    if crack.is_thermal() {
        thermal(t)
    } else {
        viridis(t)
    }
}

/// The largest crack width (0 for no cracks).
pub(crate) fn max_width(cracks: &[CrackRow]) -> f64 {
    // The 95th percentile, not the maximum: one fragment flying off after failure would
    // otherwise make every other crack look closed. Wider cracks saturate the colour map.
    let mut w: Vec<f64> = cracks
        .iter()
        .map(|c| c.width_m)
        .filter(|w| w.is_finite())
        .collect();
    if w.is_empty() {
        return 0.0;
    }
    w.sort_by(f64::total_cmp);
    w[(w.len() - 1) * 95 / 100]
}

/// The segment drawn for `crack`: centred at the crack midpoint, perpendicular to the line
/// joining the centres of particles i and j in `frame`, as long as the smaller diameter.
/// `None` if an index is outside the frame or the two centres coincide.
pub(crate) fn crack_segment(frame: &ParticleFrame, crack: &CrackRow) -> Option<[(f64, f64); 2]> {
    let (i, j) = (crack.i as usize, crack.j as usize);
    let centre = |k: usize| Some((*frame.x.get(k)?, *frame.y.get(k)?, *frame.radius.get(k)?));
    let (xi, yi, ri) = centre(i)?;
    let (xj, yj, rj) = centre(j)?;
    let (dx, dy) = (xj - xi, yj - yi);
    let d = dx.hypot(dy);
    if d.is_nan() || d <= 0.0 {
        return None;
    }
    // Unit perpendicular to i→j, scaled to half the smaller diameter (= the smaller radius).
    let half = ri.min(rj);
    let (px, py) = (-dy / d * half, dx / d * half);
    Some([(crack.x - px, crack.y - py), (crack.x + px, crack.y + py)])
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::test_support::{sample_cracks, sample_frame};

    #[test]
    fn ramps_hit_their_ends_and_clamp() {
        assert_eq!(viridis(0.0), VIRIDIS[0]);
        assert_eq!(viridis(1.0), VIRIDIS[8]);
        assert_eq!(viridis(2.0), VIRIDIS[8]);
        assert_eq!(viridis(f64::NAN), VIRIDIS[0]);
        assert_eq!(viridis(0.125), VIRIDIS[1]);
        assert_eq!(thermal(1.0), YL_OR_RD[4]);
        let mid = viridis(1.0 / 16.0);
        assert_eq!(mid, (70, 23, 103));
        assert_eq!(inferno(0.0), INFERNO[0]);
        assert_eq!(inferno(1.0), INFERNO[8]);
        assert_eq!(inferno(0.5), INFERNO[4]);
        assert_eq!(blues(0.0), BLUES[0]);
        assert_eq!(blues(1.0), BLUES[6]);
        assert_eq!(blues(0.5), BLUES[3]);
    }

    /// Relative luminance (Rec. 709 weights on the sRGB values; enough to compare colours).
    fn luma(c: Rgb) -> f64 {
        0.2126 * f64::from(c.0) + 0.7152 * f64::from(c.1) + 0.0722 * f64::from(c.2)
    }

    #[test]
    fn inferno_gets_lighter_all_the_way() {
        // Perceptual order: a hotter particle never looks darker than a colder one.
        let mut last = -1.0;
        for k in 0..=200 {
            let l = luma(inferno(f64::from(k) / 200.0));
            assert!(l >= last, "luminance drops at t = {}", f64::from(k) / 200.0);
            last = l;
        }
    }

    #[test]
    fn segment_is_perpendicular_centred_and_one_small_diameter_long() {
        let frame = sample_frame(0.0, 0);
        let crack = &sample_cracks()[0];
        let [a, b] = crack_segment(&frame, crack).unwrap();
        let (i, j) = (crack.i as usize, crack.j as usize);
        let (ux, uy) = (frame.x[j] - frame.x[i], frame.y[j] - frame.y[i]);
        let (sx, sy) = (b.0 - a.0, b.1 - a.1);
        assert!((ux * sx + uy * sy).abs() < 1e-15);
        let len = sx.hypot(sy);
        assert!((len - 2.0 * frame.radius[i].min(frame.radius[j])).abs() < 1e-15);
        assert!(((a.0 + b.0) / 2.0 - crack.x).abs() < 1e-15);
        let mut bad = crack.clone();
        bad.j = 10_000;
        assert!(crack_segment(&frame, &bad).is_none());
    }
}
