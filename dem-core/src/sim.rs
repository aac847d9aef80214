//! The simulation: state, one time step, and the dispatch that compiles the step for the physics
//! the scene selected.
//!
//! One step (LAMMPS `run` with `fix nve/sphere`, then the force fixes in order):
//! 1. initial integrate: v += ½Δt F/m, x += Δt v, ω += ½Δt T/I, and the neighbour check
//!    (`initial_integrate`)
//! 2. t += Δt; walls removed at this time give up their contacts' elastic energy
//! 3. rebuild when a particle moved more than skin/2, re-sort when due ([`crate::neighbor`])
//! 4. pair kernel (each pair once): geometry → normal law (+ damping slot) → history → Coulomb →
//!    cohesion → rolling; the force (+ on i, − on j), n × F_t and the rolling torque added to
//!    both particles' sums, in list order (so in partner-index order for each particle)
//! 5. particle kernel: the pair sums, walls (in wall order; in the dense form batched wall by
//!    wall over a block), then gravity, then drag — only the effects the scene selected are
//!    compiled in. Steps 4 and 5 run interleaved in cache-sized
//!    blocks over one particle range per task, the cross-range pairs first
//!    ([`crate::schedule`])
//! 6. final integrate: v += ½Δt F/m, ω += ½Δt T/I
//! 7. every `check_every` steps: non-finite check
//!
//! Within one [`Simulation::run`], step 6 of a particle goes straight on with step 1 of the
//! next step for it (the same operations on the same values, so the same bits: a run of n
//! steps equals n runs of one), except at the run's last step and at a check's, so that the
//! state between runs and at a check is that of the step's end. That saves a pass over the
//! particles' arrays, which by then have left the cache.
//!
//! The step is `run_impl::<C, R, Dm, N, GRAVITY, DRAG>`: cohesion, rolling, damping models and
//! the normal law (Hertz or Hooke) as types ([`crate::contact::Slots`]), gravity and drag as
//! const flags. [`Simulation::run`] picks the instance once per call through nested generic
//! functions, each matching one slot of the configuration and calling the next with the chosen
//! type (`dispatch` → `with_rolling` → `with_normal` → `with_damping` → `with_effects`), so a
//! model the scene did not select is not in the loop and no function lists the combinations.
//! `run` reaches the dispatch through the non-generic `run_2d`/`run_3d` ([`ByDim`]), so that the
//! instances are compiled in this crate only.

use crate::contact::batch::{self, Batch, WallBatch, LANES};
use crate::contact::hertz::Hertz;
use crate::contact::hooke::Hooke;
use crate::contact::normal::{NormalLaw, NormalModel};
use crate::contact::restitution_damping::{Damping, DampingModel, LammpsGamma, Restitution};
use crate::contact::rolling::{NoRolling, Rolling, RollingModel};
use crate::contact::rolling_cdt::Cdt;
use crate::contact::rolling_epsd2::Epsd2;
use crate::contact::{interact, ContactParams, Geometry, Interaction, Slots};
use crate::effects::gravity::Gravity;
use crate::effects::sjkr_cohesion::{pair_area, wall_area, Cohesion, NoCohesion, Sjkr};
use crate::effects::stokes_drag::StokesDrag;
use crate::energy::{EnergyBudget, Work};
use crate::neighbor::{moved_beyond, owner, partner, NeighborList, WallNear, SORT_CHECK_EVERY};
use crate::particles::{Particles, INERTIA_FACTOR};
use crate::scatter::{self, CohSum, PartSum, Sum};
use crate::schedule::{self, Balance, Plan, Range, Split, BLOCK};
use crate::touching::{self, Xr};
use crate::vector::{assert_dim, Vect};
use crate::walls::{Wall, WallAt, WallShape};
use crate::{contact, DemError};
use nalgebra::Vector3;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

/// Minimum number of items a rayon task handles (keeps the task overhead small).
pub(crate) const MIN_LEN: usize = 512;

/// Particles whose records the dense walk prefetches at most per group of pairs: it needs
/// about a block's worth per block, which has some 9 groups on the 50k packing at rest (4.38
/// listed pairs per particle, `reports/bench.md`), so the fetches catch up early in the block.
const PREFETCH: usize = 32;

/// How far past a group's last pair's partner the dense walk prefetches, in particles: about
/// the next two blocks' first reads. Measured with the distance counted from the block's last
/// pair (5ff72da; a group's last pair lies at most a block before it), on this project's
/// 2-core Zen 5 bench host, `harness bench --workload a-rest-50k --steps 400 --threads T
/// --budget off --rounds 1` alternated, p-steps/s: 1 thread, best of 6: none 1.03e7, 128
/// 1.24e7, 256 1.24e7, 512 1.29e7 (32 per group; 64 per group at 256: 1.20e7); 2 threads,
/// best of 4: none 2.04e7, 256 2.34e7, 512 2.24e7. The differences between the distances are
/// within the host's noise; not measured again with the group's anchor.
const PREFETCH_AHEAD: usize = 256;

/// How far ahead of the group it walks the dense walk prefetches the pair list (`pi`, `pj`,
/// the histories and their flags), in pairs. Measured as [`PREFETCH_AHEAD`] (the same
/// command and host, the group's anchor), mean (best) of 6 alternated runs, p-steps/s, 1
/// thread: none 1.17e7 (1.31e7), 128 1.23e7 (1.39e7), 256 1.21e7 (1.42e7), 512 1.26e7
/// (1.43e7); 2 threads, 5 runs: none 2.06e7 (2.34e7), 512 2.21e7 (2.39e7), 1024 2.19e7
/// (2.45e7).
const PREFETCH_PAIRS: usize = 512;

/// Numerical and physical settings of a run.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SimConfig<const D: usize> {
    /// Time step (s).
    pub dt: f64,
    /// Neighbour skin (m).
    pub skin: f64,
    /// Contact law parameters.
    pub contact: ContactParams,
    /// SJKR cohesion, if selected.
    pub cohesion: Option<Sjkr>,
    /// Rolling resistance (EPSD2 or CDT), if selected.
    #[serde(default)]
    pub rolling: Option<RollingModel>,
    /// Damping form: LAMMPS γ_n, γ_t from `contact` (default) or a restitution coefficient.
    #[serde(default)]
    pub damping: DampingModel,
    /// Normal law: Hertz (default, k_n in Pa) or Hooke (k_n in N/m) ([`crate::contact::normal`]).
    #[serde(default)]
    pub normal: NormalModel,
    /// Gravity, if selected.
    pub gravity: Option<Gravity<D>>,
    /// Stokes drag, if selected.
    pub drag: Option<StokesDrag<D>>,
    /// Steps between non-finite checks.
    pub check_every: u64,
    /// The hard time-step limit, quoted when a non-finite state is found (s).
    pub dt_limit: Option<f64>,
    /// Whether the step books the energy budget's works ([`crate::energy`]; default true).
    /// Off, the forces and the trajectory are bit-identical, but the pair kernel stores only
    /// the force and n × F_t, the particle kernel computes no powers, and
    /// [`Simulation::energy`] reports the works and the residual as not tracked: the budget is
    /// a check on the integration that throughput runs (and LAMMPS) do without.
    #[serde(default = "budget_default")]
    pub energy_budget: bool,
}

fn budget_default() -> bool {
    true
}

impl<const D: usize> Default for SimConfig<D> {
    fn default() -> Self {
        Self {
            dt: 1.0e-5,
            skin: 4.0e-4,
            contact: ContactParams::default(),
            cohesion: None,
            rolling: None,
            damping: DampingModel::LammpsGamma,
            normal: NormalModel::Hertz,
            gravity: None,
            drag: None,
            check_every: 100,
            dt_limit: None,
            energy_budget: true,
        }
    }
}

/// A pair's result, added to both of its particles: the force on i, n × F_t, the budget's
/// parts of the force (zero when it is not tracked) and the rolling torque M (zero without a
/// rolling model).
#[derive(Clone, Copy, Debug)]
struct PairRes<const D: usize> {
    force: Vect<D>,
    cross: Vector3<f64>,
    parts: PairParts<D>,
    roll: Vector3<f64>,
}

/// The parts of a force the energy budget books (kept only when it is tracked): per pair; per
/// particle they are summed in a [`PartSum`] and, with a cohesion model, a [`CohSum`].
#[derive(Clone, Copy, Debug)]
struct PairParts<const D: usize> {
    damping: Vect<D>,
    tangential: Vect<D>,
    cohesion: Vect<D>,
}

impl<const D: usize> PairParts<D> {
    const ZERO: Self = Self {
        damping: Vect::<D>::from_array_storage(nalgebra::ArrayStorage([[0.0; D]; 1])),
        tangential: Vect::<D>::from_array_storage(nalgebra::ArrayStorage([[0.0; D]; 1])),
        cohesion: Vect::<D>::from_array_storage(nalgebra::ArrayStorage([[0.0; D]; 1])),
    };
}

/// A cross pair's result (a pair whose partner lies beyond its owner's range,
/// [`crate::schedule`]): computed before the walks, added by both ranges.
#[derive(Clone, Copy, Debug)]
struct Spill<const D: usize> {
    /// The pair's index in the list.
    k: u32,
    res: PairRes<D>,
}

/// A range's spills: the results of the two halves of its cross pairs, in list order.
type Mine<'a, const D: usize> = (&'a [Spill<D>], &'a [Spill<D>]);

/// Scratch per particle and per task for one force evaluation. The budget's and the rolling
/// parts are empty unless tracked or selected.
#[derive(Clone, Debug, Default)]
struct Scratch<const D: usize> {
    /// Per particle: the budget's parts of its contact force, summed like the force.
    part_parts: Vec<PartSum>,
    /// Per particle, with a cohesion model: the budget's cohesion part of its contact force.
    part_coh: Vec<CohSum>,
    /// Powers per particle (damping, tangential, cohesion, drag, wall input).
    part_power: Vec<[f64; 5]>,
    /// Per particle: the rolling torque of its pairs, summed like the force.
    part_troll: Vec<Vector3<f64>>,
    /// Power taken by the rolling torques, per particle.
    part_roll: Vec<f64>,
    /// The split of the evaluation into tasks (reused storage).
    plan: Plan,
    /// Per piece of the cross phase (two per range, `schedule::for_halves`): the results of
    /// its cross pairs in contact, in list order.
    spills: Vec<Vec<Spill<D>>>,
    /// Per task: the seconds its walk took and whether a particle moved beyond the
    /// neighbour check's limit in its kicks.
    task_out: Vec<TaskOut>,
    /// Where the ranges are cut, moved towards equal task times.
    balance: Balance,
    /// Which form the force pass takes.
    form: ForceForm,
    /// The walls at this evaluation's time (reused storage).
    walls_at: Vec<WallAt<D>>,
    /// The walls' Verlet list (the dense form's).
    near: WallNear<D>,
    /// The dense walk's copy of each particle's position and radius, one record each.
    xr: Vec<Xr<D>>,
    /// The next pass's `xr`, written by the kicks of a dense pass that takes the next step's
    /// first half ([`KickIn::drift`]), so that the next pass need not fill `xr` in a pass of
    /// its own; swapped in when `xr_next_ready`.
    xr_next: Vec<Xr<D>>,
    /// Whether `xr_next` holds the particles' positions and radii as they are now: set by such
    /// a pass, cleared by a re-sort (`run_impl`) and by any other pass.
    xr_next_ready: bool,
    /// The dense walk's contact sums of each particle (`scatter.rs`); empty in the sparse form.
    sums: Vec<Sum>,
    /// Whether `sums`, `part_parts` and `part_coh` hold +0 only: true after a dense pass, whose
    /// walk writes each particle's sums back to +0 once its kick has read them, so that the
    /// next dense pass need not clear them (a separate pass over 64 to 160 bytes a particle,
    /// evicted from the cache by the time the walk reads them again).
    sums_zero: bool,
}

