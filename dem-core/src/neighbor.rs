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
//!   survive rebuilds and re-sorts. A build without a re-sort, with the particles where the
//!   last build left them (the same ids at the same indices), merges the old and the new list,
//!   both in (owner, partner) order, in parallel by owner; after a re-sort (or with a list
//!   loaded or edited) the histories are looked up by id pair. The two give the same bits
//!   (tested below). Without such a model the rolling history is empty and costs nothing.
//! - The search bins the particles on a grid of edge 2 R_max + skin padded with a layer of
//!   empty cells, and copies their positions and radii in cell order, so that a particle's
//!   candidates are 3^(D-1) contiguous runs (rows of 3 cells along the fastest axis), tested
//!   without branches. With the merge, this took 45 % off each rebuild of the paper column
//!   flowing (107k spheres from t = 0.2 s, 2 threads, 1,000 steps with 64 builds: 3.1–3.5 s
//!   of rebuilds against 5.6–6.5 s, the runs interleaved), for the same list.
//! - The pairs are ordered by (owner, partner): the owner is the one of the two that comes first
//!   in the arrays, the partner the other. The force pass ([`crate::sim`]) adds each pair's
//!   force to both particles in list order, so every particle sums its contacts in the order of
//!   its partners' array index: an order that depends on neither the thread count, the skin, nor
//!   the moment of the last rebuild (pairs beyond contact add nothing). Results are
//!   bit-identical across all three.

use crate::particles::Particles;
use crate::vector::Vect;
use crate::walls::{Wall, WallShape};
use nalgebra::{SVector, Vector3};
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
    /// [`NeighborList::prepare_schedule`] measures it). Set only for a list in (owner,
    /// partner) order, by a rebuild or by that check: code that edits `pi` or `pj` must set
    /// it to None (the force schedule and the rebuild's merge rely on the order).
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
    /// The rebuild's working arrays and the ids at the last build (not state: not saved; a
    /// loaded list starts without them and its first rebuild finds the histories by id).
    #[serde(skip)]
    scratch: Scratch<D>,
}

/// Owners per task of the pair search.
const CHUNK: usize = 2048;

/// The rebuild's working arrays, kept between builds so that a build allocates nothing once
/// the sizes have settled, and the particle ids in array order at the last build.
#[derive(Clone, Debug, Default)]
struct Scratch<const D: usize> {
    /// Ids at the last build (which particle each index held).
    ids: Vec<u32>,
    /// Search-grid cell of each particle.
    cells: Vec<u32>,
    /// Members of cell c: `members[cell_start[c]..cell_start[c + 1]]`, ascending.
    cell_start: Vec<u32>,
    fill: Vec<u32>,
    members: Vec<u32>,
    /// Positions and radii of `members`, in that order.
    mx: Vec<Vect<D>>,
    mr: Vec<f64>,
    /// Per search task: its pairs (and carried histories).
    parts: Vec<Part<D>>,
    /// The other buffers of the list (the previous build's, swapped in and out).
    pi: Vec<u32>,
    pj: Vec<u32>,
    hist: Vec<Vect<D>>,
    rhist: Vec<Vector3<f64>>,
}

impl<const D: usize> Scratch<D> {
    /// Bins the particles at `x` (radii `r`) on `grid`: `cells`, `cell_start`, `members` and
    /// the copies `mx`, `mr`.
    fn bin(&mut self, grid: &Grid<D>, x: &[Vect<D>], r: &[f64]) {
        let n = x.len();
        debug_assert!(
            grid.n_cells < u32::MAX as usize,
            "cell numbers are stored as u32"
        );
        self.cells.clear();
        self.cells.par_extend(
            x.par_iter()
                .with_min_len(4096)
                .map(|x| grid.cell_of(x) as u32),
        );
        self.cell_start.clear();
        self.cell_start.resize(grid.n_cells + 1, 0);
        for &c in &self.cells {
            self.cell_start[c as usize + 1] += 1;
        }
        for c in 0..grid.n_cells {
            self.cell_start[c + 1] += self.cell_start[c];
        }
        self.fill.clone_from(&self.cell_start);
        self.members.clear();
        self.members.resize(n, 0);
        for (a, &c) in self.cells.iter().enumerate() {
            self.members[self.fill[c as usize] as usize] = a as u32;
            self.fill[c as usize] += 1;
        }
        gather(&mut self.mx, &self.members, x);
        gather(&mut self.mr, &self.members, r);
    }
}

