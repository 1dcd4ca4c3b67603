//! Domains: the faces of the planar graph of closed particle pairs (MODEL §5, paper §2.3).
//!
//! Vertices are particle centres; edges are the pairs that are bonded, in contact, or open by
//! less than the cut-off gap. Each vertex keeps its neighbours sorted counter-clockwise by the
//! angle of the edge (a half-edge structure in compressed rows with slack). A face is walked
//! by the paper's rule of the smallest turning angle: arriving at v from u, leave along the
//! edge that comes next *clockwise* from v→u, i.e. the neighbour preceding u in v's
//! counter-clockwise list. Every half-edge lies on exactly one walked cycle; cycles of positive
//! signed area (counter-clockwise) are the **domains**, the others are the outer boundaries of
//! the connected components.
//!
//! ## Degenerate input, handled deterministically
//! - a vertex of degree 1 (a dangling edge): the walk turns back along the edge, which then
//!   borders the same face on both sides (zero area, no channel);
//! - a vertex of degree 0: belongs to no face;
//! - crossing edges (possible between open pairs within the cut-off): of two edges that cross,
//!   the longer is left out of the graph (ties: the larger (i, j)); in an incremental update an
//!   added edge that crosses a present one within two rings of its ends follows the same rule;
//!   an edge left out is reconsidered at the next full detection ([`DomainSet::dropped_crossings`]);
//! - a component lying inside a domain (an island) is not subtracted from that domain's area.
//!
//! ## Re-derivation where the topology changed
//! [`DomainSet::update`] takes the pairs whose edge status may have changed, applies the
//! changes to the adjacency, and re-walks only the faces that touched an end of a changed edge
//! (every other face keeps its slot, cycle and half-edges). It returns a [`TopologyChange`]: the
//! groups of old and new faces that exchanged half-edges, so the fluid can be carried over
//! (merges add, splits share).
//!
//! # See also
//! [`DomainSet::assert_well_formed`] checks Euler's formula and the area and edge invariants.

use crate::{HydraulicError, HydraulicInput, HydraulicParameters, PairKind};
use hotfrac_core::{Real, Vec2};

/// "No face" / "no slot".
pub const NONE: u32 = u32::MAX;

/// The groups of old and new faces an [`update`](DomainSet::update) exchanged: within a group
/// the old faces' fluid goes to the new faces. `old[k]`/`new[k]` are slot numbers and
/// `old_group[k]`/`new_group[k]` their group ids (0..groups).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct TopologyChange {
    /// Old face slots that were re-walked (their state is read before any new face is written).
    pub old: Vec<u32>,
    /// Group of each old face.
    pub old_group: Vec<u32>,
    /// New face slots (possibly reusing old slots).
    pub new: Vec<u32>,
    /// Group of each new face.
    pub new_group: Vec<u32>,
    /// Number of groups.
    pub groups: u32,
    /// Whether the update fell back to a full re-detection (all slots renewed; then every old
    /// face and every new face form one group).
    pub full: bool,
}

/// The domain structure: adjacency sorted by angle, the walked faces and their geometry.
///
/// # Performance
/// A full detection sorts each vertex's edges by angle and walks every half-edge once:
/// O(E log deg). An update touches only the faces around the changed edges.
#[derive(Clone, Debug, Default, serde::Serialize, serde::Deserialize)]
pub struct DomainSet {
    start: Vec<u32>,
    deg: Vec<u32>,
    room: Vec<u32>,
    nbr: Vec<u32>,
    face: Vec<u32>,
    f_start: Vec<u32>,
    f_len: Vec<u32>,
    alive: Vec<bool>,
    domain: Vec<bool>,
    arena: Vec<u32>,
    area: Vec<Real>,
    centroid: Vec<Vec2>,
    free: Vec<u32>,
    garbage: usize,
    edges: usize,
    dropped: usize,
    revision: u64,
    full_builds: u64,
    crossing_events: u64,
    scratch_cycle: Vec<u32>,
}

/// Whether pair k of the input is an edge of the domain graph.
/// `cutoff` is the fluid's cut-off gap ([`HydraulicParameters::cutoff_gap`]), taken once per
/// scan by the caller.
fn is_edge(input: &HydraulicInput<'_>, cutoff: Real, k: usize) -> bool {
    match input.pairs.kind[k] {
        PairKind::Bonded | PairKind::Contact => true,
        PairKind::Open => input.pairs.gap[k] < cutoff,
    }
}