/// The form of the force pass ([`Simulation::set_force_form`]). Both give the same bits; only
/// their speed differs.
///
/// The dense form is the default at any fraction of listed pairs in contact. Measured on the
/// 2-core AMD EPYC VM this project benches on (the same bits each time; rates in particle-steps per
/// second, 1 thread unless stated; throwaway probes, shared machine):
/// - the paper column collapsing (the `e-column-paper` start), after 2000 steps, 12 % of
///   listed pairs in contact, over the next 1000–1500: dense 6.9–7.1e6, sparse
///   4.8–5.7e6; on 2 threads 1.03e7 against 7.1e6;
/// - the same after 8000 steps, 24 % in contact (2 threads): dense 8.3–10.2e6, sparse 5.6–7.5e6;
/// - the 15k packing falling before it settles, none in contact: dense 2.3–2.5e7, sparse
///   1.9–2.1e7;
/// - the 2D Figure 3 block at paper resolution (`bench-fig3-paper`, from its lattice), 0.3 % in
///   contact after 500 steps: 642 instructions per particle-step dense against 787 sparse
///   (cachegrind; not timed, the timings spread too widely), and after 5000 steps, 38 % in
///   contact: 1.08e7 against 8.0e6 over the next 1000 steps.
///
/// The sparse form was once taken below 45 % in contact (above it the dense form was measured
/// the faster when it was first written); the dense form has since had its walls batched and
/// its gather tightened, and is now the faster at each fraction timed (0, 12, 24 and 38 %) and
/// runs fewer instructions at 0.3 %. The same bits by construction, checked by
/// `tests/determinism.rs` (a whole force pass) and the kernel tests of [`contact::batch`].
///
/// The dense form's walk takes the listed pairs 64 at a time: their contact tests into a bit
/// mask, then only the touching pairs' inputs into the batch, and a flag per pair
/// ([`NeighborList::touch`]) for the histories that may be non-zero, so that a pair out of
/// contact no longer reads its history or fills a lane. Against the one-pass walk it replaced
/// (every listed pair's inputs written to the next lane, kept only if touching; same bits):
/// the 15k packing at rest, 57 % in contact, 6.85–6.95e6 → 7.74–8.36e6 on 1 thread and
/// 0.92–1.24e7 → 1.38–1.45e7 on 2, although it runs 10 % more instructions (1,184 → 1,298
/// per particle-step, cachegrind); the same packing collapsing (its tube removed), 100 or
/// 400 steps timed after 40, 80, 150, 300, 800 and 1500, 46, 43, 37, 16, 23 and 24 % in
/// contact: 15–40 % faster (1 thread; two runs of each, interleaved; quiet machine).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum ForceForm {
    /// The dense form whenever the scene has no rolling model (a rolling model always runs
    /// sparse): the touching pairs found by a pass of contact tests into a bit mask, then put
    /// into batches for the batched pair kernel ([`contact::batch`]), each block's wall
    /// contacts batched wall by wall.
    #[default]
    Dense,
    /// Always the sparse form: a branch on each pair's test, and the scalar kernel.
    Sparse,
}

/// A DEM simulation in D dimensions.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct Simulation<const D: usize> {
    /// Settings.
    pub config: SimConfig<D>,
    /// Particle state.
    pub particles: Particles<D>,
    /// Walls.
    pub walls: Vec<Wall<D>>,
    /// Tangential history of each particle against each wall: row `k` holds wall `w` at
    /// `k * stride + w`, stride = max(1, walls).
    pub wall_hist: Vec<Vect<D>>,
    /// Rolling history (EPSD2 spring torque, N·m) of each particle against each wall, laid out
    /// like `wall_hist`; empty unless the rolling model keeps a history.
    #[serde(default)]
    pub wall_rhist: Vec<Vector3<f64>>,
    /// Verlet list with pair histories.
    pub neighbors: NeighborList<D>,
    /// Simulated time (s).
    pub time: f64,
    /// Steps taken.
    pub step: u64,
    /// Integrated works.
    pub work: Work,
    /// Mechanical energy and tangential spring energy at t = 0 (set by the first evaluation).
    pub initial_energy: Option<(f64, f64)>,
    /// Whether the forces of the current state have been evaluated.
    pub forces_ready: bool,
    /// Largest δ/R seen at the checkpoints so far.
    pub max_overlap_ratio: f64,
    #[serde(skip)]
    scratch: Scratch<D>,
}

/// A step-level operation instantiated for one selection of slots and effect flags.
trait Instance<const D: usize> {
    type Out;
    fn call<C: Cohesion, R: Rolling, Dm: Damping, N: NormalLaw, const G: bool, const DR: bool>(
        self,
        sim: &mut Simulation<D>,
        slots: Slots<C, R, Dm, N>,
    ) -> Self::Out;
}

/// `run(n)`.
struct RunSteps(u64);

impl<const D: usize> Instance<D> for RunSteps {
    type Out = Result<(), DemError>;
    fn call<C: Cohesion, R: Rolling, Dm: Damping, N: NormalLaw, const G: bool, const DR: bool>(
        self,
        sim: &mut Simulation<D>,
        slots: Slots<C, R, Dm, N>,
    ) -> Self::Out {
        sim.run_impl::<C, R, Dm, N, G, DR>(slots, self.0)
    }
}

/// `setup()`.
struct Setup;

impl<const D: usize> Instance<D> for Setup {
    type Out = ();
    fn call<C: Cohesion, R: Rolling, Dm: Damping, N: NormalLaw, const G: bool, const DR: bool>(
        self,
        sim: &mut Simulation<D>,
        slots: Slots<C, R, Dm, N>,
    ) {
        sim.setup_impl::<C, R, Dm, N, G, DR>(slots)
    }
}

/// A simulation as the concrete type it is: [`Simulation::run`] and [`Simulation::setup`] go
/// through the non-generic [`run_2d`] … [`setup_3d`] below, so that the step's instances (every
/// combination of slots and flags, for both dimensions) are compiled once, in this crate.
/// Called directly from `run`'s generic body, the dispatch was instantiated again in every crate
/// that calls `run` (a generic function is compiled where it is used, at opt-level 3), which
/// made each test binary of the workspace cost about two minutes of compile time on 2 cores.
/// The four are `#[inline(never)]`: small as they are, the compiler could otherwise copy them
/// into the calling crate, and the dispatch with them.
enum ByDim<'a> {
    Two(&'a mut Simulation<2>),
    Three(&'a mut Simulation<3>),
}

/// `sim` as a [`ByDim`]; D is 2 or 3 ([`assert_dim`], checked at compile time here too, for a
/// state that was deserialised rather than made by [`Simulation::new`]).
fn by_dim<const D: usize>(sim: &mut Simulation<D>) -> ByDim<'_> {
    const { assert_dim::<D>() };
    let any: &mut dyn std::any::Any = sim;
    if any.is::<Simulation<2>>() {
        ByDim::Two(any.downcast_mut().expect("just tested"))
    } else {
        ByDim::Three(any.downcast_mut().expect("D is 2 or 3 (assert_dim)"))
    }
}

/// `run` in 2D (see [`ByDim`]).
#[inline(never)]
fn run_2d(sim: &mut Simulation<2>, n: u64) -> Result<(), DemError> {
    sim.dispatch(RunSteps(n))
}

/// `run` in 3D (see [`ByDim`]).
#[inline(never)]
fn run_3d(sim: &mut Simulation<3>, n: u64) -> Result<(), DemError> {
    sim.dispatch(RunSteps(n))
}

/// `setup` in 2D (see [`ByDim`]).
#[inline(never)]
fn setup_2d(sim: &mut Simulation<2>) {
    sim.dispatch(Setup)
}

/// `setup` in 3D (see [`ByDim`]).
#[inline(never)]
fn setup_3d(sim: &mut Simulation<3>) {
    sim.dispatch(Setup)
}

impl<const D: usize> Simulation<D> {
    /// A simulation of `particles` between `walls`. Validates the parameters.
    pub fn new(
        config: SimConfig<D>,
        particles: Particles<D>,
        walls: Vec<Wall<D>>,
    ) -> Result<Self, DemError> {
        const { assert_dim::<D>() };
        validate(&config, &particles, &walls)?;
        let stride = walls.len().max(1);
        let n = particles.len();
        let wall_rhist = if config.rolling.is_some_and(|r| r.has_history()) {
            vec![Vector3::zeros(); n * stride]
        } else {
            Vec::new()
        };
        Ok(Self {
            neighbors: NeighborList::new(config.skin),
            config,
            particles,
            wall_hist: vec![Vect::<D>::zeros(); n * stride],
            wall_rhist,
            walls,
            time: 0.0,
            step: 0,
            work: Work::default(),
            initial_energy: None,
            forces_ready: false,
            max_overlap_ratio: 0.0,
            scratch: Scratch::default(),
        })
    }

    /// Stride of [`Simulation::wall_hist`].
    pub fn wall_stride(&self) -> usize {
        self.walls.len().max(1)
    }

    /// Advances `n` steps. Stops with an error when a checkpoint finds non-finite state.
    pub fn run(&mut self, n: u64) -> Result<(), DemError> {
        match by_dim(self) {
            ByDim::Two(s) => run_2d(s, n),
            ByDim::Three(s) => run_3d(s, n),
        }
    }

    /// Sets the form of the force pass ([`ForceForm::Dense`] by default). For tests and
    /// benchmarks: the forms give the same bits. Not saved with the state.
    pub fn set_force_form(&mut self, form: ForceForm) {
        self.scratch.form = form;
    }

    /// Evaluates the forces of the current state without advancing (LAMMPS `setup`: the
    /// tangential histories are not updated). Called by the first [`Simulation::run`].
    pub fn setup(&mut self) {
        if !self.forces_ready {
            match by_dim(self) {
                ByDim::Two(s) => setup_2d(s),
                ByDim::Three(s) => setup_3d(s),
            }
        }
    }

    /// Chooses the cohesion slot, then the rolling slot, the normal law, the damping ...
    fn dispatch<I: Instance<D>>(&mut self, op: I) -> I::Out {
        match self.config.cohesion {
            None => self.with_rolling(op, NoCohesion),
            Some(c) => self.with_rolling(op, c),
        }
    }

    /// ... then the rolling slot ...
    fn with_rolling<I: Instance<D>, C: Cohesion>(&mut self, op: I, c: C) -> I::Out {
        match self.config.rolling {
            None => self.with_normal(op, c, NoRolling),
            Some(RollingModel::Epsd2 { mu_r }) => self.with_normal(op, c, Epsd2 { mu_r }),
            Some(RollingModel::Cdt { mu_r }) => self.with_normal(op, c, Cdt { mu_r }),
        }
    }

    /// ... then the normal law (before the damping, whose restitution form depends on it) ...
    fn with_normal<I: Instance<D>, C: Cohesion, R: Rolling>(
        &mut self,
        op: I,
        cohesion: C,
        rolling: R,
    ) -> I::Out {
        let s = Slots {
            cohesion,
            rolling,
            damping: (),
            normal: (),
        };
        match self.config.normal {
            NormalModel::Hertz => self.with_damping(op, s.with_normal(Hertz)),
            NormalModel::Hooke => self.with_damping(op, s.with_normal(Hooke)),
        }
    }

    /// ... then the damping slot ...
    fn with_damping<I: Instance<D>, C: Cohesion, R: Rolling, N: NormalLaw>(
        &mut self,
        op: I,
        s: Slots<C, R, (), N>,
    ) -> I::Out {
        match self.config.damping {
            DampingModel::LammpsGamma => self.with_effects(op, s.damped(LammpsGamma)),
            DampingModel::Restitution { e } => {
                self.with_effects(op, s.damped(Restitution::for_law::<N>(e)))
            }
        }
    }

    /// ... then the gravity and drag flags, and calls the instance.
    fn with_effects<I: Instance<D>, C: Cohesion, R: Rolling, Dm: Damping, N: NormalLaw>(
        &mut self,
        op: I,
        s: Slots<C, R, Dm, N>,
    ) -> I::Out {
        match (self.config.gravity.is_some(), self.config.drag.is_some()) {
            (false, false) => op.call::<C, R, Dm, N, false, false>(self, s),
            (true, false) => op.call::<C, R, Dm, N, true, false>(self, s),
            (false, true) => op.call::<C, R, Dm, N, false, true>(self, s),
            (true, true) => op.call::<C, R, Dm, N, true, true>(self, s),
        }
    }

    fn setup_impl<
        C: Cohesion,
        R: Rolling,
        Dm: Damping,
        N: NormalLaw,
        const G: bool,
        const DR: bool,
    >(
        &mut self,
        slots: Slots<C, R, Dm, N>,
    ) {
        // As at a run's start (`run_impl`): the state may have changed since a drifting pass.
        self.scratch.xr_next_ready = false;
        self.rebuild(false);
        self.compute_forces::<C, R, Dm, N, G, DR>(slots, false, false);
        self.forces_ready = true;
        if self.initial_energy.is_none() {
            let e = self.energy();
            self.initial_energy = Some((e.mechanical, e.elastic_tangential));
        }
    }

