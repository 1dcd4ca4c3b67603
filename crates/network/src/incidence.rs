//! The node→link compressed rows of a network.

use crate::NetworkError;

/// Node→link incidence in compressed rows (salva's offsets + items): node p's items are
/// `items[offsets[p]..offsets[p + 1]]`, in link order, each `link << 1 | side` (side 0: p is the
/// link's i, 1: its j). Built by a counting sort, reusing its buffers (no allocation once grown).
#[derive(Clone, Debug, Default)]
pub struct Incidence {
    offsets: Vec<u32>,
    items: Vec<u32>,
    fill: Vec<u32>,
    rebuilds: u64,
}

impl Incidence {
    /// Build the rows of `n` nodes from the link ends `i`, `j` (equal lengths). Refuses a link
    /// to a node ≥ n or from a node to itself ([`NetworkError::BadLink`]), and more links than
    /// u32 items can index. On error the incidence is left empty.
    pub fn build(&mut self, i: &[u32], j: &[u32], n: usize) -> Result<(), NetworkError> {
        if i.len() != j.len() || n > u32::MAX as usize || i.len() > (u32::MAX >> 1) as usize {
            self.offsets.clear();
            return Err(NetworkError::Inconsistent {
                what: format!("{} first ends, {} second ends, {n} nodes", i.len(), j.len()),
            });
        }
        for k in 0..i.len() {
            let (a, b) = (i[k], j[k]);
            if a as usize >= n || b as usize >= n || a == b {
                self.offsets.clear();
                return Err(NetworkError::BadLink {
                    link: k,
                    i: a,
                    j: b,
                    nodes: n,
                });
            }
        }
        self.offsets.clear();
        self.offsets.resize(n + 1, 0);
        for k in 0..i.len() {
            self.offsets[i[k] as usize + 1] += 1;
            self.offsets[j[k] as usize + 1] += 1;
        }
        for p in 0..n {
            self.offsets[p + 1] += self.offsets[p];
        }
        self.fill.clear();
        self.fill.extend_from_slice(&self.offsets[..n]);
        self.items.clear();
        self.items.resize(2 * i.len(), 0);
        for k in 0..i.len() {
            let (a, b) = (i[k] as usize, j[k] as usize);
            self.items[self.fill[a] as usize] = (k as u32) << 1;
            self.fill[a] += 1;
            self.items[self.fill[b] as usize] = ((k as u32) << 1) | 1;
            self.fill[b] += 1;
        }
        self.rebuilds += 1;
        Ok(())
    }

    /// Number of nodes (0 before the first build).
    pub fn nodes(&self) -> usize {
        self.offsets.len().saturating_sub(1)
    }

    /// Number of builds so far.
    pub fn rebuilds(&self) -> u64 {
        self.rebuilds
    }

    /// The items of node `p`.
    #[inline(always)]
    pub fn links_of(&self, p: usize) -> &[u32] {
        &self.items[self.offsets[p] as usize..self.offsets[p + 1] as usize]
    }

    /// Net flow into node `p`, Σ over its links in link order of +flux (p is the link's i) or
    /// −flux (p is its j), `flux[k]` being link k's flow into its first node.
    #[inline(always)]
    pub fn net_inflow(&self, p: usize, flux: &[crate::__Real]) -> crate::__Real {
        let mut s = 0.0;
        for &it in self.links_of(p) {
            let q = flux[(it >> 1) as usize];
            // NOTE PERF: branch-free select: side 0 is i (+Q), side 1 is j (−Q).
            s += if it & 1 == 0 { q } else { -q };
        }
        s
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rows_in_link_order_and_errors() {
        let mut inc = Incidence::default();
        inc.build(&[0, 1, 0], &[1, 2, 2], 3).unwrap();
        assert_eq!(inc.nodes(), 3);
        assert_eq!(inc.links_of(0), &[0, 2 << 1]);
        assert_eq!(inc.links_of(1), &[1, 1 << 1]);
        assert_eq!(inc.links_of(2), &[(1 << 1) | 1, (2 << 1) | 1]);
        assert_eq!(inc.net_inflow(2, &[5.0, 1.0, 2.0]), -3.0);
        assert!(matches!(
            inc.build(&[0], &[0], 3),
            Err(NetworkError::BadLink { link: 0, .. })
        ));
        assert!(inc.build(&[0], &[3], 3).is_err());
        assert_eq!(inc.nodes(), 0);
        assert_eq!(inc.rebuilds(), 1);
    }
}
