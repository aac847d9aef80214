//! Neighbour search: a cell list and a Verlet (half) list with a skin, rebuilt when any particle
//! has moved more than half the skin since the last build (LAMMPS `neigh_modify delay 0 every 1
//! check yes`).
//!
//! - Cells have an edge of at least 2 R_max + skin, so every pair within R_i + R_j + skin lies in
//!   adjacent cells. If the particles spread so far that a dense grid would need more than
//!   [`MAX_CELLS_PER_PARTICLE`] cells per particle, the cells are enlarged (correct, only slower).
//! - For memory locality the particles are re-sorted by (cell, id) on a grid of edge 2 R_max
//!   whose longest axis varies slowest (so a wide, flat pile has a short index distance between
//!   neighbours), but not at every build: only when [`NeighborList::sort_due`], checked every
//!   [`SORT_CHECK_EVERY`] steps, finds that a particle has moved more than R_max since the last
//!   sort. Neither the sort grid nor that schedule involves the skin, so the particles' order
//!   in the arrays at every step is the same for any skin (and any thread count).
//! - Each pair is stored once, oriented by id (`id[pi] < id[pj]`), and carries its tangential
//!   history and, with a rolling model that has one (EPSD2), its rolling history; histories
//!   survive rebuilds and re-sorts (looked up by the id pair). Without such a model the rolling
//!   history is empty and costs nothing.
//! - The pairs are ordered by (owner, partner): the owner is the one of the two that comes first
//!   in the arrays, the partner the other. The force pass ([`crate::sim`]) adds each pair's
//!   force to both particles in list order, so every particle sums its contacts in the order of
//!   its partners' array index: an order that depends on neither the thread count, the skin, nor
//!   the moment of the last rebuild (pairs beyond contact add nothing). Results are
//!   bit-identical across all three.

use crate::particles::Particles;
use crate::vector::Vect;
use crate::walls::{Wall, WallShape};
use nalgebra::Vector3;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

/// Cap on the cell count of the dense grid, per particle.
pub const MAX_CELLS_PER_PARTICLE: usize = 8;

/// Steps between two checks of [`NeighborList::sort_due`] (a pass over the positions). Counted
/// from step 0, so the checks fall on the same steps for any skin.
pub const SORT_CHECK_EVERY: u64 = 100;

/// Verlet list with per-pair tangential history.
#[derive(Clone, Debug, Default, Serialize, Deserialize)]
pub struct NeighborList<const D: usize> {
    /// Skin distance (m).
    pub skin: f64,
    /// Index of each pair's first particle (the lower id). Pairs are ordered by [`owner`], then
    /// by [`partner`].
    pub pi: Vec<u32>,
    /// Index of each pair's second particle.
    pub pj: Vec<u32>,
    /// Tangential history per pair, in the orientation i → j.
    pub hist: Vec<Vect<D>>,
    /// Rolling history (EPSD2 spring torque M, N·m) per pair, in the orientation i → j; empty
    /// unless the rolling model keeps one.
    #[serde(default)]
    pub rhist: Vec<Vector3<f64>>,
    /// Largest index distance |i − j| of a pair, once measured (derived, not saved:
    /// [`NeighborList::prepare_schedule`] measures it).
    #[serde(skip)]
    pub span: Option<usize>,
    /// Per pair, 1 if its tangential history may be non-zero, 0 if it is +0 (between steps:
    /// within a step phase 1 may first write the history of a pair that has just become a
    /// cross pair, which the dense pass then flags 1): derived, kept by
    /// the dense force pass so that a pair out of contact costs its contact test and this
    /// flag, not a read of its history. Empty when not known (a rebuild, a reorder, a load,
    /// a pass of the sparse form): the next dense pass sets it from the histories. Code that
    /// writes `hist` directly must clear it, or set `span` to None, which clears it.
    #[serde(skip)]
    pub touch: Vec<u8>,
    /// Positions at the last build.
    pub x_build: Vec<Vect<D>>,
    /// Positions at the last re-sort (empty: the next build sorts).
    #[serde(default)]
    pub x_sort: Vec<Vect<D>>,
    /// Number of builds so far.
    pub builds: u64,
    /// Number of re-sorts so far.
    #[serde(default)]
    pub sorts: u64,
    /// Wall seconds spent in rebuilds so far (a cost measurement for `harness bench`; not part
    /// of the state: not saved, not compared). The step's rebuild check is done in its first
    /// integration pass and not counted here.
    #[serde(skip)]
    pub search_seconds: f64,
}

