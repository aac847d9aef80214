//! The split of one force evaluation into tasks, and the order in which a task runs its pairs
//! and its particles.
//!
//! The force pass ([`crate::sim`]) adds each pair's force to both of its particles in list
//! order; the list is ordered by (owner, partner), the owner being the particle of the pair
//! that comes first in the (cell-sorted) arrays ([`crate::neighbor::owner`]). So a particle
//! receives its contacts in the order of its partners' index: first from the pairs owned by
//! earlier particles, then from its own.
//! - The particles are split into contiguous ranges, one per task, of about equal cost: the
//!   cuts start at equal pair counts and then follow the measured times of the tasks
//!   ([`Balance`]), since a pair in contact, a particle and a wall contact cost different
//!   amounts and their mix varies along the arrays (the bottom of a packing has the floor and
//!   the most contacts, its top the free surface). Each task adds the pairs its range owns,
//!   walking its range in blocks of [`BLOCK`] particles: the pairs the block owns, then the
//!   block's particles (walls, gravity, drag), whose contacts are then all added, while their
//!   data are still in cache.
//! - A pair whose partner lies beyond its owner's range is a *cross* pair. The cross pairs are
//!   computed first, in a phase of their own (they are owned by the last `span` particles of a
//!   range, `span` being the largest index distance of a pair); their results are kept in list
//!   order. Each range's cross pairs are cut in two halves of equal count
//!   ([`Plan::halve`]), each a task of that phase ([`for_halves`]): with two threads the
//!   second range has none of its own, and one thread computing all of the first range's
//!   would leave the other waiting (50k spheres at rest, 2 ranges: about 3,800 cross pairs,
//!   5 % of a step). Each task then starts its particles' sums with the cross pairs that reach into its
//!   range, from earlier ranges in range order: these come first in list order too.
//!
//! So every particle's sum has the order of the serial walk, for any split (any number of
//! tasks, any cuts): results are bit-identical for any thread count and any balance.

/// Particles per block of a task's walk (its pairs, then its particles).
pub const BLOCK: usize = 128;

/// The split of one evaluation into tasks.
#[derive(Clone, Debug, Default)]
pub struct Plan {
    /// Particle bounds of the ranges: range t is `parts[t]..parts[t + 1]`.
    pub parts: Vec<usize>,
    /// Pair bounds: the pairs owned by range t are `pairs[t]..pairs[t + 1]`.
    pub pairs: Vec<usize>,
    /// Per range: its first pair whose partner may lie beyond the range (its owner is within
    /// `span` of the range's end); no pair before it is a cross pair.
    pub cross: Vec<usize>,
    /// Per range: where the second half of its cross pairs starts ([`Plan::halve`]), in
    /// `cross[t]..=pairs[t + 1]`.
    pub mids: Vec<usize>,
}

/// One range of a [`Plan`], as its task walks it.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Range {
    /// Its particles `a0..a1`.
    pub a0: usize,
    /// End of its particles.
    pub a1: usize,
    /// The pairs it owns, `k0..k1`.
    pub k0: usize,
    /// End of its pairs.
    pub k1: usize,
    /// Its first pair that may be a cross pair (`Plan::cross`).
    pub kc: usize,
}

