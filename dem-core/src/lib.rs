//! dem-core: a soft-sphere discrete element method ("molecular dynamics" in the source paper)
//! in 2D and 3D, with the physics of LAMMPS `pair_style gran/hertz/history`, `fix wall/gran` and
//! `fix nve/sphere`, so that runs compare with LAMMPS and LIGGGHTS number for number.
//!
//! - [`contact`]: the contact geometry and the sub-model slots (Hertz or Hooke, tangential history,
//!   rolling); [`effects`]: gravity, Stokes drag, SJKR cohesion — each its own file.
//! - [`walls`]: planes, gates, the tube; [`neighbor`]: cell + Verlet list; [`sim`]: the step.
//! - [`packing`]: deterministic particle generation and settling; [`timestep`]: dt bounds;
//!   [`energy`]: the energy budget.
//!
//! All state is plain serde data (checkpoints, and later MPI sub-domains: SPEC §5).
#![warn(missing_docs)]

pub mod contact;
pub mod effects;
pub mod energy;
pub mod error;
pub mod neighbor;
pub mod packing;
pub mod particles;
pub mod rng;
mod scatter;
pub mod schedule;
pub mod sim;
pub mod timestep;
mod touching;
pub mod vector;
pub mod walls;

/// Revision of the physics: bumped by hand whenever a change alters simulated results beyond
/// round-off (a force law, the integrator, the neighbour order). Caches of finished runs are
/// keyed by it, so results computed by older physics are not reused.
pub const PHYSICS_REVISION: u32 = 1;

pub use error::DemError;
pub use particles::Particles;
pub use sim::{ForceForm, SimConfig, Simulation};
pub use vector::Vect;