impl<const D: usize> NeighborList<D> {
    /// An empty list with the given skin.
    pub fn new(skin: f64) -> Self {
        Self {
            skin,
            ..Default::default()
        }
    }

    /// True when some particle has moved more than half the skin since the last build (or the
    /// list was never built / the particle count changed).
    pub fn needs_rebuild(&self, x: &[Vect<D>]) -> bool {
        match self.moved_limit(x.len()) {
            None => true,
            Some(lim) => x
                .par_iter()
                .zip(self.x_build.par_iter())
                .any(|(a, b)| moved_beyond(a, b, lim)),
        }
    }

    /// The squared displacement (skin/2)² beyond which a particle forces a rebuild, or `None`
    /// when the list of `n` particles needs one anyway (never built, or the count changed).
    /// With [`moved_beyond`], the test of [`NeighborList::needs_rebuild`] for callers that
    /// fold it into a pass of their own.
    pub fn moved_limit(&self, n: usize) -> Option<f64> {
        (self.x_build.len() == n && self.builds > 0).then_some(0.25 * self.skin * self.skin)
    }

    /// Whether the next build should re-sort the particles: some particle moved more than
    /// `r_max` (the largest radius, half the sort grid's cell) since the last sort, or there was
    /// none. Depends on the positions only, not on the skin.
    pub fn sort_due(&self, x: &[Vect<D>], r_max: f64) -> bool {
        if self.x_sort.len() != x.len() {
            return true;
        }
        let lim = r_max * r_max;
        x.par_iter()
            .zip(self.x_sort.par_iter())
            .with_min_len(4096)
            .any(|(a, b)| moved_beyond(a, b, lim))
    }

