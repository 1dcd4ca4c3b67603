//! The fused pair-and-particle sweep of one step (see [`crate::MechanicsPipeline::step`]).
//!
//! Bonds and contacts are stored sorted by their first particle i (i < j). The particles are cut
//! into blocks of [`BLOCK`] consecutive indices, and the blocks into at most [`MAX_SEGMENTS`]
//! segments of at least [`SEG_BLOCKS`] blocks. Within a segment the sweep runs, block by block, first the pairs whose i lies in the
//! block and then the particles of the block: every pair of a particle p has its i ≤ p, so once
//! the pairs of p's block ran, p's force is complete, unless one of its pairs has i in an earlier
//! segment. Those few particles (the first rows of each segment) are *deferred*. Segments run in
//! parallel halves (`rayon::join`); once both halves of a split ran, the deferred particles of
//! the segment at the split are integrated, and the rare ones with a pair outside that split
//! wait for the end of the sweep. The pair kernels read the particles only through the step's
//! snapshot ([`Kin`]) and the previous step's stress, so integrating a block early changes
//! nothing they see.
//!
//! NOTE PERF: the pair outputs a block writes are gathered while still in cache, instead of a
//! second pass over all 53k outputs (3 MB) after all pairs ran, and the step has one parallel
//! region less (docs/ARCHITECTURE.md, "Speed of the mechanical step", pass 4).
//!
//! Results do not depend on the thread count: every pair runs once with the same inputs, every
//! particle gathers its pairs in the same order (bonds, then contacts, each in list order), and
//! the partial sums live per block (and per segment for deferred particles), fixed by the
//! particle count alone.

use crate::bonds::{
    bond_kernel, bond_kernel_pair, BondConstants, BondEvent, BondGeometry, BondLane, BondPlastic,
    BondSet, BondState, PairInput2,
};
use crate::contacts::{
    contact_kernel_touching, release, ContactConstants, ContactEvent, ContactSet, ContactState,
};
use crate::pair::{PairInput, PairOut};
use crate::particles::Motion;
use crate::walls::{Wall, WallControl};
use hotfrac_core::{Real, Vec2, THICKNESS};

/// Particles per block.
pub const BLOCK: usize = 256;
/// Least blocks per segment (the unit of parallel work).
pub const SEG_BLOCKS: usize = 8;
/// Most segments; larger scenes get longer segments, so that the share of deferred particles
/// (about one row of the specimen per segment) stays small.
///
/// NOTE PERF: with 8 blocks (2 048 discs) per segment the 100k lattice, whose rows hold 316
/// discs, defers about one row per segment (≈ 15 % of its particles, by that count), and it ran
/// 6 % slower than with at most 16 segments (docs/ARCHITECTURE.md, pass 4).
pub const MAX_SEGMENTS: usize = 16;

/// The per-particle values a pair kernel reads, packed into one 64-byte record.
///
/// NOTE PERF: a pair reads two of these (two cache lines) instead of six scattered arrays per
/// particle; the records are refreshed from the particle set at the start of every pair stage.
#[derive(Clone, Copy, Debug, Default)]
pub(crate) struct Kin {
    pub x: Vec2,
    pub v: Vec2,
    pub w: Real,
    pub r: Real,
    pub stiffness: Real,
    pub strength: Real,
}

/// Per-block partial sums of the pair kernels.
#[derive(Clone, Copy, Debug, Default)]
pub(crate) struct PairPartial {
    pub stored: Real,
    pub friction: Real,
    pub bond: Real,
    pub damping: Real,
    pub broke: u32,
}

/// Per-block (or per-segment, for deferred particles) partial sums of the particle updates.
#[derive(Clone, Copy, Debug, Default)]
pub(crate) struct ParticlePartial {
    pub kinetic: Real,
    pub local_damping: Real,
    pub wall_force: [Real; 4],
    pub wall_contacts: [u32; 4],
    pub wall_stiffness: [Real; 4],
    pub wall_energy: Real,
    pub prescribed_work: Real,
    pub external_work: Real,
    pub nonfinite: u32,
}

/// Sign of a pair's force on side 0 (particle i) and side 1 (particle j) of an item.
const SIDE_SIGN: [Real; 2] = [-1.0, 1.0];

/// Per-particle flag: integrated after all segments ran.
pub(crate) const DEFERRED: u8 = 1;
/// Per-particle flag: may touch a wall.
pub(crate) const NEAR_WALL: u8 = 2;

/// Blocks, segments, deferred particles and the particle→pair incidence, rebuilt with the
/// contact list.
///
/// The pair outputs are stored segment by segment, each segment's bonds and then its contacts,
/// so that a segment writes one contiguous run of slots: bond k of segment s sits in slot
/// k + (first contact of s), contact c in slot c + (first bond of s + 1).
#[derive(Clone, Debug, Default)]
pub(crate) struct SweepLayout {
    /// First particle of each block, and the particle count (blocks + 1 entries).
    pub blocks: Vec<u32>,
    /// Blocks per segment (fixed by the particle count).
    pub seg_blocks: usize,
    /// First bond whose i ≥ p, for every particle p and p = n.
    pub b_start: Vec<u32>,
    /// First contact whose i ≥ p, for every particle p and p = n.
    pub c_start: Vec<u32>,
    /// Output slots of each particle's pairs: `items[off[p]..off[p + 1]]`, each
    /// `slot << 1 | side` (side 0 = i, 1 = j), bonds then contacts, each in list order.
    pub off: Vec<u32>,
    pub items: Vec<u32>,
    /// Particles with a pair whose i lies in an earlier segment, sorted.
    pub deferred: Vec<u32>,
    /// Start of each segment's deferred particles in `deferred`, and their count. Each
    /// segment's list holds first those integrated in the join tree (`..seg_tail[s]`), then
    /// those left for after the sweep (`seg_tail[s]..`).
    pub seg_deferred: Vec<u32>,
    /// See `seg_deferred`.
    pub seg_tail: Vec<u32>,
    /// First output slot of each segment, and the slot count.
    seg_slots: Vec<u32>,
    /// First segment of the join-tree node that splits at each segment (unused for 0).
    node_s0: Vec<u32>,
    /// [`DEFERRED`] and [`NEAR_WALL`] per particle.
    pub flags: Vec<u8>,
    /// The contacts of each block in the order the sweep evaluates them: those that touched
    /// at the last [`SweepLayout::order_contacts`] first.
    pub c_order: Vec<u32>,
    /// Rebuilds so far, and the rebuild `c_order` was made after.
    generation: u64,
    order_generation: Option<u64>,
    fill: Vec<u32>,
}

