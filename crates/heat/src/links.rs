//! The conduction links: the particle pairs that exchange heat and their conductances.

use hotfrac_core::Real;
use std::sync::atomic::{AtomicU64, Ordering};

static NEXT_GENERATION: AtomicU64 = AtomicU64::new(1);

/// A value never handed out before (process-wide), so that two different link sets or states
/// never share a generation.
pub(crate) fn fresh_generation() -> u64 {
    NEXT_GENERATION.fetch_add(1, Ordering::Relaxed)
}

/// Conduction links in structure-of-arrays form: link k joins particles `i[k] < j[k]` with
/// conductance `conductance[k]` (W/K per metre of thickness, Eq. 23–24, see
/// [`conductance`](crate::conductance)). The coupler builds it from the bonds and the touching
/// contacts, sorted by (i, j).
///
/// The solver does not need the links sorted, but their order fixes the order of every sum, so
/// a deterministic order (sorted) gives reproducible bits.
///
/// ## Change detection
/// The [`HeatSolver`](crate::HeatSolver) caches a CSR incidence list built from `i`/`j` and a
/// stable-step bound built from `conductance`. Every mutating method stamps the set with a fresh,
/// process-unique generation: [`push`](Self::push), [`clear`](Self::clear),
/// [`sort`](Self::sort) and [`touch`](Self::touch) change the *topology* generation (the
/// solver rebuilds its CSR), [`set_conductance`](Self::set_conductance) and
/// [`conductance_mut`](Self::conductance_mut) only the *values* generation (the solver only
/// recomputes the bound). After editing the public vectors directly, call
/// [`touch`](Self::touch). As a safety net the solver also rebuilds whenever the link count
/// differs from the cached one.
#[derive(Clone, Debug, Default, serde::Serialize, serde::Deserialize)]
pub struct ConductionLinks {
    /// First particle of each link (the smaller index).
    pub i: Vec<u32>,
    /// Second particle of each link (the larger index).
    pub j: Vec<u32>,
    /// Conductance G of each link, W/K per metre of thickness.
    pub conductance: Vec<Real>,
    /// (A checkpoint restores a fresh generation: generations are unique within a process only.)
    #[serde(skip, default = "fresh_generation")]
    topology: u64,
    #[serde(skip, default = "fresh_generation")]
    values: u64,
}

impl ConductionLinks {
    /// An empty set.
    pub fn new() -> Self {
        Self::default()
    }

    /// An empty set with room for `n` links.
    pub fn with_capacity(n: usize) -> Self {
        Self {
            i: Vec::with_capacity(n),
            j: Vec::with_capacity(n),
            conductance: Vec::with_capacity(n),
            ..Self::default()
        }
    }

    /// Add a link between particles `a` and `b` (in either order; stored as i < j) with
    /// conductance `g`, W/K per metre of thickness. A self-link (`a == b`) is stored as given and
    /// rejected by the solver.
    pub fn push(&mut self, a: u32, b: u32, g: Real) {
        let (i, j) = if a <= b { (a, b) } else { (b, a) };
        self.i.push(i);
        self.j.push(j);
        self.conductance.push(g);
        self.touch();
    }

    /// Remove every link (keeps the allocation).
    pub fn clear(&mut self) {
        self.i.clear();
        self.j.clear();
        self.conductance.clear();
        self.touch();
    }

    /// Number of links.
    pub fn len(&self) -> usize {
        self.i.len()
    }

    /// Whether there are no links.
    pub fn is_empty(&self) -> bool {
        self.i.is_empty()
    }

    /// Set the conductance of link `k`, W/K per metre of thickness (e.g. after radii changed).
    pub fn set_conductance(&mut self, k: usize, g: Real) {
        self.conductance[k] = g;
        self.values = fresh_generation();
    }

    /// Mutable access to all conductances (marks the values changed).
    pub fn conductance_mut(&mut self) -> &mut [Real] {
        self.values = fresh_generation();
        &mut self.conductance
    }

    /// Sort the links by (i, j) (stable; conductances follow their links).
    pub fn sort(&mut self) {
        let sorted = self
            .i
            .windows(2)
            .zip(self.j.windows(2))
            .all(|(a, b)| (a[0], b[0]) <= (a[1], b[1]));
        if !sorted {
            let mut idx: Vec<u32> = (0..self.len() as u32).collect();
            idx.sort_by_key(|&k| (self.i[k as usize], self.j[k as usize]));
            self.i = idx.iter().map(|&k| self.i[k as usize]).collect();
            self.j = idx.iter().map(|&k| self.j[k as usize]).collect();
            self.conductance = idx.iter().map(|&k| self.conductance[k as usize]).collect();
        }
        self.touch();
    }

    /// Mark the links (topology and values) changed after a direct edit of the public vectors.
    pub fn touch(&mut self) {
        self.topology = fresh_generation();
        self.values = self.topology;
    }

    /// Generation of the topology (`i`, `j`).
    pub fn topology_generation(&self) -> u64 {
        self.topology
    }

    /// Generation of the conductance values.
    pub fn values_generation(&self) -> u64 {
        self.values
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn push_orders_and_generations_change() {
        let mut l = ConductionLinks::new();
        let g0 = l.topology_generation();
        l.push(3, 1, 2.0);
        l.push(0, 2, 1.0);
        assert_eq!((l.i[0], l.j[0]), (1, 3));
        let g1 = l.topology_generation();
        assert_ne!(g0, g1);
        l.set_conductance(0, 5.0);
        assert_eq!(l.topology_generation(), g1);
        assert_ne!(l.values_generation(), g1);
        l.sort();
        assert_eq!(l.i, vec![0, 1]);
        assert_eq!(l.j, vec![2, 3]);
        assert_eq!(l.conductance, vec![1.0, 5.0]);
        assert_ne!(l.topology_generation(), g1);
        let c = l.clone();
        assert_eq!(c.topology_generation(), l.topology_generation());
        l.clear();
        assert!(l.is_empty());
        assert_ne!(c.topology_generation(), l.topology_generation());
    }
}