    /// Rebuilds the pair list and carries the tangential histories over; with `sort` (or when
    /// the particles were never sorted) first re-sorts `p` (and the per-particle `extra` rows
    /// of `stride` values, e.g. wall histories) by cell. `rolling` is `Some(rows)` when the
    /// rolling model keeps a history: then the pair rolling histories are carried over by id
    /// pair like the tangential ones, and `rows` (per-particle rows of `stride` values, the
    /// wall rolling histories) is re-sorted with the particles; `None` leaves
    /// [`NeighborList::rhist`] empty.
    pub fn rebuild<T: Copy + Send + Sync>(
        &mut self,
        p: &mut Particles<D>,
        extra: &mut Vec<T>,
        stride: usize,
        mut rolling: Option<&mut Vec<Vector3<f64>>>,
        sort: bool,
    ) {
        let n = p.len();
        self.touch.clear();
        let carry_rolling = rolling.is_some() && self.rhist.len() == self.pi.len();
        // 1. Old histories by id pair.
        let old = OldHistories::collect(
            &self.pi,
            &self.pj,
            &p.id,
            &self.hist,
            carry_rolling.then_some(&self.rhist[..]),
        );
        let r_max = p.max_radius();
        // 2. The re-sort, when due, by (cell, id) on a grid of edge 2 R_max: no skin in it (the
        // keys are unique, so the order is that of any sort).
        if sort || self.x_sort.len() != n {
            let grid = Grid::new(&p.x, 2.0 * r_max);
            let mut keys: Vec<(u64, u32)> = (0..n)
                .into_par_iter()
                .with_min_len(4096)
                .map(|k| (grid.cell_of(&p.x[k]) as u64, k as u32))
                .collect();
            keys.par_sort_unstable_by_key(|&(c, k)| (c << 32) | p.id[k as usize] as u64);
            let perm: Vec<u32> = keys.iter().map(|&(_, k)| k).collect();
            p.permute(&perm);
            if stride > 0 {
                permute_rows(extra, &perm, stride);
                if let Some(rows) = rolling.as_deref_mut() {
                    if rows.len() == n * stride {
                        permute_rows(rows, &perm, stride);
                    }
                }
            }
            self.x_sort = p.x.clone();
            self.sorts += 1;
        }
        if stride > 0 {
            if let Some(rows) = rolling.as_deref_mut() {
                if rows.len() != n * stride {
                    *rows = vec![Vector3::zeros(); n * stride];
                }
            }
        }
        // 3. The search grid (edge 2 R_max + skin) and its cells' particles (ascending).
        let grid = Grid::new(&p.x, 2.0 * r_max + self.skin);
        let cells: Vec<u32> =
            p.x.par_iter()
                .with_min_len(4096)
                .map(|x| grid.cell_of(x) as u32)
                .collect();
        let mut cell_start = vec![0u32; grid.n_cells + 1];
        for &c in &cells {
            cell_start[c as usize + 1] += 1;
        }
        for c in 0..grid.n_cells {
            cell_start[c + 1] += cell_start[c];
        }
        let mut fill = cell_start.clone();
        let mut members = vec![0u32; n];
        for (a, &c) in cells.iter().enumerate() {
            members[fill[c as usize] as usize] = a as u32;
            fill[c as usize] += 1;
        }
        drop(fill);
        // 4. Pairs within R_i + R_j + skin, stored once, ordered by (owner a, the first of the
        // two in the arrays; partner b) and oriented by id (id[i] < id[j]). Found in parallel
        // over fixed chunks of owners, concatenated in chunk order: the order of a serial scan.
        let skin = self.skin;
        let (x, r, id) = (&p.x, &p.radius, &p.id);
        const CHUNK: usize = 2048;
        let chunks: Vec<Vec<(u32, u32)>> = (0..n.div_ceil(CHUNK))
            .into_par_iter()
            .map(|c| {
                let mut out = Vec::with_capacity(8 * CHUNK);
                let mut mine: Vec<u32> = Vec::with_capacity(64);
                for a in c * CHUNK..((c + 1) * CHUNK).min(n) {
                    mine.clear();
                    grid.for_neighbor_cells(cells[a] as usize, |cell| {
                        let lo = cell_start[cell] as usize;
                        let hi = cell_start[cell + 1] as usize;
                        for &b in &members[lo..hi] {
                            let b = b as usize;
                            if b <= a {
                                continue;
                            }
                            let cut = r[a] + r[b] + skin;
                            if (x[a] - x[b]).norm_squared() < cut * cut {
                                mine.push(b as u32);
                            }
                        }
                    });
                    mine.sort_unstable();
                    for &b in &mine {
                        let b = b as usize;
                        out.push(if id[a] < id[b] {
                            (a as u32, b as u32)
                        } else {
                            (b as u32, a as u32)
                        });
                    }
                }
                out
            })
            .collect();
        let n_pairs: usize = chunks.iter().map(Vec::len).sum();
        self.pi.clear();
        self.pj.clear();
        self.pi.reserve(n_pairs);
        self.pj.reserve(n_pairs);
        for list in &chunks {
            for &(i, j) in list {
                self.pi.push(i);
                self.pj.push(j);
            }
        }
        drop(chunks);
        // 5. Histories back by id pair.
        let (pi, pj) = (&self.pi, &self.pj);
        let found: Vec<Option<u32>> = (0..n_pairs)
            .into_par_iter()
            .with_min_len(4096)
            .map(|k| old.find(id[pi[k] as usize], id[pj[k] as usize]))
            .collect();
        self.hist = found
            .par_iter()
            .with_min_len(4096)
            .map(|f| f.map_or_else(Vect::<D>::zeros, |q| old.hist[q as usize]))
            .collect();
        self.rhist = if rolling.is_some() {
            found
                .par_iter()
                .with_min_len(4096)
                // Empty when the rolling histories were not carried: then all start at zero.
                .map(|f| {
                    f.and_then(|q| old.rhist.get(q as usize).copied())
                        .unwrap_or_else(Vector3::zeros)
                })
                .collect()
        } else {
            Vec::new()
        };
        // Ordered as built: only the span is left to measure.
        self.span = Some(span(&self.pi, &self.pj));
        self.x_build = p.x.clone();
        self.builds += 1;
    }

    /// Puts the pairs in (owner, partner) order (lists saved by older versions were in other
    /// orders, and the force pass's sums follow the list order) and returns the span, the
    /// largest |i − j| of a pair. A rebuild sets the span; a loaded list is checked once.
    pub fn prepare_schedule(&mut self) -> usize {
        if let Some(s) = self.span {
            return s;
        }
        self.touch.clear();
        let np = self.pi.len();
        let key = |k: usize| (owner(&self.pi, &self.pj, k), partner(&self.pi, &self.pj, k));
        if !(1..np).all(|k| key(k - 1) < key(k)) {
            let mut perm: Vec<u32> = (0..np as u32).collect();
            perm.sort_by_key(|&k| key(k as usize));
            let pick = |v: &[u32]| -> Vec<u32> { perm.iter().map(|&k| v[k as usize]).collect() };
            let (pi, pj) = (pick(&self.pi), pick(&self.pj));
            self.hist = perm.iter().map(|&k| self.hist[k as usize]).collect();
            if self.rhist.len() == np {
                self.rhist = perm.iter().map(|&k| self.rhist[k as usize]).collect();
            }
            self.pi = pi;
            self.pj = pj;
        }
        let span = span(&self.pi, &self.pj);
        self.span = Some(span);
        span
    }
}