/// `start[p]` = first index k with `is[k] ≥ p` (`is` sorted), for p = 0..=n.
fn starts(n: usize, is: &[u32], start: &mut Vec<u32>) {
    start.clear();
    let mut k = 0;
    for p in 0..=n {
        while k < is.len() && (is[k] as usize) < p {
            k += 1;
        }
        start.push(k as u32);
    }
}

impl SweepLayout {
    /// Number of blocks.
    pub fn n_blocks(&self) -> usize {
        self.blocks.len() - 1
    }

    /// Number of segments.
    pub fn n_segments(&self) -> usize {
        self.n_blocks().div_ceil(self.seg_blocks)
    }

    /// First block of segment `s` (or the block count for `s` = the segment count).
    pub fn seg_block(&self, s: usize) -> usize {
        (s * self.seg_blocks).min(self.n_blocks())
    }

    /// First bond of block `b` (or the bond count).
    pub fn block_bond(&self, b: usize) -> usize {
        self.b_start[self.blocks[b] as usize] as usize
    }

    /// First contact of block `b` (or the contact count).
    pub fn block_contact(&self, b: usize) -> usize {
        self.c_start[self.blocks[b] as usize] as usize
    }

    /// First output slot of segment `s` (or the slot count).
    pub fn seg_slot(&self, s: usize) -> usize {
        let b = self.seg_block(s);
        self.block_bond(b) + self.block_contact(b)
    }

    /// Segment of particle `p`.
    fn segment_of(&self, p: u32) -> usize {
        p as usize / BLOCK / self.seg_blocks
    }

    /// Rebuild for `n` particles and the current bond and contact lists, both sorted by (i, j).
    /// Allocation-free once the buffers are warm.
    pub fn rebuild(&mut self, n: usize, bonds: &BondSet, contacts: &ContactSet) {
        // A real assert (CI tests run in release): a rebuild walks both lists anyway, so the
        // check costs no more than the rebuild's own pass, and the layout is wrong without it.
        assert!(
            bonds.i.is_sorted() && contacts.i.is_sorted(),
            "bond and contact lists must be sorted by their first particle"
        );
        self.generation += 1;
        self.blocks.clear();
        self.blocks.extend((0..n).step_by(BLOCK).map(|p| p as u32));
        self.blocks.push(n as u32);
        self.seg_blocks = SEG_BLOCKS.max(self.n_blocks().div_ceil(MAX_SEGMENTS));
        starts(n, &bonds.i, &mut self.b_start);
        starts(n, &contacts.i, &mut self.c_start);

        // Incidence: count, offsets, then fill in list order (bonds first).
        self.off.clear();
        self.off.resize(n + 1, 0);
        for (is, js) in [(&bonds.i, &bonds.j), (&contacts.i, &contacts.j)] {
            for (&i, &j) in is.iter().zip(js) {
                self.off[i as usize + 1] += 1;
                self.off[j as usize + 1] += 1;
            }
        }
        for k in 0..n {
            self.off[k + 1] += self.off[k];
        }
        self.items.clear();
        self.items.resize(self.off[n] as usize, 0);
        self.fill.clear();
        self.fill.extend_from_slice(&self.off[..n]);
        for (list, (is, js)) in [(&bonds.i, &bonds.j), (&contacts.i, &contacts.j)]
            .into_iter()
            .enumerate()
        {
            for (k, (&i, &j)) in is.iter().zip(js).enumerate() {
                let seg = self.segment_of(i);
                let slot = if list == 0 {
                    k + self.block_contact(self.seg_block(seg))
                } else {
                    k + self.block_bond(self.seg_block(seg + 1))
                } as u32;
                for (p, side) in [(i, 0), (j, 1)] {
                    let a = &mut self.fill[p as usize];
                    self.items[*a as usize] = (slot << 1) | side;
                    *a += 1;
                }
            }
        }

        // Deferred particles: some pair's i lies before p's segment. The node of
        // `Segments::run` that splits at p's segment s integrates p once both halves ran, if
        // all of p's pairs lie in segments of that node; the others wait for the end.
        let nseg = self.n_segments();
        self.seg_slots.clear();
        for s in 0..=nseg {
            let slot = self.seg_slot(s) as u32;
            self.seg_slots.push(slot);
        }
        self.node_s0.clear();
        self.node_s0.resize(nseg, 0);
        fn visit(s0: usize, s1: usize, node_s0: &mut [u32]) {
            if s1 - s0 > 1 {
                let m = (s0 + s1) / 2;
                node_s0[m] = s0 as u32;
                visit(s0, m, node_s0);
                visit(m, s1, node_s0);
            }
        }
        visit(0, nseg, &mut self.node_s0);
        self.flags.clear();
        self.flags.resize(n, 0);
        self.deferred.clear();
        self.seg_deferred.clear();
        self.seg_tail.clear();
        for s in 0..nseg {
            self.seg_deferred.push(self.deferred.len() as u32);
            let (p0, p1) = (
                self.blocks[self.seg_block(s)],
                self.blocks[self.seg_block(s + 1)],
            );
            let s0 = self.seg_slots[s];
            for at_node in [true, false] {
                if !at_node {
                    self.seg_tail.push(self.deferred.len() as u32);
                }
                for p in p0..p1 {
                    let pu = p as usize;
                    let first = self.items[self.off[pu] as usize..self.off[pu + 1] as usize]
                        .iter()
                        .map(|&it| it >> 1)
                        .min()
                        .unwrap_or(s0);
                    if first >= s0 {
                        continue;
                    }
                    // The segment of p's earliest pair.
                    let dep = self.seg_slots.partition_point(|&x| x <= first) - 1;
                    if (dep >= self.node_s0[s] as usize) == at_node {
                        self.deferred.push(p);
                        self.flags[pu] |= DEFERRED;
                    }
                }
            }
        }
        self.seg_deferred.push(self.deferred.len() as u32);
    }