    fn run_impl<
        C: Cohesion,
        R: Rolling,
        Dm: Damping,
        N: NormalLaw,
        const G: bool,
        const DR: bool,
    >(
        &mut self,
        slots: Slots<C, R, Dm, N>,
        n: u64,
    ) -> Result<(), DemError> {
        // Records a drifting pass wrote are for the step after it within its run: a run that
        // ended with an error after one (`check_binnable`) leaves them, and the state may
        // have been changed since.
        self.scratch.xr_next_ready = false;
        if !self.forces_ready {
            self.setup_impl::<C, R, Dm, N, G, DR>(slots);
        }
        let dt = self.config.dt;
        // When the last force pass took this step's first half too ([`KickIn::drift`]): its
        // answer to `initial_integrate`'s question, whether the list needs a build.
        let mut drifted: Option<bool> = None;
        for s in 0..n {
            let moved = match drifted.take() {
                Some(moved) => moved,
                None => self.initial_integrate(),
            };
            let t_old = self.time;
            self.step += 1;
            self.time += dt;
            self.account_removed_walls(t_old);
            let search = std::time::Instant::now();
            // The re-sort's schedule: fixed steps, positions only (no skin).
            let sort = self.step.is_multiple_of(SORT_CHECK_EVERY)
                && self
                    .neighbors
                    .sort_due(&self.particles.x, self.particles.max_radius());
            if moved || sort {
                // The cell grid needs a finite bounding box: a state that blew up since the
                // last check is reported here rather than binned.
                self.check_binnable()?;
                self.rebuild(sort);
            }
            self.neighbors.search_seconds += search.elapsed().as_secs_f64();
            // The force pass ends with velocity Verlet's second half kick, particle by
            // particle, and goes on with the next step's first half unless this is the run's
            // last step or a check's (which reads the state at the step's end): a pass of its
            // own over the particles' arrays took 8–10 % of a step (a-rest-50k, the paper
            // column), their data out of cache by then.
            let check =
                self.config.check_every > 0 && self.step.is_multiple_of(self.config.check_every);
            let drift = s + 1 < n && !check;
            drifted = self.compute_forces::<C, R, Dm, N, G, DR>(slots, true, drift);
            if check {
                self.check()?;
            }
        }
        self.check()
    }

    /// Rebuilds the neighbour list, re-sorting the particles first with `sort` (or when they
    /// were never sorted).
    fn rebuild(&mut self, sort: bool) {
        // A re-sort moves the particles in the arrays: records the last pass wrote for the
        // next one (`Scratch::xr_next`) would be in the old order.
        if sort || self.neighbors.x_sort.len() != self.particles.len() {
            self.scratch.xr_next_ready = false;
        }
        let stride = self.wall_stride();
        let rolling = self
            .config
            .rolling
            .is_some_and(|r| r.has_history())
            .then_some(&mut self.wall_rhist);
        self.neighbors.rebuild(
            &mut self.particles,
            &mut self.wall_hist,
            stride,
            rolling,
            sort,
        );
    }

    /// Velocity Verlet first half (LAMMPS `FixNVESphere::initial_integrate`).
    ///
    /// Returns whether a particle moved more than half the skin since the last list build (the
    /// neighbour check, [`NeighborList::needs_rebuild`], done in the same pass over x), or the
    /// list needs a build for another reason.
    fn initial_integrate(&mut self) -> bool {
        let dt = self.config.dt;
        let dtf = 0.5 * dt;
        let nl = &self.neighbors;
        let p = &mut self.particles;
        let limit = nl.moved_limit(p.len());
        let xb: &[Vect<D>] = if limit.is_some() { &nl.x_build } else { &[] };
        // Chunks of plain loops over equal-length slices (no per-element iterator adaptors or
        // bounds checks); each particle's update is its own, so any split gives the same bits.
        let moved =
            p.x.par_chunks_mut(MIN_LEN)
                .zip(p.v.par_chunks_mut(MIN_LEN))
                .zip(p.omega.par_chunks_mut(MIN_LEN))
                .zip(p.f.par_chunks(MIN_LEN))
                .zip(p.torque.par_chunks(MIN_LEN))
                .zip(p.mass.par_chunks(MIN_LEN).zip(p.radius.par_chunks(MIN_LEN)))
                .enumerate()
                .map(|(c, (((((x, v), w), f), t), (m, r)))| {
                    let n = x.len();
                    let (v, w, f, t, m, r) =
                        (&mut v[..n], &mut w[..n], &f[..n], &t[..n], &m[..n], &r[..n]);
                    for a in 0..n {
                        v[a] += f[a] * (dtf / m[a]);
                        x[a] += v[a] * dt;
                        w[a] += t[a] * (dtf / (INERTIA_FACTOR * r[a] * r[a] * m[a]));
                    }
                    match limit {
                        Some(lim) => {
                            let xb = &xb[c * MIN_LEN..c * MIN_LEN + n];
                            x.iter().zip(xb).any(|(x, xb)| moved_beyond(x, xb, lim))
                        }
                        None => false,
                    }
                })
                .reduce(|| false, |a, b| a || b);
        moved || limit.is_none()
    }

    /// Walls that stopped existing between `t_old` and now take their contacts' elastic energy
    /// with them; the budget books it as `work.wall_removal`.
    fn account_removed_walls(&mut self, t_old: f64) {
        if !self.config.energy_budget {
            return;
        }
        let t = self.time;
        for w in 0..self.walls.len() {
            if self.walls[w].active(t_old) && !self.walls[w].active(t) {
                let (en, _) = self.wall_elastic_energy(w, t_old);
                self.work.wall_removal += en;
            }
        }
    }