/// `out[k] = src[idx[k]]`, in parallel, into `out`'s buffer.
fn gather<T: Copy + Send + Sync>(out: &mut Vec<T>, idx: &[u32], src: &[T]) {
    out.clear();
    out.par_extend(idx.par_iter().with_min_len(4096).map(|&b| src[b as usize]));
}

/// A built grid with its particles binned ([`Scratch::bin`]): the search for one particle.
struct Search<'a, const D: usize> {
    grid: &'a Grid<D>,
    /// [`Grid::row_offsets`], the used ones.
    rows: &'a [isize],
    cell_start: &'a [u32],
    members: &'a [u32],
    mx: &'a [Vect<D>],
    mr: &'a [f64],
    skin: f64,
}

impl<const D: usize> Search<'_, D> {
    /// The particles after `a` in the arrays within R_a + R_b + skin of it, ascending, as
    /// `mine[..len]`; returns `len`. Every candidate of the 3^(D-1) runs is tested without a
    /// branch: written always, counted when it comes later and lies within reach.
    #[inline]
    fn later_within_reach(&self, a: usize, xa: &Vect<D>, ra: f64, mine: &mut Vec<u32>) -> usize {
        let cell = self.grid.cell_of(xa) as isize;
        let mut runs = [(0usize, 0usize); 9];
        let mut total = 0;
        for (run, &off) in runs.iter_mut().zip(self.rows) {
            let mid = (cell + off) as usize;
            *run = (
                self.cell_start[mid - 1] as usize,
                self.cell_start[mid + 2] as usize,
            );
            total += run.1 - run.0;
        }
        if mine.len() < total {
            mine.resize(total, 0);
        }
        let a32 = a as u32;
        let mut len = 0;
        for &(lo, hi) in &runs[..self.rows.len()] {
            let (mb, mx, mr) = (&self.members[lo..hi], &self.mx[lo..hi], &self.mr[lo..hi]);
            for t in 0..mb.len() {
                let cut = ra + mr[t] + self.skin;
                let near = (xa - mx[t]).norm_squared() < cut * cut;
                mine[len] = mb[t];
                len += ((mb[t] > a32) & near) as usize;
            }
        }
        mine[..len].sort_unstable();
        len
    }
}

/// The list before a rebuild, in schedule order, read by [`OldList::advance_to`] as the new
/// pairs come in the same order.
struct OldList<'a, const D: usize> {
    pi: &'a [u32],
    pj: &'a [u32],
    hist: &'a [Vect<D>],
    /// Empty unless the rolling histories are carried.
    rhist: &'a [Vector3<f64>],
}

impl<const D: usize> OldList<'_, D> {
    /// Moves `q` on to the first old pair not before `key` (owner, partner) and returns it if
    /// it is that pair.
    #[inline]
    fn advance_to(&self, q: &mut usize, key: (usize, usize)) -> Option<usize> {
        while *q < self.pi.len() && schedule_key(self.pi, self.pj, *q) < key {
            *q += 1;
        }
        (*q < self.pi.len() && schedule_key(self.pi, self.pj, *q) == key).then_some(*q)
    }
}

/// One search task's output.
#[derive(Clone, Debug, Default)]
struct Part<const D: usize> {
    /// Candidates of the current owner (a buffer).
    mine: Vec<u32>,
    pi: Vec<u32>,
    pj: Vec<u32>,
    hist: Vec<Vect<D>>,
    rhist: Vec<Vector3<f64>>,
}

impl<const D: usize> Part<D> {
    fn clear(&mut self) {
        self.pi.clear();
        self.pj.clear();
        self.hist.clear();
        self.rhist.clear();
    }
}

/// A pair's place in the schedule order: (owner, partner).
#[inline(always)]
fn schedule_key(pi: &[u32], pj: &[u32], k: usize) -> (usize, usize) {
    (owner(pi, pj, k), partner(pi, pj, k))
}

/// The first pair whose owner is at least `a` in a list in schedule order (the pair count if
/// none).
fn first_of_owner(pi: &[u32], pj: &[u32], a: usize) -> usize {
    let (mut lo, mut hi) = (0, pi.len());
    while lo < hi {
        let mid = lo + (hi - lo) / 2;
        if owner(pi, pj, mid) < a {
            lo = mid + 1;
        } else {
            hi = mid;
        }
    }
    lo
}

/// A history as the next list takes it: one that compares equal to zero starts again at +0,
/// as a new contact does (the same rule as [`OldHistories`]).
#[inline(always)]
fn carried<const N: usize>(h: SVector<f64, N>) -> SVector<f64, N> {
    if h == SVector::<f64, N>::zeros() {
        SVector::<f64, N>::zeros()
    } else {
        h
    }
}