    /// Whether `c_order` belongs to the current lists.
    pub fn order_current(&self) -> bool {
        self.order_generation == Some(self.generation)
    }

    /// Order each block's contacts: those touching now (overlap of the last step > 0) first,
    /// then the others, each in list order.
    ///
    /// NOTE PERF: whether a candidate touches is a coin toss along the list (a quarter do
    /// not), and that branch was mispredicted about 30 % of the time (cachegrind's branch
    /// simulation); grouped, it is mispredicted only where a contact opened or closed since.
    pub fn order_contacts(&mut self, st: &[ContactState]) {
        self.order_generation = Some(self.generation);
        self.c_order.clear();
        for b in 0..self.n_blocks() {
            let (c0, c1) = (self.block_contact(b), self.block_contact(b + 1));
            for touching in [true, false] {
                self.c_order.extend(
                    (c0..c1)
                        .filter(|&c| (st[c].overlap > 0.0) == touching)
                        .map(|c| c as u32),
                );
            }
        }
    }

    /// The contact order of the last [`SweepLayout::order_contacts`], if made after the last
    /// rebuild.
    pub fn current_order(&self) -> Option<&[u32]> {
        self.order_current().then_some(self.c_order.as_slice())
    }

    /// Take `order` as the contact order made after the last rebuild (a pipeline restored
    /// from a checkpoint: the order of the per-block sums must be the one the run had).
    pub fn restore_order(&mut self, order: Vec<u32>) {
        self.c_order = order;
        self.order_generation = Some(self.generation);
    }

    /// Mark the particles of `near` (sorted) as [`NEAR_WALL`], and no others.
    pub fn set_wall_flags(&mut self, near: &[u32]) {
        for f in &mut self.flags {
            *f &= !NEAR_WALL;
        }
        for &p in near {
            self.flags[p as usize] |= NEAR_WALL;
        }
    }
}

/// The inputs of the bonds (i[0], j[0]) and (i[1], j[1]) in two SIMD lanes, without the contact
/// mass and inertia.
#[inline(always)]
fn pair_input2(kin: &[Kin], i: [usize; 2], j: [usize; 2]) -> PairInput2 {
    let (a0, b0, a1, b1) = (&kin[i[0]], &kin[j[0]], &kin[i[1]], &kin[j[1]]);
    let v = |x: Real, y: Real| wide::f64x2::new([x, y]);
    PairInput2 {
        xi: [v(a0.x.x, a1.x.x), v(a0.x.y, a1.x.y)],
        xj: [v(b0.x.x, b1.x.x), v(b0.x.y, b1.x.y)],
        vi: [v(a0.v.x, a1.v.x), v(a0.v.y, a1.v.y)],
        vj: [v(b0.v.x, b1.v.x), v(b0.v.y, b1.v.y)],
        wi: v(a0.w, a1.w),
        wj: v(b0.w, b1.w),
        ri: v(a0.r, a1.r),
        rj: v(b0.r, b1.r),
        strength: wide::f64x2::splat(0.5)
            * (v(a0.strength, a1.strength) + v(b0.strength, b1.strength)),
    }
}

/// Everything the pair kernels of a step read.
pub(crate) struct PairCtx<'a> {
    pub kin: &'a [Kin],
    pub mass: &'a [Real],
    pub inertia: &'a [Real],
    /// Previous step's particle stresses (σ3 of damaged bonds).
    pub stress: &'a [[Real; 3]],
    pub bc: BondConstants,
    pub cc: ContactConstants,
    pub viscous: bool,
    pub need_s3: bool,
    pub pair_simd: bool,
    pub refresh_geom: bool,
    pub bi: &'a [u32],
    pub bj: &'a [u32],
    pub gap0: &'a [Real],
    pub ci: &'a [u32],
    pub cj: &'a [u32],
}