    /// Force and torque on every particle; `update` = a real step (history and work updated,
    /// and the velocities advanced by velocity Verlet's second half kick); with `drift` too,
    /// each particle then goes on with the next step's first half ([`KickIn::drift`]; the
    /// force and torque are then not stored), and the pass returns what `initial_integrate`
    /// would have: whether the list needs a build (`None` without `drift`).
    ///
    /// Each pair once (its force on i, n × F_t, and with a rolling model its torque), added to
    /// both of its particles in list order, so that a particle's contacts are summed in the
    /// order of its partners' array index; then per particle its walls, gravity and drag, the
    /// booked powers and, in a step, the half kick v += ½Δt F/m, ω += ½Δt τ/I (LAMMPS
    /// `FixNVESphere::final_integrate`): no law reads a particle's velocities once its
    /// contacts are all added, so the kick needs no pass of its own over the arrays. The work
    /// runs over contiguous particle ranges, one per task, in cache-sized blocks, the pairs
    /// reaching across ranges first ([`crate::schedule`]), with the bits of the serial walk.
    /// Storage the selected slots do not use (rolling torques and histories, the budget's
    /// parts) is empty and never touched.
    fn compute_forces<
        C: Cohesion,
        R: Rolling,
        Dm: Damping,
        N: NormalLaw,
        const G: bool,
        const DR: bool,
    >(
        &mut self,
        slots: Slots<C, R, Dm, N>,
        update: bool,
        drift: bool,
    ) -> Option<bool> {
        let drift = drift && update;
        let np = self.neighbors.pi.len();
        let n = self.particles.len();
        let limit = self.neighbors.moved_limit(n);
        let dt = self.config.dt;
        let cp = self.config.contact;
        let stride = self.walls.len().max(1);
        if R::HISTORY {
            // A state built without this model (e.g. a cache) gets fresh rolling histories.
            if self.neighbors.rhist.len() != np {
                self.neighbors.rhist = vec![Vector3::zeros(); np];
            }
            if self.wall_rhist.len() != n * stride {
                self.wall_rhist = vec![Vector3::zeros(); n * stride];
            }
        }
        if !(R::ACTIVE || self.scratch.form == ForceForm::Sparse) {
            self.scratch.near.refresh(
                &self.walls,
                self.time,
                &self.neighbors,
                &self.particles.radius,
                &mut self.wall_hist,
                stride,
            );
        }
        let span = self.neighbors.prepare_schedule();
        let budget = self.config.energy_budget;
        // The budget's storage: sized when tracked, emptied (and so never touched) when not.
        let n_b = if budget { n } else { 0 };
        let s = &mut self.scratch;
        s.part_parts.resize(n_b, PartSum::ZERO);
        s.part_coh
            .resize(if C::ACTIVE { n_b } else { 0 }, CohSum::ZERO);
        s.part_power.resize(n_b, [0.0; 5]);
        s.part_troll
            .resize(if R::ACTIVE { n } else { 0 }, Vector3::zeros());
        s.part_roll.resize(if R::ACTIVE { n_b } else { 0 }, 0.0);
        let tasks = if np < 2 * MIN_LEN {
            1
        } else {
            rayon::current_num_threads().clamp(1, np / MIN_LEN)
        };
        let nl = &mut self.neighbors;
        let (pi, pj) = (&nl.pi, &nl.pj);
        let owner = |k: usize| owner(pi, pj, k);
        // The batched kernel (ForceForm::Dense), or the scalar one (Sparse, and always with a
        // rolling model). The same bits either way.
        let sparse = R::ACTIVE || s.form == ForceForm::Sparse;
        // The dense form's flags' invariant between steps (a pair not flagged holds +0),
        // checked in tests: code that wrote `hist` without clearing `touch` would break it.
        // Checked here, before phase 1: phase 1 writes the histories of this step's cross
        // pairs, and a pair can be a cross pair now and not at the last pass (the balance
        // moves the range cuts), flagged 0 until the dense pass flags it 1.
        debug_assert!(
            sparse
                || nl.touch.len() != np
                || (nl.touch.iter().zip(&nl.hist)).all(|(&t, h)| t == 1 || !holds_bits(h)),
            "NeighborList::touch is stale: a pair not flagged has a non-zero history"
        );
        let cuts = s.balance.cuts(tasks);
        s.plan.build(owner, np, n, tasks, span, cuts);
        s.plan.halve(|k| partner(pi, pj, k));
        let plan = &s.plan;
        let tasks = plan.tasks();
        // Two pieces of the cross phase per range (`schedule::for_halves`).
        s.spills.resize_with(2 * tasks, Vec::new);
        s.task_out.resize(tasks, TaskOut::default());
        // Each task's walk is timed for the balance when there are several.
        let timed = tasks > 1;
        let Particles {
            x,
            v,
            omega,
            f,
            torque,
            radius,
            mass,
            ..
        } = &mut self.particles;
        let (radius, mass) = (&*radius, &*mass);
        if sparse {
            s.sums.clear();
        } else {
            if std::mem::take(&mut s.xr_next_ready) && s.xr_next.len() == n {
                std::mem::swap(&mut s.xr, &mut s.xr_next);
                debug_assert!(
                    (s.xr.iter().zip(x.iter()).zip(radius))
                        .all(|((xr, x), &r)| xr.same_bits(&Xr::new(x, r))),
                    "Scratch::xr_next is stale"
                );
            } else {
                Xr::fill(&mut s.xr, &x[..], radius);
            }
            s.sums.resize(n, Sum::ZERO);
        }
        // The dense form's kicks of a drifting pass write the next pass's records.
        let xr_next_written = drift && !sparse;
        if xr_next_written {
            s.xr_next.resize(n, Xr::default());
        }
        let xr = &s.xr[..];
        let simd = touching::Simd::detect();
        // Cleared below only if a pass of the other form (or one that did not finish) left
        // them non-zero; the dense walk leaves them +0 (`sums_zero`).
        let was_zero = std::mem::replace(&mut s.sums_zero, false);
        let sums_zero = !sparse && was_zero;
        let t = self.time;
        // Each wall's position and settings at t, once for all particles.
        s.walls_at.clear();
        s.walls_at.extend(self.walls.iter().map(|w| w.at(t)));
        let walls = &s.walls_at[..];
        let near = &s.near;
        let gravity = self.config.gravity;
        let drag = self.config.drag;
        // The law of one pair (i, j); None when out of contact (its histories reset). The
        // velocities of i and j are `vo.v[i - vo.at]` and `vo.omega[i - vo.at]` (phase 2 reads
        // them from its own range, whose velocities it advances).
        let pair_kernel = |h: &mut Vect<D>,
                           rh: &mut Vector3<f64>,
                           i: usize,
                           j: usize,
                           vo: Vel<'_, D>|
         -> Option<PairRes<D>> {
            let (ri, rj) = (radius[i], radius[j]);
            let (vi, vj) = (i - vo.at, j - vo.at);
            let omega = vo.omega;
            match Geometry::pair(
                &vo.x[vi], &vo.x[vj], &vo.v[vi], &vo.v[vj], &omega[vi], &omega[vj], ri, rj,
                mass[i], mass[j],
            ) {
                None => {
                    reset_history(h);
                    if R::HISTORY {
                        reset_history(rh);
                    }
                    None
                }
                Some(g) => {
                    let it: Interaction<D> = interact(
                        &cp,
                        &slots,
                        &g,
                        || pair_area(g.r, ri, rj),
                        || omega[vi] - omega[vj],
                        h,
                        rh,
                        dt,
                        update,
                    );
                    Some(PairRes {
                        force: it.force,
                        cross: it.n_cross_ft,
                        parts: PairParts {
                            damping: it.damping,
                            tangential: it.tangential,
                            cohesion: it.cohesion,
                        },
                        roll: it.rolling,
                    })
                }
            }
        };
        // The law of list pair kk, slot q of the task's pair storage `pm`.
        let law_at =
            |pm: &mut PairsMut<'_, D>, q: usize, kk: usize, vo: Vel<'_, D>| -> Option<PairRes<D>> {
                let mut no_rh = Vector3::zeros();
                let rh = if R::HISTORY {
                    &mut pm.rhist[q]
                } else {
                    &mut no_rh
                };
                pair_kernel(&mut pm.hist[q], rh, pi[kk] as usize, pj[kk] as usize, vo)
            };
        // Phase 1: the cross pairs of each range (partner beyond the range), in list order,
        // at the velocities before this step's second half kick (all of them: no range has
        // advanced its own yet); each range's in two pieces of equal count, piece 2t + h
        // keeping the results of half h of range t's.
        let all = Vel {
            x: &x[..],
            v: &v[..],
            omega: &omega[..],
            at: 0,
        };
        let cross_phase = |p: usize, mut pm: PairsMut<'_, D>, out: &mut Vec<Spill<D>>| {
            out.clear();
            let t = p / 2;
            let Range { a1, k1, kc, .. } = plan.range(t);
            let mid = plan.mids[t];
            let (from, to) = if p.is_multiple_of(2) {
                (kc, mid)
            } else {
                (mid, k1)
            };
            let at = plan.piece_start(p);
            for kk in from..to {
                if partner(pi, pj, kk) < a1 {
                    continue;
                }
                if let Some(res) = law_at(&mut pm, kk - at, kk, all) {
                    out.push(Spill { k: kk as u32, res });
                }
            }
        };
        let pairs = PairsMut {
            hist: &mut nl.hist,
            rhist: if R::HISTORY { &mut nl.rhist } else { &mut [] },
            touch: &mut [],
        };
        schedule::for_halves(plan, 0, 2 * tasks, pairs, &mut s.spills, &cross_phase);
        let spills = &s.spills;
        // A range's sums start at zero, then take the cross pairs of earlier ranges that reach
        // into it (in range order, each in list order: their order in the serial walk).
        // The dense form sums the force and n × F_t in `po.sums` (its kick then writes `f` and
        // `torque`), the sparse form in `po.f` and `po.torque`.
        let start = |task: usize, po: &mut PartsMut<'_, D>| {
            let Range { a0, a1, .. } = plan.range(task);
            let dense = !sparse;
            if !dense {
                po.f.fill(Vect::<D>::zeros());
                po.torque.fill(Vector3::zeros());
            }
            if sums_zero {
                debug_assert!(
                    po.sums.iter().all(|s| *s == Sum::ZERO)
                        && po.parts.iter().all(|s| *s == PartSum::ZERO)
                        && po.coh.iter().all(|s| *s == CohSum::ZERO),
                    "Scratch::sums_zero: the dense walk left a sum non-zero"
                );
            } else {
                po.sums.fill(Sum::ZERO);
                po.parts.fill(PartSum::ZERO);
                po.coh.fill(CohSum::ZERO);
            }
            po.troll.fill(Vector3::zeros());
            for from in &spills[..2 * task] {
                for sp in from {
                    let kk = sp.k as usize;
                    let b = partner(pi, pj, kk);
                    if (a0..a1).contains(&b) {
                        let i_side = b == pi[kk] as usize;
                        if dense {
                            add_res_dense::<D, C>(po, b - a0, i_side, &sp.res, budget);
                        } else {
                            add_res::<D, R, C>(po, b - a0, i_side, &sp.res, budget);
                        }
                    }
                }
            }
        };
        let walls_in = WallsIn {
            walls,
            dt,
            cp,
            radius,
            mass,
            update,
            budget,
        };
        // The walls of the particles a0 + [q0, q1) of `po`, whose pair contacts are all added,
        // wall by wall with the batched law ([`batch::eval_walls`]): each particle adds its
        // walls in wall order after its pairs, as `wall_sum` adds them. The torque sums become
        // −R (Σ n × F_t) first, and with the budget the wall power is summed in `pp[·][4]`.
        // The dense form only (no rolling model).
        let walls_block =
            |po: &mut PartsMut<'_, D>, wb: &mut WallBatch<D>, a0: usize, q0: usize, q1: usize| {
                for q in q0..q1 {
                    let scale = -radius[a0 + q];
                    for t in &mut po.sums[q].t[..3] {
                        *t *= scale;
                    }
                    if budget {
                        po.pp[q][4] = 0.0;
                    }
                }
                let flush = |wb: &mut WallBatch<D>,
                             w: usize,
                             cpw: &ContactParams,
                             po: &mut PartsMut<'_, D>| {
                    batch::eval_walls(wb, cpw, &slots, dt, update, budget);
                    let v_wall = walls[w].v_wall;
                    for l in 0..wb.len.min(LANES) {
                        let q = wb.slot[l] as usize;
                        let force = Vect::<D>::from_fn(|c, _| wb.force[c][l]);
                        let sum = &mut po.sums[q];
                        for c in 0..D {
                            sum.f[c] += force[c];
                        }
                        for c in 0..3 {
                            sum.t[c] -= wb.cross[c][l] * wb.radius[l];
                        }
                        if budget {
                            let damping = Vect::<D>::from_fn(|c, _| wb.parts.damping[c][l]);
                            let tangential = Vect::<D>::from_fn(|c, _| wb.parts.tangential[c][l]);
                            let cohesion = Vect::<D>::from_fn(|c, _| wb.parts.cohesion[c][l]);
                            scatter::add_to(&mut po.parts[q].d, true, &damping);
                            scatter::add_to(&mut po.parts[q].t, true, &tangential);
                            if C::ACTIVE {
                                scatter::add_to(&mut po.coh[q].c, true, &cohesion);
                            }
                            let f_el = force - damping - tangential - cohesion;
                            po.pp[q][4] += f_el.dot(&v_wall);
                        }
                        po.wh[q * stride + w] = Vect::<D>::from_fn(|c, _| wb.s[c][l]);
                    }
                    wb.len = 0;
                };
                for (w, wall) in walls.iter().enumerate() {
                    let cpw = wall.params(&cp);
                    let culled = w < WallNear::<D>::MAX_WALLS;
                    for q in q0..q1 {
                        let a = a0 + q;
                        let r = radius[a];
                        // Not a candidate (the walls' Verlet list): out of contact, its
                        // history +0 already.
                        if culled && !near.may_touch(a, w) {
                            // (For finite positions: a NaN one is reported by the check.)
                            debug_assert!(
                                !wall.active
                                    || po.x[q].iter().any(|c| !c.is_finite())
                                    || wall.contact(&po.x[q], r).is_none(),
                                "WallNear: particle {a} touches wall {w} but is not its candidate"
                            );
                            debug_assert!(!holds_bits(&po.wh[q * stride + w]));
                            continue;
                        }
                        // The tests of wall.contact and Geometry::wall (not `wc.r < r`: a NaN goes
                        // on to the law, as there).
                        // The position from `xr` (the same values as `x`, at the start of every
                        // dense pass, the only form that calls `walls_block`), which
                        // the block's pair tests have just read: `x[a]` had left the cache.
                        #[allow(clippy::neg_cmp_op_on_partial_ord)]
                        let wc = if wall.active {
                            wall.contact(&xr[a].x(), r).filter(|wc| !(wc.r >= r))
                        } else {
                            None
                        };
                        let h = &mut po.wh[q * stride + w];
                        let Some(wc) = wc else {
                            reset_history(h);
                            continue;
                        };
                        let l = wb.len % LANES;
                        wb.slot[l] = q as u32;
                        let vr = po.v[q] - wc.v_wall;
                        for c in 0..D {
                            wb.n[c][l] = wc.n[c];
                            wb.vr[c][l] = vr[c];
                            wb.s[c][l] = h[c];
                        }
                        for c in 0..3 {
                            wb.w[c][l] = po.omega[q][c];
                        }
                        (wb.r[l], wb.r_eff[l]) = (wc.r, wc.r_eff);
                        (wb.radius[l], wb.mass[l]) = (r, mass[a]);
                        wb.len += 1;
                        if wb.len == LANES {
                            flush(wb, w, &cpw, po);
                        }
                    }
                    if wb.len > 0 {
                        flush(wb, w, &cpw, po);
                    }
                }
            };
        // A particle whose contacts and walls are all added: gravity, drag, the second half
        // kick and its powers ([`kick`]). Both forms end each particle here.
        let kicks = KickIn {
            radius,
            mass,
            gravity: gravity.as_ref(),
            drag: drag.as_ref(),
            dt,
            update,
            budget,
            drift,
            limit,
            x_build: if drift && limit.is_some() {
                &nl.x_build
            } else {
                &[]
            },
        };
        let kick = |a: usize, out: &mut PartsMut<'_, D>, q: usize, cs: &ContactSum<D>| {
            kick::<D, R, G, DR>(&kicks, a, out, q, cs)
        };
        // The sparse form's sums of a particle as `kick` takes them: its pair sums, the torque
        // made −R (Σ n × F_t), with its walls added (the dense form adds them in `walls_block`).
        let sums = |a: usize, out: &mut PartsMut<'_, D>, q: usize| {
            let torque = out.torque[q] * -radius[a];
            let mut cs = ContactSum::of::<R, C>(out, q, out.f[q], torque, budget);
            let wh = &mut out.wh[q * stride..(q + 1) * stride];
            let whr: &mut [Vector3<f64>] = if R::HISTORY {
                &mut out.whr[q * stride..(q + 1) * stride]
            } else {
                &mut []
            };
            let va = (&out.x[q], &out.v[q], &out.omega[q]);
            wall_sum(&walls_in, &slots, a, va, &mut cs, wh, whr);
            cs
        };
        // A cross pair met in its owner's walk: its owner's side, from the spill (`c` is the
        // cursor into the range's spills, its two pieces one after the other, in list order; a
        // cross pair out of contact has none).
        let cross_owner =
            |kk: usize, mine: Mine<'_, D>, c: &mut usize, po: &mut PartsMut<'_, D>, a0: usize| {
                let (first, second) = mine;
                let next = match c.checked_sub(first.len()) {
                    None => first.get(*c),
                    Some(q) => second.get(q),
                };
                if let Some(sp) = next.filter(|sp| sp.k as usize == kk) {
                    let o = owner(kk);
                    let i_side = o == pi[kk] as usize;
                    if sparse {
                        add_res::<D, R, C>(po, o - a0, i_side, &sp.res, budget);
                    } else {
                        add_res_dense::<D, C>(po, o - a0, i_side, &sp.res, budget);
                    }
                    *c += 1;
                }
            };
        // Phase 2, the sparse form: each range walks its particles block by block: the pairs
        // the block owns (the scalar kernel), then the block's particles, whose contacts are
        // then all added.
        let walk_sparse =
            |task: usize, mut pm: PairsMut<'_, D>, mut po: PartsMut<'_, D>, out: &mut TaskOut| {
                let clock = timed.then(std::time::Instant::now);
                let Range { a0, a1, k0, k1, kc } = plan.range(task);
                let mine = (&spills[2 * task][..], &spills[2 * task + 1][..]);
                start(task, &mut po);
                let mut moved = false;
                let (mut e, mut k, mut c) = (a0, k0, 0);
                while e < a1 {
                    let e2 = (e + BLOCK).min(a1);
                    let k2 = Plan::first_owned(owner, k, k1, e2);
                    for kk in k..k2 {
                        // No cross pair before kc.
                        if kk >= kc && partner(pi, pj, kk) >= a1 {
                            cross_owner(kk, mine, &mut c, &mut po, a0);
                        } else if let Some(r) = law_at(&mut pm, kk - k0, kk, po.vel(a0)) {
                            add_res::<D, R, C>(&mut po, pi[kk] as usize - a0, true, &r, budget);
                            add_res::<D, R, C>(&mut po, pj[kk] as usize - a0, false, &r, budget);
                        }
                    }
                    k = k2;
                    for a in e..e2 {
                        let cs = sums(a, &mut po, a - a0);
                        moved |= kick(a, &mut po, a - a0, &cs);
                    }
                    e = e2;
                }
                *out = TaskOut {
                    secs: clock.map_or(0.0, |c| c.elapsed().as_secs_f64()),
                    moved,
                };
            };
        // The dense form (no rolling model): the same walk with the batched kernel; a cross pair
        // first flushes the batch, so that the sums keep the list order; the block's walls go
        // through `walls_block` (batched) instead of `wall_sum` (scalar). The block loop is
        // written out in both walks: a shared helper taking the block's body as a closure gave
        // the same bits but 8 % more instructions per particle-step (callgrind, 15k packing).
        let walk_dense =
            |task: usize, pm: PairsMut<'_, D>, mut po: PartsMut<'_, D>, out: &mut TaskOut| {
                let clock = timed.then(std::time::Instant::now);
                let Range { a0, a1, k0, k1, kc } = plan.range(task);
                let mine = (&spills[2 * task][..], &spills[2 * task + 1][..]);
                start(task, &mut po);
                let (hist, touch) = (pm.hist, pm.touch);
                let flush = |bt: &mut Batch<D>, hist: &mut [Vect<D>], po: &mut PartsMut<'_, D>| {
                    if bt.len == 0 {
                        return;
                    }
                    let m = bt.len.min(LANES);
                    // The rest of the inputs, for the lanes kept: from the range's own velocities
                    // and masses, cut to one length (so that one bounds check serves the three).
                    let na = po.v.len();
                    let (v, omega, ms) = (&po.v[..na], &po.omega[..na], &mass[a0..a0 + na]);
                    for l in 0..m {
                        let (i, j) = (bt.i[l] as usize - a0, bt.j[l] as usize - a0);
                        let vr = v[i] - v[j];
                        for c in 0..D {
                            bt.vr[c][l] = vr[c];
                        }
                        for c in 0..3 {
                            bt.wi[c][l] = omega[i][c];
                            bt.wj[c][l] = omega[j][c];
                        }
                        (bt.mi[l], bt.mj[l]) = (ms[i], ms[j]);
                    }
                    batch::eval(bt, &cp, &slots, dt, update, budget);
                    // The forces and n × F_t into the sums and, with the budget, its parts into
                    // theirs (empty without it), lane after lane (`scatter.rs`).
                    scatter::scatter(simd, bt, m, a0, po.sums, (po.parts, po.coh));
                    for l in 0..m {
                        hist[bt.slot[l] as usize] = Vect::<D>::from_fn(|c, _| bt.s[c][l]);
                    }
                    bt.len = 0;
                };
                let mut bt = Batch::<D>::default();
                let mut gd = touching::Group::<D>::default();
                let mut wb = WallBatch::<D>::default();
                let mut moved = false;
                let (mut e, mut k, mut c) = (a0, k0, 0);
                // The prefetch of the partners' records (below): the next particle to fetch
                // and the end of the range to fetch.
                let (mut pf, mut hi) = (a0, a0);
                while e < a1 {
                    let e2 = (e + BLOCK).min(a1);
                    // The wall histories of the block's particles that may touch a wall
                    // (with more walls than the mask holds, every particle may), which
                    // `walls_block` reads after the block's pairs.
                    if !walls.is_empty() {
                        for a in e..e2 {
                            if near.any(a) {
                                let q = a - a0;
                                simd.prefetch(&po.wh[q * stride]);
                                simd.prefetch(&po.wh[(q + 1) * stride - 1]);
                            }
                        }
                    }
                    // The block's pairs 64 at a time: the contact test of each, as one bit of
                    // `hits` (the cross pairs, computed in phase 1, as bits of `cross`), and,
                    // in list order, the pairs in contact into the batch's lanes and the cross
                    // pairs' results (each after a flush, so that the sums keep the list
                    // order); then the histories of the pairs that left contact reset. A pair
                    // out of contact costs the test and its `touch` flag, not a lane. The
                    // batch keeps four lanes free between pairs (`touching::pack` stores four
                    // at once), so it is flushed at 61 lanes or more: where a batch ends does
                    // not change any bit (each lane's law reads only its own inputs, and the sums
                    // take the lanes in order across batches).
                    // The block's pairs end where the owner reaches e2; that end is found
                    // group by group, within the group's own 64 pairs (the last one tested,
                    // and `first_owned` over them where the block ends inside), not by a
                    // search ahead of the walk: every probe of the list past the pairs the walk
                    // was reading missed the cache (`first_owned` stepping 64 pairs from the
                    // block's start took 3.7 % of the samples, `perf record -e cpu-clock`,
                    // a-rest-50k, 1 thread). The same groups either way.
                    let mut g0 = k;
                    loop {
                        let end = (g0 + touching::GROUP).min(k1);
                        let g1 = if end > g0 && owner(end - 1) < e2 {
                            end
                        } else {
                            Plan::first_owned(owner, g0, end, e2)
                        };
                        if g1 == g0 {
                            break;
                        }
                        let (gi, gj) = (&pi[g0..g1], &pj[g0..g1]);
                        // A particle's records (its sums, position and radius, velocities and
                        // mass) are first read in a step by the pair whose owner is the
                        // earliest of its partners, and by then they have left the cache. That
                        // pair's owner lies about a layer of cells before it (the pairs point
                        // forward, the arrays are in cell order), so as the walk goes on its
                        // first reads advance with it: the group's last pair's partner, plus
                        // two blocks. The records up to there are fetched ahead, a few at each
                        // group, so that the walk does not wait for each in turn. A hint: no
                        // bit changes.
                        hi = hi.max((partner(pi, pj, g1 - 1) + PREFETCH_AHEAD).min(a1));
                        let to = (pf + PREFETCH).min(hi);
                        for a in pf..to {
                            let q = a - a0;
                            simd.prefetch(&po.sums[q]);
                            simd.prefetch(&xr[a]);
                            simd.prefetch(&po.v[q]);
                            simd.prefetch(&po.omega[q]);
                            simd.prefetch(&mass[a]);
                        }
                        pf = pf.max(to);
                        // And the pair list's streams (pairs, histories, flags) a few groups
                        // ahead: the CPU's own prefetch did not keep up with them.
                        if g0 + PREFETCH_PAIRS + touching::GROUP <= k1 {
                            let ahead = g0 + PREFETCH_PAIRS;
                            let q = ahead - k0;
                            // Every other history: 48 bytes apart, so every line of the run.
                            for b in (0..touching::GROUP).step_by(2) {
                                simd.prefetch(&hist[q + b]);
                            }
                            for b in (0..touching::GROUP).step_by(16) {
                                simd.prefetch(&pi[ahead + b]);
                                simd.prefetch(&pj[ahead + b]);
                            }
                            simd.prefetch(&touch[q]);
                        }
                        // Only a group past kc can hold cross pairs (phase 1 computed them).
                        let mut cross = 0u64;
                        if g1 > kc {
                            for (b, (&i, &j)) in gi.iter().zip(gj).enumerate() {
                                if g0 + b >= kc && (i.max(j) as usize) >= a1 {
                                    cross |= 1 << b;
                                }
                            }
                        }
                        // Geometry::pair's test, on the same values, four pairs at a time where the
                        // CPU has AVX2 (`touching.rs`). Without cross pairs the touching ones go
                        // straight into the batch (`touching::pack`).
                        let hits = if cross == 0 {
                            let mut out =
                                |bt: &mut Batch<D>, hist: &mut [Vect<D>]| flush(bt, hist, &mut po);
                            touching::pack(simd, xr, gi, gj, g0 - k0, hist, &mut bt, &mut out)
                        } else {
                            // The cross pairs' bits of the test are dropped.
                            let hits = touching::hits(simd, xr, gi, gj, &mut gd) & !cross;
                            let mut m = hits | cross;
                            while m != 0 {
                                let b = m.trailing_zeros() as usize;
                                let kk = g0 + b;
                                m &= m - 1;
                                if (cross >> b) & 1 == 1 {
                                    flush(&mut bt, hist, &mut po);
                                    cross_owner(kk, mine, &mut c, &mut po, a0);
                                    continue;
                                }
                                // The pair's geometry into the next lane: Δx, |Δx|² and the radii
                                // as the test computed and read them (`touching::Group`), and its
                                // history. b < GROUP (a bit of the mask): the remainder only tells
                                // the compiler so, sparing the bounds checks.
                                let (q, b) = (kk - k0, b % touching::GROUP);
                                touching::push(
                                    &mut bt,
                                    q,
                                    (pi[kk], pj[kk]),
                                    |c| gd.del[c][b],
                                    gd.rsq[b],
                                    (gd.ri[b], gd.rj[b]),
                                    &hist[q],
                                );
                                // Four lanes kept free, as `touching::pack` needs.
                                if bt.len > LANES - 4 {
                                    flush(&mut bt, hist, &mut po);
                                }
                            }
                            hits
                        };
                        // A pair whose history may be non-zero (touching at its last pass, or a
                        // cross pair, whose history phase 1 keeps) and that is out of contact
                        // now resets it to +0, as `reset_history`; the flags then say which
                        // pairs touch (or are cross pairs) now. The history of a pair not
                        // flagged and not a cross pair is +0 already (one that became a cross
                        // pair at this step's cuts may have had its history written by phase 1,
                        // and is flagged now). The flags go to and from a mask eight at a
                        // time (`flag_mask`, `set_flags`): only the pairs that left contact are
                        // visited one by one.
                        let now = hits | cross;
                        let (fl, h) = (&mut touch[g0 - k0..g1 - k0], &mut hist[g0 - k0..g1 - k0]);
                        let mut gone = flag_mask(fl) & !now;
                        while gone != 0 {
                            h[gone.trailing_zeros() as usize] = Vect::<D>::zeros();
                            gone &= gone - 1;
                        }
                        set_flags(fl, now);
                        g0 = g1;
                    }
                    flush(&mut bt, hist, &mut po);
                    k = g0;
                    walls_block(&mut po, &mut wb, a0, e - a0, e2 - a0);
                    for a in e..e2 {
                        let q = a - a0;
                        let sum = &po.sums[q];
                        let mut cs =
                            ContactSum::of::<R, C>(&po, q, sum.force(), sum.torque(), budget);
                        // Read: +0 again for the next pass (`Scratch::sums_zero`).
                        po.sums[q] = Sum::ZERO;
                        if budget {
                            cs.wall_in = po.pp[q][4];
                            po.parts[q] = PartSum::ZERO;
                            if C::ACTIVE {
                                po.coh[q] = CohSum::ZERO;
                            }
                        }
                        moved |= kick(a, &mut po, q, &cs);
                    }
                    e = e2;
                }
                *out = TaskOut {
                    secs: clock.map_or(0.0, |c| c.elapsed().as_secs_f64()),
                    moved,
                };
            };
        // The dense form's flags of the histories that may be non-zero, from the histories
        // when not known (the first dense pass after a rebuild, a reorder, a load or a pass
        // of the sparse form, which does not keep them).
        if !sparse && nl.touch.len() != np {
            nl.touch.clear();
            nl.touch
                .extend(nl.hist.iter().map(|h| u8::from(holds_bits(h))));
        }
        let pairs = PairsMut {
            hist: &mut nl.hist,
            rhist: if R::HISTORY { &mut nl.rhist } else { &mut [] },
            touch: if sparse { &mut [] } else { &mut nl.touch },
        };
        let parts = PartsMut {
            x,
            v,
            omega,
            f,
            torque,
            parts: &mut s.part_parts,
            coh: &mut s.part_coh,
            troll: &mut s.part_troll,
            wh: &mut self.wall_hist,
            whr: if R::HISTORY {
                &mut self.wall_rhist
            } else {
                &mut []
            },
            pp: &mut s.part_power,
            proll: &mut s.part_roll,
            sums: &mut s.sums,
            xr_next: if xr_next_written {
                &mut s.xr_next
            } else {
                &mut []
            },
            stride,
        };
        let times = &mut s.task_out;
        if sparse {
            schedule::for_ranges(plan, 0, tasks, pairs, parts, times, &walk_sparse);
            nl.touch.clear();
        } else {
            schedule::for_ranges(plan, 0, tasks, pairs, parts, times, &walk_dense);
            s.sums_zero = true;
        }
        if timed {
            s.balance.update(&s.plan, s.task_out.iter().map(|o| o.secs));
        }
        if update && budget {
            let part = fixed_sum(&s.part_power);
            self.work.normal_damping += part[0] * dt;
            self.work.tangential += part[1] * dt;
            self.work.cohesion += part[2] * dt;
            self.work.drag += part[3] * dt;
            self.work.wall_input += part[4] * dt;
            if R::ACTIVE {
                let roll = fixed_sum_1(&s.part_roll);
                self.work.rolling += roll * dt;
            }
        }
        self.scratch.xr_next_ready = xr_next_written;
        drift.then(|| limit.is_none() || self.scratch.task_out.iter().any(|o| o.moved))
    }

    /// Normal (Hertz or Hooke) and tangential spring energy of the contacts of wall `w` at time
    /// `t` (J).
    fn wall_elastic_energy(&self, w: usize, t: f64) -> (f64, f64) {
        let wall = &self.walls[w];
        if !wall.active(t) {
            return (0.0, 0.0);
        }
        let stride = self.wall_stride();
        let p = &self.particles;
        let kn = self.config.contact.kn;
        let kt = self.config.contact.kt;
        let law = self.config.normal;
        let mut en = 0.0;
        let mut et = 0.0;
        for a in 0..p.len() {
            if let Some(wc) = wall.contact(&p.x[a], p.radius[a], t) {
                let delta = p.radius[a] - wc.r;
                if delta > 0.0 {
                    en += law.elastic_energy(kn, wc.r_eff, delta);
                    et += contact::tangential_history::spring_energy(
                        kt,
                        law.factor(delta, wc.r_eff),
                        &self.wall_hist[a * stride + w],
                    );
                }
            }
        }
        (en, et)
    }

    /// The energy budget of the current state (SPEC §2; see [`crate::energy`]).
    pub fn energy(&self) -> EnergyBudget {
        let p = &self.particles;
        let mut e = EnergyBudget::default();
        for a in 0..p.len() {
            let m = p.mass[a];
            e.kinetic_translational += 0.5 * m * p.v[a].norm_squared();
            e.kinetic_rotational +=
                0.5 * INERTIA_FACTOR * m * p.radius[a] * p.radius[a] * p.omega[a].norm_squared();
            if let Some(g) = &self.config.gravity {
                e.gravitational += g.potential(m, &p.x[a]);
            }
        }
        let (kn, kt) = (self.config.contact.kn, self.config.contact.kt);
        let law = self.config.normal;
        let nl = &self.neighbors;
        for k in 0..nl.pi.len() {
            let (i, j) = (nl.pi[k] as usize, nl.pj[k] as usize);
            let (ri, rj) = (p.radius[i], p.radius[j]);
            let delta = ri + rj - (p.x[i] - p.x[j]).norm();
            if delta > 0.0 {
                let r_eff = ri * rj / (ri + rj);
                e.elastic_normal += law.elastic_energy(kn, r_eff, delta);
                e.elastic_tangential += contact::tangential_history::spring_energy(
                    kt,
                    law.factor(delta, r_eff),
                    &nl.hist[k],
                );
            }
        }
        for w in 0..self.walls.len() {
            let (en, et) = self.wall_elastic_energy(w, self.time);
            e.elastic_normal += en;
            e.elastic_tangential += et;
        }
        e.work = self.work;
        e.mechanical =
            e.kinetic_translational + e.kinetic_rotational + e.gravitational + e.elastic_normal;
        let (m0, t0) = self
            .initial_energy
            .unwrap_or((e.mechanical, e.elastic_tangential));
        e.initial_mechanical = m0;
        if !self.config.energy_budget {
            // The works were not booked: what depends on them is not a number, not a zero.
            e.tracked = false;
            e.dissipated_tangential = f64::NAN;
            e.residual = f64::NAN;
            return e;
        }
        e.dissipated_tangential = e.work.tangential - (e.elastic_tangential - t0);
        let w = &e.work;
        e.residual = e.mechanical - m0 + w.normal_damping + w.tangential + w.drag + w.cohesion
            - w.wall_input
            + w.wall_removal
            + w.rolling;
        e
    }

    /// Overlap δ = R_i + R_j − |x_i − x_j| of listed pair k (> 0 in contact).
    fn pair_overlap(&self, k: usize) -> f64 {
        let (p, nl) = (&self.particles, &self.neighbors);
        let (i, j) = (nl.pi[k] as usize, nl.pj[k] as usize);
        p.radius[i] + p.radius[j] - (p.x[i] - p.x[j]).norm()
    }

    /// Number of listed pairs in contact (a particle-step's cost depends on it: `harness bench`
    /// reports it).
    pub fn pairs_in_contact(&self) -> usize {
        (0..self.neighbors.pi.len())
            .filter(|&k| self.pair_overlap(k) > 0.0)
            .count()
    }

    /// Overlap δ/R of listed pair k, R the smaller radius, when it touches.
    fn pair_overlap_ratio(&self, k: usize) -> Option<f64> {
        let (p, nl) = (&self.particles, &self.neighbors);
        let (i, j) = (nl.pi[k] as usize, nl.pj[k] as usize);
        let delta = self.pair_overlap(k);
        (delta > 0.0).then(|| delta / p.radius[i].min(p.radius[j]))
    }

    /// Overlap δ/R of particle `a` with `wall`, when it touches.
    fn wall_overlap_ratio(&self, wall: &Wall<D>, a: usize) -> Option<f64> {
        let p = &self.particles;
        let wc = wall.contact(&p.x[a], p.radius[a], self.time)?;
        Some((p.radius[a] - wc.r) / p.radius[a])
    }

    /// Largest and mean overlap δ/R over the touching pairs and wall contacts.
    pub fn overlap_stats(&self) -> (f64, f64) {
        let p = &self.particles;
        let nl = &self.neighbors;
        let (mut max, mut sum, mut count) = (0.0f64, 0.0, 0usize);
        let ratios = (0..nl.pi.len()).filter_map(|k| self.pair_overlap_ratio(k));
        let walls = self.walls.iter().filter(|w| w.active(self.time));
        let wall_ratios =
            walls.flat_map(|w| (0..p.len()).filter_map(move |a| self.wall_overlap_ratio(w, a)));
        for ratio in ratios.chain(wall_ratios) {
            max = max.max(ratio);
            sum += ratio;
            count += 1;
        }
        (max, if count > 0 { sum / count as f64 } else { 0.0 })
    }

    /// The largest overlap δ/R over the touching pairs and wall contacts (0 with none), as
    /// [`Simulation::overlap_stats`] gives it, in parallel: the check's one figure. A maximum
    /// does not depend on the order it is taken in. The serial walk took 5 ms per check on
    /// the 50k packing (1.3 % of a step every 100 steps, not shared between threads).
    fn largest_overlap_ratio(&self) -> f64 {
        let p = &self.particles;
        let pairs = (0..self.neighbors.pi.len())
            .into_par_iter()
            .with_min_len(4096)
            .filter_map(|k| self.pair_overlap_ratio(k))
            .reduce(|| 0.0, f64::max);
        let walls = self.walls.iter().filter(|w| w.active(self.time));
        walls.fold(pairs, |max, w| {
            (0..p.len())
                .into_par_iter()
                .with_min_len(4096)
                .filter_map(|a| self.wall_overlap_ratio(w, a))
                .reduce(|| max, f64::max)
        })
    }

    /// Non-finite check (SPEC: the step never panics on physics; non-finite state is reported
    /// with the particle, the step and the likely cause).
    pub fn check(&mut self) -> Result<(), DemError> {
        let p = &self.particles;
        let bad = (0..p.len())
            .into_par_iter()
            .filter_map(|a| {
                let field = if !p.x[a].iter().all(|c| c.is_finite()) {
                    "position"
                } else if !p.v[a].iter().all(|c| c.is_finite()) {
                    "velocity"
                } else if !p.omega[a].iter().all(|c| c.is_finite()) {
                    "angular velocity"
                } else {
                    return None;
                };
                Some((p.id[a], field))
            })
            .min_by_key(|&(id, _)| id);
        if let Some((id, field)) = bad {
            return Err(DemError::NonFinite {
                step: self.step,
                time: self.time,
                id,
                field,
                cause: self.likely_cause(),
            });
        }
        let max = self.largest_overlap_ratio();
        self.max_overlap_ratio = self.max_overlap_ratio.max(max);
        Ok(())
    }

    /// Before a neighbour rebuild: the cell grid needs finite positions and a finite bounding
    /// box (a NaN or infinite extent would never size it). Otherwise [`Simulation::check`]'s
    /// error, or, for finite positions too far apart, an error naming the farthest particle.
    fn check_binnable(&mut self) -> Result<(), DemError> {
        let p = &self.particles;
        let mut lo = [f64::INFINITY; D];
        let mut hi = [f64::NEG_INFINITY; D];
        let mut finite = true;
        for x in &p.x {
            for k in 0..D {
                finite &= x[k].is_finite();
                lo[k] = lo[k].min(x[k]);
                hi[k] = hi[k].max(x[k]);
            }
        }
        if finite && (0..D).all(|k| (hi[k] - lo[k]).is_finite()) {
            return Ok(());
        }
        self.check()?;
        let p = &self.particles;
        let far = (0..p.len())
            .max_by(|&a, &b| {
                p.x[a]
                    .amax()
                    .total_cmp(&p.x[b].amax())
                    .then(p.id[b].cmp(&p.id[a]))
            })
            .map_or(0, |a| p.id[a]);
        Err(DemError::NonFinite {
            step: self.step,
            time: self.time,
            id: far,
            field: "position (out of the range a cell grid can bin)",
            cause: self.likely_cause(),
        })
    }

    /// The likely cause of a non-finite state, with figures.
    fn likely_cause(&self) -> String {
        match self.config.dt_limit {
            Some(lim) if self.config.dt > 0.5 * lim => format!(
                "time step too large: dt = {:.3e} s is {:.2}× the Verlet limit {:.3e} s",
                self.config.dt,
                self.config.dt / lim,
                lim
            ),
            _ if self.max_overlap_ratio > 0.5 => format!(
                "overlap too deep: δ/R reached {:.2} at the last checkpoint (contacts this soft \
                     need a smaller dt or a stiffer k_n)",
                self.max_overlap_ratio
            ),
            _ => format!(
                "unknown (dt = {:.3e} s, max δ/R so far {:.3}); rerun with a smaller dt",
                self.config.dt, self.max_overlap_ratio
            ),
        }
    }
}

