//! # hotfrac-network
//!
//! The network problem that heat (MODEL §6, Eq. 23) and fluid (MODEL §5, Eq. 16–18) share:
//! nodes with a capacity c_i, links k = (i, j) with a weight g_k, and the evolution
//!
//! c_i dx_i/dt = Σ_k g_k (x_j − x_i) + s_i,
//!
//! i.e. c ẋ = −L x + s with L the weighted graph Laplacian. For heat, x is the temperature,
//! c = m c_g and g the conductance of Eq. 24; for fluid, x is the domain pressure, c = V_r/K_f and
//! g = w³/(12 μ L_c) of Eq. 16. Some nodes are *fixed* (Dirichlet: a prescribed temperature,
//! a drained or fixed-pressure domain): their rows drop out, their links still count in their
//! neighbours' diagonals.
//!
//! What lives here:
//! - [`Incidence`]: the node→link compressed rows (offsets + items, salva's layout) built from
//!   the link end arrays, each node's items in link order;
//! - [`stability_bound`]: the Gershgorin bound λ̂ ≥ λ_max(c⁻¹L) over the free nodes, so the
//!   forward-Euler step dt ≤ 2/λ̂ is stable ([`stable_step`]), [`link_flux`] (one flux per link
//!   into its first node) and [`Incidence::net_inflow`] (each node's signed gather in link order):
//!   the explicit update is x_i += dt · net_inflow_i / c_i, written by each physics with its own
//!   bookkeeping;
//! - two solvers of the backward-Euler step (c/dt + L) x^{n+1} = (c/dt) x^n + s (+ Dirichlet
//!   terms): [`CgSolver`] (Jacobi-preconditioned conjugate gradients over the incidence, no
//!   factorisation) and [`CholeskySolver`] (faer's sparse Cholesky: a symbolic factorisation
//!   once per topology, a numeric factorisation per step). Both take the system as a
//!   [`BackwardEuler`] value.
//!
//! ## Determinism
//! Every pass runs over fixed chunks of [`CHUNK`] nodes or links, parallel above [`PARALLEL_MIN`],
//! each chunk writing only its own slots, and partial sums are reduced in chunk order, so the
//! results are bit-identical at any thread count. The Cholesky solve runs faer sequentially
//! (`Par::Seq`) for the same reason.
//!
//! ```
//! use hotfrac_network::*;
//! // A chain 0 – 1 – 2 of unit capacities and weights, node 0 fixed at 1, node 2 free.
//! let (i, j, g) = (vec![0u32, 1], vec![1u32, 2], vec![1.0, 1.0]);
//! let mut inc = Incidence::default();
//! inc.build(&i, &j, 3).unwrap();
//! let cap = vec![1.0; 3];
//! let fixed = |p: usize| p == 0;
//! let links = LinkView { i: &i, j: &j, weight: &g };
//! // Gershgorin: node 1 has row sum 2 + 1 (to free node 2), node 2 has 1 + 1: λ̂ = 3.
//! let mut maxima = Vec::new();
//! let bound = stability_bound(&inc, links, &cap, fixed, &mut maxima);
//! assert_eq!(bound, 3.0);
//! assert_eq!(stable_step(bound), 2.0 / 3.0);
//! // One backward-Euler step of dt = 1 from x = (1, 0, 0), by CG and by Cholesky.
//! let sys = BackwardEuler { incidence: &inc, links, capacity: &cap, fixed, source: None, dt: 1.0 };
//! let x_old = vec![1.0, 0.0, 0.0];
//! let mut x_cg = x_old.clone();
//! let rep = CgSolver::default().solve(&sys, &x_old, &mut x_cg, 1e-14, 100);
//! assert!(rep.converged);
//! let mut x_ch = x_old.clone();
//! let mut chol = CholeskySolver::default();
//! chol.solve(&sys, &x_old, &mut x_ch).unwrap();
//! // (2 + 1) x1 − x2 = 0 + 1, −x1 + (1 + 1) x2 = 0: x1 = 2/5, x2 = 1/5.
//! for x in [&x_cg, &x_ch] {
//!     assert!((x[1] - 0.4).abs() < 1e-14 && (x[2] - 0.2).abs() < 1e-14);
//! }
//! ```

mod cg;
mod cholesky;
mod explicit;
mod incidence;

pub use cg::{CgReport, CgSolver};
pub use cholesky::CholeskySolver;
pub use explicit::{link_flux, stability_bound, stable_step};
pub use incidence::Incidence;

#[doc(hidden)]
pub use rayon as __rayon;

use hotfrac_core::Real;

/// Fixed chunk length of the parallel loops (results do not depend on the thread count).
pub const CHUNK: usize = 1024;

/// Below this many nodes plus links the passes run on the calling thread.
///
/// NOTE PERF: a rayon fork–join costs microseconds, more than a whole step of a small network;
/// the sequential path runs the same per-chunk code, so the bits do not change.
pub const PARALLEL_MIN: usize = 4 * CHUNK;

