//! Moriguchi's CIP (constrained interpolation profile) solver for 2D viscous and Bingham
//! free-surface flow on a fixed Eulerian grid (SPEC §3): the geomaterial (φ = 1) and the air
//! above it (φ = 0) on one staggered grid, one pressure equation over the whole box.
//!
//! - [`grid`]: the MAC layout, indexing, wall ghosts, bilinear sampling.
//! - [`cip`]: 1D and 2D (type A) CIP advection with the derivative update of C-CUP;
//!   [`csl2`]: the exactly conservative CIP-CSL2 for φ.
//! - [`bingham`]: the apparent viscosity η' = min(η₀ + τ_y/γ̇, η_max), τ_y = c + p tan φ_f.
//! - [`viscous`]: implicit viscous step (SPD, CG + block multigrid); [`pressure`]:
//!   variable-density projection (CG + multigrid); [`multigrid`]: the aggregation V-cycle;
//!   [`pcg`]: CG with fixed-order reductions, and IC(0)/MIC(0).
//! - [`solver`]: [`Cip`], the C-CUP step; [`output`]: free surface, h(x), front, mass,
//!   kinetic energy, cell fields for VTK.
//!
//! ```
//! use cip_reference::{Cip, CipConfig, Rect};
//!
//! // a 0.4 m × 0.2 m block of Newtonian fluid at rest in a 1 m × 0.5 m box, 5 cm cells
//! let config = CipConfig { lx: 1.0, ly: 0.5, dx: 0.05, cohesion: 0.0, eta0: 10.0, ..Default::default() };
//! let mut cip = Cip::with_rectangles(config, &[Rect { x0: 0.0, x1: 0.4, y0: 0.0, y1: 0.2 }])?;
//! let info = cip.step()?;
//! assert!(info.mass_error.abs() < 1e-3);
//! let h = cip.height_profile(0.1);
//! assert!((h.h[0] - 0.2).abs() < 1e-3);
//! # Ok::<(), cip_reference::CipError>(())
//! ```
//!
//! **Choices where the SPEC is silent** (each switchable in [`CipConfig`]): quasi-monotone
//! CIP for u, v and φ, and the bound-limited ([0, 1]) profile for φ by CIP-CSL2 (`monotone`, on:
//! without it the air's corner jets grow until the run fails, and CSL2's φ overshoots grow
//! where the flow converges); air viscosity 0.1 Pa·s (`eta_air`: damps those jets, which otherwise set Δt);
//! pressure gauge p = 0 at the top-left cell; η' evaluated where each stress lives (cells
//! for τ_xx, τ_yy, vertices for τ_xy) with the harmonic mean over the cells at a vertex;
//! C-CUP derivative update by central differences; the Jacobian of the departure map for
//! the derivatives' non-advective terms.
//!
//! **Determinism.** Every kernel computes each node alone; reductions (dot products) sum
//! fixed blocks serially; the multigrid smoother reads only values of the other colour.
//! 1, 2 and 3 threads give the same bits, and a serde checkpoint restarts bit-identically
//! (tested).
//!
//! **State.** [`Cip`] is plain serde data (checkpoints); its work space is rebuilt on the
//! first step after deserialisation.
#![warn(missing_docs)]

pub mod bingham;
pub mod cip;
pub mod config;
pub mod csl2;
pub mod error;
pub mod grid;
pub mod multigrid;
pub mod output;
pub mod pcg;
pub mod pressure;
pub mod solver;
pub mod verification;
pub mod viscous;

/// Revision of the CIP's numerics: bumped by hand whenever a change alters simulated results
/// beyond round-off (2: the bound-limited CIP-CSL2 profile under `monotone`). Caches of finished
/// CIP runs are keyed by it, so results of older numerics are not reused.
pub const PHYSICS_REVISION: u32 = 2;

pub use config::{Boundary, CipConfig};
pub use error::CipError;
pub use grid::Grid;
pub use output::{CellFields, HeightProfile};
pub use solver::{Cip, PhaseSeconds, PhiState, Rect, StepInfo};

/// Runs `f` compiled for the widest instruction set this CPU has (`pulp`'s run-time dispatch:
/// AVX-512 or AVX2 on an x86-64 that has it, else the baseline SSE2), so that the loops
/// inlined into it vectorise eight or four f64 wide instead of two. The same bits on every
/// CPU: Rust never contracts a * b + c into a fused multiply-add by itself, and each lane does
/// the scalar operations in the scalar order. For the hot passes of the solves (the smoother,
/// the residual, the matrix product), and the harness's memory-rate reference. The CPU is
/// asked once per process.
#[inline(always)]
pub fn wide<R>(f: impl FnOnce() -> R) -> R {
    struct Op<F>(F);
    impl<R, F: FnOnce() -> R> pulp::WithSimd for Op<F> {
        type Output = R;
        #[inline(always)]
        fn with_simd<S: pulp::Simd>(self, _: S) -> R {
            (self.0)()
        }
    }
    static ARCH: std::sync::LazyLock<pulp::Arch> = std::sync::LazyLock::new(pulp::Arch::new);
    ARCH.dispatch(Op(f))
}

/// Uniform numbers in [0, 1) for the unit tests' random inputs: Marsaglia's xorshift64
/// (J. Stat. Softw. 8 (2003), shifts 13, 7, 17), the top 53 bits of each state.
#[cfg(test)]
pub(crate) fn xorshift(seed: u64) -> impl FnMut() -> f64 {
    let mut s = seed;
    move || {
        s ^= s << 13;
        s ^= s >> 7;
        s ^= s << 17;
        (s >> 11) as f64 / (1u64 << 53) as f64
    }
}