/// The histories of a list about to be rebuilt, found by id pair: the pairs with a non-zero
/// tangential or rolling history, grouped by their lower id (CSR), each with its partner's id.
/// A history that compares equal to zero is kept as +0 (as a new contact starts).
struct OldHistories<const D: usize> {
    /// Pairs of lower id `a` are `start[a]..start[a + 1]`.
    start: Vec<u32>,
    /// The higher id of each kept pair.
    partner: Vec<u32>,
    hist: Vec<Vect<D>>,
    /// Empty unless rolling histories are carried.
    rhist: Vec<Vector3<f64>>,
}

impl<const D: usize> OldHistories<D> {
    fn collect(
        pi: &[u32],
        pj: &[u32],
        id: &[u32],
        hist: &[Vect<D>],
        rhist: Option<&[Vector3<f64>]>,
    ) -> Self {
        let zero_t = |k: usize| hist[k] == Vect::<D>::zeros();
        let zero_r = |k: usize| rhist.is_none_or(|r| r[k] == Vector3::zeros());
        let keep: Vec<u32> = (0..pi.len())
            .filter(|&k| !(zero_t(k) && zero_r(k)))
            .map(|k| k as u32)
            .collect();
        let ids = id.iter().map(|&i| i as usize + 1).max().unwrap_or(0);
        let mut start = vec![0u32; ids + 1];
        for &k in &keep {
            start[id[pi[k as usize] as usize] as usize + 1] += 1;
        }
        for a in 0..ids {
            start[a + 1] += start[a];
        }
        let mut fill = start.clone();
        let m = keep.len();
        let mut partner = vec![0u32; m];
        let mut h = vec![Vect::<D>::zeros(); m];
        let mut rh = vec![Vector3::zeros(); if rhist.is_some() { m } else { 0 }];
        for &k in &keep {
            let k = k as usize;
            let a = id[pi[k] as usize] as usize;
            let q = fill[a] as usize;
            fill[a] += 1;
            partner[q] = id[pj[k] as usize];
            if !zero_t(k) {
                h[q] = hist[k];
            }
            if let Some(r) = rhist {
                if !zero_r(k) {
                    rh[q] = r[k];
                }
            }
        }
        Self {
            start,
            partner,
            hist: h,
            rhist: rh,
        }
    }

    /// The slot of the pair (a, b), a < b by id, if it had a history.
    #[inline]
    fn find(&self, a: u32, b: u32) -> Option<u32> {
        let a = a as usize;
        if a + 1 >= self.start.len() {
            return None;
        }
        (self.start[a]..self.start[a + 1]).find(|&q| self.partner[q as usize] == b)
    }
}

/// The walls' Verlet list: which particles may touch each wall before the pair list's next
/// build, so that the dense force pass tests only those against the wall (most of a packing
/// is far from its walls; each test and history check cost ~30 instructions per particle and
/// wall, cachegrind on the 15k packing).
///
/// A particle is a candidate of wall w when its gap to the wall ([`WallShape::gap`]) at the
/// pair list's build positions `x_build` is at most the skin. Until the next build no particle
/// moves more than half the skin from `x_build` (the rebuild check), and the mask is made
/// again whenever a wall has been lifted more than half the skin since it was made; so the
/// gap of a particle that is not a candidate stays positive: it touches nothing, and the full
/// test would find no contact. When the mask is made, the history of each particle that is
/// not a candidate is reset to +0, as the full pass resets a contact that has ended; nothing
/// else writes it until it is a candidate again. The same bits as testing every particle
/// against every wall, by construction, for finite positions (`tests/wall_verlet_list.rs`
/// compares the forms). A particle whose position has become non-finite since the build may
/// be skipped where the full pass would send NaN through the wall's law; the state is
/// non-finite either way and the next check reports it.
///
/// Without a list build yet, or with more than [`WallNear::MAX_WALLS`] walls, every particle
/// is a candidate of every wall.
#[derive(Clone, Debug, Default)]
pub(crate) struct WallNear<const D: usize> {
    /// Per particle: bit w set when it may touch wall w.
    pub mask: Vec<u8>,
    /// The walls' shapes (before any lift) and lift offsets (m) the mask was made for.
    shapes: Vec<WallShape<D>>,
    offsets: Vec<f64>,
    /// The pair list's build count the mask was made at (0: never made).
    build: u64,
}

