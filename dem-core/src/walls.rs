//! Walls: planes (floor, box sides, a gate removed at a given time) and a vertical cylinder
//! (the sand-column tube) that can be removed at a given time or lifted at a given speed.
//!
//! Every wall uses the same Hertz + history contact law as the particles, with the sphere
//! against an infinite mass: m_eff = m_i (LAMMPS `fix wall/gran hertz/history`).
//! - plane: R_eff = R; the normal is the wall's inward normal; d = (x − p)·n, overlap R − d.
//! - cylinder (3D, axis along z through (c_x, c_y), particles inside): the contact normal points
//!   from the wall to the axis. LAMMPS 2021 treats the tube as a curved wall of radius
//!   r_wall = −2 R_c (`fix_wall_gran.cpp`: "rwall = −2r_c if inside cylinder"), so
//!   R_eff = R r_wall/(r_wall + R) = 2 R_c R/(2 R_c − R), about 1 % above R for R/R_c = 0.02:
//!   [`Curvature::Lammps`]. The exact concave Hertz radius is R_c R/(R_c − R): [`Curvature::Exact`].
//! - lifting: the tube spans [z_lo, z_hi] and both rise at `speed` from `start`; it touches only
//!   particles whose centre lies within its span (its rim is not modelled). The wall velocity
//!   enters the relative velocity of the contact.

use crate::contact::ContactParams;
use crate::vector::Vect;
use serde::{Deserialize, Serialize};

/// Which curved-wall radius a cylinder uses in the Hertz factor.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Curvature {
    /// LAMMPS 2021 parity: r_wall = −2 R_c.
    #[default]
    Lammps,
    /// The concave-contact Hertz radius R_c R/(R_c − R).
    Exact,
}

/// Geometry of a wall.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub enum WallShape<const D: usize> {
    /// Half-space boundary through `point` with unit inward `normal`.
    Plane {
        /// A point on the plane (m).
        point: Vect<D>,
        /// Unit normal pointing into the region where particles live.
        normal: Vect<D>,
    },
    /// Vertical (z-axis) cylinder with particles inside; 3D only.
    Cylinder {
        /// Axis position (x, y) (m).
        center: [f64; 2],
        /// Inner radius R_c (m).
        radius: f64,
        /// Lower end of the tube at t = 0 (m).
        z_lo: f64,
        /// Upper end of the tube at t = 0 (m).
        z_hi: f64,
        /// Curved-wall radius convention.
        curvature: Curvature,
    },
}

/// Vertical lift of a wall: it starts moving at `start` with velocity `speed` along +z (+y in 2D).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Lift {
    /// Time the lift starts (s).
    pub start: f64,
    /// Lift speed (m/s).
    pub speed: f64,
}

impl<const D: usize> WallShape<D> {
    /// A lower bound of the gap between the surface of a sphere (centre `x`, radius `radius`)
    /// and the wall: the plane's d − R; the tube's R_c − ρ − R, its ends ignored (a sphere
    /// beyond them touches nothing, so the bound holds). No contact is possible while it is
    /// positive ([`WallAt::contact`] asks d < R, R_c − ρ < R): what the walls' Verlet list
    /// (`neighbor::WallNear`) keeps its candidates by. NaN for a non-finite centre.
    #[inline]
    pub fn gap(&self, x: &Vect<D>, radius: f64) -> f64 {
        match self {
            WallShape::Plane { point, normal } => (x - point).dot(normal) - radius,
            WallShape::Cylinder {
                center, radius: rc, ..
            } => {
                let (ex, ey) = (x[0] - center[0], x[1] - center[1]);
                rc - (ex * ex + ey * ey).sqrt() - radius
            }
        }
    }
}