/// Whether segments ab and cd cross properly (not at a shared end).
fn crosses(a: Vec2, b: Vec2, c: Vec2, d: Vec2) -> bool {
    let o = |p: Vec2, q: Vec2, r: Vec2| (q - p).perp_dot(r - p);
    let (d1, d2) = (o(a, b, c), o(a, b, d));
    let (d3, d4) = (o(c, d, a), o(c, d, b));
    d1 * d2 < 0.0 && d3 * d4 < 0.0
}

/// Whether edge (a, b) loses against (c, d) when they cross: the longer loses, ties the larger
/// (i, j).
fn loses(pos: &[Vec2], e: (u32, u32), f: (u32, u32)) -> bool {
    let le = pos[e.0 as usize].distance_squared(pos[e.1 as usize]);
    let lf = pos[f.0 as usize].distance_squared(pos[f.1 as usize]);
    le > lf || (le == lf && e > f)
}

fn angle(pos: &[Vec2], v: usize, w: u32) -> Real {
    let d = pos[w as usize] - pos[v];
    d.y.atan2(d.x)
}

impl DomainSet {
    /// Detect the domains of `input` from scratch.
    pub fn detect(
        input: &HydraulicInput<'_>,
        params: &HydraulicParameters,
    ) -> Result<Self, HydraulicError> {
        let mut s = Self::default();
        s.rebuild(input, params)?;
        Ok(s)
    }

    /// Full re-detection into this structure (reusing its buffers).
    pub fn rebuild(
        &mut self,
        input: &HydraulicInput<'_>,
        params: &HydraulicParameters,
    ) -> Result<(), HydraulicError> {
        input.validate()?;
        let n = input.pos.len();
        let pos = input.pos;
        let pairs = &input.pairs;
        // Candidate edges, then crossings.
        let cutoff = params.cutoff_gap();
        let mut cand: Vec<(u32, u32)> = (0..pairs.len())
            .filter(|&k| is_edge(input, cutoff, k))
            .map(|k| (pairs.i[k], pairs.j[k]))
            .collect();
        let dropped = drop_crossings(pos, &mut cand);
        // Adjacency with slack.
        self.deg.clear();
        self.deg.resize(n, 0);
        for &(a, b) in &cand {
            self.deg[a as usize] += 1;
            self.deg[b as usize] += 1;
        }
        self.start.clear();
        self.room.clear();
        let mut total = 0u32;
        for v in 0..n {
            self.start.push(total);
            let r = (self.deg[v] + 4).max(8);
            self.room.push(r);
            total += r;
        }
        self.nbr.clear();
        self.nbr.resize(total as usize, NONE);
        self.face.clear();
        self.face.resize(total as usize, NONE);
        let mut fill = vec![0u32; n];
        for &(a, b) in &cand {
            let (a, b) = (a as usize, b as usize);
            self.nbr[(self.start[a] + fill[a]) as usize] = b as u32;
            fill[a] += 1;
            self.nbr[(self.start[b] + fill[b]) as usize] = a as u32;
            fill[b] += 1;
        }
        for v in 0..n {
            let s = self.start[v] as usize;
            let row = &mut self.nbr[s..s + self.deg[v] as usize];
            row.sort_by(|&p, &q| {
                angle(pos, v, p)
                    .total_cmp(&angle(pos, v, q))
                    .then(p.cmp(&q))
            });
        }
        self.edges = cand.len();
        self.dropped = dropped;
        if dropped > 0 {
            self.crossing_events += 1;
        }
        self.f_start.clear();
        self.f_len.clear();
        self.alive.clear();
        self.domain.clear();
        self.arena.clear();
        self.area.clear();
        self.centroid.clear();
        self.free.clear();
        self.garbage = 0;
        for v in 0..n {
            for k in 0..self.deg[v] {
                if self.face[(self.start[v] + k) as usize] == NONE {
                    self.walk(pos, v as u32, k);
                }
            }
        }
        self.revision += 1;
        self.full_builds += 1;
        Ok(())
    }

    /// Position of `w` in the neighbour list of `v`.
    #[inline]
    fn slot_of(&self, v: u32, w: u32) -> Option<u32> {
        let s = self.start[v as usize] as usize;
        let d = self.deg[v as usize] as usize;
        self.nbr[s..s + d]
            .iter()
            .position(|&x| x == w)
            .map(|p| p as u32)
    }