impl PairCtx<'_> {
    /// The inputs of the pair (i, j) from the particle records; the contact mass and inertia
    /// only with dashpots.
    ///
    /// NOTE PERF: a plain closure here was not inlined (≈ 30 instructions per pair of call and
    /// copy overhead; callgrind 21.0 → 20.5 M instructions per step); this is forced inline.
    #[inline(always)]
    fn input(&self, i: usize, j: usize) -> PairInput {
        let (a, b) = (&self.kin[i], &self.kin[j]);
        // NOTE PERF: the contact mass and inertia cost two divisions per pair and are used by
        // the dashpots only.
        let (mass, inertia) = (self.mass, self.inertia);
        PairInput {
            xi: a.x,
            xj: b.x,
            vi: a.v,
            vj: b.v,
            wi: a.w,
            wj: b.w,
            ri: a.r,
            rj: b.r,
            strength: 0.5 * (a.strength + b.strength),
            mc: if self.viscous {
                mass[i] * mass[j] / (mass[i] + mass[j])
            } else {
                0.0
            },
            ic: if self.viscous {
                inertia[i] * inertia[j] / (inertia[i] + inertia[j])
            } else {
                0.0
            },
        }
    }

    #[inline(always)]
    fn refresh(&self, geom: &mut BondGeometry, i: usize, j: usize) {
        if self.refresh_geom {
            let strength = 0.5 * (self.kin[i].strength + self.kin[j].strength);
            *geom = BondGeometry::new(self.kin[i].r, self.kin[j].r, strength, &self.bc);
        }
    }

    #[inline(always)]
    fn add(part: &mut PairPartial, ev: BondEvent) {
        part.stored += ev.stored;
        part.bond += ev.dissipated;
        part.damping += ev.damping;
        part.broke += ev.broke as u32;
    }

    #[inline(always)]
    #[allow(clippy::too_many_arguments)]
    fn scalar(
        &self,
        st: &mut BondState,
        pl: &mut BondPlastic,
        geom: &BondGeometry,
        out: &mut PairOut,
        i: usize,
        j: usize,
        gap0: Real,
    ) -> BondEvent {
        // NOTE PERF: σ3 of the pair's mean stress needs a square root; it is computed only
        // for bonds past their damage onset.
        let s3 = || {
            if self.need_s3 {
                let (a, b) = (self.stress[i], self.stress[j]);
                crate::particles::principal([
                    0.5 * (a[0] + b[0]),
                    0.5 * (a[1] + b[1]),
                    0.5 * (a[2] + b[2]),
                ])
                .1
            } else {
                0.0
            }
        };
        bond_kernel(st, pl, gap0, &self.input(i, j), geom, &self.bc, s3, out)
    }

    /// The bonds `first..first + st.len()` (Eq. 1, 2, 6, 7, 14, 15): their states, cached
    /// geometry and output slots are the slices given.
    pub fn bonds(
        &self,
        first: usize,
        st: &mut [BondState],
        pl: &mut [BondPlastic],
        geom: &mut [BondGeometry],
        out: &mut [PairOut],
        part: &mut PairPartial,
    ) {
        let end = first + st.len();
        let (bi, bj, gap0) = (
            &self.bi[first..end],
            &self.bj[first..end],
            &self.gap0[first..end],
        );
        // NOTE PERF: zipped slices instead of indices drop seven bounds checks per bond; bonds
        // go two at a time through the SIMD kernel when both are on its elastic path.
        let mut k = 0;
        if self.pair_simd {
            let pairs = st
                .chunks_exact_mut(2)
                .zip(pl.chunks_exact_mut(2))
                .zip(geom.chunks_exact_mut(2))
                .zip(out.chunks_exact_mut(2))
                .zip(bi.chunks_exact(2))
                .zip(bj.chunks_exact(2))
                .zip(gap0.chunks_exact(2));
            for ((((((st, pl), geom), out), bi), bj), gap0) in pairs {
                let (ia, ja) = (bi[0] as usize, bj[0] as usize);
                let (ib, jb) = (bi[1] as usize, bj[1] as usize);
                let [ga, gb] = geom else { unreachable!() };
                self.refresh(ga, ia, ja);
                self.refresh(gb, ib, jb);
                let [sa, sb] = st else { unreachable!() };
                let [oa, ob] = out else { unreachable!() };
                let p2 = pair_input2(self.kin, [ia, ib], [ja, jb]);
                let mut la = BondLane {
                    s: &mut *sa,
                    gap0: gap0[0],
                    g: ga,
                    out: &mut *oa,
                };
                let mut lb = BondLane {
                    s: &mut *sb,
                    gap0: gap0[1],
                    g: gb,
                    out: &mut *ob,
                };
                if let Some([ea, eb]) = bond_kernel_pair(&mut la, &mut lb, &p2, &self.bc) {
                    Self::add(part, ea);
                    Self::add(part, eb);
                } else {
                    let [pa, pb] = pl else { unreachable!() };
                    Self::add(part, self.scalar(sa, pa, ga, oa, ia, ja, gap0[0]));
                    Self::add(part, self.scalar(sb, pb, gb, ob, ib, jb, gap0[1]));
                }
            }
            k = st.len() / 2 * 2;
        }
        let rows = st[k..]
            .iter_mut()
            .zip(pl[k..].iter_mut())
            .zip(geom[k..].iter_mut())
            .zip(out[k..].iter_mut())
            .zip(&bi[k..])
            .zip(&bj[k..])
            .zip(&gap0[k..]);
        for ((((((st, pl), geom), out), &i), &j), &gap0) in rows {
            let (i, j) = (i as usize, j as usize);
            self.refresh(geom, i, j);
            Self::add(part, self.scalar(st, pl, geom, out, i, j, gap0));
        }
    }

    /// The contacts `first..first + st.len()` (Eq. 3–5), in the order `order` (their indices).
    pub fn contacts(
        &self,
        first: usize,
        order: &[u32],
        st: &mut [ContactState],
        out: &mut [PairOut],
        part: &mut PairPartial,
    ) {
        let kin = self.kin;
        for &c in order {
            let k = c as usize - first;
            let (st, out) = (&mut st[k], &mut out[k]);
            let (i, j) = (self.ci[c as usize] as usize, self.cj[c as usize] as usize);
            // NOTE PERF: about a quarter of the candidates do not touch; they skip gathering
            // their inputs, and those already released the step before (all zero: their
            // output slot is zero too: the slots are zeroed at every list rebuild) skip writing.
            let d = kin[j].x - kin[i].x;
            let reach = kin[i].r + kin[j].r - st.gap;
            let d2 = d.length_squared();
            if d2 >= reach * reach {
                if st.overlap != 0.0 || st.fs != 0.0 || st.energy != 0.0 {
                    let mut ev = ContactEvent::default();
                    release(st, &mut ev);
                    *out = PairOut::default();
                    part.friction += ev.friction;
                }
                continue;
            }
            let sf = 0.5 * (kin[i].stiffness + kin[j].stiffness);
            let ev = contact_kernel_touching(st, &self.input(i, j), &self.cc, sf, out, d, d2);
            part.stored += ev.stored;
            part.friction += ev.friction;
            part.damping += ev.damping;
        }
    }
}