impl<const D: usize> WallNear<D> {
    /// Walls a mask byte holds.
    pub const MAX_WALLS: usize = 8;

    /// Makes the mask again when it is stale: another list build (the particles may have been
    /// re-sorted), other walls, a wall lifted more than half the skin since, another particle
    /// count. `hist` holds the wall histories, row `a` at `a * stride + w`.
    pub fn refresh(
        &mut self,
        walls: &[Wall<D>],
        t: f64,
        nl: &NeighborList<D>,
        radius: &[f64],
        hist: &mut [Vect<D>],
        stride: usize,
    ) {
        let n = radius.len();
        let half = 0.5 * nl.skin;
        let fresh = self.mask.len() == n
            && self.build == nl.builds
            && self.shapes.len() == walls.len()
            && walls
                .iter()
                .zip(&self.shapes)
                .zip(&self.offsets)
                .all(|((w, s), &dz)| w.shape == *s && (w.lift_state(t).0 - dz).abs() <= half);
        if fresh {
            return;
        }
        self.shapes.clear();
        self.shapes.extend(walls.iter().map(|w| w.shape));
        self.offsets.clear();
        self.offsets.extend(walls.iter().map(|w| w.lift_state(t).0));
        self.build = nl.builds;
        self.mask.clear();
        if walls.len() > Self::MAX_WALLS {
            // Every particle is a candidate of every wall until another build.
            self.mask.resize(n, u8::MAX);
            return;
        }
        if nl.moved_limit(n).is_none() {
            // No build positions to bound the motion by: every particle is a candidate, and
            // the mask is made again after the next build (`build` 0 stands for none).
            self.mask.resize(n, u8::MAX);
            self.build = 0;
            return;
        }
        // The skin and a slack of 1e-9 of it and of the radius, far beyond the round-off of
        // the gaps (~1e-16 of the coordinates).
        let shapes: Vec<WallShape<D>> = walls.iter().map(|w| w.at(t).shape).collect();
        self.mask.extend(
            nl.x_build
                .iter()
                .zip(radius)
                .enumerate()
                .map(|(a, (x, &r))| {
                    let margin = nl.skin * (1.0 + 1e-9) + 1e-9 * r;
                    let mut m = 0u8;
                    for (w, shape) in shapes.iter().enumerate() {
                        #[allow(clippy::neg_cmp_op_on_partial_ord)]
                        if !(shape.gap(x, r) > margin) {
                            m |= 1 << w;
                        } else {
                            // Out of contact now (module doc): the reset the full pass would make.
                            crate::sim::reset_history(&mut hist[a * stride + w]);
                        }
                    }
                    m
                }),
        );
    }

    /// Whether particle `a` may touch wall `w` (< [`Self::MAX_WALLS`]).
    #[inline(always)]
    pub fn may_touch(&self, a: usize, w: usize) -> bool {
        (self.mask[a] >> w) & 1 == 1
    }
}

/// Whether a particle now at `x` moved beyond the limit `lim` ([`NeighborList::moved_limit`])
/// from `x_build`.
#[inline(always)]
pub fn moved_beyond<const D: usize>(x: &Vect<D>, x_build: &Vect<D>, lim: f64) -> bool {
    (x - x_build).norm_squared() > lim
}

/// The owner of the pair (`pi[k]`, `pj[k]`): whichever of its particles comes first in the
/// particle arrays. The force schedule ([`crate::schedule`]) computes a pair with its owner's
/// block.
#[inline(always)]
pub fn owner(pi: &[u32], pj: &[u32], k: usize) -> usize {
    pi[k].min(pj[k]) as usize
}

/// The partner of the pair (`pi[k]`, `pj[k]`): whichever of its particles comes later in the
/// particle arrays.
#[inline(always)]
pub fn partner(pi: &[u32], pj: &[u32], k: usize) -> usize {
    pi[k].max(pj[k]) as usize
}