    /// The neighbours of `v`, counter-clockwise.
    pub fn neighbours(&self, v: u32) -> &[u32] {
        let s = self.start[v as usize] as usize;
        &self.nbr[s..s + self.deg[v as usize] as usize]
    }

    /// Face on the left of half-edge v → w (if the edge exists).
    pub fn face_of(&self, v: u32, w: u32) -> Option<u32> {
        self.slot_of(v, w)
            .map(|k| self.face[(self.start[v as usize] + k) as usize])
    }

    fn alloc_slot(&mut self) -> u32 {
        if let Some(f) = self.free.pop() {
            f
        } else {
            self.f_start.push(0);
            self.f_len.push(0);
            self.alive.push(false);
            self.domain.push(false);
            self.area.push(0.0);
            self.centroid.push(Vec2::ZERO);
            (self.alive.len() - 1) as u32
        }
    }

    /// Walk the face left of half-edge (v0, slot k0), store it in a fresh slot, return it.
    fn walk(&mut self, pos: &[Vec2], v0: u32, k0: u32) -> u32 {
        let f = self.alloc_slot();
        self.scratch_cycle.clear();
        let (mut v, mut k) = (v0, k0);
        loop {
            self.scratch_cycle.push(v);
            let h = (self.start[v as usize] + k) as usize;
            self.face[h] = f;
            let w = self.nbr[h];
            let p = self.slot_of(w, v).expect("adjacency is symmetric");
            let d = self.deg[w as usize];
            k = (p + d - 1) % d;
            v = w;
            if v == v0 && k == k0 {
                break;
            }
        }
        let fs = self.arena.len() as u32;
        self.arena.extend_from_slice(&self.scratch_cycle);
        let fu = f as usize;
        self.f_start[fu] = fs;
        self.f_len[fu] = self.scratch_cycle.len() as u32;
        self.alive[fu] = true;
        let (a, c) = polygon(pos, &self.arena[fs as usize..], self.f_len[fu] as usize);
        self.area[fu] = a;
        self.centroid[fu] = c;
        self.domain[fu] = a > 0.0;
        f
    }

