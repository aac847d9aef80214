//! The simulation: state, one time step, and the dispatch that compiles the step for the physics
//! the scene selected.
//!
//! One step (LAMMPS `run` with `fix nve/sphere`, then the force fixes in order):
//! 1. initial integrate: v += ½Δt F/m, x += Δt v, ω += ½Δt T/I, and the neighbour check
//!    (`initial_integrate`)
//! 2. t += Δt; walls removed at this time give up their contacts' elastic energy
//! 3. rebuild + re-sort when a particle moved more than skin/2 ([`crate::neighbor`])
//! 4. pair kernel (each pair once): geometry → normal law (+ damping slot) → history → Coulomb →
//!    cohesion → rolling; per-pair force on i, n × F_t and the rolling torque
//! 5. particle kernel: sum the pair forces in partner-id order, walls (in wall order), then
//!    gravity, then drag — only the effects the scene selected are compiled in. Steps 4 and 5 run
//!    interleaved in cache-sized blocks over one particle range per task ([`crate::schedule`])
//! 6. final integrate: v += ½Δt F/m, ω += ½Δt T/I
//! 7. every `check_every` steps: non-finite check
//!
//! The step is `run_impl::<C, R, Dm, N, GRAVITY, DRAG>`: cohesion, rolling, damping models and
//! the normal law (Hertz or Hooke) as types ([`crate::contact::Slots`]), gravity and drag as
//! const flags. [`Simulation::run`] picks the instance once per call through nested generic
//! functions, each matching one slot of the configuration and calling the next with the chosen
//! type (`dispatch` → `with_rolling` → `with_normal` → `with_damping` → `with_effects`), so a
//! model the scene did not select is not in the loop and no function lists the combinations.

use crate::contact::batch::{self, Batch, LANES};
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
use crate::neighbor::{moved_beyond, owner, NeighborList, J_ROLE};
use crate::particles::{Particles, INERTIA_FACTOR};
use crate::schedule::{self, Plan, Split, BLOCK};
use crate::vector::{assert_dim, Vect};
use crate::walls::{Wall, WallShape};
use crate::{contact, DemError};
use nalgebra::Vector3;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

/// Minimum number of items a rayon task handles (keeps the task overhead small).
const MIN_LEN: usize = 512;

/// The fraction of listed pairs in contact (at the previous evaluation) from which the force
/// pass takes its dense-contact form: the pair kernel in batches ([`contact::batch`]) and a
/// gather that weights pairs out of contact by 0 instead of skipping them with a branch
/// (`GatherIn::skip_untouched`). Both forms give the same bits; only their speed differs.
/// Measured on a quiet 2-core Xeon (a probe of the paper column's first 400 steps, 57 % of the
/// pairs in contact): the dense form 11–15 % faster; with a third in contact (a lattice packing)
/// the sparse form was faster. On a noisy 2-core EPYC (run-to-run spread ±25 %) a probe of the
/// 15k bench packing (56 % in contact) gave the dense form 0–20 %, within the noise.
pub const DENSE: f64 = 0.45;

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

/// What the pair pass leaves for the gather, per pair: the force on i and n × F_t.
#[derive(Clone, Copy, Debug)]
struct PairOut<const D: usize> {
    force: Vect<D>,
    cross: Vector3<f64>,
}

impl<const D: usize> PairOut<D> {
    const ZERO: Self = Self {
        force: Vect::<D>::from_array_storage(nalgebra::ArrayStorage([[0.0; D]; 1])),
        cross: Vector3::new(0.0, 0.0, 0.0),
    };
}

/// The parts of a pair's force the energy budget books (kept only when it is tracked).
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

/// Scratch per pair and per particle for one force evaluation. The rolling parts are empty
/// unless a rolling model is selected.
#[derive(Clone, Debug, Default)]
struct Scratch<const D: usize> {
    /// Per pair of the list: the forces, valid only where `touch` is 1 (a pair out of contact
    /// writes one byte, not its zeros, and the gather skips it).
    pair: Vec<PairOut<D>>,
    /// Per pair: the budget's parts of the force, like `pair`; empty when the energy budget
    /// is not tracked.
    pair_parts: Vec<PairParts<D>>,
    /// Per pair: 1 if in contact this evaluation.
    touch: Vec<u8>,
    /// Powers per particle (damping, tangential, cohesion, drag, wall input); empty when the
    /// budget is off.
    part_power: Vec<[f64; 5]>,
    /// Rolling torque M per pair.
    pair_roll: Vec<Vector3<f64>>,
    /// Power taken by the rolling torques, per particle (empty when the budget is off).
    part_roll: Vec<f64>,
    /// The split of the evaluation into tasks (reused storage).
    plan: Plan,
    /// One ring of recent pair results per task ([`crate::schedule`]).
    rings: Vec<Ring<D>>,
    /// Pairs in contact at the previous evaluation (it picks the gather's form).
    touching: f64,
    /// Which form the force pass takes.
    form: ForceForm,
}