/// Largest index distance |i − j| of the pairs.
fn span(pi: &[u32], pj: &[u32]) -> usize {
    pi.iter()
        .zip(pj)
        .map(|(&i, &j)| i.abs_diff(j) as usize)
        .max()
        .unwrap_or(0)
}

/// Reorders per-particle rows of `stride` values so that new row k holds old row `perm[k]`.
fn permute_rows<T: Copy + Send + Sync>(rows: &mut Vec<T>, perm: &[u32], stride: usize) {
    let old = std::mem::take(rows);
    *rows = perm
        .par_iter()
        .with_min_len(4096)
        .flat_map_iter(|&k| {
            old[k as usize * stride..(k as usize + 1) * stride]
                .iter()
                .copied()
        })
        .collect();
}

/// A dense grid of cubic cells over the particles' bounding box, its cells numbered with the
/// axis of most cells varying slowest.
struct Grid<const D: usize> {
    lo: Vect<D>,
    h: f64,
    dims: [usize; D],
    /// The axes from the slowest-varying to the fastest in a cell's number: by falling cell
    /// count, ties with the higher axis first (so a tall box numbers z slowest, then y, x).
    order: [usize; D],
    n_cells: usize,
}

impl<const D: usize> Grid<D> {
    fn new(x: &[Vect<D>], min_cell: f64) -> Self {
        let mut lo = Vect::<D>::repeat(f64::INFINITY);
        let mut hi = Vect::<D>::repeat(f64::NEG_INFINITY);
        for p in x {
            lo = lo.inf(p);
            hi = hi.sup(p);
        }
        if x.is_empty() {
            lo = Vect::<D>::zeros();
            hi = Vect::<D>::zeros();
        }
        let max_cells = MAX_CELLS_PER_PARTICLE * x.len().max(1) + 64;
        let mut h = min_cell.max(f64::MIN_POSITIVE);
        loop {
            let mut dims = [1usize; D];
            let mut total = 1usize;
            for k in 0..D {
                let cells = ((hi[k] - lo[k]) / h).floor() + 1.0;
                dims[k] = if cells.is_finite() && cells < 1e9 {
                    cells as usize
                } else {
                    usize::MAX / 4
                };
                total = total.saturating_mul(dims[k]);
            }
            if total <= max_cells {
                let mut order = [0usize; D];
                for (k, o) in order.iter_mut().enumerate() {
                    *o = D - 1 - k;
                }
                order.sort_by_key(|&k| std::cmp::Reverse(dims[k])); // stable
                return Self {
                    lo,
                    h,
                    dims,
                    order,
                    n_cells: total,
                };
            }
            h *= ((total as f64) / (max_cells as f64))
                .powf(1.0 / D as f64)
                .max(1.01);
        }
    }

    #[inline]
    fn coords(&self, x: &Vect<D>) -> [usize; D] {
        let mut c = [0usize; D];
        for k in 0..D {
            c[k] = (((x[k] - self.lo[k]) / self.h) as usize).min(self.dims[k] - 1);
        }
        c
    }

    #[inline]
    fn cell_of(&self, x: &Vect<D>) -> usize {
        self.linear(&self.coords(x))
    }

    #[inline]
    fn linear(&self, c: &[usize; D]) -> usize {
        let mut l = 0;
        for &k in &self.order {
            l = l * self.dims[k] + c[k];
        }
        l
    }

    /// Calls `f` for each cell adjacent to (and including) `cell`.
    #[inline]
    fn for_neighbor_cells(&self, cell: usize, mut f: impl FnMut(usize)) {
        let mut c = [0usize; D];
        let mut rest = cell;
        for &k in self.order.iter().rev() {
            c[k] = rest % self.dims[k];
            rest /= self.dims[k];
        }
        let n_off = 3usize.pow(D as u32);
        for o in 0..n_off {
            let mut q = [0usize; D];
            let mut code = o;
            let mut ok = true;
            for k in 0..D {
                let d = (code % 3) as isize - 1;
                code /= 3;
                let v = c[k] as isize + d;
                if v < 0 || v >= self.dims[k] as isize {
                    ok = false;
                    break;
                }
                q[k] = v as usize;
            }
            if ok {
                f(self.linear(&q));
            }
        }
    }
}