    /// Apply the edge status of `changed` pairs (particle pairs, either order) as `input` gives
    /// it now (an edge if closed, or open by less than the cut-off; a pair absent from the input
    /// is no edge), re-walking only the faces at the ends of changed edges. Falls back to a
    /// full re-detection when a vertex's row has no room left. Returns the face groups for the
    /// fluid.
    pub fn update(
        &mut self,
        input: &HydraulicInput<'_>,
        params: &HydraulicParameters,
        changed: &[(u32, u32)],
    ) -> Result<TopologyChange, HydraulicError> {
        let n = input.pos.len();
        if n != self.deg.len() {
            return self.full_change(input, params);
        }
        let pos = input.pos;
        let cutoff = params.cutoff_gap();
        // Effective changes: (a, b, add).
        let mut ops: Vec<(u32, u32, bool)> = Vec::new();
        for &(a, b) in changed {
            if a == b || a as usize >= n || b as usize >= n {
                return Err(HydraulicError::Inconsistent {
                    what: format!("changed pair ({a}, {b}) among {n} particles"),
                });
            }
            let (a, b) = if a < b { (a, b) } else { (b, a) };
            let want = input
                .pairs
                .find(a, b)
                .is_some_and(|k| is_edge(input, cutoff, k));
            let have = self.slot_of(a, b).is_some();
            if want != have && !ops.iter().any(|&(x, y, _)| (x, y) == (a, b)) {
                ops.push((a, b, want));
            }
        }
        // Crossing rule for additions (present edges within two rings of the ends).
        let mut extra: Vec<(u32, u32, bool)> = Vec::new();
        ops.retain(|&(a, b, add)| {
            if !add {
                return true;
            }
            let mut keep = true;
            let mut near: Vec<u32> = vec![a, b];
            for &x in [a, b].iter() {
                near.extend_from_slice(self.neighbours(x));
            }
            near.sort_unstable();
            near.dedup();
            for &x in &near {
                for &y in self.neighbours(x) {
                    if x < y && x != a && x != b && y != a && y != b {
                        let (pa, pb) = (pos[a as usize], pos[b as usize]);
                        if crosses(pa, pb, pos[x as usize], pos[y as usize]) {
                            if loses(pos, (a, b), (x, y)) {
                                keep = false;
                            } else if !extra.iter().any(|&(p, q, _)| (p, q) == (x, y)) {
                                extra.push((x, y, false));
                            }
                        }
                    }
                }
            }
            if !keep {
                self.dropped += 1;
                self.crossing_events += 1;
            }
            keep
        });
        if !extra.is_empty() {
            self.crossing_events += 1;
        }
        ops.extend(extra);
        if ops.is_empty() {
            return Ok(TopologyChange::default());
        }
        // Room check before touching anything.
        {
            let mut need: Vec<(u32, i64)> = Vec::new();
            for &(a, b, add) in &ops {
                let d = if add { 1 } else { -1 };
                need.push((a, d));
                need.push((b, d));
            }
            need.sort_unstable();
            let mut k = 0;
            while k < need.len() {
                let v = need[k].0;
                let mut s = 0i64;
                while k < need.len() && need[k].0 == v {
                    s += need[k].1;
                    k += 1;
                }
                if self.deg[v as usize] as i64 + s > self.room[v as usize] as i64 {
                    return self.full_change(input, params);
                }
            }
        }
        // Affected faces: all faces around the ends of changed edges.
        let mut old: Vec<u32> = Vec::new();
        for &(a, b, _) in &ops {
            for x in [a, b] {
                let s = self.start[x as usize];
                for k in 0..self.deg[x as usize] {
                    let y = self.nbr[(s + k) as usize];
                    old.push(self.face[(s + k) as usize]);
                    old.push(self.face_of(y, x).expect("symmetric"));
                }
            }
        }
        old.sort_unstable();
        old.dedup();
        // Old half-edges of the affected faces, keyed (a, b) → old face, and their vertices.
        let keyed = self.keyed_half_edges(&old);
        let mut verts: Vec<u32> = keyed.iter().map(|e| (e.0 >> 32) as u32).collect();
        // Apply the changes.
        for &(a, b, add) in &ops {
            if add {
                self.insert(pos, a, b);
                self.insert(pos, b, a);
                self.edges += 1;
            } else {
                self.remove(a, b);
                self.remove(b, a);
                self.edges -= 1;
            }
            verts.push(a);
            verts.push(b);
        }
        verts.sort_unstable();
        verts.dedup();
        // Clear the affected half-edges, retire the old slots (freed slots are reused lowest
        // first).
        for &v in &verts {
            let s = self.start[v as usize];
            for k in 0..self.deg[v as usize] {
                let h = (s + k) as usize;
                let f = self.face[h];
                if f == NONE || old.binary_search(&f).is_ok() {
                    self.face[h] = NONE;
                }
            }
        }
        for &f in &old {
            let fu = f as usize;
            self.alive[fu] = false;
            self.domain[fu] = false;
            self.garbage += self.f_len[fu] as usize;
            self.free.push(f);
        }
        self.free.sort_unstable_by(|a, b| b.cmp(a));
        // Re-walk.
        let mut new: Vec<u32> = Vec::new();
        for &v in &verts {
            for k in 0..self.deg[v as usize] {
                if self.face[(self.start[v as usize] + k) as usize] == NONE {
                    new.push(self.walk(pos, v, k));
                }
            }
        }
        let mut change = self.groups(old, &keyed, new);
        change.full = false;
        self.maybe_compact();
        self.revision += 1;
        Ok(change)
    }

    /// The old half-edges of `faces`, keyed (a << 32 | b) → face, sorted.
    fn keyed_half_edges(&self, faces: &[u32]) -> Vec<(u64, u32)> {
        let mut keyed = Vec::new();
        for &f in faces {
            let (s, l) = (
                self.f_start[f as usize] as usize,
                self.f_len[f as usize] as usize,
            );
            for t in 0..l {
                let a = self.arena[s + t];
                let b = self.arena[s + (t + 1) % l];
                keyed.push((((a as u64) << 32) | b as u64, f));
            }
        }
        keyed.sort_unstable();
        keyed
    }