/// The form of the force pass ([`Simulation::set_force_form`]). Both give the same bits; only
/// their speed differs.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum ForceForm {
    /// Dense when at least [`DENSE`] of the listed pairs touched at the previous evaluation.
    #[default]
    Auto,
    /// Always the sparse form: the scalar pair kernel, the gather that skips pairs out of
    /// contact.
    Sparse,
    /// The dense form whenever the scene has no rolling model (which always runs sparse): the
    /// batched pair kernel, the rings, the weighted gather.
    Dense,
}

/// Where a task's pair results go in the dense form: its ring, or the full list.
struct Res<'a, const D: usize> {
    out: &'a mut [PairOut<D>],
    parts: &'a mut [PairParts<D>],
}

/// The results of a task's most recent pairs, pair q of the task at `q & mask`: they are read
/// back by the particles of the next blocks while still in cache, instead of streaming a
/// result per pair of the whole list through memory. Pairs a band reads after the walk are
/// copied to the full list as well.
#[derive(Clone, Debug, Default)]
struct Ring<const D: usize> {
    /// Pairs of the task in contact at this evaluation.
    touching: usize,
    out: Vec<PairOut<D>>,
    /// Empty when the energy budget is not tracked.
    parts: Vec<PairParts<D>>,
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
        self.dispatch(RunSteps(n))
    }

    /// Fixes the form of the force pass instead of choosing it by the fraction of pairs in
    /// contact ([`ForceForm::Auto`], the default). For tests and benchmarks: the forms give the
    /// same bits. Not saved with the state.
    pub fn set_force_form(&mut self, form: ForceForm) {
        self.scratch.form = form;
    }

    /// Evaluates the forces of the current state without advancing (LAMMPS `setup`: the
    /// tangential histories are not updated). Called by the first [`Simulation::run`].
    pub fn setup(&mut self) {
        if !self.forces_ready {
            self.dispatch(Setup)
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
        self.rebuild();
        self.compute_forces::<C, R, Dm, N, G, DR>(slots, false);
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
        if !self.forces_ready {
            self.setup_impl::<C, R, Dm, N, G, DR>(slots);
        }
        let dt = self.config.dt;
        for _ in 0..n {
            let moved = self.initial_integrate();
            let t_old = self.time;
            self.step += 1;
            self.time += dt;
            self.account_removed_walls(t_old);
            let search = std::time::Instant::now();
            if moved {
                // The cell grid needs a finite bounding box: a state that blew up since the
                // last check is reported here rather than binned.
                self.check_binnable()?;
                self.rebuild();
            }
            self.neighbors.search_seconds += search.elapsed().as_secs_f64();
            self.compute_forces::<C, R, Dm, N, G, DR>(slots, true);
            self.final_integrate();
            if self.config.check_every > 0 && self.step.is_multiple_of(self.config.check_every) {
                self.check()?;
            }
        }
        self.check()
    }

    fn rebuild(&mut self) {
        let stride = self.wall_stride();
        let rolling = self
            .config
            .rolling
            .is_some_and(|r| r.has_history())
            .then_some(&mut self.wall_rhist);
        self.neighbors
            .rebuild(&mut self.particles, &mut self.wall_hist, stride, rolling);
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
        let moved =
            p.x.par_iter_mut()
                .zip(p.v.par_iter_mut())
                .zip(p.omega.par_iter_mut())
                .zip(p.f.par_iter())
                .zip(p.torque.par_iter())
                .zip(p.mass.par_iter().zip(p.radius.par_iter()))
                .enumerate()
                .with_min_len(MIN_LEN)
                .map(|(a, (((((x, v), w), f), t), (&m, &r)))| {
                    *v += f * (dtf / m);
                    *x += *v * dt;
                    *w += t * (dtf / (INERTIA_FACTOR * r * r * m));
                    limit.is_some_and(|lim| moved_beyond(x, &xb[a], lim))
                })
                .reduce(|| false, |a, b| a || b);
        moved || limit.is_none()
    }

    /// Velocity Verlet second half (LAMMPS `FixNVESphere::final_integrate`).
    fn final_integrate(&mut self) {
        let dtf = 0.5 * self.config.dt;
        let p = &mut self.particles;
        p.v.par_iter_mut()
            .zip(p.omega.par_iter_mut())
            .zip(p.f.par_iter())
            .zip(p.torque.par_iter())
            .zip(p.mass.par_iter().zip(p.radius.par_iter()))
            .with_min_len(MIN_LEN)
            .for_each(|((((v, w), f), t), (&m, &r))| {
                *v += f * (dtf / m);
                *w += t * (dtf / (INERTIA_FACTOR * r * r * m));
            });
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

    /// Force and torque on every particle; `update` = a real step (history and work updated).
    ///
    /// Two kernels: the pair kernel (every pair once: its force on i, n × F_t and the rolling
    /// torque into the pair's [`PairOut`]) and the particle kernel (sums a particle's pairs in
    /// partner-id order, then its walls, gravity and drag, and books the powers). They run
    /// interleaved in cache-sized blocks over contiguous particle ranges, one per task
    /// ([`crate::schedule`]); a particle is summed once all its pairs are done. Storage the
    /// selected slots do not use (rolling torques and histories) is empty and never touched.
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
    ) {
        let np = self.neighbors.pi.len();
        let n = self.particles.len();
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
        let span = self.neighbors.prepare_schedule();
        let budget = self.config.energy_budget;
        // The budget's storage: sized when tracked, emptied (and so never touched) when not.
        let (np_b, n_b) = if budget { (np, n) } else { (0, 0) };
        let s = &mut self.scratch;
        s.pair.resize(np, PairOut::ZERO);
        s.touch.resize(np, 0);
        s.pair_parts.resize(np_b, PairParts::ZERO);
        s.part_power.resize(n_b, [0.0; 5]);
        if R::ACTIVE {
            s.pair_roll.resize(np, Vector3::zeros());
            s.part_roll.resize(n_b, 0.0);
        }
        let tasks = if np < 2 * MIN_LEN {
            1
        } else {
            rayon::current_num_threads().clamp(1, np / MIN_LEN)
        };
        let nl = &mut self.neighbors;
        let (pi, pj) = (&nl.pi, &nl.pj);
        let owner = |k: usize| owner(pi, pj, k);
        // Sparse contact (see DENSE), and always with a rolling model: the scalar pair kernel,
        // results to the full list, and the gather that skips pairs out of contact. Dense: the
        // batched kernel, results to the tasks' rings, and the weighted gather.
        let sparse = R::ACTIVE
            || match s.form {
                ForceForm::Auto => s.touching < DENSE * np as f64,
                ForceForm::Sparse => true,
                ForceForm::Dense => false,
            };
        s.plan.build(owner, np, n, tasks, span);
        s.rings.resize_with(tasks, Ring::default);
        if !sparse {
            s.plan.plan_rings(owner, np, span);
            for (t, ring) in s.rings.iter_mut().enumerate() {
                let len = s.plan.ring_mask[t].wrapping_add(1);
                ring.out.resize(len, PairOut::ZERO);
                ring.parts
                    .resize(if budget { len } else { 0 }, PairParts::ZERO);
            }
        }
        let plan = &s.plan;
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
        let (x, v, omega, radius, mass) = (&*x, &*v, &*omega, &*radius, &*mass);
        let walls = &self.walls;
        let t = self.time;
        let gravity = self.config.gravity;
        let drag = self.config.drag;
        let pair_kernel = |out: &mut PairOut<D>,
                           parts: Option<&mut PairParts<D>>,
                           touch: &mut u8,
                           roll: &mut Vector3<f64>,
                           h: &mut Vect<D>,
                           rh: &mut Vector3<f64>,
                           i: usize,
                           j: usize| {
            let (ri, rj) = (radius[i], radius[j]);
            match Geometry::pair(
                &x[i], &x[j], &v[i], &v[j], &omega[i], &omega[j], ri, rj, mass[i], mass[j],
            ) {
                None => {
                    reset_history(h);
                    *touch = 0;
                    if R::HISTORY {
                        reset_history(rh);
                    }
                }
                Some(g) => {
                    *touch = 1;
                    let it: Interaction<D> = interact(
                        &cp,
                        &slots,
                        &g,
                        || pair_area(g.r, ri, rj),
                        || omega[i] - omega[j],
                        h,
                        rh,
                        dt,
                        update,
                    );
                    *out = PairOut {
                        force: it.force,
                        cross: it.n_cross_ft,
                    };
                    if let Some(parts) = parts {
                        *parts = PairParts {
                            damping: it.damping,
                            tangential: it.tangential,
                            cohesion: it.cohesion,
                        };
                    }
                    if R::ACTIVE {
                        *roll = it.rolling;
                    }
                }
            }
        };
        // The pair kernel in batches ([`contact::batch`]): the touching pairs of `k..k2` (list
        // indices; `k0` is the first pair of `pm`) are gathered LANES at a time, evaluated in
        // structure-of-arrays form and scattered back, with the same bits as `pair_kernel`.
        // Not for rolling models, whose per-contact torque state stays in `pair_kernel`.
        let batch_pairs = |bt: &mut Batch<D>,
                           touch: &mut [u8],
                           hist: &mut [Vect<D>],
                           res: &mut Res<'_, D>,
                           mask: usize,
                           k: usize,
                           k2: usize,
                           k0: usize|
         -> usize {
            let flush = |bt: &mut Batch<D>, hist: &mut [Vect<D>], res: &mut Res<'_, D>| {
                batch::eval(bt, &cp, &slots, dt, update);
                for l in 0..bt.len {
                    let q = bt.slot[l] as usize;
                    let w = q & mask;
                    res.out[w] = PairOut {
                        force: Vect::<D>::from_fn(|c, _| bt.force[c][l]),
                        cross: Vector3::from_fn(|c, _| bt.cross[c][l]),
                    };
                    if let Some(parts) = res.parts.get_mut(w) {
                        *parts = PairParts {
                            damping: Vect::<D>::from_fn(|c, _| bt.damping[c][l]),
                            tangential: Vect::<D>::from_fn(|c, _| bt.tangential[c][l]),
                            cohesion: Vect::<D>::from_fn(|c, _| bt.cohesion[c][l]),
                        };
                    }
                    hist[q] = Vect::<D>::from_fn(|c, _| bt.s[c][l]);
                }
                bt.len = 0;
            };
            let mut touching = 0;
            for kk in k..k2 {
                let q = kk - k0;
                let (i, j) = (pi[kk] as usize, pj[kk] as usize);
                // Geometry::pair's test, on the same values.
                let del = x[i] - x[j];
                let rsq = del.norm_squared();
                let radsum = radius[i] + radius[j];
                // Not `rsq < radsum²`: a NaN goes on to the law, as in Geometry::pair.
                let hit = !matches!(
                    rsq.partial_cmp(&(radsum * radsum)),
                    Some(std::cmp::Ordering::Greater | std::cmp::Ordering::Equal)
                );
                touch[q] = hit as u8;
                touching += hit as usize;
                if !hit {
                    reset_history(&mut hist[q]);
                    continue;
                }
                let l = bt.len;
                bt.slot[l] = q as u32;
                bt.rsq[l] = rsq;
                let vr = v[i] - v[j];
                let h = &hist[q];
                for c in 0..D {
                    bt.del[c][l] = del[c];
                    bt.vr[c][l] = vr[c];
                    bt.s[c][l] = h[c];
                }
                for c in 0..3 {
                    bt.wi[c][l] = omega[i][c];
                    bt.wj[c][l] = omega[j][c];
                }
                (bt.ri[l], bt.rj[l]) = (radius[i], radius[j]);
                (bt.mi[l], bt.mj[l]) = (mass[i], mass[j]);
                bt.len += 1;
                if bt.len == LANES {
                    flush(bt, hist, res);
                }
            }
            if bt.len > 0 {
                flush(bt, hist, res);
            }
            touching
        };
        let gather = GatherIn {
            entries: &nl.entries,
            offsets: &nl.offsets,
            walls,
            t,
            dt,
            cp,
            x,
            v,
            omega,
            radius,
            mass,
            update,
            budget,
            skip_untouched: sparse,
        };
        let part_kernel =
            |a: usize, view: &PairsView<'_, D>, out: &mut PartsMut<'_, D>, q: usize| {
                let wh = &mut out.wh[q * stride..(q + 1) * stride];
                let whr: &mut [Vector3<f64>] = if R::HISTORY {
                    &mut out.whr[q * stride..(q + 1) * stride]
                } else {
                    &mut []
                };
                let ContactSum {
                    mut f,
                    mut torque,
                    troll,
                    fd,
                    ft,
                    fc,
                    wall_in,
                } = contact_sum(&gather, view, &slots, a, wh, whr);
                let r = radius[a];
                let mut f_drag = Vect::<D>::zeros();
                if G {
                    if let Some(gr) = &gravity {
                        f += gr.force(mass[a]);
                    }
                }
                if DR {
                    if let Some(dr) = &drag {
                        f_drag = dr.force(r, &v[a]);
                        f += f_drag;
                    }
                }
                let torque_t = torque;
                if R::ACTIVE {
                    torque += troll;
                }
                out.f[q] = f;
                out.torque[q] = torque;
                if update && budget {
                    // Powers at the full-step velocity v_n = v_{n-1/2} + ½Δt F_n/m: with it the
                    // booked work telescopes exactly with velocity Verlet's kinetic energy.
                    let dtf = 0.5 * dt;
                    let m = mass[a];
                    let v_full = v[a] + f * (dtf / m);
                    let w_full = omega[a] + torque * (dtf / (INERTIA_FACTOR * r * r * m));
                    out.pp[q] = [
                        -fd.dot(&v_full),
                        -(ft.dot(&v_full) + torque_t.dot(&w_full)),
                        -fc.dot(&v_full),
                        -f_drag.dot(&v_full),
                        wall_in,
                    ];
                    if R::ACTIVE {
                        out.proll[q] = -troll.dot(&w_full);
                    }
                }
            };
        // Sums the particles from `g` up to `e` (of the range starting at `a0`), whose pairs
        // are all done; both walks call it after each block.
        let sum_done = |g: &mut usize,
                        e: usize,
                        a0: usize,
                        view: &PairsView<'_, D>,
                        po: &mut PartsMut<'_, D>| {
            while *g < e {
                part_kernel(*g, view, po, *g - a0);
                *g += 1;
            }
        };
        // Phase 1: each range walks its particles block by block: the pairs the block owns, then
        // the block's interior particles, whose pairs are all done. The sparse form: the scalar
        // kernel, each result to the full list.
        let walk_sparse =
            |task: usize, pm: PairsMut<'_, D>, mut po: PartsMut<'_, D>, _: &mut Ring<D>| {
                let (a0, a1) = (plan.parts[task], plan.parts[task + 1]);
                let (k0, k1) = (plan.pairs[task], plan.pairs[task + 1]);
                let (mut e, mut k, mut g) = (a0, k0, plan.interior[task]);
                let (mut no_roll, mut no_rh) = (Vector3::zeros(), Vector3::zeros());
                while e < a1 {
                    let e2 = (e + BLOCK).min(a1);
                    let k2 = Plan::first_owned(owner, k, k1, e2);
                    for kk in k..k2 {
                        let q = kk - k0;
                        let roll = if R::ACTIVE {
                            &mut pm.roll[q]
                        } else {
                            &mut no_roll
                        };
                        let rh = if R::HISTORY {
                            &mut pm.rhist[q]
                        } else {
                            &mut no_rh
                        };
                        pair_kernel(
                            &mut pm.out[q],
                            pm.parts.get_mut(q),
                            &mut pm.touch[q],
                            roll,
                            &mut pm.hist[q],
                            rh,
                            pi[kk] as usize,
                            pj[kk] as usize,
                        );
                    }
                    k = k2;
                    e = e2;
                    // Every particle before e now has all its pairs done.
                    if g < e {
                        let view = PairsView {
                            out: pm.out,
                            parts: pm.parts,
                            touch: pm.touch,
                            roll: pm.roll,
                            base: k0,
                            mask: usize::MAX,
                        };
                        sum_done(&mut g, e, a0, &view, &mut po);
                    }
                }
            };
        // The dense form (no rolling model): the batched kernel, the results to the task's ring
        // (and those a band reads to the full list as well).
        let walk_dense = |task: usize,
                          pm: PairsMut<'_, D>,
                          mut po: PartsMut<'_, D>,
                          ring: &mut Ring<D>| {
            let (a0, a1) = (plan.parts[task], plan.parts[task + 1]);
            let (k0, k1) = (plan.pairs[task], plan.pairs[task + 1]);
            let (mut e, mut k, mut g) = (a0, k0, plan.interior[task]);
            let mask = plan.ring_mask[task];
            // Pairs a band reads (list indices outside head..tail) also go to the full list.
            let (head, tail) = (plan.head[task] - k0, plan.tail[task] - k0);
            let PairsMut {
                out,
                parts,
                touch,
                hist,
                ..
            } = pm;
            // The pair results go to the ring, or straight to the full list when the ring
            // would be no smaller (mask = usize::MAX).
            let (mut res, mut keep) = if mask == usize::MAX {
                (Res { out, parts }, None)
            } else {
                let r = Res {
                    out: &mut ring.out[..],
                    parts: &mut ring.parts[..],
                };
                (r, Some(Res { out, parts }))
            };
            let mut bt = Batch::<D>::default();
            let mut touching = 0;
            while e < a1 {
                let e2 = (e + BLOCK).min(a1);
                let k2 = Plan::first_owned(owner, k, k1, e2);
                touching += batch_pairs(&mut bt, touch, hist, &mut res, mask, k, k2, k0);
                // Keep what a band will read.
                if let Some(full) = keep.as_mut() {
                    for q in (k - k0..head.min(k2 - k0)).chain(tail.max(k - k0)..k2 - k0) {
                        let w = q & mask;
                        full.out[q] = res.out[w];
                        if let (Some(to), Some(from)) = (full.parts.get_mut(q), res.parts.get(w)) {
                            *to = *from;
                        }
                    }
                }
                k = k2;
                e = e2;
                // Every particle before e now has all its pairs done.
                if g < e {
                    let view = PairsView {
                        out: res.out,
                        parts: res.parts,
                        touch,
                        roll: &[],
                        base: k0,
                        mask,
                    };
                    sum_done(&mut g, e, a0, &view, &mut po);
                }
            }
            ring.touching = touching;
        };
        let rhist: &mut [Vector3<f64>] = if R::HISTORY { &mut nl.rhist } else { &mut [] };
        let pairs = PairsMut {
            out: &mut s.pair,
            parts: &mut s.pair_parts,
            touch: &mut s.touch,
            roll: if R::ACTIVE { &mut s.pair_roll } else { &mut [] },
            hist: &mut nl.hist,
            rhist,
        };
        let mut parts = PartsMut {
            f,
            torque,
            wh: &mut self.wall_hist,
            whr: if R::HISTORY {
                &mut self.wall_rhist
            } else {
                &mut []
            },
            pp: &mut s.part_power,
            proll: if R::ACTIVE { &mut s.part_roll } else { &mut [] },
            stride,
        };
        let tasks = plan.tasks();
        if sparse {
            let rings = &mut s.rings;
            schedule::for_ranges(plan, 0, tasks, pairs, parts.reborrow(), rings, &walk_sparse);
            if !R::ACTIVE {
                // The touching pairs, for the next evaluation's choice of form.
                s.touching = s.touch.iter().map(|&t| u64::from(t)).sum::<u64>() as f64;
            }
        } else {
            let rings = &mut s.rings;
            schedule::for_ranges(plan, 0, tasks, pairs, parts.reborrow(), rings, &walk_dense);
            s.touching = s.rings.iter().map(|r| r.touching as f64).sum();
        }
        // Phase 2: the bands, whose partners may lie in another range, now that every pair is
        // done.
        let view = PairsView {
            out: &s.pair,
            parts: &s.pair_parts,
            touch: &s.touch,
            roll: &s.pair_roll,
            base: 0,
            mask: usize::MAX,
        };
        let band = |a0: usize, mut po: PartsMut<'_, D>| {
            for q in 0..po.f.len() {
                part_kernel(a0 + q, &view, &mut po, q);
            }
        };
        schedule::for_bands(&plan.bands, 0, parts, &band);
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

    /// Largest and mean overlap δ/R over the touching pairs and wall contacts.
    pub fn overlap_stats(&self) -> (f64, f64) {
        let p = &self.particles;
        let nl = &self.neighbors;
        let (mut max, mut sum, mut count) = (0.0f64, 0.0, 0usize);
        for k in 0..nl.pi.len() {
            let (i, j) = (nl.pi[k] as usize, nl.pj[k] as usize);
            let delta = self.pair_overlap(k);
            if delta > 0.0 {
                let ratio = delta / p.radius[i].min(p.radius[j]);
                max = max.max(ratio);
                sum += ratio;
                count += 1;
            }
        }
        for wall in self.walls.iter().filter(|w| w.active(self.time)) {
            for a in 0..p.len() {
                if let Some(wc) = wall.contact(&p.x[a], p.radius[a], self.time) {
                    let ratio = (p.radius[a] - wc.r) / p.radius[a];
                    max = max.max(ratio);
                    sum += ratio;
                    count += 1;
                }
            }
        }
        (max, if count > 0 { sum / count as f64 } else { 0.0 })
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
        let (max, _) = self.overlap_stats();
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

/// Read-only inputs of [`contact_sum`].
struct GatherIn<'a, const D: usize> {
    entries: &'a [u32],
    offsets: &'a [u32],
    walls: &'a [Wall<D>],
    t: f64,
    dt: f64,
    cp: ContactParams,
    x: &'a [Vect<D>],
    v: &'a [Vect<D>],
    omega: &'a [Vector3<f64>],
    radius: &'a [f64],
    mass: &'a [f64],
    update: bool,
    /// Whether the energy budget is tracked (the force parts and the wall power summed).
    budget: bool,
    /// Skip the pairs out of contact with a branch instead of weighting them by 0: cheaper
    /// when most listed pairs are out of contact (the branch is then mostly predicted, and
    /// their results need not be loaded). Either way gives the same bits.
    skip_untouched: bool,
}