/// Everything the particle updates of a step read.
pub(crate) struct ParticleCtx<'a> {
    pub radius: &'a [Real],
    pub mass: &'a [Real],
    pub inertia: &'a [Real],
    pub ext: &'a [Vec2],
    pub motion: &'a [Motion],
    pub stiff: &'a [Real],
    pub walls: [Wall; 4],
    /// Local damping coefficient (0 = none).
    pub alpha: Real,
    pub e_mod: Real,
    pub dt: Real,
    /// π/(1 − porosity): A_p = area_factor r².
    pub area_factor: Real,
    pub layout: &'a SweepLayout,
}

/// Mutable per-particle arrays of a range of particles starting at `first`.
pub(crate) struct ParticleMut<'a> {
    pub first: usize,
    pub pos: &'a mut [Vec2],
    pub vel: &'a mut [Vec2],
    pub rot: &'a mut [Real],
    pub av: &'a mut [Real],
    pub frc: &'a mut [Vec2],
    pub tq: &'a mut [Real],
    /// The new stresses (written here, swapped into the particle set after the step).
    pub stress: &'a mut [[Real; 3]],
}

impl ParticleMut<'_> {
    /// Split at particle `at` (absolute index).
    pub fn split(&mut self, at: usize) -> (ParticleMut<'_>, ParticleMut<'_>) {
        let k = at - self.first;
        let (pos, pos2) = self.pos.split_at_mut(k);
        let (vel, vel2) = self.vel.split_at_mut(k);
        let (rot, rot2) = self.rot.split_at_mut(k);
        let (av, av2) = self.av.split_at_mut(k);
        let (frc, frc2) = self.frc.split_at_mut(k);
        let (tq, tq2) = self.tq.split_at_mut(k);
        let (stress, stress2) = self.stress.split_at_mut(k);
        (
            ParticleMut {
                first: self.first,
                pos,
                vel,
                rot,
                av,
                frc,
                tq,
                stress,
            },
            ParticleMut {
                first: at,
                pos: pos2,
                vel: vel2,
                rot: rot2,
                av: av2,
                frc: frc2,
                tq: tq2,
                stress: stress2,
            },
        )
    }
}

/// Pair output slots from slot `first` on.
pub(crate) struct OutView<'a> {
    pub out: &'a [PairOut],
    pub first: usize,
}

impl ParticleCtx<'_> {
    /// Gather particle `i`'s pair outputs, add wall and external forces and damping, and
    /// integrate it (leapfrog velocity Verlet; local damping F_d = −α |F| sgn(v) per component).
    #[inline(always)]
    pub fn update(
        &self,
        i: usize,
        pm: &mut ParticleMut,
        out: &OutView,
        part: &mut ParticlePartial,
    ) {
        let k = i - pm.first;
        let l = self.layout;
        let (radius, mass, inertia, ext, dt) =
            (self.radius, self.mass, self.inertia, self.ext, self.dt);
        let r = radius[i];
        let mut f = Vec2::ZERO;
        let mut t = 0.0;
        let mut s = [0.0; 3];
        // NOTE PERF: one loop, branch-free: side 0 is i (−f, t_i), side 1 is j (+f, t_j); the
        // stress term n ⊗ F is the same for both sides (x_c = ±r n, f_c = ∓F) and comes
        // precomputed. (Two loops, bonds and contacts, or four, by side, cost a mispredicted
        // loop exit each per particle: slower although fewer instructions.)
        for &it in &l.items[l.off[i] as usize..l.off[i + 1] as usize] {
            let o = &out.out[(it >> 1) as usize - out.first];
            let side = (it & 1) as usize;
            f += o.f * SIDE_SIGN[side];
            t += o.t[side];
            s[0] += o.s[0];
            s[1] += o.s[1];
            s[2] += o.s[2];
        }
        // Walls (frictionless, k_w = 2 E t), for listed particles only.
        let near_wall = l.flags[i] & NEAR_WALL != 0;
        let walls_here: &[Wall] = if near_wall { &self.walls } else { &[] };
        let pos = &mut pm.pos[k];
        for (wk, wall) in walls_here.iter().enumerate() {
            if wall.control == WallControl::Absent {
                continue;
            }
            let coord = if wall.side.is_horizontal() {
                pos.y
            } else {
                pos.x
            };
            let dist = (coord - wall.position) * wall.side.inward();
            let ov = r - dist;
            if ov > 0.0 {
                let kw = 2.0 * self.e_mod * THICKNESS * self.stiff[i];
                let fw = kw * ov;
                let fv = fw * wall.side.inward();
                if wall.side.is_horizontal() {
                    f.y += fv;
                    s[1] += fw;
                } else {
                    f.x += fv;
                    s[0] += fw;
                }
                part.wall_force[wk] += fw;
                part.wall_contacts[wk] += 1;
                part.wall_stiffness[wk] += kw;
                part.wall_energy += 0.5 * fw * ov;
            }
        }
        let ap = self.area_factor * r * r;
        // The pair terms above lack the branch length r: σ = (r/A_p) Σ n ⊗ F. Wall terms were
        // added as force; they need r/A_p too, which `scale` does.
        let scale = r / ap;
        pm.stress[k] = [s[0] * scale, s[1] * scale, s[2] * scale];
        let (vel, av) = (&mut pm.vel[k], &mut pm.av[k]);
        f += ext[i];
        part.external_work += ext[i].dot(*vel) * dt;
        let v_old = *vel;
        let w_old = *av;
        let alpha = self.alpha;
        match self.motion[i] {
            Motion::Free => {
                let mut fd = Vec2::ZERO;
                let mut td = 0.0;
                if alpha > 0.0 {
                    fd = Vec2::new(
                        -alpha * f.x.abs() * sgn(vel.x),
                        -alpha * f.y.abs() * sgn(vel.y),
                    );
                    td = -alpha * t.abs() * sgn(*av);
                }
                *vel += (f + fd) * (dt / mass[i]);
                *av += (t + td) * (dt / inertia[i]);
                // Dissipation of local damping: −F_d · v at mid-step.
                part.local_damping -=
                    (fd.dot(0.5 * (v_old + *vel)) + td * 0.5 * (w_old + *av)) * dt;
                *pos += *vel * dt;
                pm.rot[k] += *av * dt;
            }
            Motion::Prescribed => {
                // The grip supplies −f to keep its velocity.
                part.prescribed_work -= f.dot(*vel) * dt;
                *pos += *vel * dt;
            }
        }
        pm.frc[k] = f;
        pm.tq[k] = t;
        // Kinetic energy at time t, from the mean of the two half-step velocities, to match
        // the stored energy at the positions x(t).
        let vm = 0.5 * (v_old + *vel);
        let wm = 0.5 * (w_old + *av);
        let ke = 0.5 * mass[i] * vm.length_squared() + 0.5 * inertia[i] * wm * wm;
        if !ke.is_finite() || !pos.is_finite() {
            part.nonfinite += 1;
        }
        part.kinetic += ke;
    }
}

