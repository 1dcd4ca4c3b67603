//! The explicit (forward-Euler) update of a network and its Gershgorin stable step.
//!
//! x_i^{n+1} = x_i^n + (dt / c_i) Σ_k g_k (x_j^n − x_i^n) (+ dt s_i / c_i) is stable for
//! dt ≤ 2/λ_max(c⁻¹L). [`stability_bound`] gives a Gershgorin bound λ̂ ≥ λ_max computed on the
//! symmetric similar matrix c^{-1/2} L c^{-1/2} over the free nodes:
//!
//! λ̂ = max_i [ Σ_j g_ij / c_i + Σ_{j free} g_ij / √(c_i c_j) ],  i free,
//!
//! so dt ≤ 2/λ̂ is stable ([`stable_step`]). For a uniform chain λ̂ = 4g/c, the limit of λ_max for
//! a long chain; for fluid domains of equal V_r and ΣC, 2/λ̂ = V_r / (K_f ΣC), the bound of
//! MODEL §5.

use crate::{Incidence, LinkView, CHUNK, PARALLEL_MIN};
use hotfrac_core::Real;
use rayon::prelude::*;

/// The Gershgorin bound λ̂ of λ_max(c⁻¹L) over the free nodes (see the module docs); 0 when no
/// free node has a link. `maxima` is scratch (one entry per chunk of nodes). Fixed nodes are
/// Dirichlet: their rows and columns drop out, their links still count in their neighbours'
/// diagonals. Capacities of free nodes must be > 0.
pub fn stability_bound<F>(
    inc: &Incidence,
    links: LinkView<'_>,
    capacity: &[Real],
    fixed: F,
    maxima: &mut Vec<Real>,
) -> Real
where
    F: Fn(usize) -> bool + Sync,
{
    let n = capacity.len();
    let g = links.weight;
    let row_max = |ci: usize| -> Real {
        let end = ((ci + 1) * CHUNK).min(n);
        let mut mx: Real = 0.0;
        for p in ci * CHUNK..end {
            if fixed(p) {
                continue;
            }
            let cp = capacity[p];
            let mut diag = 0.0;
            let mut off = 0.0;
            for &it in inc.links_of(p) {
                let (k, q) = links.other(it);
                diag += g[k];
                if !fixed(q) {
                    off += g[k] / (cp * capacity[q]).sqrt();
                }
            }
            mx = mx.max(diag / cp + off);
        }
        mx
    };
    let chunks = n.div_ceil(CHUNK);
    maxima.clear();
    maxima.resize(chunks, 0.0);
    if n + links.len() >= PARALLEL_MIN {
        maxima
            .par_iter_mut()
            .enumerate()
            .for_each(|(ci, m)| *m = row_max(ci));
    } else {
        for (ci, m) in maxima.iter_mut().enumerate() {
            *m = row_max(ci);
        }
    }
    // Max is exact and order-independent.
    maxima.iter().fold(0.0, |a: Real, &b| a.max(b))
}

/// The stable forward-Euler step 2/λ̂ for a bound λ̂ from [`stability_bound`]; infinite for
/// λ̂ = 0 (nothing to limit the step).
pub fn stable_step(bound: Real) -> Real {
    if bound > 0.0 {
        2.0 / bound
    } else {
        Real::INFINITY
    }
}

/// Flux of every link into its first node, `out[k] = g_k (x[j_k] − x[i_k])` (resized to the
/// link count), parallel over fixed chunks of links when `links + nodes` ≥ [`PARALLEL_MIN`]
/// (`parallel`).
pub fn link_flux(links: LinkView<'_>, x: &[Real], out: &mut Vec<Real>, parallel: bool) {
    let m = links.len();
    out.clear();
    out.resize(m, 0.0);
    let (li, lj, g) = (links.i, links.j, links.weight);
    let kernel = |ci: usize, out: &mut [Real]| {
        let base = ci * CHUNK;
        for (k, q) in out.iter_mut().enumerate() {
            let l = base + k;
            *q = g[l] * (x[lj[l] as usize] - x[li[l] as usize]);
        }
    };
    if parallel {
        out.par_chunks_mut(CHUNK)
            .enumerate()
            .for_each(|(ci, o)| kernel(ci, o));
    } else {
        for (ci, o) in out.chunks_mut(CHUNK).enumerate() {
            kernel(ci, o);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn uniform_chain_bound_is_4g_over_c() {
        let n = 100;
        let i: Vec<u32> = (0..n - 1).collect();
        let j: Vec<u32> = (1..n).collect();
        let g = vec![3.0; (n - 1) as usize];
        let mut inc = Incidence::default();
        inc.build(&i, &j, n as usize).unwrap();
        let cap = vec![7.6; n as usize];
        let links = LinkView {
            i: &i,
            j: &j,
            weight: &g,
        };
        let b = stability_bound(&inc, links, &cap, |_| false, &mut Vec::new());
        assert!((b - 4.0 * 3.0 / 7.6).abs() < 1e-14);
        // All fixed: no bound.
        assert_eq!(
            stable_step(stability_bound(
                &inc,
                links,
                &cap,
                |_| true,
                &mut Vec::new()
            )),
            Real::INFINITY
        );
        let x: Vec<Real> = (0..n).map(|p| (p * p) as Real).collect();
        let mut f = Vec::new();
        link_flux(links, &x, &mut f, false);
        let mut fp = Vec::new();
        link_flux(links, &x, &mut fp, true);
        assert_eq!(f, fp);
        assert_eq!(f[2], 3.0 * (9.0 - 4.0));
        assert_eq!(inc.net_inflow(3, &f), f[3] - f[2]);
    }
}
