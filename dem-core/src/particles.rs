//! Particle state as separate arrays (structure of arrays), re-sorted by cell when the neighbour
//! list finds a re-sort due ([`crate::neighbor`]).
//!
//! Every array is plain data (serde), so a sub-domain's particles can be packed and sent
//! (SPEC §5) and a run can be checkpointed. `id` is the particle's identity: indices change at
//! each re-sort, ids never do.

use crate::vector::Vect;
use nalgebra::Vector3;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

/// The particles of one (sub-)domain.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Particles<const D: usize> {
    /// Stable identity (0-based).
    pub id: Vec<u32>,
    /// Centre positions (m).
    pub x: Vec<Vect<D>>,
    /// Velocities (m/s).
    pub v: Vec<Vect<D>>,
    /// Angular velocities (rad/s); only z is non-zero in 2D.
    pub omega: Vec<Vector3<f64>>,
    /// Forces from the last evaluation (N). Within a `Simulation::run` they are stored only
    /// at the run's last step and at a check's (the others take the next step's first half in
    /// the same pass, `sim.rs`): between runs they are the last step's (after a run that ended
    /// with an error, unspecified: the state is not finite then).
    pub f: Vec<Vect<D>>,
    /// Torques from the last evaluation (N·m), stored as `f` is.
    pub torque: Vec<Vector3<f64>>,
    /// Radii (m).
    pub radius: Vec<f64>,
    /// Masses (kg): spheres, 4/3 π R³ ρ, also in 2D (LAMMPS `dimension 2`, atom_style sphere).
    pub mass: Vec<f64>,
}

impl<const D: usize> Particles<D> {
    /// Number of particles.
    pub fn len(&self) -> usize {
        self.x.len()
    }

    /// True when there are no particles.
    pub fn is_empty(&self) -> bool {
        self.x.is_empty()
    }

    /// Appends a sphere of density `density` at rest.
    pub fn push(&mut self, x: Vect<D>, radius: f64, density: f64) {
        self.id.push(self.x.len() as u32);
        self.x.push(x);
        self.v.push(Vect::<D>::zeros());
        self.omega.push(Vector3::zeros());
        self.f.push(Vect::<D>::zeros());
        self.torque.push(Vector3::zeros());
        self.radius.push(radius);
        self.mass.push(sphere_mass(radius, density));
    }

    /// Reorders every array so that new index k holds old index `perm[k]`.
    pub fn permute(&mut self, perm: &[u32]) {
        fn apply<T: Copy + Send + Sync>(v: &mut Vec<T>, perm: &[u32]) {
            let old = std::mem::take(v);
            *v = perm
                .par_iter()
                .with_min_len(4096)
                .map(|&k| old[k as usize])
                .collect();
        }
        apply(&mut self.id, perm);
        apply(&mut self.x, perm);
        apply(&mut self.v, perm);
        apply(&mut self.omega, perm);
        apply(&mut self.f, perm);
        apply(&mut self.torque, perm);
        apply(&mut self.radius, perm);
        apply(&mut self.mass, perm);
    }

    /// Largest radius (0 for no particles).
    pub fn max_radius(&self) -> f64 {
        self.radius.iter().copied().fold(0.0, f64::max)
    }

    /// Index of each id: `index_of()[id] = index`.
    pub fn index_of(&self) -> Vec<u32> {
        let mut idx = vec![u32::MAX; self.len()];
        for (k, &id) in self.id.iter().enumerate() {
            idx[id as usize] = k as u32;
        }
        idx
    }
}

/// Mass of a sphere, 4/3 π R³ ρ (kg).
pub fn sphere_mass(radius: f64, density: f64) -> f64 {
    4.0 / 3.0 * std::f64::consts::PI * radius.powi(3) * density
}

/// Moment of inertia factor of a solid sphere: I = 2/5 m R² (LAMMPS `fix nve/sphere`, also in 2D).
pub const INERTIA_FACTOR: f64 = 0.4;