/// The pair results a particle kernel reads: pairs `base..base + out.len()` of the list.
struct PairsView<'a, const D: usize> {
    out: &'a [PairOut<D>],
    /// Empty when the energy budget is not tracked.
    parts: &'a [PairParts<D>],
    touch: &'a [u8],
    /// Empty without a rolling model.
    roll: &'a [Vector3<f64>],
    /// Pair k's touch flag is `touch[k - base]`, its results `out[(k - base) & mask]` (the
    /// walk's ring, or the full list with mask = usize::MAX).
    base: usize,
    mask: usize,
}

/// Per-pair storage of a contiguous run of pairs (the unused rolling arrays empty).
struct PairsMut<'a, const D: usize> {
    out: &'a mut [PairOut<D>],
    parts: &'a mut [PairParts<D>],
    touch: &'a mut [u8],
    roll: &'a mut [Vector3<f64>],
    hist: &'a mut [Vect<D>],
    rhist: &'a mut [Vector3<f64>],
}

impl<const D: usize> Split for PairsMut<'_, D> {
    fn split_at(self, at: usize) -> (Self, Self) {
        let (o0, o1) = self.out.split_at_mut(at);
        let (b0, b1) = split_used(self.parts, at);
        let (t0, t1) = self.touch.split_at_mut(at);
        let (r0, r1) = split_used(self.roll, at);
        let (h0, h1) = self.hist.split_at_mut(at);
        let (q0, q1) = split_used(self.rhist, at);
        (
            Self {
                out: o0,
                parts: b0,
                touch: t0,
                roll: r0,
                hist: h0,
                rhist: q0,
            },
            Self {
                out: o1,
                parts: b1,
                touch: t1,
                roll: r1,
                hist: h1,
                rhist: q1,
            },
        )
    }
}