impl Plan {
    /// Splits `n` particles into `tasks` ranges, range t starting at the owner of pair
    /// ⌊`cuts[t − 1]` · np⌋ (at most np − 1; equal pair counts when `cuts` does not have
    /// `tasks − 1` entries; equal particle counts when there are no pairs), and never before
    /// range t − 1. `owner` is the owner of each pair (non-decreasing), `span` the largest
    /// index distance within a pair. Reuses the plan's storage.
    pub fn build(
        &mut self,
        owner: impl Fn(usize) -> usize,
        np: usize,
        n: usize,
        tasks: usize,
        span: usize,
        cuts: &[f64],
    ) {
        let tasks = tasks.max(1);
        let cut = |t: usize| {
            if cuts.len() + 1 == tasks {
                ((cuts[t - 1] * np as f64) as usize).min(np.saturating_sub(1))
            } else {
                np * t / tasks
            }
        };
        let first_owned_by = |a: usize| partition_point(np, |k| owner(k) < a);
        self.parts.clear();
        self.pairs.clear();
        self.parts.push(0);
        self.pairs.push(0);
        for t in 1..tasks {
            let at = if np == 0 {
                n * t / tasks
            } else {
                owner(cut(t))
            };
            let at = at.clamp(*self.parts.last().unwrap_or(&0), n);
            self.parts.push(at);
            self.pairs.push(first_owned_by(at));
        }
        self.parts.push(n);
        self.pairs.push(np);
        self.cross.clear();
        for t in 0..tasks {
            let (a0, a1) = (self.parts[t], self.parts[t + 1]);
            let k1 = self.pairs[t + 1];
            // The last range has no partner beyond it.
            self.cross.push(if t + 1 == tasks {
                k1
            } else {
                first_owned_by(a1.saturating_sub(span).max(a0))
            });
        }
    }

    /// Sets [`Plan::mids`]: range t's cross pairs (those of `cross[t]..pairs[t + 1]` whose
    /// `partner` is at or beyond the range's end) split at the pair after which half of them
    /// (rounded down) come, so that the two halves of the cross phase have equal counts. One
    /// pass and a half over those pairs' partners (a few microseconds).
    pub fn halve(&mut self, partner: impl Fn(usize) -> usize) {
        self.mids.clear();
        for t in 0..self.tasks() {
            let Range { a1, k1, kc, .. } = self.range(t);
            let total = (kc..k1).filter(|&k| partner(k) >= a1).count();
            let (mut mid, mut seen) = (kc, 0);
            while seen < total / 2 {
                seen += usize::from(partner(mid) >= a1);
                mid += 1;
            }
            self.mids.push(mid);
        }
    }

    /// Where piece `p` of the cross phase starts in the pair list: piece 2t is range t's pairs
    /// before `mids[t]`, piece 2t + 1 the rest of them ([`for_halves`]); piece 2 × tasks is
    /// the end of the list.
    #[inline(always)]
    pub fn piece_start(&self, p: usize) -> usize {
        if p.is_multiple_of(2) {
            self.pairs[p / 2]
        } else {
            self.mids[p / 2]
        }
    }

    /// Number of ranges.
    pub fn tasks(&self) -> usize {
        self.parts.len() - 1
    }

    /// Range `t`'s bounds.
    #[inline(always)]
    pub fn range(&self, t: usize) -> Range {
        Range {
            a0: self.parts[t],
            a1: self.parts[t + 1],
            k0: self.pairs[t],
            k1: self.pairs[t + 1],
            kc: self.cross[t],
        }
    }