/// A wall with its schedule.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Wall<const D: usize> {
    /// Name used in reports and errors.
    pub name: String,
    /// Geometry.
    pub shape: WallShape<D>,
    /// Friction coefficient against this wall; `None` uses the material's μ.
    pub friction: Option<f64>,
    /// `limit_damping` against this wall; `None` uses the material's setting. LAMMPS 2021
    /// applies `limit_damping` to the pair style only (`fix wall/gran` rejects the keyword), so
    /// LAMMPS parity with a limited material needs `Some(false)` here.
    pub limit_damping: Option<bool>,
    /// The wall disappears at this time (a gate, an instantly removed tube).
    pub remove_at: Option<f64>,
    /// The wall is lifted (a tube pulled up).
    pub lift: Option<Lift>,
}

/// One sphere–wall contact candidate: normal (wall → particle), distance, R_eff, wall velocity.
#[derive(Clone, Copy, Debug)]
pub struct WallContact<const D: usize> {
    /// Unit normal from the wall towards the particle centre.
    pub n: Vect<D>,
    /// Distance from the wall surface to the centre (m).
    pub r: f64,
    /// Effective radius in the Hertz factor (m).
    pub r_eff: f64,
    /// Velocity of the wall surface (m/s).
    pub v_wall: Vect<D>,
}

impl<const D: usize> Wall<D> {
    /// A permanent wall with the material's friction and damping settings.
    pub fn new(name: impl Into<String>, shape: WallShape<D>) -> Self {
        Self {
            name: name.into(),
            shape,
            friction: None,
            remove_at: None,
            lift: None,
            limit_damping: None,
        }
    }

    /// A permanent plane through `point` with inward normal `normal` (normalised here).
    pub fn plane(name: impl Into<String>, point: Vect<D>, normal: Vect<D>) -> Self {
        Self::new(
            name,
            WallShape::Plane {
                point,
                normal: normal.normalize(),
            },
        )
    }

    /// Whether the wall exists at time `t`.
    #[inline]
    pub fn active(&self, t: f64) -> bool {
        self.remove_at.is_none_or(|tr| t < tr)
    }

    /// Vertical offset and velocity of a lifted wall at time `t`.
    #[inline]
    pub(crate) fn lift_state(&self, t: f64) -> (f64, f64) {
        match self.lift {
            Some(l) if t > l.start => ((t - l.start) * l.speed, l.speed),
            _ => (0.0, 0.0),
        }
    }

    /// The contact of a sphere (centre `x`, radius `radius`) with this wall at time `t`, if the
    /// sphere reaches the wall. The caller has checked [`Wall::active`].
    #[inline]
    pub fn contact(&self, x: &Vect<D>, radius: f64, t: f64) -> Option<WallContact<D>> {
        self.at(t).contact(x, radius)
    }

    /// The wall as it stands at time `t`: its lift applied, its settings resolved against the
    /// material's `mu` and `limit_damping`. The force pass takes it once per step, not once
    /// per particle.
    pub fn at(&self, t: f64) -> WallAt<D> {
        let (dz, vz) = self.lift_state(t);
        let mut v_wall = Vect::<D>::zeros();
        v_wall[D - 1] = vz;
        let shape = match &self.shape {
            WallShape::Plane { point, normal } => {
                let mut p = *point;
                p[D - 1] += dz;
                WallShape::Plane {
                    point: p,
                    normal: *normal,
                }
            }
            WallShape::Cylinder {
                center,
                radius,
                z_lo,
                z_hi,
                curvature,
            } => WallShape::Cylinder {
                center: *center,
                radius: *radius,
                z_lo: z_lo + dz,
                z_hi: z_hi + dz,
                curvature: *curvature,
            },
        };
        WallAt {
            active: self.active(t),
            shape,
            v_wall,
            friction: self.friction,
            limit_damping: self.limit_damping,
        }
    }
}