/// Per-particle outputs of a contiguous run of particles (the unused rolling arrays empty).
struct PartsMut<'a, const D: usize> {
    f: &'a mut [Vect<D>],
    torque: &'a mut [Vector3<f64>],
    /// Wall histories, `stride` per particle.
    wh: &'a mut [Vect<D>],
    whr: &'a mut [Vector3<f64>],
    pp: &'a mut [[f64; 5]],
    proll: &'a mut [f64],
    stride: usize,
}

impl<const D: usize> PartsMut<'_, D> {
    fn reborrow(&mut self) -> PartsMut<'_, D> {
        PartsMut {
            f: self.f,
            torque: self.torque,
            wh: self.wh,
            whr: self.whr,
            pp: self.pp,
            proll: self.proll,
            stride: self.stride,
        }
    }
}

impl<const D: usize> Split for PartsMut<'_, D> {
    fn split_at(self, at: usize) -> (Self, Self) {
        let st = self.stride;
        let (f0, f1) = self.f.split_at_mut(at);
        let (t0, t1) = self.torque.split_at_mut(at);
        let (w0, w1) = self.wh.split_at_mut(at * st);
        let (r0, r1) = split_used(self.whr, at * st);
        let (p0, p1) = split_used(self.pp, at);
        let (q0, q1) = split_used(self.proll, at);
        (
            Self {
                f: f0,
                torque: t0,
                wh: w0,
                whr: r0,
                pp: p0,
                proll: q0,
                stride: st,
            },
            Self {
                f: f1,
                torque: t1,
                wh: w1,
                whr: r1,
                pp: p1,
                proll: q1,
                stride: st,
            },
        )
    }
}