/// Positions, velocities and angular velocities that a pair law reads: those of particle `i`
/// at `x[i - at]`, `v[i - at]` (all particles' in phase 1, `at` = 0; a range's own in phase
/// 2, where the range's kicks may also advance them to the next step, [`KickIn::drift`]).
#[derive(Clone, Copy)]
struct Vel<'a, const D: usize> {
    x: &'a [Vect<D>],
    v: &'a [Vect<D>],
    omega: &'a [Vector3<f64>],
    at: usize,
}

/// Read-only inputs of [`wall_sum`].
struct WallsIn<'a, const D: usize> {
    walls: &'a [WallAt<D>],
    dt: f64,
    cp: ContactParams,
    radius: &'a [f64],
    mass: &'a [f64],
    update: bool,
    /// Whether the energy budget is tracked (the force parts and the wall power summed).
    budget: bool,
}

/// Adds a pair's result to one of its particles (`q` within the range of `po`), in the sparse
/// form (the dense form's is [`add_res_dense`]): the pair's i receives +F and −M, its j −F and
/// +M; both n × F_t. Always inlined: it runs twice per
/// touching pair, and a call costs about as much as the additions. Without a cohesion model
/// the cohesion parts are ±0 and their sums stay +0 from the start, so they are not added.
#[inline(always)]
fn add_res<const D: usize, R: Rolling, C: Cohesion>(
    po: &mut PartsMut<'_, D>,
    q: usize,
    i_side: bool,
    r: &PairRes<D>,
    budget: bool,
) {
    if i_side {
        po.f[q] += r.force;
        if R::ACTIVE {
            po.troll[q] -= r.roll;
        }
    } else {
        po.f[q] -= r.force;
        if R::ACTIVE {
            po.troll[q] += r.roll;
        }
    }
    if budget {
        add_parts::<D, C>(po, q, i_side, &r.parts);
    }
    po.torque[q] += r.cross;
}

