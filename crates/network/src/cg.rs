//! The backward-Euler step by Jacobi-preconditioned conjugate gradients over the incidence.
//!
//! A = c/dt + L on the free nodes (its diagonal c_i/dt + Σ_j g_ij counts every link, its
//! off-diagonal −g_ij only links between free nodes), b = (c/dt) x^n + s + Σ_{fixed q} g x_q.
//! A is symmetric positive definite (c > 0) and an M-matrix, so the exact solution obeys the
//! discrete maximum principle for every dt. No matrix is stored: A p is a gather over the
//! incidence.
//!
//! Passes over fixed chunks of [`CHUNK`](crate::CHUNK) nodes (parallel above
//! [`PARALLEL_MIN`]), each writing only its own chunk and reducing per-chunk partial sums in
//! chunk order, so every dot product — and so every iterate — is bit-identical at any thread
//! count.

use crate::{chunked, reduce, BackwardEuler, Part, CHUNK, PARALLEL_MIN};
use hotfrac_core::Real;

/// What one [`CgSolver::solve`] did.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct CgReport {
    /// Iterations (one A p product each).
    pub iterations: u64,
    /// Whether ‖r‖₂ ≤ tolerance ‖b‖₂ was reached (by the CG recurrence).
    pub converged: bool,
    /// ‖r‖₂² of the recurrence at the end.
    pub rr: Real,
    /// ‖b‖₂² over the free nodes.
    pub bb: Real,
}

/// Scratch of the CG solve, one entry per node (grown, never shrunk): the Jacobi diagonal, the
/// residual, the search direction and A p. Holds no state between solves.
#[derive(Clone, Debug, Default)]
pub struct CgSolver {
    diag: Vec<Real>,
    r: Vec<Real>,
    p: Vec<Real>,
    q: Vec<Real>,
    parts: Vec<Part>,
}

impl CgSolver {
    /// Solve the backward-Euler step `sys` from `x_old` (x^n) into `x`, which enters as the
    /// warm start on the free nodes and holds the Dirichlet values on the fixed ones (left
    /// unchanged). Stops when ‖b − A x‖₂ ≤ `tolerance` ‖b‖₂ (recurrence residual) or after
    /// `max_iterations`; `x` then holds the last iterate. Nothing is allocated once the buffers
    /// have grown to the problem size.
    pub fn solve<F>(
        &mut self,
        sys: &BackwardEuler<'_, F>,
        x_old: &[Real],
        x: &mut [Real],
        tolerance: Real,
        max_iterations: u64,
    ) -> CgReport
    where
        F: Fn(usize) -> bool + Sync,
    {
        let n = x.len();
        let par = n + sys.links.len() >= PARALLEL_MIN;
        let CgSolver {
            diag,
            r,
            p,
            q,
            parts,
        } = self;
        for v in [&mut *diag, &mut *r, &mut *p, &mut *q] {
            v.clear();
            v.resize(n, 0.0);
        }
        parts.clear();
        parts.resize(n.div_ceil(CHUNK), Part::default());
        let inc = sys.incidence;
        let links = sys.links;
        let g = links.weight;
        let cap = sys.capacity;
        let fixed = &sys.fixed;
        let dt = sys.dt;
        let source = sys.source;

        // Pass 1: diagonal, right-hand side norm, initial residual r = b − A x and direction
        // p = r / diag.
        {
            let temp = &*x;
            chunked!(
                par,
                n,
                parts,
                [diag, r, p],
                |_ci, lo, [d, res, dir], part| {
                    let mut s = [0.0; 4];
                    for k in 0..d.len() {
                        let i = lo + k;
                        if fixed(i) {
                            (d[k], res[k], dir[k]) = (1.0, 0.0, 0.0);
                            continue;
                        }
                        let (c, xi) = (cap[i], temp[i]);
                        let (mut gsum, mut flow, mut dirichlet) = (0.0, 0.0, 0.0);
                        for &it in inc.links_of(i) {
                            let (l, o) = links.other(it);
                            gsum += g[l];
                            flow += g[l] * (temp[o] - xi);
                            if fixed(o) {
                                dirichlet += g[l] * temp[o];
                            }
                        }
                        let di = c / dt + gsum;
                        let mut ri = c * (x_old[i] - xi) / dt + flow;
                        let mut bi = c * x_old[i] / dt + dirichlet;
                        if let Some(src) = source {
                            ri += src[i];
                            bi += src[i];
                        }
                        (d[k], res[k], dir[k]) = (di, ri, ri / di);
                        s[0] += ri * ri;
                        s[1] += ri * ri / di;
                        s[2] += bi * bi;
                    }
                    *part = Part { s, bad: 0 };
                }
            );
        }
        let first = reduce(parts);
        let (mut rr, mut rz, bb) = (first.s[0], first.s[1], first.s[2]);
        let threshold = tolerance * tolerance * bb;
        let mut iterations = 0u64;
        while rr > threshold && iterations < max_iterations {
            // q = A p and p·q.
            {
                let (p, d) = (&p[..], &diag[..]);
                chunked!(par, n, parts, [q], |_ci, lo, [aq], part| {
                    let mut pq = 0.0;
                    for (k, out) in aq.iter_mut().enumerate() {
                        let i = lo + k;
                        if fixed(i) {
                            *out = 0.0;
                            continue;
                        }
                        // p is 0 on fixed nodes: no test needed in the gather.
                        let mut v = d[i] * p[i];
                        for &it in inc.links_of(i) {
                            let (l, o) = links.other(it);
                            v -= g[l] * p[o];
                        }
                        *out = v;
                        pq += p[i] * v;
                    }
                    *part = Part {
                        s: [pq, 0.0, 0.0, 0.0],
                        bad: 0,
                    };
                });
            }
            let pq = reduce(parts).s[0];
            let alpha = rz / pq;
            if !(pq > 0.0 && alpha.is_finite()) {
                break;
            }
            // x += α p, r −= α q, and the new r·r, r·z.
            {
                let (p, q, d) = (&p[..], &q[..], &diag[..]);
                chunked!(par, n, parts, [x, r], |_ci, lo, [xs, res], part| {
                    let mut s = [0.0; 4];
                    for k in 0..xs.len() {
                        let i = lo + k;
                        xs[k] += alpha * p[i];
                        res[k] -= alpha * q[i];
                        s[0] += res[k] * res[k];
                        s[1] += res[k] * res[k] / d[i];
                    }
                    *part = Part { s, bad: 0 };
                });
            }
            iterations += 1;
            let red = reduce(parts);
            rr = red.s[0];
            if rr <= threshold {
                break;
            }
            let beta = red.s[1] / rz;
            rz = red.s[1];
            // p = z + β p, z = r / diag.
            {
                let (r, d) = (&r[..], &diag[..]);
                chunked!(par, n, parts, [p], |_ci, lo, [dir], _part| {
                    for (k, pk) in dir.iter_mut().enumerate() {
                        let i = lo + k;
                        *pk = r[i] / d[i] + beta * *pk;
                    }
                });
            }
        }
        CgReport {
            iterations,
            converged: rr <= threshold,
            rr,
            bb,
        }
    }
}