    /// Groups of old and new faces: a new face joins the old faces of its half-edges, and an
    /// old edge that is gone joins the old faces on its two sides.
    fn groups(&self, old: Vec<u32>, keyed: &[(u64, u32)], new: Vec<u32>) -> TopologyChange {
        let old_index = |f: u32| old.binary_search(&f).expect("affected") as u32;
        let base = old.len() as u32;
        let mut uf: Vec<u32> = (0..base + new.len() as u32).collect();
        for &(key, f) in keyed {
            let (a, b) = ((key >> 32) as u32, key as u32);
            if self.slot_of(a, b).is_none() {
                let twin = ((b as u64) << 32) | a as u64;
                if let Ok(p) = keyed.binary_search_by_key(&twin, |e| e.0) {
                    union(&mut uf, old_index(f), old_index(keyed[p].1));
                }
            }
        }
        for (t, &f) in new.iter().enumerate() {
            let (s, l) = (
                self.f_start[f as usize] as usize,
                self.f_len[f as usize] as usize,
            );
            for q in 0..l {
                let a = self.arena[s + q];
                let b = self.arena[s + (q + 1) % l];
                let key = ((a as u64) << 32) | b as u64;
                if let Ok(p) = keyed.binary_search_by_key(&key, |e| e.0) {
                    union(&mut uf, base + t as u32, old_index(keyed[p].1));
                }
            }
        }
        let mut gid = vec![NONE; uf.len()];
        let mut groups = 0u32;
        let mut group_of = |x: u32, uf: &mut Vec<u32>| {
            let r = find(uf, x) as usize;
            if gid[r] == NONE {
                gid[r] = groups;
                groups += 1;
            }
            gid[r]
        };
        let old_group: Vec<u32> = (0..base).map(|x| group_of(x, &mut uf)).collect();
        let new_group: Vec<u32> = (0..new.len() as u32)
            .map(|t| group_of(base + t, &mut uf))
            .collect();
        TopologyChange {
            old,
            old_group,
            new,
            new_group,
            groups,
            full: false,
        }
    }

    /// The pairs whose edge status in `input` differs from the graph's (pairs of the input that
    /// should be edges and are not, or the reverse, and edges no longer in the input), sorted:
    /// what [`update`](Self::update) needs after a mechanical step.
    pub fn changed_pairs(
        &self,
        input: &HydraulicInput<'_>,
        params: &HydraulicParameters,
        out: &mut Vec<(u32, u32)>,
    ) {
        out.clear();
        let p = &input.pairs;
        if input.pos.len() != self.deg.len() {
            return;
        }
        let cutoff = params.cutoff_gap();
        for k in 0..p.len() {
            let want = is_edge(input, cutoff, k);
            let have = self.slot_of(p.i[k], p.j[k]).is_some();
            if want != have {
                out.push((p.i[k], p.j[k]));
            }
        }
        self.for_each_edge(|a, b, _, _| {
            if p.find(a, b).is_none() {
                out.push((a, b));
            }
        });
        out.sort_unstable();
        out.dedup();
    }

    fn full_change(
        &mut self,
        input: &HydraulicInput<'_>,
        params: &HydraulicParameters,
    ) -> Result<TopologyChange, HydraulicError> {
        let old: Vec<u32> = (0..self.alive.len() as u32)
            .filter(|&f| self.alive[f as usize])
            .collect();
        let keyed = self.keyed_half_edges(&old);
        self.rebuild(input, params)?;
        let new: Vec<u32> = (0..self.alive.len() as u32).collect();
        let mut change = self.groups(old, &keyed, new);
        change.full = true;
        Ok(change)
    }

    /// Insert w into v's row at its angular place (room was checked).
    fn insert(&mut self, pos: &[Vec2], v: u32, w: u32) {
        let s = self.start[v as usize] as usize;
        let d = self.deg[v as usize] as usize;
        let aw = angle(pos, v as usize, w);
        let mut at = d;
        for t in 0..d {
            let x = self.nbr[s + t];
            let ax = angle(pos, v as usize, x);
            if aw.total_cmp(&ax).then(w.cmp(&x)).is_lt() {
                at = t;
                break;
            }
        }
        for t in (at..d).rev() {
            self.nbr[s + t + 1] = self.nbr[s + t];
            self.face[s + t + 1] = self.face[s + t];
        }
        self.nbr[s + at] = w;
        self.face[s + at] = NONE;
        self.deg[v as usize] += 1;
    }

    fn remove(&mut self, v: u32, w: u32) {
        let s = self.start[v as usize] as usize;
        let d = self.deg[v as usize] as usize;
        let at = self.slot_of(v, w).expect("present") as usize;
        for t in at..d - 1 {
            self.nbr[s + t] = self.nbr[s + t + 1];
            self.face[s + t] = self.face[s + t + 1];
        }
        self.nbr[s + d - 1] = NONE;
        self.face[s + d - 1] = NONE;
        self.deg[v as usize] -= 1;
    }