/// A wall at one time (from [`Wall::at`]): where it is and how fast it moves.
#[derive(Clone, Copy, Debug)]
pub struct WallAt<const D: usize> {
    /// Whether the wall exists at that time.
    pub active: bool,
    /// Its geometry at that time (a lifted wall's offset added to its point or span).
    pub shape: WallShape<D>,
    /// Velocity of its surface (m/s).
    pub v_wall: Vect<D>,
    /// As [`Wall::friction`].
    pub friction: Option<f64>,
    /// As [`Wall::limit_damping`].
    pub limit_damping: Option<bool>,
}

impl<const D: usize> WallAt<D> {
    /// The material's contact parameters `cp` with this wall's own μ and `limit_damping`.
    #[inline]
    pub fn params(&self, cp: &ContactParams) -> ContactParams {
        ContactParams {
            mu: self.friction.unwrap_or(cp.mu),
            limit_damping: self.limit_damping.unwrap_or(cp.limit_damping),
            ..*cp
        }
    }

    /// The contact of a sphere (centre `x`, radius `radius`) with this wall, if the sphere
    /// reaches it. The caller has checked [`WallAt::active`].
    #[inline(always)]
    pub fn contact(&self, x: &Vect<D>, radius: f64) -> Option<WallContact<D>> {
        let v_wall = self.v_wall;
        match &self.shape {
            WallShape::Plane { point, normal } => {
                let d = (x - point).dot(normal);
                (d < radius).then_some(WallContact {
                    n: *normal,
                    r: d,
                    r_eff: radius,
                    v_wall,
                })
            }
            WallShape::Cylinder {
                center,
                radius: rc,
                z_lo,
                z_hi,
                curvature,
            } => {
                let (rc, z_lo, z_hi) = (*rc, *z_lo, *z_hi);
                let z = x[D - 1];
                if z < z_lo || z > z_hi {
                    return None;
                }
                let ex = x[0] - center[0];
                let ey = x[1] - center[1];
                let rho2 = ex * ex + ey * ey;
                // Most particles are well inside the tube: found without the square root by a
                // test with a margin far beyond round-off, so that every particle it passes on
                // gets the exact test below.
                let inner = rc - radius;
                if inner > 0.0 && rho2 < inner * inner * (1.0 - 1e-9) {
                    return None;
                }
                let rho = rho2.sqrt();
                let delr = rc - rho;
                if delr >= radius || rho == 0.0 {
                    return None;
                }
                let mut n = Vect::<D>::zeros();
                n[0] = -ex / rho;
                n[1] = -ey / rho;
                let r_eff = match curvature {
                    Curvature::Lammps => {
                        let rwall = -2.0 * rc;
                        radius * rwall / (rwall + radius)
                    }
                    Curvature::Exact => rc * radius / (rc - radius),
                };
                Some(WallContact {
                    n,
                    r: delr,
                    r_eff,
                    v_wall,
                })
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lammps_tube_radius_is_one_percent_above_r() {
        // SPEC §2: R_eff = 2 R_c R/(2 R_c − R); for R = 1 mm, R_c = 5 cm that is R · 1.0101.
        let w = Wall::<3> {
            name: "tube".into(),
            shape: WallShape::Cylinder {
                center: [0.0, 0.0],
                radius: 0.05,
                z_lo: 0.0,
                z_hi: 0.1,
                curvature: Curvature::Lammps,
            },
            friction: None,
            limit_damping: None,
            remove_at: Some(0.5),
            lift: None,
        };
        let c = w
            .contact(&Vect::<3>::new(0.0495, 0.0, 0.05), 1.0e-3, 0.0)
            .unwrap();
        assert!((c.r_eff / 1.0e-3 - 0.1 / 0.099).abs() < 1e-12);
        assert!((c.r - 5.0e-4).abs() < 1e-15);
        assert!((c.n[0] + 1.0).abs() < 1e-15);
        assert!(w.active(0.4) && !w.active(0.5));
        // Above the tube: no contact.
        assert!(w
            .contact(&Vect::<3>::new(0.0495, 0.0, 0.2), 1.0e-3, 0.0)
            .is_none());
    }
}
