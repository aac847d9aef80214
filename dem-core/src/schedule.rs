//! The order in which one force evaluation runs its pair pass and its particle pass, so that
//! each pair's result is read back while it is still in cache.
//!
//! The pair pass writes one result per pair; the particle pass sums, for each particle, the
//! results of its pairs in partner-id order ([`crate::sim`]). Run one after the other over 10⁵
//! particles, the results (~20 MB) have left the core's cache before they are summed. Instead:
//! - the pair list is ordered by each pair's *owner*, the particle of the pair that comes first
//!   in the (cell-sorted) particle arrays ([`crate::neighbor::NeighborList::owner`]);
//! - the particles are split into contiguous ranges, one per task, and each task walks its range
//!   in blocks of [`BLOCK`] particles: the pairs the block owns, then the block's particles, whose
//!   pairs are all owned by it or by earlier particles and so are done;
//! - a particle within `span` (the largest index distance of a pair) of its range's start may
//!   have a pair owned by the previous range: these *bands* are summed in a second parallel
//!   phase, after every pair is done.
//!
//! Only the moment at which a particle is summed changes, never what it sums or in which order:
//! results are bit-identical to two separate passes, for any number of tasks.

/// Particles per block of the pipelined walk (its pairs, then its particles).
pub const BLOCK: usize = 128;

/// The split of one evaluation into tasks.
#[derive(Clone, Debug, Default)]
pub struct Plan {
    /// Particle bounds of the ranges: range t is `parts[t]..parts[t + 1]`.
    pub parts: Vec<usize>,
    /// Pair bounds: the pairs owned by range t are `pairs[t]..pairs[t + 1]`.
    pub pairs: Vec<usize>,
    /// The first particle of range t summed during its walk: from there to the range's end,
    /// all of a particle's pairs are owned in the range.
    pub interior: Vec<usize>,
    /// The rest of each range, summed after all pairs (sorted, disjoint).
    pub bands: Vec<(usize, usize)>,
    /// Per range: the length − 1 of its ring (a power of two less one, used as a mask): the
    /// most pairs, from the first that a block's particles read to the last the block owns;
    /// `usize::MAX` for no ring (the results go to the full list).
    pub ring_mask: Vec<usize>,
    /// Per range: its pairs before `head[t]` and from `tail[t]` on (list indices) may be read by
    /// a band, after every pair is done, so they are kept in the full list as well as the ring.
    pub head: Vec<usize>,
    /// See `head`.
    pub tail: Vec<usize>,
}

impl Plan {
    /// Splits `n` particles into `tasks` ranges of about equal pair counts. `owner` is the
    /// owner of each pair (non-decreasing), `span` the largest index distance within a pair.
    /// Reuses the plan's storage.
    pub fn build(
        &mut self,
        owner: impl Fn(usize) -> usize,
        np: usize,
        n: usize,
        tasks: usize,
        span: usize,
    ) {
        let tasks = tasks.max(1);
        let first_owned_by = |a: usize| partition_point(np, |k| owner(k) < a);
        self.parts.clear();
        self.pairs.clear();
        self.parts.push(0);
        self.pairs.push(0);
        for t in 1..tasks {
            let at = if np == 0 {
                n * t / tasks
            } else {
                owner(np * t / tasks)
            };
            let at = at.clamp(*self.parts.last().unwrap_or(&0), n);
            self.parts.push(at);
            self.pairs.push(first_owned_by(at));
        }
        self.parts.push(n);
        self.pairs.push(np);
        self.interior.clear();
        self.bands.clear();
        for t in 0..tasks {
            let (a0, a1) = (self.parts[t], self.parts[t + 1]);
            let lo = if a0 == 0 { 0 } else { (a0 + span).min(a1) };
            self.interior.push(lo);
            if a0 < lo {
                self.bands.push((a0, lo));
            }
        }
    }

    /// Sizes the rings of the dense force form ([`crate::sim`]) for the plan `build` made:
    /// `ring_mask`, `head` and `tail` per range. Left out of `build` because the sparse form
    /// uses no ring and the walk over every block costs ~1–2 % of a step.
    pub fn plan_rings(&mut self, owner: impl Fn(usize) -> usize, np: usize, span: usize) {
        let first_owned_by = |a: usize| partition_point(np, |k| owner(k) < a);
        let tasks = self.tasks();
        self.ring_mask.clear();
        self.head.clear();
        self.tail.clear();
        for t in 0..tasks {
            let (a0, a1) = (self.parts[t], self.parts[t + 1]);
            let lo = self.interior[t];
            // A band particle a reads pairs owned from a − span to a: the first pairs of its
            // own range (owners before `lo`) and the last of earlier ranges (owners from
            // a1 − span on).
            self.head.push(first_owned_by(lo));
            let last = t + 1 == tasks;
            self.tail.push(if last {
                self.pairs[t + 1]
            } else {
                first_owned_by(a1.saturating_sub(span).max(a0))
            });
            // The walk sums a block's particles [e, e2) once the pairs it owns are done; they
            // read pairs owned from e − span on (never before a0, nor before `lo`, where the
            // walk starts summing).
            let mut need = 1;
            let mut e = a0;
            while e < a1 {
                let e2 = (e + BLOCK).min(a1);
                if e2 > lo {
                    let from = e.saturating_sub(span).max(a0);
                    need = need.max(first_owned_by(e2) - first_owned_by(from));
                }
                e = e2;
            }
            // No ring when it would be no smaller than the range's part of the list.
            let ring = need.next_power_of_two();
            let off = ring >= self.pairs[t + 1] - self.pairs[t];
            self.ring_mask.push(if off { usize::MAX } else { ring - 1 });
        }
    }