    /// Rewrite the cycle arena without the retired faces once they are half of it.
    fn maybe_compact(&mut self) {
        if self.garbage * 2 <= self.arena.len() {
            return;
        }
        let mut arena = Vec::with_capacity(self.arena.len() - self.garbage);
        for f in 0..self.alive.len() {
            if self.alive[f] {
                let (s, l) = (self.f_start[f] as usize, self.f_len[f] as usize);
                self.f_start[f] = arena.len() as u32;
                arena.extend_from_slice(&self.arena[s..s + l]);
            }
        }
        self.arena = arena;
        self.garbage = 0;
    }

    /// Recompute every live face's signed area and centroid from the current positions.
    pub fn update_geometry(&mut self, pos: &[Vec2]) {
        for f in 0..self.alive.len() {
            if self.alive[f] {
                let s = self.f_start[f] as usize;
                let (a, c) = polygon(pos, &self.arena[s..], self.f_len[f] as usize);
                self.area[f] = a;
                self.centroid[f] = c;
            }
        }
    }

    /// Number of vertices (particles) of the graph.
    pub fn vertex_count(&self) -> usize {
        self.deg.len()
    }

    /// Number of face slots (live or free); per-slot arrays have this length.
    pub fn slots(&self) -> usize {
        self.alive.len()
    }

    /// Whether slot f holds a live domain (a bounded face).
    pub fn is_domain(&self, f: u32) -> bool {
        self.alive[f as usize] && self.domain[f as usize]
    }

    /// Whether slot f holds a live face (domain or outer boundary).
    pub fn is_alive(&self, f: u32) -> bool {
        self.alive[f as usize]
    }

    /// Number of live domains.
    pub fn domain_count(&self) -> usize {
        (0..self.alive.len())
            .filter(|&f| self.alive[f] && self.domain[f])
            .count()
    }

    /// Number of edges of the graph.
    pub fn edge_count(&self) -> usize {
        self.edges
    }

    /// Crossing edges left out so far (see the module docs).
    pub fn dropped_crossings(&self) -> usize {
        self.dropped
    }

    /// Changes whenever the crossing rule left a wanted edge out of the graph or removed a
    /// present one (at a detection or an update). While it is unchanged and no edge was left
    /// out before, the graph's edges are exactly the input's edge pairs, so a caller that tracks
    /// which pairs changed their edge status can pass just those to [`update`](Self::update)
    /// instead of scanning with [`changed_pairs`](Self::changed_pairs).
    pub fn crossing_events(&self) -> u64 {
        self.crossing_events
    }

    /// Changes with every detection or update that changed something.
    pub fn revision(&self) -> u64 {
        self.revision
    }

    /// Number of full detections so far.
    pub fn full_builds(&self) -> u64 {
        self.full_builds
    }

    /// Signed area of face f at the last geometry update, m² (× t: V_r per metre).
    pub fn area(&self, f: u32) -> Real {
        self.area[f as usize]
    }

    /// Centroid of face f (vertex mean when its area vanishes), m.
    pub fn centroid(&self, f: u32) -> Vec2 {
        self.centroid[f as usize]
    }

    /// The vertex cycle of face f, counter-clockwise for domains.
    pub fn cycle(&self, f: u32) -> &[u32] {
        let s = self.f_start[f as usize] as usize;
        &self.arena[s..s + self.f_len[f as usize] as usize]
    }

    /// Every live face's cycle rotated to start at its smallest (vertex, next) pair, sorted, with
    /// a flag for domains: the same for any two structures with the same faces.
    pub fn canonical_faces(&self) -> Vec<(bool, Vec<u32>)> {
        let mut out = Vec::new();
        for f in 0..self.alive.len() as u32 {
            if !self.alive[f as usize] {
                continue;
            }
            let c = self.cycle(f);
            let l = c.len();
            let best = (0..l)
                .min_by_key(|&t| (c[t], c[(t + 1) % l]))
                .expect("non-empty");
            let rot: Vec<u32> = (0..l).map(|t| c[(best + t) % l]).collect();
            out.push((self.domain[f as usize], rot));
        }
        out.sort();
        out
    }

    /// The domain containing point `p` (smallest area if nested), if any.
    pub fn locate(&self, pos: &[Vec2], p: Vec2) -> Option<u32> {
        let mut best: Option<(Real, u32)> = None;
        for f in 0..self.alive.len() as u32 {
            if !self.is_domain(f) {
                continue;
            }
            let c = self.cycle(f);
            let mut inside = false;
            let l = c.len();
            for t in 0..l {
                let a = pos[c[t] as usize];
                let b = pos[c[(t + 1) % l] as usize];
                if (a.y > p.y) != (b.y > p.y) {
                    let x = a.x + (p.y - a.y) / (b.y - a.y) * (b.x - a.x);
                    if p.x < x {
                        inside = !inside;
                    }
                }
            }
            if inside && best.is_none_or(|(a, _)| self.area[f as usize] < a) {
                best = Some((self.area[f as usize], f));
            }
        }
        best.map(|(_, f)| f)
    }