/// sgn(x): 1, −1, or 0 for 0 and NaN.
///
/// NOTE PERF: branch-free; the sign of a velocity component is a coin toss in a quasi-static
/// specimen, and three mispredicted branches per particle cost more than the whole gather.
#[inline(always)]
fn sgn(x: Real) -> Real {
    ((x > 0.0) as i32 - (x < 0.0) as i32) as Real
}

/// Mutable state of a run of segments `s0..s1`: their particles, pairs, output slots and
/// partial sums.
pub(crate) struct Segments<'a> {
    pub s0: usize,
    pub s1: usize,
    pub pm: ParticleMut<'a>,
    pub b_first: usize,
    pub bst: &'a mut [BondState],
    pub bpl: &'a mut [BondPlastic],
    pub bgeom: &'a mut [BondGeometry],
    pub c_first: usize,
    pub cst: &'a mut [ContactState],
    /// Output slots from slot `o_first` on.
    pub o_first: usize,
    pub out: &'a mut [PairOut],
    /// Per block from the first block of `s0`.
    pub ppb: &'a mut [PairPartial],
    pub ppc: &'a mut [PairPartial],
    pub ppart: &'a mut [ParticlePartial],
    /// Per segment from `s0` (deferred particles).
    pub pdef: &'a mut [ParticlePartial],
}

impl Segments<'_> {
    fn split(&mut self, l: &SweepLayout, s: usize) -> (Segments<'_>, Segments<'_>) {
        let blk = l.seg_block(s);
        let blk0 = l.seg_block(self.s0);
        let (p, b, c, o) = (
            l.blocks[blk] as usize,
            l.block_bond(blk),
            l.block_contact(blk),
            l.seg_slot(s),
        );
        let (pm, pm2) = self.pm.split(p);
        let kb = b - self.b_first;
        let (bst, bst2) = self.bst.split_at_mut(kb);
        let (bpl, bpl2) = self.bpl.split_at_mut(kb);
        let (bgeom, bgeom2) = self.bgeom.split_at_mut(kb);
        let (cst, cst2) = self.cst.split_at_mut(c - self.c_first);
        let (out, out2) = self.out.split_at_mut(o - self.o_first);
        let kk = blk - blk0;
        let (ppb, ppb2) = self.ppb.split_at_mut(kk);
        let (ppc, ppc2) = self.ppc.split_at_mut(kk);
        let (ppart, ppart2) = self.ppart.split_at_mut(kk);
        let (pdef, pdef2) = self.pdef.split_at_mut(s - self.s0);
        (
            Segments {
                s0: self.s0,
                s1: s,
                pm,
                b_first: self.b_first,
                bst,
                bpl,
                bgeom,
                c_first: self.c_first,
                cst,
                o_first: self.o_first,
                out,
                ppb,
                ppc,
                ppart,
                pdef,
            },
            Segments {
                s0: s,
                s1: self.s1,
                pm: pm2,
                b_first: b,
                bst: bst2,
                bpl: bpl2,
                bgeom: bgeom2,
                c_first: c,
                cst: cst2,
                o_first: o,
                out: out2,
                ppb: ppb2,
                ppc: ppc2,
                ppart: ppart2,
                pdef: pdef2,
            },
        )
    }

    /// Run the segments, in parallel halves; `particles` = None runs the pairs only. Once both
    /// halves ran, the deferred particles of the middle segment whose pairs all lie in this
    /// run are integrated.
    ///
    /// NOTE PERF: so that the deferred particles do not wait for a sequential pass after the
    /// sweep (≈ 20 µs per step on the 11.5k bench specimen).
    pub fn run(&mut self, pairs: &PairCtx, particles: Option<&ParticleCtx>, l: &SweepLayout) {
        if self.s1 - self.s0 <= 1 {
            self.run_one(pairs, particles, l);
            return;
        }
        let mid = (self.s0 + self.s1) / 2;
        {
            let (mut a, mut b) = self.split(l, mid);
            rayon::join(|| a.run(pairs, particles, l), || b.run(pairs, particles, l));
        }
        if let Some(pc) = particles {
            let view = OutView {
                out: self.out,
                first: self.o_first,
            };
            let part = &mut self.pdef[mid - self.s0];
            for &p in &l.deferred[l.seg_deferred[mid] as usize..l.seg_tail[mid] as usize] {
                pc.update(p as usize, &mut self.pm, &view, part);
            }
        }
    }

    fn run_one(&mut self, pairs: &PairCtx, particles: Option<&ParticleCtx>, l: &SweepLayout) {
        let blk0 = l.seg_block(self.s0);
        let blk1 = l.seg_block(self.s1);
        // This segment's slots: its bonds, then its contacts.
        let nb_seg = l.block_bond(blk1) - self.b_first;
        for blk in blk0..blk1 {
            let kk = blk - blk0;
            let (out_b, out_c) = self.out.split_at_mut(nb_seg);
            let (b0, b1) = (
                l.block_bond(blk) - self.b_first,
                l.block_bond(blk + 1) - self.b_first,
            );
            pairs.bonds(
                self.b_first + b0,
                &mut self.bst[b0..b1],
                &mut self.bpl[b0..b1],
                &mut self.bgeom[b0..b1],
                &mut out_b[b0..b1],
                &mut self.ppb[kk],
            );
            let (c0, c1) = (
                l.block_contact(blk) - self.c_first,
                l.block_contact(blk + 1) - self.c_first,
            );
            pairs.contacts(
                self.c_first + c0,
                &l.c_order[self.c_first + c0..self.c_first + c1],
                &mut self.cst[c0..c1],
                &mut out_c[c0..c1],
                &mut self.ppc[kk],
            );
            let Some(pc) = particles else { continue };
            let view = OutView {
                out: self.out,
                first: self.o_first,
            };
            for p in l.blocks[blk] as usize..l.blocks[blk + 1] as usize {
                if l.flags[p] & DEFERRED == 0 {
                    pc.update(p, &mut self.pm, &view, &mut self.ppart[kk]);
                }
            }
        }
    }
}