/// [`add_res`] for the dense form (no rolling model): the force and n × F_t into the slot's
/// [`Sum`], the budget's parts as there.
#[inline(always)]
fn add_res_dense<const D: usize, C: Cohesion>(
    po: &mut PartsMut<'_, D>,
    q: usize,
    i_side: bool,
    r: &PairRes<D>,
    budget: bool,
) {
    if i_side {
        po.sums[q].add_i(&r.force, &r.cross);
    } else {
        po.sums[q].add_j(&r.force, &r.cross);
    }
    if budget {
        add_parts::<D, C>(po, q, i_side, &r.parts);
    }
}

/// The budget's parts of a pair's force added to its i (+) or its j (−), as in [`add_res`].
#[inline(always)]
fn add_parts<const D: usize, C: Cohesion>(
    po: &mut PartsMut<'_, D>,
    q: usize,
    i_side: bool,
    p: &PairParts<D>,
) {
    scatter::add_to(&mut po.parts[q].d, i_side, &p.damping);
    scatter::add_to(&mut po.parts[q].t, i_side, &p.tangential);
    if C::ACTIVE {
        scatter::add_to(&mut po.coh[q].c, i_side, &p.cohesion);
    }
}

/// The flags `t` (each 0 or 1, at most 64) as the bits of a mask, flag b at bit b: eight
/// flags at a time, as the bytes of a word, the multiplication moving byte k's bit to bit
/// 56 + k (the partial products fall on distinct bits, so no carry reaches the top byte).
#[inline(always)]
fn flag_mask(t: &[u8]) -> u64 {
    let mut m = 0u64;
    let mut words = t.chunks_exact(8);
    for (w, c) in (&mut words).enumerate() {
        let bytes = u64::from_le_bytes(c.try_into().expect("8 flags"));
        m |= (bytes.wrapping_mul(0x0102_0408_1020_4080) >> 56) << (8 * w);
    }
    let base = t.len() & !7;
    for (b, &f) in words.remainder().iter().enumerate() {
        m |= u64::from(f) << (base + b);
    }
    m
}