    /// Every edge: (a, b, face left of a→b, face left of b→a), a < b, in vertex order.
    pub fn for_each_edge(&self, mut visit: impl FnMut(u32, u32, u32, u32)) {
        for a in 0..self.deg.len() as u32 {
            let s = self.start[a as usize];
            for k in 0..self.deg[a as usize] {
                let b = self.nbr[(s + k) as usize];
                if a < b {
                    let fa = self.face[(s + k) as usize];
                    let fb = self.face_of(b, a).expect("symmetric");
                    visit(a, b, fa, fb);
                }
            }
        }
    }

    /// Check the structure (panics with what is wrong):
    /// - the adjacency is symmetric and each row sorted counter-clockwise at `pos`;
    /// - every half-edge lies on exactly one live face, and each face's cycle runs along
    ///   existing half-edges of that face (so every edge borders at most two domains);
    /// - Euler's formula V − E + F = 2C over the vertices with an edge (F counting every walked
    ///   cycle, C the connected components);
    /// - the domain areas sum to the area inside the outer rings (to 1e-9 relative).
    pub fn assert_well_formed(&self, pos: &[Vec2]) {
        let n = self.deg.len();
        assert_eq!(pos.len(), n, "positions for every vertex");
        let mut half = 0usize;
        for v in 0..n as u32 {
            let row = self.neighbours(v);
            for (t, &w) in row.iter().enumerate() {
                assert!(self.slot_of(w, v).is_some(), "edge {v}-{w} not symmetric");
                if t > 0 {
                    let (a0, a1) = (
                        angle(pos, v as usize, row[t - 1]),
                        angle(pos, v as usize, w),
                    );
                    assert!(a0 <= a1, "row of {v} not sorted by angle");
                }
                let f = self.face[(self.start[v as usize] + t as u32) as usize];
                assert!(
                    f != NONE && self.alive[f as usize],
                    "half-edge {v}->{w} has no face"
                );
            }
            half += row.len();
        }
        assert_eq!(half, 2 * self.edges, "edge count");
        let mut on_cycles = 0usize;
        let (mut dom_area, mut outer_area) = (0.0, 0.0);
        let mut faces = 0usize;
        for f in 0..self.alive.len() as u32 {
            if !self.alive[f as usize] {
                continue;
            }
            faces += 1;
            let c = self.cycle(f);
            let l = c.len();
            for t in 0..l {
                let (a, b) = (c[t], c[(t + 1) % l]);
                assert_eq!(
                    self.face_of(a, b),
                    Some(f),
                    "cycle of face {f} leaves it at {a}->{b}"
                );
            }
            on_cycles += l;
            let (a, _) = polygon(pos, c, l);
            if self.domain[f as usize] {
                dom_area += a;
            } else {
                outer_area -= a;
            }
        }
        assert_eq!(on_cycles, half, "every half-edge on exactly one cycle");
        // Components over vertices with an edge.
        let mut uf: Vec<u32> = (0..n as u32).collect();
        let mut verts = 0usize;
        for v in 0..n as u32 {
            if self.deg[v as usize] > 0 {
                verts += 1;
            }
            for &w in self.neighbours(v) {
                union(&mut uf, v, w);
            }
        }
        let comps = (0..n as u32)
            .filter(|&v| self.deg[v as usize] > 0 && find(&mut uf, v) == v)
            .count();
        assert_eq!(
            verts as i64 - self.edges as i64 + faces as i64,
            2 * comps as i64,
            "Euler: V − E + F = 2C"
        );
        let scale = dom_area.abs().max(outer_area.abs()).max(Real::MIN_POSITIVE);
        assert!(
            (dom_area - outer_area).abs() <= 1e-9 * scale,
            "domain areas {dom_area:e} against the area inside the outer rings {outer_area:e}"
        );
    }
}