/// Writes the parts' vectors (`part(t)` of each part `t`) one after the other into `out`, in
/// parallel.
fn concat<P: Sync, T: Copy + Send + Sync>(
    out: &mut Vec<T>,
    parts: &[P],
    part: impl Fn(&P) -> &Vec<T> + Sync,
    fill: T,
) {
    let total = parts.iter().map(|t| part(t).len()).sum();
    out.clear();
    out.resize(total, fill);
    let mut dst: Vec<&mut [T]> = Vec::with_capacity(parts.len());
    let mut rest = &mut out[..];
    for t in parts {
        let (d, r) = std::mem::take(&mut rest).split_at_mut(part(t).len());
        dst.push(d);
        rest = r;
    }
    dst.into_par_iter()
        .zip(parts.par_iter())
        .for_each(|(d, t)| d.copy_from_slice(part(t)));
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
        let resort = sort || self.x_sort.len() != n;
        // 1. How the histories are carried over. Without a re-sort, and with the same
        // particles at the same indices as at the last build (their ids), a pair keeps its
        // (owner, partner) indices, and old and new lists are both in that order: the new list
        // takes each history by a merge of the two, in parallel by owner (`span` is set only
        // for a list in that order). Otherwise (a re-sort, a list loaded or edited) the old
        // histories are found by id pair.
        let by_index = !resort
            && self.scratch.ids == p.id
            && self.hist.len() == self.pi.len()
            && self.span.is_some();
        let by_id = (!by_index).then(|| {
            OldHistories::collect(
                &self.pi,
                &self.pj,
                &p.id,
                &self.hist,
                carry_rolling.then_some(&self.rhist[..]),
            )
        });
        let r_max = p.max_radius();
        // 2. The re-sort, when due, by (cell, id) on a grid of edge 2 R_max: no skin in it (the
        // keys are unique, so the order is that of any sort).
        if resort {
            let grid = Grid::new(&p.x, 2.0 * r_max, false);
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
            self.x_sort.clone_from(&p.x);
            self.sorts += 1;
        }
        if stride > 0 {
            if let Some(rows) = rolling.as_deref_mut() {
                if rows.len() != n * stride {
                    *rows = vec![Vector3::zeros(); n * stride];
                }
            }
        }
        // 3. The search grid (edge 2 R_max + skin), its cells' particles (`members`, by cell),
        // and their positions and radii copied in that order: a particle's candidates are
        // 3^(D-1) contiguous runs of these arrays, one per row of up to 3 cells along the
        // grid's fastest axis.
        let grid = Grid::new(&p.x, 2.0 * r_max + self.skin, true);
        let skin = self.skin;
        let (x, r, id) = (&p.x, &p.radius, &p.id);
        let Self {
            pi: old_pi,
            pj: old_pj,
            hist: old_hist,
            rhist: old_rhist,
            scratch: s,
            ..
        } = self;
        s.bin(&grid, x, r);
        let (row_off, rows) = grid.row_offsets();
        // 4. Pairs within R_i + R_j + skin, stored once, ordered by (owner a, the first of the
        // two in the arrays; partner b) and oriented by id (id[i] < id[j]). Found in parallel
        // over fixed chunks of owners, concatenated in chunk order: the order of a serial scan.
        // With `by_index`, each chunk also takes its pairs' histories from the old list.
        let n_chunks = n.div_ceil(CHUNK);
        s.parts.resize_with(n_chunks, Default::default);
        let search = Search {
            grid: &grid,
            rows: &row_off[..rows],
            cell_start: &s.cell_start,
            members: &s.members,
            mx: &s.mx,
            mr: &s.mr,
            skin,
        };
        let old = OldList {
            pi: &old_pi[..],
            pj: &old_pj[..],
            hist: &old_hist[..],
            rhist: if carry_rolling { &old_rhist[..] } else { &[] },
        };
        let with_rolling = rolling.is_some();
        s.parts[..n_chunks]
            .par_iter_mut()
            .enumerate()
            .for_each(|(c, part)| {
                part.clear();
                let owners = c * CHUNK..((c + 1) * CHUNK).min(n);
                // The old list's first pair of this chunk's owners.
                let mut q = if by_index {
                    first_of_owner(old.pi, old.pj, owners.start)
                } else {
                    0
                };
                for a in owners {
                    let len = search.later_within_reach(a, &x[a], r[a], &mut part.mine);
                    for &b in &part.mine[..len] {
                        let (i, j) = if id[a] < id[b as usize] {
                            (a as u32, b)
                        } else {
                            (b, a as u32)
                        };
                        part.pi.push(i);
                        part.pj.push(j);
                        if by_index {
                            let found = old.advance_to(&mut q, (a, b as usize));
                            part.hist.push(
                                found.map_or_else(Vect::<D>::zeros, |q| carried(old.hist[q])),
                            );
                            if with_rolling {
                                part.rhist.push(
                                    found
                                        .and_then(|q| old.rhist.get(q))
                                        .map_or_else(Vector3::zeros, |&m| carried(m)),
                                );
                            }
                        }
                    }
                }
            });
        let parts = &s.parts[..n_chunks];
        concat(&mut s.pi, parts, |t| &t.pi, 0);
        concat(&mut s.pj, parts, |t| &t.pj, 0);
        if by_index {
            concat(&mut s.hist, parts, |t| &t.hist, Vect::<D>::zeros());
            concat(&mut s.rhist, parts, |t| &t.rhist, Vector3::zeros());
        }
        // The new list in place; the old one's buffers are kept for the next build.
        std::mem::swap(&mut self.pi, &mut self.scratch.pi);
        std::mem::swap(&mut self.pj, &mut self.scratch.pj);
        if by_index {
            std::mem::swap(&mut self.hist, &mut self.scratch.hist);
            std::mem::swap(&mut self.rhist, &mut self.scratch.rhist);
        }
        // 5. Otherwise the histories back by id pair.
        if let Some(old) = by_id {
            let n_pairs = self.pi.len();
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
        }
        if rolling.is_none() {
            self.rhist.clear();
        }
        // Ordered as built: only the span is left to measure.
        self.span = Some(span(&self.pi, &self.pj));
        self.x_build.clone_from(&p.x);
        self.scratch.ids.clone_from(&p.id);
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

    /// Whether particle `a` may touch a wall (always, with more than [`Self::MAX_WALLS`] walls
    /// or before the first list build: every mask byte is then all ones).
    #[inline(always)]
    pub fn any(&self, a: usize) -> bool {
        self.mask[a] != 0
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
///
/// With `pad`, a layer of empty cells surrounds the box (`dims` counts them, coordinates
/// start at 1), so every cell inside has all its neighbours at fixed offsets of its number.
struct Grid<const D: usize> {
    lo: Vect<D>,
    h: f64,
    /// Cells per axis, the padding included.
    dims: [usize; D],
    /// Cells per axis over the box (the padding excluded), and the padding (0 or 1).
    inner: [usize; D],
    pad: usize,
    /// The axes from the slowest-varying to the fastest in a cell's number: by falling cell
    /// count, ties with the higher axis first (so a tall box numbers z slowest, then y, x).
    order: [usize; D],
    n_cells: usize,
}

impl<const D: usize> Grid<D> {
    fn new(x: &[Vect<D>], min_cell: f64, pad: bool) -> Self {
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
                // The cap counts the padding too.
                total = total.saturating_mul(dims[k].saturating_add(2 * pad as usize));
            }
            if total <= max_cells {
                let mut order = [0usize; D];
                for (k, o) in order.iter_mut().enumerate() {
                    *o = D - 1 - k;
                }
                order.sort_by_key(|&k| std::cmp::Reverse(dims[k])); // stable
                let pad = pad as usize;
                let inner = dims;
                let dims = dims.map(|d| d + 2 * pad);
                return Self {
                    lo,
                    h,
                    dims,
                    inner,
                    pad,
                    order,
                    n_cells: dims.iter().product(),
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
            c[k] = (((x[k] - self.lo[k]) / self.h) as usize).min(self.inner[k] - 1) + self.pad;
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

    /// The rows of cells around a cell of a padded grid, as offsets of their middle cells'
    /// numbers from the cell's (3^(D-1) of them, the first `count`): the rows run along the
    /// fastest axis of the numbering, so the cells `mid - 1..=mid + 1` of a row are
    /// consecutive numbers, and their particles one contiguous run of an array sorted by
    /// cell.
    fn row_offsets(&self) -> ([isize; 9], usize) {
        debug_assert_eq!(self.pad, 1, "row offsets need the padding");
        let mut stride = [0isize; D];
        let mut s = 1isize;
        for &k in self.order.iter().rev() {
            stride[k] = s;
            s *= self.dims[k] as isize;
        }
        let mut out = [0isize; 9];
        let count = 3usize.pow(D as u32 - 1);
        for (o, slot) in out.iter_mut().enumerate().take(count) {
            let mut code = o;
            for &k in &self.order[..D - 1] {
                *slot += ((code % 3) as isize - 1) * stride[k];
                code /= 3;
            }
        }
        (out, count)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// 6 × 6 × 6 spheres of radius 1 mm on a jittered lattice of pitch 2.1 mm, so that most
    /// neighbours lie within reach of a 0.4 mm skin. A fixed LCG keeps it reproducible.
    fn lattice(seed: u64) -> Particles<3> {
        let mut p = Particles::<3>::default();
        let mut s = seed;
        let mut jitter = || {
            s = s
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            ((s >> 11) as f64 / (1u64 << 53) as f64 - 0.5) * 2e-4
        };
        for i in 0..6 {
            for j in 0..6 {
                for k in 0..6 {
                    let x = Vect::<3>::new(i as f64, j as f64, k as f64) * 2.1e-3;
                    let d = Vect::<3>::new(jitter(), jitter(), jitter());
                    p.push(x + d, 1e-3, 2500.0);
                }
            }
        }
        p
    }

    /// The merge by index (a rebuild without a re-sort) must carry exactly what the look-up
    /// by id pair carries, bit for bit, rolling histories included, with the +0 rule for
    /// histories equal to zero. Reference: the look-up by id (`OldHistories`), forced on a
    /// copy by forgetting the ids of the last build. Cost: microseconds.
    #[test]
    fn the_merge_by_index_carries_what_the_look_up_by_id_carries() {
        let mut p = lattice(7);
        let mut nl = NeighborList::<3>::new(4e-4);
        let mut rows: Vec<Vector3<f64>> = Vec::new();
        nl.rebuild(&mut p, &mut Vec::<u8>::new(), 0, Some(&mut rows), true);
        let np = nl.pi.len();
        assert!(np > 400, "{np} pairs");
        // Histories: most non-zero, some exactly zero, some −0 (equal to zero, carried as +0).
        for k in 0..np {
            let f = k as f64 * 1e-7;
            nl.hist[k] = match k % 5 {
                0 => Vect::<3>::zeros(),
                1 => Vect::<3>::new(-0.0, 0.0, -0.0),
                _ => Vect::<3>::new(f, -2.0 * f, 0.5 * f),
            };
            nl.rhist[k] = match k % 3 {
                0 => Vector3::zeros(),
                1 => Vector3::new(0.0, -0.0, 0.0),
                _ => Vector3::new(-f, f, 3.0 * f),
            };
        }
        // Move every sphere by up to 0.15 mm (less than R_max: no re-sort is due), so that
        // pairs enter and leave the list.
        for (a, x) in p.x.iter_mut().enumerate() {
            let t = a as f64 * 0.37;
            *x += Vect::<3>::new(t.sin(), t.cos(), (2.0 * t).sin()) * 1.5e-4;
        }
        let mut by_id = nl.clone();
        by_id.scratch.ids.clear();
        let mut p2 = p.clone();
        // The merge's conditions hold for `nl`: the same ids, and a span (set only for a list
        // in strictly ascending (owner, partner) order, checked here too).
        assert!(nl.scratch.ids == p.id && nl.span.is_some());
        let keys: Vec<_> = (0..nl.pi.len())
            .map(|k| schedule_key(&nl.pi, &nl.pj, k))
            .collect();
        assert!(keys.windows(2).all(|w| w[0] < w[1]));
        nl.rebuild(&mut p, &mut Vec::<u8>::new(), 0, Some(&mut rows), false);
        by_id.rebuild(&mut p2, &mut Vec::<u8>::new(), 0, Some(&mut rows), false);
        assert_eq!(nl.sorts, 1, "no re-sort in the second build");
        assert_eq!(nl.pi, by_id.pi);
        assert_eq!(nl.pj, by_id.pj);
        let bits3 = |v: &[Vect<3>]| -> Vec<u64> {
            v.iter()
                .flat_map(|h| h.iter().map(|c| c.to_bits()))
                .collect()
        };
        assert_eq!(bits3(&nl.hist), bits3(&by_id.hist));
        assert_eq!(bits3(&nl.rhist), bits3(&by_id.rhist));
        // The test must see pairs carried, pairs new, and pairs that were dropped.
        let carried = nl.hist.iter().filter(|h| **h != Vect::<3>::zeros()).count();
        assert!(
            carried > 100 && carried < nl.pi.len(),
            "{carried} of {}",
            nl.pi.len()
        );
        assert_ne!(nl.pi.len(), np, "the move must change the list");
        // Without the rolling model the rolling histories are dropped on both paths.
        let mut nl3 = nl.clone();
        nl3.rebuild(&mut p, &mut Vec::<u8>::new(), 0, None, false);
        assert!(nl3.rhist.is_empty());
        assert_eq!(bits3(&nl3.hist), bits3(&nl.hist));
    }
}