/// `v.split_at_mut(at)`, or two empty slices for an unused (empty) array.
fn split_used<T>(v: &mut [T], at: usize) -> (&mut [T], &mut [T]) {
    v.split_at_mut(if v.is_empty() { 0 } else { at })
}

/// The contacts of one particle, summed: pairs in partner-id order, then the walls in order.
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

/// Sums the contacts of particle `a` (pair forces from the pair pass, then its wall contacts,
/// updating its wall histories `wh` and wall rolling histories `whr`). Generic over the contact
/// slots only and kept out of line, so that the particle pass's gravity/drag instances share it:
/// it is compiled once per contact law.
#[inline(never)]
fn contact_sum<const D: usize, C: Cohesion, R: Rolling, Dm: Damping, N: NormalLaw>(
    gi: &GatherIn<'_, D>,
    pv: &PairsView<'_, D>,
    slots: &Slots<C, R, Dm, N>,
    a: usize,
    wh: &mut [Vect<D>],
    whr: &mut [Vector3<f64>],
) -> ContactSum<D> {
    let (x, v, omega, mass) = (gi.x, gi.v, gi.omega, gi.mass);
    let (t, dt, cp) = (gi.t, gi.dt, gi.cp);
    let mut f = Vect::<D>::zeros();
    let mut cross = Vector3::zeros();
    // Parts of the force, for the energy budget.
    let mut fd = Vect::<D>::zeros();
    let mut ft = Vect::<D>::zeros();
    let mut fc = Vect::<D>::zeros();
    // Rolling torque on this particle (only with a rolling model).
    let mut troll = Vector3::zeros();
    let pairs = &gi.entries[gi.offsets[a] as usize..gi.offsets[a + 1] as usize];
    if gi.skip_untouched {
        for &e in pairs {
            let k = (e & !J_ROLE) as usize - pv.base;
            // A pair out of contact adds nothing (its PairOut is stale, not zero).
            if pv.touch[k] == 0 {
                continue;
            }
            let k = k & pv.mask;
            let o = &pv.out[k];
            if e & J_ROLE != 0 {
                f -= o.force;
                if R::ACTIVE {
                    troll += pv.roll[k];
                }
                if gi.budget {
                    let b = &pv.parts[k];
                    fd -= b.damping;
                    ft -= b.tangential;
                    fc -= b.cohesion;
                }
            } else {
                f += o.force;
                if R::ACTIVE {
                    troll -= pv.roll[k];
                }
                if gi.budget {
                    let b = &pv.parts[k];
                    fd += b.damping;
                    ft += b.tangential;
                    fc += b.cohesion;
                }
            }
            cross += o.cross;
        }
    } else {
        // Branch-free, the same sums: the partner's side weighted by −1 (f + (−1)·x is f − x
        // exactly), a pair out of contact by 0 (its results are stale but finite, and ±0 added
        // to a sum that starts at +0 changes no bit). In a dense packing the roles and the
        // touching pattern are data-dependent branches that a CPU mispredicts; the stale
        // results come from the ring, in cache.
        for &e in pairs {
            let k = (e & !J_ROLE) as usize - pv.base;
            let on = f64::from(pv.touch[k]);
            let sgn = if e & J_ROLE != 0 { -on } else { on };
            let k = k & pv.mask;
            let o = &pv.out[k];
            f += o.force * sgn;
            cross += o.cross * on;
            if R::ACTIVE {
                troll -= pv.roll[k] * sgn;
            }
            if gi.budget {
                let b = &pv.parts[k];
                fd += b.damping * sgn;
                ft += b.tangential * sgn;
                fc += b.cohesion * sgn;
            }
        }
    }
    let r = gi.radius[a];
    let mut torque = cross * -r;
    let mut wall_in = 0.0;
    for (w, wall) in gi.walls.iter().enumerate() {
        let h = &mut wh[w];
        let mut no_rh = Vector3::zeros();
        let rh = if R::HISTORY { &mut whr[w] } else { &mut no_rh };
        let contact = if wall.active(t) {
            wall.contact(&x[a], r, t).and_then(|wc| {
                Geometry::wall(
                    wc.n, wc.r, &v[a], &wc.v_wall, &omega[a], r, wc.r_eff, mass[a],
                )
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
        let cpw = ContactParams {
            mu: wall.friction.unwrap_or(cp.mu),
            limit_damping: wall.limit_damping.unwrap_or(cp.limit_damping),
            ..cp
        };
        let it = interact(
            &cpw,
            slots,
            &g,
            || wall_area(wc.r, r),
            || omega[a],
            h,
            rh,
            dt,
            gi.update,
        );
        f += it.force;
        torque -= it.n_cross_ft * r;
        if R::ACTIVE {
            troll -= it.rolling;
        }
        if gi.budget {
            fd += it.damping;
            ft += it.tangential;
            fc += it.cohesion;
            // A moving wall's elastic push does work F_el · v_wall (energy module doc).
            let f_el = it.force - it.damping - it.tangential - it.cohesion;
            wall_in += f_el.dot(&wc.v_wall);
        }
    }
    ContactSum {
        f,
        torque,
        troll,
        fd,
        ft,
        fc,
        wall_in,
    }
}

/// Resets the history of a contact that is out of contact to +0, writing only when it is not
/// +0 already: most listed pairs and most particle–wall rows stay out of contact, and
/// rewriting their zeros every step would stream those arrays through memory.
#[inline(always)]
fn reset_history<const K: usize>(h: &mut Vect<K>) {
    if h.iter().any(|c| c.to_bits() != 0) {
        *h = Vect::<K>::zeros();
    }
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
