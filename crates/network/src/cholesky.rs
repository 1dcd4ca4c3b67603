//! The backward-Euler step by faer's sparse Cholesky factorisation, symbolic part reused.
//!
//! The matrix is assembled over *all* nodes with the pattern of the incidence (one diagonal
//! entry per node, one upper entry per linked pair): on a fixed node the row and column are the
//! identity (its off-diagonal values 0, its right-hand side the Dirichlet value), so which nodes
//! are fixed can change from step to step (a domain saturating, a boundary switching) without
//! touching the pattern. Hence the split, faer's own (STYLE.md):
//!
//! - **symbolic** (once per topology, [`CholeskySolver::analyse`]): the upper pattern in
//!   compressed columns, AMD ordering, elimination tree, supernodes; cost grows with the fill;
//! - **numeric** (every step, [`CholeskySolver::solve`]): the values of A = c/dt + L from the
//!   links, the L Lᵀ factorisation in the kept symbolic structure and two triangular solves.
//!
//! The topology key is the incidence's rebuild count and the node and link counts; the solver
//! re-analyses when it changes. faer runs sequentially (`Par::Seq`) so the bits do not depend on
//! the thread count.

use crate::{BackwardEuler, Incidence, NetworkError};
use faer::dyn_stack::{MemBuffer, MemStack};
use faer::linalg::cholesky::llt::factor::LltRegularization;
use faer::sparse::linalg::cholesky::{
    factorize_symbolic_cholesky, CholeskySymbolicParams, SymbolicCholesky, SymmetricOrdering,
};
use faer::sparse::{SparseColMatRef, SymbolicSparseColMatRef};
use faer::{Conj, MatMut, Par, Side};
use hotfrac_core::Real;

/// Sparse Cholesky solver of the backward-Euler network step with the symbolic factorisation
/// kept while the topology is unchanged. Scratch only: it can always be rebuilt.
///
/// # Performance
/// For planar networks (domains, particle contacts) with AMD ordering the factor has
/// O(n log n) entries; the numeric factorisation and solve are a few times the cost of a
/// handful of CG iterations, and independent of how stiff the system is (c/dt against g).
/// See the `// NOTE PERF:` in the hydraulics crate for the measured comparison with CG.
#[derive(Default)]
pub struct CholeskySolver {
    /// Upper compressed columns: column pointers, row indices (sorted), per link the value slot
    /// of its off-diagonal entry, per node the slot of its diagonal.
    col_ptr: Vec<u32>,
    row_idx: Vec<u32>,
    link_slot: Vec<u32>,
    diag_slot: Vec<u32>,
    values: Vec<Real>,
    l_values: Vec<Real>,
    rhs: Vec<Real>,
    symbolic: Option<SymbolicCholesky<u32>>,
    mem: Option<MemBuffer>,
    key: Option<(u64, usize, usize)>,
    analyses: u64,
    factorisations: u64,
}

impl std::fmt::Debug for CholeskySolver {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("CholeskySolver")
            .field("nodes", &self.diag_slot.len())
            .field("factor_entries", &self.factor_entries())
            .field("analyses", &self.analyses)
            .field("factorisations", &self.factorisations)
            .finish()
    }
}

impl CholeskySolver {
    /// Number of symbolic analyses so far (one per topology).
    pub fn analyses(&self) -> u64 {
        self.analyses
    }

    /// Number of numeric factorisations so far (one per solve).
    pub fn factorisations(&self) -> u64 {
        self.factorisations
    }

    /// Number of entries of the factor L (0 before the first analysis).
    pub fn factor_entries(&self) -> usize {
        self.symbolic.as_ref().map_or(0, |s| s.len_val())
    }

    /// Forget the symbolic factorisation (the next solve re-analyses).
    pub fn invalidate(&mut self) {
        self.key = None;
    }