/// Flag b of `t` set to bit b of `m`, eight at a time through [`SPREAD`].
#[inline(always)]
fn set_flags(t: &mut [u8], m: u64) {
    let base = t.len() & !7;
    let mut words = t.chunks_exact_mut(8);
    for (w, c) in (&mut words).enumerate() {
        c.copy_from_slice(&SPREAD[((m >> (8 * w)) & 0xff) as usize].to_le_bytes());
    }
    for (b, f) in words.into_remainder().iter_mut().enumerate() {
        *f = ((m >> (base + b)) & 1) as u8;
    }
}

/// Byte k of `SPREAD[c]` is bit k of c.
static SPREAD: [u64; 256] = {
    let mut t = [0u64; 256];
    let mut c = 0;
    while c < 256 {
        let mut k = 0;
        while k < 8 {
            t[c] |= (((c >> k) & 1) as u64) << (8 * k);
            k += 1;
        }
        c += 1;
    }
    t
};

/// What a task of the force pass's walk reports.
#[derive(Clone, Copy, Debug, Default)]
struct TaskOut {
    /// The seconds its walk took (0 with one task: not timed).
    secs: f64,
    /// Whether one of its particles moved beyond the neighbour check's limit
    /// ([`KickIn::drift`]).
    moved: bool,
}

/// Per-pair storage of a contiguous run of pairs (the rolling histories empty unless kept).
struct PairsMut<'a, const D: usize> {
    hist: &'a mut [Vect<D>],
    rhist: &'a mut [Vector3<f64>],
    /// [`NeighborList::touch`] (the dense form; empty in the sparse form and phase 1).
    touch: &'a mut [u8],
}

impl<const D: usize> Split for PairsMut<'_, D> {
    fn split_at(self, at: usize) -> (Self, Self) {
        let (h0, h1) = self.hist.split_at_mut(at);
        let (q0, q1) = split_used(self.rhist, at);
        let (t0, t1) = split_used(self.touch, at);
        (
            Self {
                hist: h0,
                rhist: q0,
                touch: t0,
            },
            Self {
                hist: h1,
                rhist: q1,
                touch: t1,
            },
        )
    }
}

/// Per-particle sums and outputs of a contiguous run of particles (the unused budget and
/// rolling arrays empty). The pair sums (the force and n × F_t) are held by `f` and `torque`
/// in the sparse form, by `sums` in the dense form, until the particle kernel writes the
/// particle's force and torque to `f` and `torque` (unless it drifts, [`KickIn::drift`]:
/// then the sparse form leaves its pair sums there).
struct PartsMut<'a, const D: usize> {
    /// Positions: read by the range's laws, and advanced to the next step after the kick when
    /// the pass takes the next step's first half too ([`KickIn::drift`]).
    x: &'a mut [Vect<D>],
    /// Velocities and angular velocities: read by the range's laws, then advanced by the
    /// second half kick of velocity Verlet once the particle's force is complete.
    v: &'a mut [Vect<D>],
    omega: &'a mut [Vector3<f64>],
    f: &'a mut [Vect<D>],
    torque: &'a mut [Vector3<f64>],
    /// The budget's parts of the pair forces, summed.
    parts: &'a mut [PartSum],
    /// With a cohesion model, the budget's cohesion parts of the pair forces, summed.
    coh: &'a mut [CohSum],
    /// The rolling torques of the pairs, summed.
    troll: &'a mut [Vector3<f64>],
    /// Wall histories, `stride` per particle.
    wh: &'a mut [Vect<D>],
    whr: &'a mut [Vector3<f64>],
    pp: &'a mut [[f64; 5]],
    proll: &'a mut [f64],
    /// The dense form's sums of the force and n × F_t (empty in the sparse form).
    sums: &'a mut [Sum],
    /// The next pass's position and radius records (`Scratch::xr_next`), written by a
    /// drifting kick; empty when the pass writes none.
    xr_next: &'a mut [Xr<D>],
    stride: usize,
}

impl<const D: usize> Split for PartsMut<'_, D> {
    fn split_at(self, at: usize) -> (Self, Self) {
        let st = self.stride;
        let (x0, x1) = self.x.split_at_mut(at);
        let (v0, v1) = self.v.split_at_mut(at);
        let (o0, o1) = self.omega.split_at_mut(at);
        let (f0, f1) = self.f.split_at_mut(at);
        let (t0, t1) = self.torque.split_at_mut(at);
        let (b0, b1) = split_used(self.parts, at);
        let (c0, c1) = split_used(self.coh, at);
        let (l0, l1) = split_used(self.troll, at);
        let (w0, w1) = self.wh.split_at_mut(at * st);
        let (r0, r1) = split_used(self.whr, at * st);
        let (p0, p1) = split_used(self.pp, at);
        let (q0, q1) = split_used(self.proll, at);
        let (s0, s1) = split_used(self.sums, at);
        let (n0, n1) = split_used(self.xr_next, at);
        (
            Self {
                x: x0,
                v: v0,
                omega: o0,
                f: f0,
                torque: t0,
                parts: b0,
                coh: c0,
                troll: l0,
                wh: w0,
                whr: r0,
                pp: p0,
                proll: q0,
                sums: s0,
                xr_next: n0,
                stride: st,
            },
            Self {
                x: x1,
                v: v1,
                omega: o1,
                f: f1,
                torque: t1,
                parts: b1,
                coh: c1,
                troll: l1,
                wh: w1,
                whr: r1,
                pp: p1,
                proll: q1,
                sums: s1,
                xr_next: n1,
                stride: st,
            },
        )
    }
}

impl<const D: usize> PartsMut<'_, D> {
    /// The range's positions and velocities, for the laws of its own pairs (`a0`: its first
    /// particle).
    fn vel(&self, a0: usize) -> Vel<'_, D> {
        Vel {
            x: self.x,
            v: self.v,
            omega: self.omega,
            at: a0,
        }
    }
}

/// `v.split_at_mut(at)`, or two empty slices for an unused (empty) array.
fn split_used<T>(v: &mut [T], at: usize) -> (&mut [T], &mut [T]) {
    v.split_at_mut(if v.is_empty() { 0 } else { at })
}

/// The contacts of one particle, summed: pairs in partner-index order, then the walls in order.
struct ContactSum<const D: usize> {
    /// Total contact force.
    f: Vect<D>,
    /// Torque of the tangential forces.
    torque: Vector3<f64>,
    /// Torque of the rolling resistance (zero without a rolling model).
    troll: Vector3<f64>,
    /// Normal damping, tangential and cohesion parts of `f`, for the energy budget.
    fd: Vect<D>,
    ft: Vect<D>,
    fc: Vect<D>,
    /// Power put in by moving walls.
    wall_in: f64,
}

/// What [`kick`] reads besides the particle's sums: the particles' radii and masses, the
/// body forces the scene selected, the step's settings.
struct KickIn<'a, const D: usize> {
    radius: &'a [f64],
    mass: &'a [f64],
    gravity: Option<&'a Gravity<D>>,
    drag: Option<&'a StokesDrag<D>>,
    dt: f64,
    update: bool,
    budget: bool,
    /// Whether the kick goes on with the next step's first half (`initial_integrate`'s update
    /// of the particle, and its neighbour check against `x_build` at `limit`): the pass
    /// then leaves the particles at the next step's positions and half-step velocities.
    drift: bool,
    limit: Option<f64>,
    x_build: &'a [Vect<D>],
}

/// A particle whose contacts and walls are all added (its sums `cs`: the torque −R (Σ n × F_t)
/// of its pairs and walls, `troll` its rolling torques and, with the budget, the parts and
/// the wall power): gravity, drag, the second half kick and its powers, into slot `q` of
/// `out`. With [`KickIn::drift`], then the next step's first half
/// ([`Simulation::initial_integrate`] for this particle, the same operations on the same
/// values, so the same bits) and its next `Xr` record, while the particle's data are in cache:
/// returns whether it moved beyond the neighbour check's limit.
/// Both forms end each particle here. Always inlined, so that the sums stay in
/// registers: the closure it replaced, called from both walks and kept out of line, built
/// the sums in memory and took a `walls_done` switch; the dense walk now builds them from its
/// slots in place: 50 fewer instructions per particle-step from this alone (1,213 → 1,163,
/// cachegrind, 15k packing at rest, same bits; the walls' Verlet list then took it to 1,099).
#[inline(always)]
fn kick<const D: usize, R: Rolling, const G: bool, const DR: bool>(
    k: &KickIn<'_, D>,
    a: usize,
    out: &mut PartsMut<'_, D>,
    q: usize,
    cs: &ContactSum<D>,
) -> bool {
    let r = k.radius[a];
    let mut f = cs.f;
    let mut torque = cs.torque;
    let mut f_drag = Vect::<D>::zeros();
    if G {
        if let Some(gr) = k.gravity {
            f += gr.force(k.mass[a]);
        }
    }
    if DR {
        if let Some(dr) = k.drag {
            f_drag = dr.force(r, &out.v[q]);
            f += f_drag;
        }
    }
    let torque_t = torque;
    if R::ACTIVE {
        torque += cs.troll;
    }
    // Stored for the readers of the state between runs and at a check, and for the next
    // step's first half: a drifting kick takes that half itself, from these values, so no one
    // reads them before the next pass stores them again (saves 48 bytes of stores a particle).
    if !k.drift {
        out.f[q] = f;
        out.torque[q] = torque;
    }
    if !k.update {
        return false;
    }
    // Velocity Verlet's second half kick (LAMMPS `FixNVESphere::final_integrate`):
    // v_n = v_{n-1/2} + ½Δt F_n/m, ω likewise with I = (2/5) m R². No law of this step reads
    // the particle's velocities after this: its pairs and walls are all added.
    let dtf = 0.5 * k.dt;
    let m = k.mass[a];
    let v_full = out.v[q] + f * (dtf / m);
    let w_full = out.omega[q] + torque * (dtf / (INERTIA_FACTOR * r * r * m));
    out.v[q] = v_full;
    out.omega[q] = w_full;
    if k.budget {
        // Powers at the full-step velocity: with it the booked work telescopes exactly with
        // velocity Verlet's kinetic energy.
        out.pp[q] = [
            -cs.fd.dot(&v_full),
            -(cs.ft.dot(&v_full) + torque_t.dot(&w_full)),
            -cs.fc.dot(&v_full),
            -f_drag.dot(&v_full),
            cs.wall_in,
        ];
        if R::ACTIVE {
            out.proll[q] = -cs.troll.dot(&w_full);
        }
    }
    if !k.drift {
        return false;
    }
    // The next step's first half, as `initial_integrate` writes it: v += ½Δt F/m, x += Δt v,
    // ω += ½Δt τ/I, from the force and torque just stored.
    let v_half = v_full + f * (dtf / m);
    let x_next = out.x[q] + v_half * k.dt;
    out.v[q] = v_half;
    out.x[q] = x_next;
    if let Some(xr) = out.xr_next.get_mut(q) {
        *xr = Xr::new(&x_next, r);
    }
    out.omega[q] = w_full + torque * (dtf / (INERTIA_FACTOR * r * r * m));
    k.limit
        .is_some_and(|lim| moved_beyond(&x_next, &k.x_build[a], lim))
}

impl<const D: usize> ContactSum<D> {
    /// The sums of slot `q` of `sums`: the force `f` and torque `torque` given, the rolling
    /// torque and (with the budget) the parts from `sums`, no wall power yet.
    #[inline(always)]
    fn of<R: Rolling, C: Cohesion>(
        sums: &PartsMut<'_, D>,
        q: usize,
        f: Vect<D>,
        torque: Vector3<f64>,
        budget: bool,
    ) -> Self {
        let parts = if budget {
            let p = &sums.parts[q];
            PairParts {
                damping: scatter::vect::<D>(&p.d),
                tangential: scatter::vect::<D>(&p.t),
                cohesion: if C::ACTIVE {
                    scatter::vect::<D>(&sums.coh[q].c)
                } else {
                    Vect::<D>::zeros()
                },
            }
        } else {
            PairParts::ZERO
        };
        ContactSum {
            f,
            torque,
            troll: if R::ACTIVE {
                sums.troll[q]
            } else {
                Vector3::zeros()
            },
            fd: parts.damping,
            ft: parts.tangential,
            fc: parts.cohesion,
            wall_in: 0.0,
        }
    }
}