    /// Number of ranges.
    pub fn tasks(&self) -> usize {
        self.parts.len() - 1
    }

    /// The first pair at or after `k0` (and before `k1`) whose owner is `a` or later.
    pub fn first_owned(owner: impl Fn(usize) -> usize, k0: usize, k1: usize, a: usize) -> usize {
        k0 + partition_point(k1 - k0, |q| owner(k0 + q) < a)
    }
}

/// The first index in `0..len` where `pred` is false (`pred` true then false along the range).
fn partition_point(len: usize, pred: impl Fn(usize) -> bool) -> usize {
    let (mut lo, mut hi) = (0, len);
    while lo < hi {
        let mid = lo + (hi - lo) / 2;
        if pred(mid) {
            lo = mid + 1;
        } else {
            hi = mid;
        }
    }
    lo
}

/// Storage indexed by pair or by particle that a task can be given a contiguous part of.
pub trait Split: Sized + Send {
    /// The first `at` items and the rest.
    fn split_at(self, at: usize) -> (Self, Self);
}

/// Calls `leaf(t, pairs of range t, particles of range t, storage of task t)` for the ranges
/// `t0..t1` of `plan` in parallel; `pairs` and `parts` cover exactly those ranges, `own` has
/// one item per range.
pub fn for_ranges<P: Split, Q: Split, O: Send, F: Fn(usize, P, Q, &mut O) + Sync>(
    plan: &Plan,
    t0: usize,
    t1: usize,
    pairs: P,
    parts: Q,
    own: &mut [O],
    leaf: &F,
) {
    if t1 - t0 <= 1 {
        leaf(t0, pairs, parts, &mut own[0]);
        return;
    }
    let tm = (t0 + t1) / 2;
    let (pl, pr) = pairs.split_at(plan.pairs[tm] - plan.pairs[t0]);
    let (ql, qr) = parts.split_at(plan.parts[tm] - plan.parts[t0]);
    let (ol, or) = own.split_at_mut(tm - t0);
    rayon::join(
        || for_ranges(plan, t0, tm, pl, ql, ol, leaf),
        || for_ranges(plan, tm, t1, pr, qr, or, leaf),
    );
}

/// Calls `leaf(first particle, its particles)` for each of `bands` (sorted, disjoint) in
/// parallel; `parts` covers the particles from `start` on.
pub fn for_bands<Q: Split, F: Fn(usize, Q) + Sync>(
    bands: &[(usize, usize)],
    start: usize,
    parts: Q,
    leaf: &F,
) {
    match bands.len() {
        0 => {}
        1 => {
            let (lo, hi) = bands[0];
            let (_, rest) = parts.split_at(lo - start);
            let (band, _) = rest.split_at(hi - lo);
            leaf(lo, band);
        }
        m => {
            let mid = m / 2;
            let at = bands[mid].0;
            let (l, r) = parts.split_at(at - start);
            rayon::join(
                || for_bands(&bands[..mid], start, l, leaf),
                || for_bands(&bands[mid..], at, r, leaf),
            );
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ranges_cover_every_particle_once() {
        // 10 particles, each owning pairs with its next two; 3 tasks.
        let mut own = Vec::new();
        for a in 0..10usize {
            for b in [a + 1, a + 2] {
                if b < 10 {
                    own.push(a);
                }
            }
        }
        let mut plan = Plan::default();
        plan.build(|k| own[k], own.len(), 10, 3, 2);
        let mut seen = [0; 10];
        let interiors = (0..plan.tasks()).map(|t| (plan.interior[t], plan.parts[t + 1]));
        for (lo, hi) in interiors.chain(plan.bands.iter().copied()) {
            for a in lo..hi {
                seen[a] += 1;
            }
        }
        assert_eq!(seen, [1; 10]);
        // A range's pairs are exactly those it owns.
        for t in 0..plan.tasks() {
            for k in plan.pairs[t]..plan.pairs[t + 1] {
                assert!((plan.parts[t]..plan.parts[t + 1]).contains(&own[k]));
            }
            // Interior particles have no pair owned before their range.
            assert!(t == 0 || plan.interior[t] >= plan.parts[t] + 2);
        }
        assert_eq!(Plan::first_owned(|k| own[k], 0, own.len(), 3), 6);
    }
}