/// Errors of the network layer.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum NetworkError {
    /// A link names a node out of range or joins a node to itself.
    #[error("link {link} joins {i} and {j} among {nodes} nodes")]
    BadLink {
        /// Link index.
        link: usize,
        /// First node.
        i: u32,
        /// Second node.
        j: u32,
        /// Node count.
        nodes: usize,
    },
    /// Array lengths do not fit together, or too many items for u32 indices.
    #[error("inconsistent network input: {what}")]
    Inconsistent {
        /// What does not fit.
        what: String,
    },
    /// The sparse Cholesky factorisation failed (matrix not positive definite, or out of
    /// memory).
    #[error("sparse Cholesky failed: {what}")]
    Factorisation {
        /// faer's reason.
        what: String,
    },
}

/// The links of a network as borrowed slices: link k joins `i[k]` and `j[k]` with weight
/// `weight[k]` ≥ 0 (a conductance: flow into i = weight (x_j − x_i)).
#[derive(Clone, Copy, Debug)]
pub struct LinkView<'a> {
    /// First node of each link.
    pub i: &'a [u32],
    /// Second node of each link.
    pub j: &'a [u32],
    /// Weight of each link (W/K for heat, m³/(Pa s) per metre for fluid).
    pub weight: &'a [Real],
}

impl LinkView<'_> {
    /// Number of links.
    pub fn len(&self) -> usize {
        self.i.len()
    }

    /// Whether there are no links.
    pub fn is_empty(&self) -> bool {
        self.i.is_empty()
    }

    /// The link of incidence item `it` and the node at its other end.
    #[inline(always)]
    pub fn other(&self, it: u32) -> (usize, usize) {
        let k = (it >> 1) as usize;
        (k, if it & 1 == 0 { self.j[k] } else { self.i[k] } as usize)
    }
}

/// One backward-Euler step of the network, (c/dt + L) x^{n+1} = (c/dt) x^n + s + Σ_{fixed q}
/// g x_q, as the solvers see it. `x` passed to a solver holds the Dirichlet values on the fixed
/// nodes (unchanged by the solve).
#[derive(Clone, Copy)]
pub struct BackwardEuler<'a, F> {
    /// Incidence built from `links` (same topology, same node count).
    pub incidence: &'a Incidence,
    /// The links and their weights.
    pub links: LinkView<'a>,
    /// Capacity c_i of each node (> 0 on free nodes; not read on fixed ones).
    pub capacity: &'a [Real],
    /// Whether node p is fixed (Dirichlet).
    pub fixed: F,
    /// Source s_i of each node (flow in per unit time), or none.
    pub source: Option<&'a [Real]>,
    /// Step, > 0.
    pub dt: Real,
}

/// Per-chunk partial sums of one pass (four sums and a count).
#[derive(Clone, Copy, Debug, Default)]
pub struct Part {
    /// Partial sums.
    pub s: [Real; 4],
    /// A count (non-finite values, …).
    pub bad: u32,
}

/// Sum the partial sums in chunk order.
pub fn reduce(parts: &[Part]) -> Part {
    let mut t = Part::default();
    for p in parts {
        for (a, b) in t.s.iter_mut().zip(&p.s) {
            *a += b;
        }
        t.bad += p.bad;
    }
    t
}

/// Run `$body` for every fixed chunk `$ci` of nodes `$lo..$lo + len`, with `$b` the chunk's
/// part of each mutable buffer `$buf` and `$part` its [`Part`]; in parallel over chunks when
/// `$par`, else in chunk order on this thread (same bits either way). `$parts` must hold
/// ⌈n / CHUNK⌉ parts.
#[macro_export]
macro_rules! chunked {
    ($par:expr, $n:expr, $parts:expr, [$($buf:expr),+],
     |$ci:ident, $lo:ident, [$($b:ident),+], $part:ident| $body:block) => {{
        #[allow(unused_imports)]
        use $crate::__rayon::prelude::*;
        let kernel = |$ci: usize, $($b: &mut [$crate::__Real],)+ $part: &mut $crate::Part| {
            let $lo = $ci * $crate::CHUNK;
            $body
        };
        if $par {
            ($($buf.par_chunks_mut($crate::CHUNK),)+ $parts.par_iter_mut())
                .into_par_iter()
                .enumerate()
                .for_each(|($ci, ($($b,)+ $part))| kernel($ci, $($b,)+ $part));
        } else {
            for ($ci, $part) in $parts.iter_mut().enumerate() {
                let lo = $ci * $crate::CHUNK;
                let hi = (lo + $crate::CHUNK).min($n);
                kernel($ci, $(&mut $buf[lo..hi],)+ $part);
            }
        }
    }};
}

#[doc(hidden)]
pub type __Real = Real;
