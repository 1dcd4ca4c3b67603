//! Uniform-grid broad phase (cell list).
//!
//! Algorithm: the cell side is `h = 2·(r_max + margin)` (slightly inflated against rounding), the
//! largest interaction distance, so every candidate of particle `i` lies in the 3×3 block of cells
//! around its own. The grid covers the bounding box of the centres; when that box is so sparse
//! that the grid would exceed ~4 cells per particle, `h` is doubled until it does not (larger
//! cells stay correct). Particles are binned by a counting sort (cell counts, exclusive prefix
//! sum, stable scatter — no hashing), so each cell lists its particles in ascending index.
//! Then, for every `i` in ascending order, the 9 neighbouring cells are scanned for `j > i`
//! passing the exact test [`within`]; the few hits of one `i` are sorted, which
//! makes the whole list sorted by `(i, j)` with no global sort. Above a size threshold the `i`
//! range is split into fixed chunks processed in parallel with rayon and concatenated in order,
//! so the result is identical for any thread count. All buffers are kept between calls.

use crate::{within, BroadPhase, INFLATE};
use hotfrac_core::Vec2;
use rayon::prelude::*;

/// Particles per parallel chunk.
const CHUNK: usize = 4096;

/// Uniform grid broad phase, cell size `2·(max radius + margin)`, counting sort into cells.
#[derive(Clone, Debug)]
pub struct CellList {
    /// Particle count from which the pair loop runs in parallel (`usize::MAX`: never).
    pub parallel_threshold: usize,
    cell_of: Vec<u32>,
    cell_start: Vec<u32>,
    sorted: Vec<u32>,
    chunks: Vec<Vec<(u32, u32)>>,
}

impl Default for CellList {
    fn default() -> Self {
        Self::new()
    }
}

struct Grid<'a> {
    origin: Vec2,
    inv_h: f64,
    nx: usize,
    ny: usize,
    cell_start: &'a [u32],
    sorted: &'a [u32],
}

impl Grid<'_> {
    #[inline(always)]
    fn coords(&self, x: Vec2) -> (usize, usize) {
        let cx = ((x.x - self.origin.x) * self.inv_h) as usize;
        let cy = ((x.y - self.origin.y) * self.inv_h) as usize;
        (cx.min(self.nx - 1), cy.min(self.ny - 1))
    }

    fn pairs_of_range(
        &self,
        range: std::ops::Range<usize>,
        pos: &[Vec2],
        radius: &[f64],
        margin: f64,
        out: &mut Vec<(u32, u32)>,
    ) {
        for i in range {
            let xi = pos[i];
            let ri = radius[i];
            let (cx, cy) = self.coords(xi);
            let start_len = out.len();
            let y0 = cy.saturating_sub(1);
            let y1 = (cy + 1).min(self.ny - 1);
            let x0 = cx.saturating_sub(1);
            let x1 = (cx + 1).min(self.nx - 1);
            for y in y0..=y1 {
                let row = y * self.nx;
                // Cells x0..=x1 of one row are contiguous in the sorted array.
                let a = self.cell_start[row + x0] as usize;
                let b = self.cell_start[row + x1 + 1] as usize;
                for &j in &self.sorted[a..b] {
                    let ju = j as usize;
                    if ju > i && within(xi, pos[ju], ri, radius[ju], margin) {
                        out.push((i as u32, j));
                    }
                }
            }
            let hits = &mut out[start_len..];
            if hits.len() > 1 {
                hits.sort_unstable();
            }
        }
    }
}

impl CellList {
    /// A new, empty cell list (parallel from 20 000 particles).
    pub fn new() -> Self {
        Self {
            parallel_threshold: 20_000,
            cell_of: Vec::new(),
            cell_start: Vec::new(),
            sorted: Vec::new(),
            chunks: Vec::new(),
        }
    }
}

impl BroadPhase for CellList {
    fn find_pairs(&mut self, pos: &[Vec2], radius: &[f64], margin: f64, out: &mut Vec<(u32, u32)>) {
        assert_eq!(pos.len(), radius.len(), "pos and radius lengths differ");
        out.clear();
        let n = pos.len();
        if n < 2 {
            return;
        }
        let mut lo = pos[0];
        let mut hi = pos[0];
        let mut r_max = radius[0];
        for (x, &r) in pos.iter().zip(radius) {
            lo = lo.min(*x);
            hi = hi.max(*x);
            r_max = r_max.max(r);
        }
        let mut h = 2.0 * (r_max + margin) * INFLATE;
        assert!(
            lo.is_finite() && hi.is_finite(),
            "non-finite particle position"
        );
        if h.is_nan() || h <= 0.0 || h.is_infinite() {
            // Zero interaction distance: nothing can satisfy the strict test.
            return;
        }
        let ext = hi - lo;
        let max_cells = 4 * n + 64;
        let (nx, ny) = loop {
            let nx = (ext.x / h) as usize + 1;
            let ny = (ext.y / h) as usize + 1;
            if nx.saturating_mul(ny) <= max_cells {
                break (nx, ny);
            }
            h *= 2.0;
        };
        // One extra column of padding makes `row + x1 + 1` always valid.
        let ncells = nx * ny;
        self.cell_start.clear();
        self.cell_start.resize(ncells + 2, 0);
        self.cell_of.clear();
        self.cell_of.resize(n, 0);
        self.sorted.clear();
        self.sorted.resize(n, 0);
        let inv_h = 1.0 / h;
        {
            let grid = Grid {
                origin: lo,
                inv_h,
                nx,
                ny,
                cell_start: &[],
                sorted: &[],
            };
            for (i, x) in pos.iter().enumerate() {
                let (cx, cy) = grid.coords(*x);
                let c = cy * nx + cx;
                self.cell_of[i] = c as u32;
                self.cell_start[c + 1] += 1;
            }
        }
        for c in 0..=ncells {
            self.cell_start[c + 1] += self.cell_start[c];
        }
        // Stable scatter (uses cell_start[c] as a cursor, restored afterwards).
        for i in 0..n {
            let c = self.cell_of[i] as usize;
            let k = self.cell_start[c];
            self.sorted[k as usize] = i as u32;
            self.cell_start[c] = k + 1;
        }
        for c in (1..=ncells).rev() {
            self.cell_start[c] = self.cell_start[c - 1];
        }
        self.cell_start[0] = 0;
        let grid = Grid {
            origin: lo,
            inv_h,
            nx,
            ny,
            cell_start: &self.cell_start,
            sorted: &self.sorted,
        };
        if n < self.parallel_threshold {
            grid.pairs_of_range(0..n, pos, radius, margin, out);
        } else {
            let nchunks = n.div_ceil(CHUNK);
            if self.chunks.len() < nchunks {
                self.chunks.resize_with(nchunks, Vec::new);
            }
            self.chunks[..nchunks]
                .par_iter_mut()
                .enumerate()
                .for_each(|(k, buf)| {
                    buf.clear();
                    let range = k * CHUNK..((k + 1) * CHUNK).min(n);
                    grid.pairs_of_range(range, pos, radius, margin, buf);
                });
            let total: usize = self.chunks[..nchunks].iter().map(Vec::len).sum();
            out.reserve(total);
            for buf in &self.chunks[..nchunks] {
                out.extend_from_slice(buf);
            }
        }
    }

    fn name(&self) -> &'static str {
        "cell_list"
    }
}
