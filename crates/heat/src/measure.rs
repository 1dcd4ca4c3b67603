//! The conductivity measurement of Eq. 30.

use crate::links::ConductionLinks;
use hotfrac_core::{Real, THICKNESS};

/// Heat flow and conductivity between two adjacent layers (Eq. 30).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LayerConductivity {
    /// The lower layer k (the pair is k, k + 1).
    pub lower: u32,
    /// dQ/dt from layer k to layer k + 1, W per metre of thickness: Σ G (T_a − T_b) over the
    /// links with end a in layer k and end b in layer k + 1.
    pub heat_flow_w: Real,
    /// Δx = |c_{k+1} − c_k|, the distance between the layer centres, m.
    pub dx: Real,
    /// ΔT = T̄_{k+1} − T̄_k, the difference of the layers' mean temperatures, °C.
    pub delta_t: Real,
    /// k = −(dQ/dt) Δx / (A ΔT), A = width × thickness, W/(m K) (Eq. 30); `None` when
    /// |ΔT| ≤ 1e-9 °C or a layer is empty.
    pub conductivity: Option<Real>,
}

/// Effective conductivity between adjacent layers of particles from a temperature field (Eq. 30).
///
/// - `temperature`: per particle, °C;
/// - `links`: the conduction links (their conductances give the flows);
/// - `layer_of`: per particle, the layer it belongs to (`None`: in no layer);
/// - `layer_centre`: per layer, its centre coordinate along the direction of heat flow, m (any
///   axis: y for horizontal layers);
/// - `width`: the layers' extent across the flow, m; the section is A = width × [`THICKNESS`].
///
/// For each pair of adjacent layers (k, k + 1) the heat flow dQ/dt from k to k + 1 is the sum
/// over links with one end in k and the other in k + 1 of G (T_k-end − T_(k+1)-end); ΔT is the
/// difference of the layers' arithmetic mean temperatures T̄_{k+1} − T̄_k and Δx the distance
/// between their centres, and k = −(dQ/dt) Δx / (A ΔT). Links that skip a layer are not counted,
/// so layers should be at least one link length thick. Returns one entry per adjacent pair
/// (`layer_centre.len() − 1` entries, fewer than that only if there are no layers).
///
/// # Panics
/// If `layer_of` and `temperature` differ in length, or a layer index is ≥ `layer_centre.len()`.
pub fn layer_conductivity(
    temperature: &[Real],
    links: &ConductionLinks,
    layer_of: &[Option<u32>],
    layer_centre: &[Real],
    width: Real,
) -> Vec<LayerConductivity> {
    assert_eq!(
        temperature.len(),
        layer_of.len(),
        "one layer entry per particle"
    );
    let nl = layer_centre.len();
    if nl < 2 {
        return Vec::new();
    }
    let mut sum = vec![0.0; nl];
    let mut count = vec![0usize; nl];
    for (t, l) in temperature.iter().zip(layer_of) {
        if let Some(l) = *l {
            sum[l as usize] += t;
            count[l as usize] += 1;
        }
    }
    let mut flow = vec![0.0; nl - 1];
    for k in 0..links.len() {
        let (a, b) = (links.i[k] as usize, links.j[k] as usize);
        let (Some(la), Some(lb)) = (layer_of[a], layer_of[b]) else {
            continue;
        };
        let g = links.conductance[k];
        if lb == la + 1 {
            flow[la as usize] += g * (temperature[a] - temperature[b]);
        } else if la == lb + 1 {
            flow[lb as usize] += g * (temperature[b] - temperature[a]);
        }
    }
    let area = width * THICKNESS;
    (0..nl - 1)
        .map(|k| {
            let dx = (layer_centre[k + 1] - layer_centre[k]).abs();
            let (mut delta_t, mut conductivity) = (Real::NAN, None);
            if count[k] > 0 && count[k + 1] > 0 {
                delta_t = sum[k + 1] / count[k + 1] as Real - sum[k] / count[k] as Real;
                if delta_t.abs() > 1e-9 {
                    conductivity = Some(-flow[k] * dx / (area * delta_t));
                }
            }
            LayerConductivity {
                lower: k as u32,
                heat_flow_w: flow[k],
                dx,
                delta_t,
                conductivity,
            }
        })
        .collect()
}