/// Signed area and centroid of the polygon of the first `l` vertices of `c`.
fn polygon(pos: &[Vec2], c: &[u32], l: usize) -> (Real, Vec2) {
    let mut a2 = 0.0;
    let mut cx = Vec2::ZERO;
    let mut mean = Vec2::ZERO;
    let o = pos[c[0] as usize];
    for t in 0..l {
        let p = pos[c[t] as usize] - o;
        let q = pos[c[(t + 1) % l] as usize] - o;
        let cr = p.perp_dot(q);
        a2 += cr;
        cx += (p + q) * cr;
        mean += p;
    }
    let area = 0.5 * a2;
    let centroid = if area.abs() > 1e-12 * mean.length_squared().max(Real::MIN_POSITIVE) {
        o + cx / (3.0 * a2)
    } else {
        o + mean / l as Real
    };
    (area, centroid)
}

fn find(uf: &mut [u32], mut x: u32) -> u32 {
    while uf[x as usize] != x {
        let p = uf[x as usize];
        uf[x as usize] = uf[p as usize];
        x = p;
    }
    x
}

fn union(uf: &mut [u32], a: u32, b: u32) {
    let (ra, rb) = (find(uf, a), find(uf, b));
    if ra != rb {
        // The smaller root wins: deterministic.
        let (lo, hi) = if ra < rb { (ra, rb) } else { (rb, ra) };
        uf[hi as usize] = lo;
    }
}

/// Drop the loser of every crossing pair of candidate edges (uniform grid over the edges'
/// boxes); returns how many were dropped. Keeps the order of the rest.
fn drop_crossings(pos: &[Vec2], cand: &mut Vec<(u32, u32)>) -> usize {
    if cand.len() < 2 {
        return 0;
    }
    let mut h: Real = 0.0;
    let (mut lo, mut hi) = (Vec2::splat(Real::INFINITY), Vec2::splat(Real::NEG_INFINITY));
    for &(a, b) in cand.iter() {
        let (p, q) = (pos[a as usize], pos[b as usize]);
        h = h.max((p - q).abs().max_element());
        lo = lo.min(p.min(q));
        hi = hi.max(p.max(q));
    }
    let h = h.max(Real::MIN_POSITIVE);
    let nx = (((hi.x - lo.x) / h) as usize + 1).min(1 << 12);
    let ny = (((hi.y - lo.y) / h) as usize + 1).min(1 << 12);
    let cell = |p: Vec2| {
        let cx = (((p.x - lo.x) / h) as usize).min(nx - 1);
        let cy = (((p.y - lo.y) / h) as usize).min(ny - 1);
        cy * nx + cx
    };
    // Each edge is listed in the cell of its first end. Edges are at most h long along each
    // axis, so the first ends of two crossing edges are within 2h along each axis: the 5×5
    // block of cells around one holds the other.
    let mut count = vec![0u32; nx * ny + 1];
    for &(a, _) in cand.iter() {
        count[cell(pos[a as usize]) + 1] += 1;
    }
    for c in 0..nx * ny {
        count[c + 1] += count[c];
    }
    let mut items = vec![0u32; cand.len()];
    let mut fill = count.clone();
    for (k, &(a, _)) in cand.iter().enumerate() {
        let c = cell(pos[a as usize]);
        items[fill[c] as usize] = k as u32;
        fill[c] += 1;
    }
    let mut drop = vec![false; cand.len()];
    for (k, &(a, b)) in cand.iter().enumerate() {
        let c = cell(pos[a as usize]);
        let (cx, cy) = ((c % nx) as i64, (c / nx) as i64);
        for dy in -2..=2i64 {
            for dx in -2..=2i64 {
                let (x, y) = (cx + dx, cy + dy);
                if x < 0 || y < 0 || x >= nx as i64 || y >= ny as i64 {
                    continue;
                }
                let cc = y as usize * nx + x as usize;
                for &o in &items[count[cc] as usize..count[cc + 1] as usize] {
                    let (c2, d2) = cand[o as usize];
                    // Each unordered pair once (o > k); the loser is marked.
                    if (o as usize) <= k || c2 == a || c2 == b || d2 == a || d2 == b {
                        continue;
                    }
                    let cr = crosses(
                        pos[a as usize],
                        pos[b as usize],
                        pos[c2 as usize],
                        pos[d2 as usize],
                    );
                    if cr {
                        if loses(pos, (a, b), (c2, d2)) {
                            drop[k] = true;
                        } else {
                            drop[o as usize] = true;
                        }
                    }
                }
            }
        }
    }
    let before = cand.len();
    let mut k = 0;
    cand.retain(|_| {
        k += 1;
        !drop[k - 1]
    });
    before - cand.len()
}