    /// The first pair at or after `k0` (and before `k1`) whose owner is `a` or later.
    ///
    /// Found by stepping from `k0` 64 pairs at a time (the last pair of each step tested), then
    /// bisecting the last step; past 32 steps the rest is bisected. The dense walk asks within
    /// the group of 64 pairs it is about to read (one test, then at most a bisection of the
    /// group); the sparse walk asks for the end of the next block's pairs, a few hundred on,
    /// whose probes read `pi` and `pj` four cache lines apart, in order (not measured there).
    /// A bisection of the whole rest of the range read ~18 far-apart places of the list per
    /// block, each a cache miss: 3 % of the samples of a 50k step at rest in the dense walk
    /// (`perf record -e cpu-clock`, 1 thread). The same answer in every case: the first pair
    /// where `owner < a` is false.
    pub fn first_owned(owner: impl Fn(usize) -> usize, k0: usize, k1: usize, a: usize) -> usize {
        const STEP: usize = 64;
        let len = k1 - k0;
        let pred = |q: usize| owner(k0 + q) < a;
        // `pred` holds on [0, lo).
        let mut lo = 0;
        for _ in 0..32 {
            if lo + STEP > len || !pred(lo + STEP - 1) {
                let hi = (lo + STEP).min(len);
                return k0 + lo + partition_point(hi - lo, |q| pred(lo + q));
            }
            lo += STEP;
        }
        k0 + lo + partition_point(len - lo, |q| pred(lo + q))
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

/// The cuts between the ranges, as fractions of the pair list, moved after each evaluation
/// towards equal measured times.
///
/// With range t holding pairs `[k_t, k_{t+1})` and taking `s_t` seconds, the cost is taken
/// as uniform within each range (`s_t / (k_{t+1} − k_t)` per pair); cut t is then moved
/// half way to where that piecewise-linear cumulative cost reaches `t/T` of the total. The
/// halving damps the noise of the timings (a machine shared with other work), and a range
/// that got slower for a while (another process on its core) sheds pairs to the others. The
/// split never changes a result ([`crate::schedule`]: any split gives the serial walk's bits),
/// only which thread waits for which. The cuts are positions in the pair list: particles
/// that own no pair go with the range before them, so their own cost (walls, gravity) moves
/// only with their neighbours'.
#[derive(Clone, Debug, Default)]
pub struct Balance {
    /// Cut t (between ranges t and t + 1) as a fraction of the pairs; `tasks − 1` entries.
    pub cuts: Vec<f64>,
    /// The seconds of the last evaluation's tasks (reused storage).
    secs: Vec<f64>,
}

impl Balance {
    /// The cuts for `tasks` ranges: equal pair counts when the task count changed.
    pub fn cuts(&mut self, tasks: usize) -> &[f64] {
        let tasks = tasks.max(1);
        if self.cuts.len() + 1 != tasks {
            self.cuts = (1..tasks).map(|t| t as f64 / tasks as f64).collect();
        }
        &self.cuts
    }

    /// Moves the cuts after an evaluation of `plan` whose ranges took `secs` seconds, in
    /// range order.
    pub fn update(&mut self, plan: &Plan, secs: impl IntoIterator<Item = f64>) {
        let tasks = plan.tasks();
        let np = plan.pairs[tasks];
        self.secs.clear();
        self.secs.extend(secs);
        let secs = &self.secs[..];
        if tasks < 2 || np == 0 || secs.len() != tasks || self.cuts.len() + 1 != tasks {
            return;
        }
        let total: f64 = secs.iter().sum();
        if !(total.is_finite() && total > 0.0) {
            return;
        }
        // Walk the cumulative cost once: range r spans [k_r, k_{r+1}) and costs secs[r].
        let (mut r, mut before) = (0, 0.0);
        for t in 1..tasks {
            let goal = total * t as f64 / tasks as f64;
            while r + 1 < tasks && before + secs[r] < goal {
                before += secs[r];
                r += 1;
            }
            let (k0, k1) = (plan.pairs[r] as f64, plan.pairs[r + 1] as f64);
            let within = if secs[r] > 0.0 {
                ((goal - before) / secs[r]).clamp(0.0, 1.0)
            } else {
                0.0
            };
            let target = (k0 + within * (k1 - k0)) / np as f64;
            self.cuts[t - 1] += 0.5 * (target - self.cuts[t - 1]);
        }
        // Keep the cuts increasing and inside the list.
        let mut lo = 0.0;
        for c in &mut self.cuts {
            *c = c.clamp(lo, 1.0);
            lo = *c;
        }
    }
}

/// Storage indexed by pair or by particle that a task can be given a contiguous part of.
pub trait Split: Sized + Send {
    /// The first `at` items and the rest.
    fn split_at(self, at: usize) -> (Self, Self);
}

/// No storage (for a phase that needs none of one kind).
impl Split for () {
    fn split_at(self, _: usize) -> (Self, Self) {
        ((), ())
    }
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
    let starts = |t: usize| (plan.pairs[t], plan.parts[t]);
    fork(&starts, t0, t1, pairs, parts, own, leaf);
}

/// Calls `leaf(p, pairs of piece p, storage of piece p)` for the pieces `p0..p1` of `plan`'s
/// cross phase in parallel (piece 2t: range t's pairs before `mids[t]`, piece 2t + 1: the rest
/// of range t's pairs; [`Plan::piece_start`]); `pairs` covers exactly those pieces, `own` has
/// one item per piece. Needs [`Plan::halve`] after the build.
pub fn for_halves<P: Split, O: Send, F: Fn(usize, P, &mut O) + Sync>(
    plan: &Plan,
    p0: usize,
    p1: usize,
    pairs: P,
    own: &mut [O],
    leaf: &F,
) {
    let starts = |p: usize| (plan.piece_start(p), 0);
    let leaf = |p: usize, pm: P, _: (), o: &mut O| leaf(p, pm, o);
    fork(&starts, p0, p1, pairs, (), own, &leaf);
}

/// The recursive split of [`for_ranges`] and [`for_halves`]: items `t0..t1`, item t's pairs
/// and particles starting at `starts(t)`, halved and joined until one item is left.
fn fork<P: Split, Q: Split, O: Send, F: Fn(usize, P, Q, &mut O) + Sync>(
    starts: &(impl Fn(usize) -> (usize, usize) + Sync),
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
    let ((k0, a0), (km, am)) = (starts(t0), starts(tm));
    let (pl, pr) = pairs.split_at(km - k0);
    let (ql, qr) = parts.split_at(am - a0);
    let (ol, or) = own.split_at_mut(tm - t0);
    rayon::join(
        || fork(starts, t0, tm, pl, ql, ol, leaf),
        || fork(starts, tm, t1, pr, qr, or, leaf),
    );
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ranges_split_the_pairs_by_owner_and_find_every_cross_pair() {
        // Cost: microseconds. Reference: the plan's definition, checked pair by pair.
        // 10 particles, each owning pairs with its next two (span 2); 3 tasks.
        let mut pairs = Vec::new();
        for a in 0..10usize {
            for b in [a + 1, a + 2] {
                if b < 10 {
                    pairs.push((a, b));
                }
            }
        }
        let own = |k: usize| pairs[k].0;
        // Equal pair counts (no cuts), then any cuts a balance could give, extreme ones too:
        // empty ranges, equal cuts, out of [0, 1], NaN.
        let nan = f64::NAN;
        let cuts: [&[f64]; 8] = [
            &[],
            &[0.0, 0.0],
            &[1.0, 1.0],
            &[0.0, 1.0],
            &[0.5, 0.5],
            &[nan, 0.3],
            &[-1.0, 2.0],
            &[0.05, 0.06],
        ];
        for c in cuts {
            let mut plan = Plan::default();
            plan.build(own, pairs.len(), 10, 3, 2, c);
            assert_eq!(plan.tasks(), 3);
            assert_eq!(plan.parts[0], 0);
            assert_eq!(plan.parts[3], 10);
            assert_eq!(plan.pairs[3], pairs.len());
            for t in 0..plan.tasks() {
                let (a0, a1) = (plan.parts[t], plan.parts[t + 1]);
                assert!(a0 <= a1, "{c:?}: ranges in order");
                if c.is_empty() {
                    assert!(a0 < a1, "no empty range with equal pair counts here");
                }
                assert!((plan.pairs[t]..=plan.pairs[t + 1]).contains(&plan.cross[t]));
                for k in plan.pairs[t]..plan.pairs[t + 1] {
                    // A range's pairs are exactly those it owns ...
                    assert!((a0..a1).contains(&pairs[k].0), "{c:?}: pair {k}");
                    // ... and none before `cross` reaches beyond it.
                    if pairs[k].1 >= a1 {
                        assert!(
                            k >= plan.cross[t],
                            "{c:?}: cross pair {k} before {}",
                            plan.cross[t]
                        );
                    }
                }
            }
            assert_eq!(plan.cross[2], pairs.len());
            // The halves of each range's cross pairs: in order, covering them, of equal
            // counts (the first rounded down).
            plan.halve(|k| pairs[k].1);
            assert_eq!(plan.mids.len(), 3);
            for t in 0..plan.tasks() {
                let (a1, kc, mid, k1) = (
                    plan.parts[t + 1],
                    plan.cross[t],
                    plan.mids[t],
                    plan.pairs[t + 1],
                );
                assert!(kc <= mid && mid <= k1, "{c:?}: range {t}: mid {mid}");
                let count = |r: std::ops::Range<usize>| r.filter(|&k| pairs[k].1 >= a1).count();
                let (first, second) = (count(kc..mid), count(mid..k1));
                assert_eq!(first, (first + second) / 2, "{c:?}: range {t}");
                assert_eq!(plan.piece_start(2 * t), plan.pairs[t]);
                assert_eq!(plan.piece_start(2 * t + 1), mid);
            }
            assert_eq!(plan.piece_start(6), pairs.len());
        }
        assert_eq!(Plan::first_owned(own, 0, pairs.len(), 3), 6);
    }

    #[test]
    fn first_owned_is_the_first_pair_at_or_past_the_owner() {
        // Cost: about 0.25 s. Reference: the standard library's partition point of the
        // sorted owners, clamped to the range asked. Owners in order with 0 to 5 pairs each
        // (gaps included: particles that own none), ~3000 pairs, so that the 64-pair steps end
        // before, at and past the answer and ranges longer than 32 steps take the bisection.
        let mut owners = Vec::new();
        for a in 0..1200usize {
            owners.extend(std::iter::repeat_n(a, (a * 7 + a / 3) % 6));
        }
        let own = |k: usize| owners[k];
        let n = owners.len();
        assert!(n > 32 * 64);
        for k0 in (0..n).step_by(7) {
            for k1 in (k0..=n.min(k0 + 200)).step_by(3).chain([n]) {
                for a in (0..=1201).step_by(3) {
                    let want = owners.partition_point(|&o| o < a).clamp(k0, k1);
                    assert_eq!(Plan::first_owned(own, k0, k1, a), want, "{k0}..{k1}, {a}");
                }
            }
        }
    }

    #[test]
    fn the_balance_moves_the_cuts_to_equal_cost() {
        // Cost: microseconds. Reference: 100 particles owning one pair each, the first 50
        // pairs costing 3 and the rest 1 (a dense bottom, a loose top). The cumulative cost
        // is 3k up to k = 50 (150 of the total 200): two equal ranges cut where 3k = 100,
        // k = 100/3; three where 3k = 200/3 and 400/3, k = 200/9 and 400/9.
        let n = 100;
        let own = |k: usize| k;
        let cost = |k: usize| if k < 50 { 3.0 } else { 1.0 };
        for (tasks, want) in [
            (2usize, vec![100.0 / 3.0]),
            (3, vec![200.0 / 9.0, 400.0 / 9.0]),
        ] {
            let mut plan = Plan::default();
            let mut bal = Balance::default();
            plan.build(own, n, n, tasks, 1, bal.cuts(tasks));
            assert_eq!(plan.parts[1], n / tasks, "equal pair counts first");
            for _ in 0..30 {
                let secs: Vec<f64> = (0..tasks)
                    .map(|t| (plan.pairs[t]..plan.pairs[t + 1]).map(cost).sum())
                    .collect();
                bal.update(&plan, secs);
                plan.build(own, n, n, tasks, 1, bal.cuts(tasks));
            }
            for (t, w) in want.iter().enumerate() {
                // Within one pair of the equal-cost cut (the cuts fall on whole particles).
                let at = plan.parts[t + 1] as f64;
                assert!(
                    (at - w).abs() <= 1.0,
                    "{tasks} tasks: cut {t} at {at}, want {w}"
                );
            }
        }
        // A changed task count starts again from equal pair counts.
        let mut bal = Balance {
            cuts: vec![0.1],
            ..Default::default()
        };
        assert_eq!(bal.cuts(4), &[0.25, 0.5, 0.75]);
    }
}