/// Integrate the deferred particles left for after the sweep (those with a pair outside the
/// join-tree node of their segment; none on a row-ordered specimen), their partial sums per
/// segment.
pub(crate) fn run_deferred(
    pc: &ParticleCtx,
    pm: &mut ParticleMut,
    out: &OutView,
    l: &SweepLayout,
    parts: &mut [ParticlePartial],
) {
    for (s, part) in parts.iter_mut().enumerate() {
        for &p in &l.deferred[l.seg_tail[s] as usize..l.seg_deferred[s + 1] as usize] {
            pc.update(p as usize, pm, out, part);
        }
    }
}

/// Tests only: integrate every particle but those left for `run_deferred` after all pairs
/// ran: the non-deferred ones in block order, then the deferred ones of the join tree.
#[cfg(test)]
pub(crate) fn run_all(
    pc: &ParticleCtx,
    pm: &mut ParticleMut,
    out: &OutView,
    l: &SweepLayout,
    parts: &mut [ParticlePartial],
    pdef: &mut [ParticlePartial],
) {
    for (b, part) in parts.iter_mut().enumerate() {
        for p in l.blocks[b] as usize..l.blocks[b + 1] as usize {
            if l.flags[p] & DEFERRED == 0 {
                pc.update(p, pm, out, part);
            }
        }
    }
    for (s, part) in pdef.iter_mut().enumerate() {
        for &p in &l.deferred[l.seg_deferred[s] as usize..l.seg_tail[s] as usize] {
            pc.update(p as usize, pm, out, part);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::*;

    /// A jittered hexagonal patch of ~`n` discs with bonds between near neighbours, kicked
    /// hard enough to damage and break bonds.
    /// With `long`, a few bonds also join particles ~4 000 indices apart, so that some
    /// deferred particles depend on segments outside their join-tree node.
    fn kicked_patch(nx: usize, ny: usize, long: bool) -> MechanicsWorld {
        let r = 2.5e-4;
        let mut seed = 0x2545_f491_4f6c_dd1du64;
        let mut rnd = move || {
            seed ^= seed << 13;
            seed ^= seed >> 7;
            seed ^= seed << 17;
            (seed >> 11) as f64 / (1u64 << 53) as f64 - 0.5
        };
        let mut pos = Vec::new();
        let mut rad = Vec::new();
        for j in 0..ny {
            for i in 0..nx {
                let x = 2.0 * r * i as f64 + if j % 2 == 1 { r } else { 0.0 };
                let y = j as f64 * r * 3f64.sqrt();
                pos.push(Vec2::new(x + 0.02 * r * rnd(), y + 0.02 * r * rnd()));
                rad.push(r * (1.0 + 0.01 * rnd()));
            }
        }
        // Bonds from a cell-free scan of the lattice neighbours, given in reverse order to
        // check that `BondSet::new` sorts them.
        let mut pairs = Vec::new();
        for a in 0..pos.len() {
            for b in a + 1..(a + nx + 2).min(pos.len()) {
                if (pos[a] - pos[b]).length() < 2.1 * r {
                    pairs.push((a as u32, b as u32));
                }
            }
        }
        let mut gaps = vec![0.0; pairs.len()];
        if long {
            for a in (0..pos.len().saturating_sub(4100)).step_by(97) {
                let b = a + 4000 + a % 100;
                pairs.push((a as u32, b as u32));
                gaps.push((pos[b] - pos[a]).length() - rad[a] - rad[b]);
            }
        }
        pairs.reverse();
        gaps.reverse();
        let mut p = ParticleSet::new(pos, rad, 2630.0, 0.1);
        for (k, v) in p.vel.iter_mut().enumerate() {
            *v = Vec2::new(rnd(), rnd()) * 0.3 + Vec2::new(0.0, if k % 7 == 0 { 0.5 } else { 0.0 });
        }
        let bonds = BondSet::new(&pairs, &gaps, &p.pos, &p.rot);
        assert!(bonds.is_sorted());
        let walls = WallSet::new(
            [-2.0 * r, -2.0 * r, 2.0 * r * nx as f64, 2.0 * r * ny as f64],
            [WallControl::Fixed; 4],
        );
        MechanicsWorld::new(
            p,
            bonds,
            walls,
            MaterialParameters::default(),
            IntegrationParameters::default(),
        )
        .unwrap()
    }

    fn state(w: &MechanicsWorld) -> Vec<u64> {
        let p = &w.particles;
        let mut v = Vec::new();
        for i in 0..p.len() {
            for x in [
                p.pos[i].x,
                p.pos[i].y,
                p.vel[i].x,
                p.vel[i].y,
                p.ang_vel[i],
                p.force[i].x,
                p.force[i].y,
                p.torque[i],
                p.stress[i][0],
                p.stress[i][1],
                p.stress[i][2],
            ] {
                v.push(x.to_bits());
            }
        }
        for s in &w.bonds.state {
            v.push(s.fn_.to_bits());
            v.push(s.damage.to_bits());
        }
        v.push(w.cracks.len() as u64);
        v
    }

    fn run(threads: usize, unfused: bool, long: bool) -> (Vec<u64>, usize, usize) {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        pool.install(|| {
            let mut w = kicked_patch(80, 90, long);
            let mut pipe = MechanicsPipeline::new(&w);
            pipe.unfused = unfused;
            // The most particles left for the end in any step's layout (the long bonds that
            // cause them may break during the run).
            let mut ntail = 0;
            for _ in 0..300 {
                pipe.step(&mut w).unwrap();
                ntail = ntail.max(
                    (0..pipe.layout.n_segments())
                        .map(|s| {
                            (pipe.layout.seg_deferred[s + 1] - pipe.layout.seg_tail[s]) as usize
                        })
                        .sum::<usize>(),
                );
            }
            (state(&w), pipe.layout.n_segments(), ntail)
        })
    }

    /// The fused sweep integrates each particle only once all of its pairs ran: the result is
    /// bit for bit that of all pairs first and then all particles, at 1 and 2 threads, on a
    /// patch of several segments with deferred particles and broken bonds.
    #[test]
    fn fused_sweep_equals_pairs_then_particles() {
        for long in [false, true] {
            let (reference, nseg, ntail) = run(1, true, long);
            assert!(nseg >= 3, "{nseg} segments");
            // Row-ordered lattice: every deferred particle is integrated in the join tree;
            // with the long bonds some wait for the end.
            assert_eq!(
                ntail > 0,
                long,
                "{ntail} deferred particles left for the end (most in any step)"
            );
            let (fused1, ..) = run(1, false, long);
            let (fused2, ..) = run(2, false, long);
            assert!(
                *reference.last().unwrap() > 0,
                "the kick should break bonds"
            );
            assert!(
                reference == fused1,
                "fused sweep at 1 thread differs (long {long})"
            );
            assert!(
                reference == fused2,
                "fused sweep at 2 threads differs (long {long})"
            );
        }
    }

    /// Layout invariants: a particle that is not deferred reads only slots of its own segment,
    /// written by blocks up to its own.
    #[test]
    fn non_deferred_particles_read_only_finished_slots() {
        let mut w = kicked_patch(60, 70, true);
        let mut pipe = MechanicsPipeline::new(&w);
        for _ in 0..3 {
            pipe.step(&mut w).unwrap();
        }
        pipe.layout.order_contacts(&w.contacts.state);
        let l = &pipe.layout;
        let mut checked = 0;
        for s in 0..l.n_segments() {
            let (b0, b1) = (l.seg_block(s), l.seg_block(s + 1));
            let nb_seg = l.block_bond(b1) - l.block_bond(b0);
            for b in b0..b1 {
                // Slots written once block b's pairs ran: the segment's bonds and contacts of
                // blocks b0..=b.
                let base = l.seg_slot(s);
                let bonds_done = base..base + l.block_bond(b + 1) - l.block_bond(b0);
                let cbase = base + nb_seg;
                let contacts_done = cbase..cbase + l.block_contact(b + 1) - l.block_contact(b0);
                for p in l.blocks[b] as usize..l.blocks[b + 1] as usize {
                    if l.flags[p] & DEFERRED != 0 {
                        continue;
                    }
                    for &it in &l.items[l.off[p] as usize..l.off[p + 1] as usize] {
                        let slot = (it >> 1) as usize;
                        assert!(
                            bonds_done.contains(&slot) || contacts_done.contains(&slot),
                            "particle {p} reads slot {slot} before it is written"
                        );
                        checked += 1;
                    }
                }
            }
        }
        assert!(checked > 10_000);
        // The contact order is, block by block, a permutation of the block's contacts with
        // the touching ones first.
        let mut n_touching = 0;
        for b in 0..l.n_blocks() {
            let (c0, c1) = (l.block_contact(b), l.block_contact(b + 1));
            let mut got: Vec<usize> = l.c_order[c0..c1].iter().map(|&c| c as usize).collect();
            let touching: Vec<bool> = got
                .iter()
                .map(|&c| w.contacts.state[c].overlap > 0.0)
                .collect();
            assert!(
                touching.windows(2).all(|t| t[0] >= t[1]),
                "block {b}: touching first"
            );
            n_touching += touching.iter().filter(|&&t| t).count();
            got.sort_unstable();
            assert_eq!(got, (c0..c1).collect::<Vec<_>>(), "block {b}");
        }
        assert!(
            n_touching > 1000 && n_touching < w.contacts.len(),
            "{n_touching} of {} touch",
            w.contacts.len()
        );
    }

    /// Bonds given out of order are stored sorted, and `sort` restores the order of a set
    /// shuffled by hand, carrying every field along.
    #[test]
    fn bonds_are_kept_sorted() {
        let pos = vec![
            Vec2::ZERO,
            Vec2::X,
            Vec2::new(2.0, 0.0),
            Vec2::new(3.0, 0.0),
        ];
        let rot = vec![0.0; 4];
        let b = BondSet::new(&[(2, 3), (0, 2), (0, 1)], &[0.3, 0.2, 0.1], &pos, &rot);
        assert_eq!(b.i, vec![0, 0, 2]);
        assert_eq!(b.j, vec![1, 2, 3]);
        assert_eq!(b.gap0, vec![0.1, 0.2, 0.3]);
        let mut c = b.clone();
        c.i.swap(0, 2);
        c.j.swap(0, 2);
        c.gap0.swap(0, 2);
        c.angle_i.swap(0, 2);
        assert!(!c.is_sorted());
        c.sort();
        assert_eq!((c.i, c.j, c.gap0, c.angle_i), (b.i, b.j, b.gap0, b.angle_i));
    }
}