    /// The symbolic step: pattern, ordering and symbolic factorisation for the topology of
    /// `inc` (built from `i`, `j`). Called by [`solve`](Self::solve) when the topology changed.
    pub fn analyse(&mut self, inc: &Incidence, i: &[u32], j: &[u32]) -> Result<(), NetworkError> {
        let n = inc.nodes();
        let m = i.len();
        // Column p holds the rows q ≤ p: its diagonal and its links to lower nodes, sorted.
        self.col_ptr.clear();
        self.row_idx.clear();
        self.link_slot.clear();
        self.link_slot.resize(m, u32::MAX);
        self.diag_slot.clear();
        self.diag_slot.resize(n, 0);
        self.col_ptr.push(0);
        let mut rows: Vec<(u32, u32)> = Vec::new();
        for p in 0..n {
            rows.clear();
            rows.push((p as u32, u32::MAX));
            for &it in inc.links_of(p) {
                let k = (it >> 1) as usize;
                let q = if it & 1 == 0 { j[k] } else { i[k] };
                if (q as usize) < p {
                    rows.push((q, k as u32));
                }
            }
            rows.sort_unstable();
            let mut last = u32::MAX;
            for &(q, k) in &rows {
                if q != last {
                    self.row_idx.push(q);
                    last = q;
                }
                let slot = (self.row_idx.len() - 1) as u32;
                if k == u32::MAX {
                    self.diag_slot[p] = slot;
                } else {
                    self.link_slot[k as usize] = slot;
                }
            }
            self.col_ptr.push(self.row_idx.len() as u32);
        }
        let pattern =
            SymbolicSparseColMatRef::new_checked(n, n, &self.col_ptr, None, &self.row_idx);
        let symbolic = factorize_symbolic_cholesky(
            pattern,
            Side::Upper,
            SymmetricOrdering::Amd,
            CholeskySymbolicParams::default(),
        )
        .map_err(|e| NetworkError::Factorisation {
            what: format!("{e:?}"),
        })?;
        let req = symbolic
            .factorize_numeric_llt_scratch::<Real>(Par::Seq, Default::default())
            .or(symbolic.solve_in_place_scratch::<Real>(1, Par::Seq));
        self.mem = Some(MemBuffer::new(req));
        self.l_values.clear();
        self.l_values.resize(symbolic.len_val(), 0.0);
        self.values.clear();
        self.values.resize(self.row_idx.len(), 0.0);
        self.rhs.clear();
        self.rhs.resize(n, 0.0);
        self.symbolic = Some(symbolic);
        self.key = Some((inc.rebuilds(), n, m));
        self.analyses += 1;
        Ok(())
    }

    /// Solve the backward-Euler step `sys` from `x_old` into `x` (which holds the Dirichlet
    /// values on the fixed nodes; they are kept). Re-analyses if the topology changed, then
    /// assembles, factorises numerically and solves. Nothing is allocated while the topology is
    /// unchanged.
    pub fn solve<F>(
        &mut self,
        sys: &BackwardEuler<'_, F>,
        x_old: &[Real],
        x: &mut [Real],
    ) -> Result<(), NetworkError>
    where
        F: Fn(usize) -> bool + Sync,
    {
        let inc = sys.incidence;
        let links = sys.links;
        let n = inc.nodes();
        if x.len() != n || x_old.len() != n || sys.capacity.len() != n {
            return Err(NetworkError::Inconsistent {
                what: format!(
                    "{} unknowns, {} old values, {} capacities for {n} nodes",
                    x.len(),
                    x_old.len(),
                    sys.capacity.len()
                ),
            });
        }
        if self.key != Some((inc.rebuilds(), n, links.len())) {
            self.analyse(inc, links.i, links.j)?;
        }
        let fixed = &sys.fixed;
        let (dt, cap, g) = (sys.dt, sys.capacity, links.weight);
        // Assembly: diagonal c/dt (1 on fixed nodes), then every link.
        self.values.fill(0.0);
        for p in 0..n {
            let fp = fixed(p);
            self.values[self.diag_slot[p] as usize] = if fp { 1.0 } else { cap[p] / dt };
            self.rhs[p] = if fp {
                x[p]
            } else {
                cap[p] * x_old[p] / dt + sys.source.map_or(0.0, |s| s[p])
            };
        }
        for (k, &gk) in g.iter().enumerate() {
            let (a, b) = (links.i[k] as usize, links.j[k] as usize);
            let (fa, fb) = (fixed(a), fixed(b));
            if !fa {
                self.values[self.diag_slot[a] as usize] += gk;
            }
            if !fb {
                self.values[self.diag_slot[b] as usize] += gk;
            }
            match (fa, fb) {
                (false, false) => self.values[self.link_slot[k] as usize] -= gk,
                (false, true) => self.rhs[a] += gk * x[b],
                (true, false) => self.rhs[b] += gk * x[a],
                (true, true) => {}
            }
        }
        let symbolic = self.symbolic.as_ref().expect("analysed above");
        let mem = self.mem.as_mut().expect("analysed above");
        let pattern =
            SymbolicSparseColMatRef::new_checked(n, n, &self.col_ptr, None, &self.row_idx);
        let a = SparseColMatRef::new(pattern, &self.values);
        let llt = symbolic
            .factorize_numeric_llt::<Real>(
                &mut self.l_values,
                a,
                Side::Upper,
                LltRegularization::default(),
                Par::Seq,
                MemStack::new(mem),
                Default::default(),
            )
            .map_err(|e| NetworkError::Factorisation {
                what: format!("{e:?}"),
            })?;
        llt.solve_in_place_with_conj(
            Conj::No,
            MatMut::from_column_major_slice_mut(&mut self.rhs, n, 1),
            Par::Seq,
            MemStack::new(mem),
        );
        self.factorisations += 1;
        for (p, (xp, &sol)) in x.iter_mut().zip(&self.rhs).enumerate() {
            if !fixed(p) {
                *xp = sol;
            }
        }
        Ok(())
    }
}