/// Adds the wall contacts of particle `a` (position `xa`, velocity `va`, angular velocity `wa`)
/// to its contact
/// sums `cs` (its pair sums, the torque already −R (Σ n × F_t)), updating its wall histories
/// `wh` and wall rolling histories `whr`:
/// the sparse form's walls (the dense form's are batched, `walls_block`, with the same bits).
/// Generic over the contact slots only and kept out of line, so that the particle pass's
/// gravity/drag instances share it: it is compiled once per contact law.
#[inline(never)]
fn wall_sum<const D: usize, C: Cohesion, R: Rolling, Dm: Damping, N: NormalLaw>(
    gi: &WallsIn<'_, D>,
    slots: &Slots<C, R, Dm, N>,
    a: usize,
    (xa, va, wa): (&Vect<D>, &Vect<D>, &Vector3<f64>),
    cs: &mut ContactSum<D>,
    wh: &mut [Vect<D>],
    whr: &mut [Vector3<f64>],
) {
    let mass = gi.mass;
    let (dt, cp) = (gi.dt, gi.cp);
    let r = gi.radius[a];
    for (w, wall) in gi.walls.iter().enumerate() {
        let h = &mut wh[w];
        let mut no_rh = Vector3::zeros();
        let rh = if R::HISTORY { &mut whr[w] } else { &mut no_rh };
        let contact = if wall.active {
            wall.contact(xa, r).and_then(|wc| {
                Geometry::wall(wc.n, wc.r, va, &wc.v_wall, wa, r, wc.r_eff, mass[a])
                    .map(|g| (wc, g))
            })
        } else {
            None
        };
        let Some((wc, g)) = contact else {
            reset_history(h);
            if R::HISTORY {
                reset_history(rh);
            }
            continue;
        };
        let cpw = wall.params(&cp);
        let it = interact(
            &cpw,
            slots,
            &g,
            || wall_area(wc.r, r),
            || *wa,
            h,
            rh,
            dt,
            gi.update,
        );
        cs.f += it.force;
        cs.torque -= it.n_cross_ft * r;
        if R::ACTIVE {
            cs.troll -= it.rolling;
        }
        if gi.budget {
            cs.fd += it.damping;
            cs.ft += it.tangential;
            cs.fc += it.cohesion;
            // A moving wall's elastic push does work F_el · v_wall (energy module doc).
            let f_el = it.force - it.damping - it.tangential - it.cohesion;
            cs.wall_in += f_el.dot(&wc.v_wall);
        }
    }
}

/// Resets the history of a contact that is out of contact to +0, writing only when it is not
/// +0 already: most listed pairs and most particle–wall rows stay out of contact, and
/// rewriting their zeros every step would stream those arrays through memory.
#[inline(always)]
pub(crate) fn reset_history<const K: usize>(h: &mut Vect<K>) {
    if holds_bits(h) {
        *h = Vect::<K>::zeros();
    }
}

/// Whether a history is anything but +0 (−0 and NaN included): the test of
/// [`reset_history`] and of the dense form's flags ([`NeighborList::touch`]).
fn holds_bits<const K: usize>(h: &Vect<K>) -> bool {
    h.iter().any(|c| c.to_bits() != 0)
}

/// Sum of rows in fixed blocks, so that the result does not depend on the thread count.
fn fixed_sum<const K: usize>(rows: &[[f64; K]]) -> [f64; K] {
    const BLOCK: usize = 4096;
    let blocks: Vec<[f64; K]> = rows
        .par_chunks(BLOCK)
        .map(|c| {
            let mut s = [0.0; K];
            for r in c {
                for k in 0..K {
                    s[k] += r[k];
                }
            }
            s
        })
        .collect();
    let mut s = [0.0; K];
    for b in blocks {
        for k in 0..K {
            s[k] += b[k];
        }
    }
    s
}

/// Sum of a column in fixed blocks (see [`fixed_sum`]).
fn fixed_sum_1(rows: &[f64]) -> f64 {
    const BLOCK: usize = 4096;
    let blocks: Vec<f64> = rows.par_chunks(BLOCK).map(|c| c.iter().sum()).collect();
    blocks.iter().sum()
}

fn invalid(field: &str, value: f64, reason: &str) -> DemError {
    DemError::InvalidParameter {
        field: field.into(),
        value,
        reason: reason.into(),
    }
}

fn validate<const D: usize>(
    c: &SimConfig<D>,
    p: &Particles<D>,
    walls: &[Wall<D>],
) -> Result<(), DemError> {
    let positive = [
        ("dt", c.dt),
        ("contact.kn", c.contact.kn),
        ("contact.kt", c.contact.kt),
    ];
    for (name, v) in positive {
        if !(v.is_finite() && v > 0.0) {
            return Err(invalid(name, v, "must be a positive finite number"));
        }
    }
    let non_negative = [
        ("skin", c.skin),
        ("contact.gamma_n", c.contact.gamma_n),
        ("contact.gamma_t", c.contact.gamma_t),
        ("contact.mu", c.contact.mu),
    ];
    for (name, v) in non_negative {
        if !(v.is_finite() && v >= 0.0) {
            return Err(invalid(name, v, "must be a finite number ≥ 0"));
        }
    }
    if let Some(s) = c.cohesion {
        if !(s.energy_density.is_finite() && s.energy_density >= 0.0) {
            return Err(invalid(
                "cohesion.energy_density",
                s.energy_density,
                "must be ≥ 0 (Pa)",
            ));
        }
    }
    if let Some(r) = c.rolling {
        let mu_r = r.mu_r();
        if !(mu_r.is_finite() && mu_r >= 0.0) {
            return Err(invalid(
                "rolling.mu_r",
                mu_r,
                "the rolling friction coefficient must be a finite number ≥ 0",
            ));
        }
    }
    if let DampingModel::Restitution { e } = c.damping {
        if !(e > 0.0 && e <= 1.0) {
            return Err(invalid(
                "damping.restitution",
                e,
                "the coefficient of restitution must be in (0, 1] (1: no damping)",
            ));
        }
        for (name, v) in [
            ("contact.gamma_n", c.contact.gamma_n),
            ("contact.gamma_t", c.contact.gamma_t),
        ] {
            if v != 0.0 {
                return Err(invalid(
                    name,
                    v,
                    "must be 0 when the damping is given as a restitution coefficient \
                     (the two damping forms exclude each other)",
                ));
            }
        }
    }
    for a in 0..p.len() {
        if !(p.radius[a] > 0.0
            && p.mass[a] > 0.0
            && p.radius[a].is_finite()
            && p.mass[a].is_finite())
        {
            return Err(invalid(
                "particle radius/mass",
                p.radius[a],
                "must be positive",
            ));
        }
        if !p.x[a].iter().chain(p.v[a].iter()).all(|v| v.is_finite()) {
            return Err(invalid(
                "particle position/velocity",
                f64::NAN,
                "must be finite",
            ));
        }
    }
    for w in walls {
        if D == 2 && matches!(w.shape, WallShape::Cylinder { .. }) {
            return Err(DemError::Setup(format!(
                "wall `{}`: a cylinder needs dimension = 3 (in 2D use two planes)",
                w.name
            )));
        }
        if let WallShape::Plane { normal, .. } = &w.shape {
            if (normal.norm() - 1.0).abs() > 1e-9 {
                return Err(invalid(
                    &format!("walls.{}.normal", w.name),
                    normal.norm(),
                    "the normal must have unit length",
                ));
            }
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::{flag_mask, set_flags};

    /// A compressed lattice of spheres at rest in a tube with a floor: spheres of 4 mm in a
    /// tube of radius 4 cm, grown 20 % after placing, so that most touch and those at the
    /// boundary press on the walls.
    fn pressed_pile_in_tube() -> crate::Simulation<3> {
        use crate::packing::{generate, Arrangement, Fill, Region};
        use crate::walls::{Wall, WallShape};
        use crate::{Particles, SimConfig, Simulation, Vect};
        let d = 4.0e-3;
        let rc = 0.04;
        let mut p = Particles::<3>::default();
        // The tube and the floor bound the region; the spheres are placed inside it and then
        // grown by 20 %, so that those at its boundary press on the walls.
        let region = Region::Cylinder {
            center: [0.0, 0.0],
            radius: rc,
            z_lo: 0.0,
            z_hi: 0.05,
        };
        let fill = Fill {
            region,
            diameter: d,
            spread: 0.1,
            arrangement: Arrangement::Lattice,
            density: 2650.0,
            seed: 2,
            max_count: None,
        };
        generate(&fill, &mut p).unwrap();
        for k in 0..p.len() {
            p.radius[k] *= 1.2;
        }
        let cfg = SimConfig {
            dt: 1.0e-5,
            skin: 0.2 * d,
            ..Default::default()
        };
        let floor = Wall::plane("floor", Vect::<3>::zeros(), Vect::<3>::new(0.0, 0.0, 1.0));
        let tube = Wall::new(
            "tube",
            WallShape::Cylinder {
                center: [0.0, 0.0],
                radius: rc,
                z_lo: 0.0,
                z_hi: 0.1,
                curvature: Default::default(),
            },
        );
        Simulation::new(cfg, p, vec![floor, tube]).unwrap()
    }

    /// The check's parallel largest overlap is `overlap_stats`'s serial one, on pairs and
    /// walls, and on the walls alone. Cost: one list build of ~3,000 spheres, milliseconds.
    #[test]
    fn the_checks_largest_overlap_is_overlap_stats_one() {
        let mut sim = pressed_pile_in_tube();
        sim.rebuild(true);
        let (max, mean) = sim.overlap_stats();
        assert!(
            max > 0.1 && mean > 0.0,
            "the pile must press: {max}, {mean}"
        );
        assert_eq!(sim.largest_overlap_ratio().to_bits(), max.to_bits());
        // The walls alone: with the pairs in, a wall maximum below theirs is not checked.
        sim.neighbors.pi.clear();
        sim.neighbors.pj.clear();
        let (wall_max, _) = sim.overlap_stats();
        assert!(wall_max > 0.0, "the pile must press on its walls");
        assert_eq!(sim.largest_overlap_ratio().to_bits(), wall_max.to_bits());
    }

    /// The walls' Verlet list culls: in a settled-looking pile in a tube (a compressed lattice,
    /// spheres at rest), most spheres are far from the tube and the floor and are not their
    /// candidates, while every sphere touching a wall is. (That culling keeps the bits is
    /// `tests/wall_verlet_list.rs`.) The list is built as the step builds it (a pair-list
    /// build, then `WallNear::refresh`), without running a step: a unit test that runs one makes
    /// this crate's unit-test binary compile every instance of the step. Cost: one list build
    /// of ~3,000 spheres, milliseconds.
    #[test]
    fn the_walls_verlet_list_keeps_the_touching_spheres_and_culls_the_far_ones() {
        let mut sim = pressed_pile_in_tube();
        sim.rebuild(true);
        let stride = sim.wall_stride();
        sim.scratch.near.refresh(
            &sim.walls,
            sim.time,
            &sim.neighbors,
            &sim.particles.radius,
            &mut sim.wall_hist,
            stride,
        );
        let n = sim.particles.len();
        let near = &sim.scratch.near;
        assert_eq!(near.mask.len(), n);
        let mut touching = [0usize; 2];
        let mut culled = [0usize; 2];
        for a in 0..n {
            let (x, r) = (&sim.particles.x[a], sim.particles.radius[a]);
            for (w, wall) in sim.walls.iter().enumerate() {
                if wall.contact(x, r, sim.time).is_some() {
                    touching[w] += 1;
                    assert!(
                        near.may_touch(a, w),
                        "sphere {a} touches wall {w}, not kept"
                    );
                }
                culled[w] += usize::from(!near.may_touch(a, w));
            }
        }
        // The floor: the bottom layer of ~12 (pitch d, height 5 cm) touches it; the tube: the
        // outer ring of a 4 cm tube, roughly 2 d / R_c of the spheres.
        assert!(touching.iter().all(|&t| t > 0), "contacts: {touching:?}");
        assert!(
            culled[0] > n * 3 / 4 && culled[1] > n / 2,
            "culled {culled:?} of {n}: the list keeps too many"
        );
    }

    /// The dense walk's flag helpers against the plain bit-by-bit definition, for every group
    /// length (0 to 64, the short last group of a block included) and masks with every byte
    /// value in every byte of the word, all ones, alternating bits and a xorshift64 sequence.
    #[test]
    fn flag_words_match_the_bit_by_bit_definition() {
        let mut masks = vec![
            u64::MAX,
            0x5555_5555_5555_5555,
            0xaaaa_aaaa_aaaa_aaaa,
            1,
            1 << 63,
        ];
        let mut z = 0x9e37_79b9_7f4a_7c15_u64;
        masks.extend((0..=255u64).map(|c| c * 0x0101_0101_0101_0101));
        for _ in 0..200 {
            z ^= z << 13;
            z ^= z >> 7;
            z ^= z << 17;
            masks.push(z);
        }
        for len in 0..=64usize {
            let low = if len == 64 {
                u64::MAX
            } else {
                (1u64 << len) - 1
            };
            for &m in &masks {
                let mut t = vec![7u8; len];
                set_flags(&mut t, m);
                for (b, &f) in t.iter().enumerate() {
                    assert_eq!(u64::from(f), (m >> b) & 1, "len {len} mask {m:#x} flag {b}");
                }
                assert_eq!(flag_mask(&t), m & low, "len {len} mask {m:#x}");
            }
        }
    }
}
