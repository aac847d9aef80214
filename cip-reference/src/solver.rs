//! The C-CUP time step (Yabe & Wang, J. Phys. Soc. Jpn. 60 (1991) 2105; Yabe, Xiao & Utsumi,
//! J. Comput. Phys. 169 (2001) 556) for two incompressible phases on the MAC grid, as in
//! Moriguchi's CIP analysis of geomaterial flow.
//!
//! One step, from (uⁿ, φⁿ, pⁿ⁻¹) and their CIP derivatives:
//!
//! 1. Δt = min(dt_max, cfl Δx / max(|u|, |v|)) ([`Cip::stable_dt`]; advection only: the
//!    viscous and pressure terms are implicit).
//! 2. Material properties from φⁿ (clamped to [0, 1]): ρ on the faces (linear in φ), η' in
//!    the cells and on the vertices (Bingham, from uⁿ and pⁿ⁻¹, see [`crate::bingham`]),
//!    phases mixed linearly in a cell, harmonic mean over the cells at a vertex.
//! 3. Non-advection phase:
//!    - implicit viscous step with gravity and the old pressure gradient ([`crate::viscous`]);
//!    - projection: the old gradient is taken out again and the whole pressure solved for,
//!      warm-started from pⁿ⁻¹ ([`crate::pressure`]);
//!    - C-CUP derivative update of u and v from the change of u over the phase
//!      ([`crate::cip::update_derivatives`]).
//! 4. Advection phase, with the projected (divergence-free to the solver tolerance) velocity:
//!    φ by CIP (with its derivatives) or CIP-CSL2 ([`crate::csl2`]); u and v with their
//!    derivatives by 2D type-A CIP ([`crate::cip::advect_2d`]); quasi-monotone (values
//!    clipped to the stencil's range) when `monotone` is set.
//! 5. t += Δt; every field is checked for NaN/∞; the material area change is reported.
//!
//! At construction the pressure is the solution of the same Poisson problem for ũ = g (the
//! pressure that holds the initial material at rest if it could), so that a fluid at rest
//! starts in balance.
//!
//! Wall faces are held at zero normal velocity. The derivatives there are set from the
//! wall: the tangential one is zero, the normal one is the one-sided second-order difference
//! (4 u₁ − u₂)/(2Δx).

use serde::{Deserialize, Serialize};

use crate::bingham::{cell_viscosity, vertex_viscosity, BinghamParams};
use crate::cip::{advect_2d, central_derivatives, update_derivatives};
use crate::config::CipConfig;
use crate::csl2::{Csl2, Csl2Scratch};
use crate::error::CipError;
use crate::grid::{Grid, MacVelocity};
use crate::pcg::IterationBytes;
use crate::pressure::{add_gradient, face_density, PressureSolver};
use crate::viscous::ViscousSolver;

/// An axis-aligned rectangle of material (m).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Rect {
    /// Left edge.
    pub x0: f64,
    /// Right edge.
    pub x1: f64,
    /// Bottom edge.
    pub y0: f64,
    /// Top edge.
    pub y1: f64,
}

/// What one step did.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct StepInfo {
    /// Step number after this step (1 for the first).
    pub step: u64,
    /// Time after this step (s).
    pub time: f64,
    /// The time step taken (s).
    pub dt: f64,
    /// PCG iterations of the pressure solve.
    pub pressure_iterations: usize,
    /// Final relative residual of the pressure solve.
    pub pressure_residual: f64,
    /// PCG iterations of the viscous solve.
    pub viscous_iterations: usize,
    /// Final relative residual of the viscous solve.
    pub viscous_residual: f64,
    /// Relative change of the material area since the start, (Σφ − Σφ₀)/Σφ₀.
    pub mass_error: f64,
    /// Largest face velocity component after the step (m/s).
    pub max_speed: f64,
    /// Wall-clock seconds of the step's phases (a cost measurement for `harness bench`, not a
    /// result: it differs from run to run).
    pub seconds: PhaseSeconds,
}

/// Wall-clock seconds of one step's phases ([`StepInfo::seconds`]).
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct PhaseSeconds {
    /// Face densities and the Bingham viscosities in the cells and at the vertices.
    pub properties: f64,
    /// Assembly and multigrid-preconditioned CG solve of the implicit viscous step.
    pub viscous: f64,
    /// Assembly and multigrid-preconditioned CG solve of the pressure projection, with the
    /// gradient updates around it.
    pub pressure: f64,
    /// C-CUP derivative update and the CIP / CIP-CSL2 advection of φ, u and v.
    pub advection: f64,
    /// The non-finite check, the mass error and the largest speed.
    pub checks: f64,
}

impl PhaseSeconds {
    /// The sum of every phase.
    pub fn total(&self) -> f64 {
        self.properties + self.viscous + self.pressure + self.advection + self.checks
    }

    /// Adds `o` phase by phase.
    pub fn add(&mut self, o: &Self) {
        self.properties += o.properties;
        self.viscous += o.viscous;
        self.pressure += o.pressure;
        self.advection += o.advection;
        self.checks += o.checks;
    }
}

/// The colour function and its auxiliary data.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub enum PhiState {
    /// Non-conservative CIP: point values at the cell centres with their derivatives.
    Cip {
        /// φ at the cell centres.
        phi: Vec<f64>,
        /// ∂φ/∂x.
        phi_x: Vec<f64>,
        /// ∂φ/∂y.
        phi_y: Vec<f64>,
    },
    /// Conservative CIP-CSL2: cell averages, face line averages, vertex values.
    Csl2(Csl2),
}

impl PhiState {
    /// The cell-centred φ (nx × ny).
    pub fn cells(&self) -> &[f64] {
        match self {
            PhiState::Cip { phi, .. } => phi,
            PhiState::Csl2(c) => &c.cell,
        }
    }
}

#[derive(Debug, Clone, Default)]
struct Workspace {
    visc: ViscousSolver,
    pres: PressureSolver,
    rho_u: Vec<f64>,
    rho_v: Vec<f64>,
    eta_n: Vec<f64>,
    u0: Vec<f64>,
    v0: Vec<f64>,
    a: [Vec<f64>; 3],
    b: [Vec<f64>; 3],
    c: [Vec<f64>; 3],
    csl: Csl2Scratch,
}

impl Workspace {
    fn new(grid: &Grid) -> Self {
        let (nu, nv, nc) = (grid.nu(), grid.nv(), grid.cells());
        Self {
            visc: ViscousSolver::new(grid),
            pres: PressureSolver::new(grid),
            rho_u: vec![0.0; nu],
            rho_v: vec![0.0; nv],
            eta_n: vec![0.0; grid.nvert()],
            u0: vec![0.0; nu],
            v0: vec![0.0; nv],
            a: [vec![0.0; nu], vec![0.0; nu], vec![0.0; nu]],
            b: [vec![0.0; nv], vec![0.0; nv], vec![0.0; nv]],
            c: [vec![0.0; nc], vec![0.0; nc], vec![0.0; nc]],
            csl: Csl2Scratch::default(),
        }
    }
}

/// The CIP solver state: grid, fields and clock. Plain serde data (the work space is
/// rebuilt on the first step after deserialisation).
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Cip {
    pub(crate) config: CipConfig,
    pub(crate) grid: Grid,
    pub(crate) time: f64,
    pub(crate) steps: u64,
    pub(crate) phi: PhiState,
    pub(crate) u: Vec<f64>,
    pub(crate) ux: Vec<f64>,
    pub(crate) uy: Vec<f64>,
    pub(crate) v: Vec<f64>,
    pub(crate) vx: Vec<f64>,
    pub(crate) vy: Vec<f64>,
    pub(crate) p: Vec<f64>,
    pub(crate) eta: Vec<f64>,
    pub(crate) area0: f64,
    #[serde(skip)]
    work: Option<Box<Workspace>>,
}

impl Cip {
    /// A solver at rest with the cell-centred colour function `phi0` (nx × ny, x fastest,
    /// values in [0, 1]).
    ///
    /// # Errors
    ///
    /// [`CipError::InvalidConfig`] for a bad setting; [`CipError::InvalidInitial`] if `phi0`
    /// has the wrong length, holds values outside [0, 1] or no material;
    /// [`CipError::NotConverged`] if the initial pressure solve fails.
    pub fn new(config: CipConfig, phi0: Vec<f64>) -> Result<Self, CipError> {
        let grid = Self::grid_of(&config)?;
        if phi0.len() != grid.cells() {
            return Err(CipError::InvalidInitial {
                reason: format!(
                    "phi has {} values, the grid {} × {} = {} cells",
                    phi0.len(),
                    grid.nx,
                    grid.ny,
                    grid.cells()
                ),
            });
        }
        if let Some(k) = phi0
            .iter()
            .position(|f| !(f.is_finite() && (0.0..=1.0).contains(f)))
        {
            return Err(CipError::InvalidInitial {
                reason: format!(
                    "phi = {} at cell ({}, {}) is outside [0, 1]",
                    phi0[k],
                    k % grid.nx,
                    k / grid.nx
                ),
            });
        }
        let state = if config.conservative {
            PhiState::Csl2(Csl2::from_cells(&grid, &phi0))
        } else {
            let l = grid.cell_layout();
            let mut phi_x = vec![0.0; grid.cells()];
            let mut phi_y = vec![0.0; grid.cells()];
            central_derivatives(&l, &phi0, &mut phi_x, &mut phi_y);
            PhiState::Cip {
                phi: phi0,
                phi_x,
                phi_y,
            }
        };
        Self::from_state(config, grid, state)
    }

    /// A solver at rest with the material in the union of `rects` (cell values are the exact
    /// area fractions).
    ///
    /// # Errors
    ///
    /// As [`Cip::new`]; also [`CipError::InvalidInitial`] for a rectangle that is empty or
    /// reaches outside the domain.
    pub fn with_rectangles(config: CipConfig, rects: &[Rect]) -> Result<Self, CipError> {
        let grid = Self::grid_of(&config)?;
        let (lx, ly) = (grid.lx(), grid.ly());
        let eps = 1e-9 * lx.max(ly);
        for r in rects {
            let ok = [r.x0, r.x1, r.y0, r.y1].iter().all(|a| a.is_finite())
                && r.x0 < r.x1
                && r.y0 < r.y1;
            if !ok {
                return Err(CipError::InvalidInitial {
                    reason: format!("rectangle {r:?} is empty or not finite"),
                });
            }
            if r.x0 < -eps || r.y0 < -eps || r.x1 > lx + eps || r.y1 > ly + eps {
                return Err(CipError::InvalidInitial {
                    reason: format!(
                        "material outside the domain: rectangle {r:?} vs [0, {lx}] × [0, {ly}]"
                    ),
                });
            }
        }
        let dx = grid.dx;
        let mut phi = vec![0.0; grid.cells()];
        for j in 0..grid.ny {
            for i in 0..grid.nx {
                let (cx0, cy0) = (i as f64 * dx, j as f64 * dx);
                let mut f: f64 = 0.0;
                for r in rects {
                    let wx = (r.x1.min(cx0 + dx) - r.x0.max(cx0)).max(0.0);
                    let wy = (r.y1.min(cy0 + dx) - r.y0.max(cy0)).max(0.0);
                    f += wx * wy / (dx * dx);
                }
                phi[grid.c(i, j)] = f.min(1.0);
            }
        }
        Self::new(config, phi)
    }

    /// A solver at rest with the material where `inside(x, y)` holds, sampled with
    /// `sub` × `sub` points per cell (CIP-CSL2 also gets its face and vertex values from
    /// the indicator).
    ///
    /// # Errors
    ///
    /// As [`Cip::new`].
    pub fn with_indicator(
        config: CipConfig,
        inside: impl Fn(f64, f64) -> bool,
        sub: usize,
    ) -> Result<Self, CipError> {
        let grid = Self::grid_of(&config)?;
        let c = Csl2::from_indicator(&grid, inside, sub);
        if config.conservative {
            Self::from_state(config, grid, PhiState::Csl2(c))
        } else {
            Self::new(config, c.cell)
        }
    }

    fn grid_of(config: &CipConfig) -> Result<Grid, CipError> {
        let (nx, ny) = config.validate()?;
        Ok(Grid {
            nx,
            ny,
            dx: config.dx,
            periodic_x: config.periodic_x,
            boundary: config.boundary,
        })
    }

    fn from_state(config: CipConfig, grid: Grid, phi: PhiState) -> Result<Self, CipError> {
        let area0: f64 = phi.cells().iter().sum();
        if area0 <= 0.0 {
            return Err(CipError::InvalidInitial {
                reason: "no material (phi is zero everywhere)".into(),
            });
        }
        let (nu, nv, nc) = (grid.nu(), grid.nv(), grid.cells());
        let mut s = Self {
            config,
            grid,
            time: 0.0,
            steps: 0,
            phi,
            u: vec![0.0; nu],
            ux: vec![0.0; nu],
            uy: vec![0.0; nu],
            v: vec![0.0; nv],
            vx: vec![0.0; nv],
            vy: vec![0.0; nv],
            p: vec![0.0; nc],
            eta: vec![0.0; nc],
            area0,
            work: None,
        };
        s.initial_pressure()?;
        s.update_viscosity();
        Ok(s)
    }

    fn bingham(&self) -> BinghamParams {
        BinghamParams {
            eta0: self.config.eta0,
            eta_max: self.config.eta_max,
            cohesion: self.config.cohesion,
            tan_phi: self.config.tan_friction(),
            eta_air: self.config.eta_air,
        }
    }

    fn update_viscosity(&mut self) {
        let prm = self.bingham();
        cell_viscosity(
            &self.grid,
            &prm,
            &self.u,
            &self.v,
            &self.p,
            self.phi.cells(),
            &mut self.eta,
        );
    }

    fn take_work(&mut self) -> Box<Workspace> {
        match self.work.take() {
            Some(w) => w,
            None => Box::new(Workspace::new(&self.grid)),
        }
    }

    /// p for ũ = g: the pressure that balances gravity for the initial φ.
    fn initial_pressure(&mut self) -> Result<(), CipError> {
        let mut w = self.take_work();
        let g = self.grid;
        face_density(
            &g,
            self.phi.cells(),
            self.config.rho_material,
            self.config.rho_air,
            &mut w.rho_u,
            &mut w.rho_v,
        );
        w.pres.assemble(&g, &w.rho_u, &w.rho_v);
        let (gu, gv) = (&mut w.u0, &mut w.v0);
        for j in 0..g.ny {
            for i in 0..=g.nx {
                gu[g.xu(i, j)] = if g.u_fixed(i) && !g.periodic_x {
                    0.0
                } else {
                    self.config.gravity[0]
                };
            }
        }
        for j in 0..=g.ny {
            for i in 0..g.nx {
                gv[g.yv(i, j)] = if g.v_fixed(j) {
                    0.0
                } else {
                    self.config.gravity[1]
                };
            }
        }
        let info = w.pres.solve(
            &g,
            &w.u0,
            &w.v0,
            1.0,
            &mut self.p,
            self.config.pressure_tol,
            self.config.max_iter,
        );
        self.work = Some(w);
        info.ok_or_error("pressure", 0, self.config.pressure_tol)?;
        Ok(())
    }

    /// The traffic model of one pressure and one viscous CG iteration (a cost model for
    /// `harness bench`), from the solvers' arrays; None before the first step of this value
    /// (a state read from a checkpoint has no work space yet).
    pub fn iteration_bytes(&self) -> Option<[IterationBytes; 2]> {
        let w = self.work.as_ref()?;
        Some([w.pres.iteration_bytes(), w.visc.iteration_bytes()])
    }

    /// The advective time step min(dt_max, cfl Δx / max(|u|, |v|)) (s).
    pub fn stable_dt(&self) -> f64 {
        let vmax = MacVelocity::new(&self.grid, &self.u, &self.v).max_speed();
        if vmax > 0.0 {
            (self.config.cfl * self.grid.dx / vmax).min(self.config.dt_max)
        } else {
            self.config.dt_max
        }
    }

    /// One step with Δt = [`Cip::stable_dt`].
    ///
    /// # Errors
    ///
    /// [`CipError::NotConverged`] if a linear solve fails, [`CipError::NonFinite`] if a
    /// field is not finite after the step. After an error the state is left part-way through
    /// the step: restart from a clone or checkpoint taken before it.
    pub fn step(&mut self) -> Result<StepInfo, CipError> {
        let dt = self.stable_dt();
        self.step_dt(dt)
    }

    /// Steps until `t_end`, the last step shortened to land on it; returns every step's
    /// info.
    ///
    /// # Errors
    ///
    /// As [`Cip::step`].
    pub fn advance_to(&mut self, t_end: f64) -> Result<Vec<StepInfo>, CipError> {
        let mut out = Vec::new();
        let tiny = 1e-12 * t_end.abs().max(1.0);
        while self.time < t_end - tiny {
            let dt = self.stable_dt().min(t_end - self.time);
            out.push(self.step_dt(dt)?);
        }
        Ok(out)
    }

    fn step_dt(&mut self, dt: f64) -> Result<StepInfo, CipError> {
        let mut w = self.take_work();
        // one hand-off into the thread pool per step, not one per kernel
        let r = rayon::scope(|_| self.step_inner(dt, &mut w));
        self.work = Some(w);
        r
    }

    fn step_inner(&mut self, dt: f64, w: &mut Workspace) -> Result<StepInfo, CipError> {
        let mut seconds = PhaseSeconds::default();
        let mut clock = std::time::Instant::now();
        let mut lap = |phase: &mut f64| {
            let now = std::time::Instant::now();
            *phase += (now - clock).as_secs_f64();
            clock = now;
        };
        let g = self.grid;
        let cfg = &self.config;
        // 2. properties
        face_density(
            &g,
            self.phi.cells(),
            cfg.rho_material,
            cfg.rho_air,
            &mut w.rho_u,
            &mut w.rho_v,
        );
        self.update_viscosity();
        let cfg = &self.config;
        vertex_viscosity(
            &g,
            &self.bingham(),
            &self.u,
            &self.v,
            &self.p,
            self.phi.cells(),
            &mut w.eta_n,
        );
        w.u0.copy_from_slice(&self.u);
        w.v0.copy_from_slice(&self.v);
        lap(&mut seconds.properties);
        // 3a. viscous + gravity + old pressure gradient
        w.visc
            .assemble(&g, &w.rho_u, &w.rho_v, &self.eta, &w.eta_n, dt);
        let vi = w.visc.solve(
            &g,
            &w.rho_u,
            &w.rho_v,
            &self.p,
            cfg.gravity,
            dt,
            &mut self.u,
            &mut self.v,
            cfg.viscous_tol,
            cfg.max_iter,
        );
        vi.ok_or_error("viscous", self.steps + 1, cfg.viscous_tol)?;
        lap(&mut seconds.viscous);
        // 3b. projection for the whole pressure
        add_gradient(
            &g,
            &w.rho_u,
            &w.rho_v,
            &self.p,
            dt,
            1.0,
            &mut self.u,
            &mut self.v,
        );
        w.pres.assemble(&g, &w.rho_u, &w.rho_v);
        let pi = w.pres.solve(
            &g,
            &self.u,
            &self.v,
            dt,
            &mut self.p,
            cfg.pressure_tol,
            cfg.max_iter,
        );
        pi.ok_or_error("pressure", self.steps + 1, cfg.pressure_tol)?;
        add_gradient(
            &g,
            &w.rho_u,
            &w.rho_v,
            &self.p,
            dt,
            -1.0,
            &mut self.u,
            &mut self.v,
        );
        lap(&mut seconds.pressure);
        // 3c. C-CUP derivative update
        let lu = g.u_layout();
        let lv = g.v_layout();
        let ufix = |i: usize, _j: usize| g.u_fixed(i);
        let vfix = |_i: usize, j: usize| g.v_fixed(j);
        update_derivatives(&lu, &ufix, &self.u, &w.u0, &mut self.ux, &mut self.uy);
        update_derivatives(&lv, &vfix, &self.v, &w.v0, &mut self.vx, &mut self.vy);
        self.wall_derivatives();
        // 4. advection with the projected velocity
        let monotone = self.config.monotone;
        {
            let vel = MacVelocity::new(&g, &self.u, &self.v);
            match &mut self.phi {
                PhiState::Cip { phi, phi_x, phi_y } => {
                    let lc = g.cell_layout();
                    let [c0, c1, c2] = &mut w.c;
                    advect_2d(
                        &lc,
                        &|_, _| false,
                        [phi, phi_x, phi_y],
                        [c0, c1, c2],
                        &vel,
                        dt,
                        monotone,
                    );
                    std::mem::swap(phi, c0);
                    std::mem::swap(phi_x, c1);
                    std::mem::swap(phi_y, c2);
                }
                PhiState::Csl2(c) => c.advect(&g, &self.u, &self.v, dt, monotone, &mut w.csl),
            }
            let [a0, a1, a2] = &mut w.a;
            advect_2d(
                &lu,
                &ufix,
                [&self.u, &self.ux, &self.uy],
                [a0, a1, a2],
                &vel,
                dt,
                monotone,
            );
            let [b0, b1, b2] = &mut w.b;
            advect_2d(
                &lv,
                &vfix,
                [&self.v, &self.vx, &self.vy],
                [b0, b1, b2],
                &vel,
                dt,
                monotone,
            );
        }
        std::mem::swap(&mut self.u, &mut w.a[0]);
        std::mem::swap(&mut self.ux, &mut w.a[1]);
        std::mem::swap(&mut self.uy, &mut w.a[2]);
        std::mem::swap(&mut self.v, &mut w.b[0]);
        std::mem::swap(&mut self.vx, &mut w.b[1]);
        std::mem::swap(&mut self.vy, &mut w.b[2]);
        self.wall_derivatives();
        lap(&mut seconds.advection);
        // 5. clock, checks, mass
        self.time += dt;
        self.steps += 1;
        self.check_finite()?;
        let mass_error = self.mass_error();
        let max_speed = MacVelocity::new(&g, &self.u, &self.v).max_speed();
        lap(&mut seconds.checks);
        Ok(StepInfo {
            step: self.steps,
            time: self.time,
            dt,
            pressure_iterations: pi.iterations,
            pressure_residual: pi.residual,
            viscous_iterations: vi.iterations,
            viscous_residual: vi.residual,
            mass_error,
            max_speed,
            seconds,
        })
    }

    /// Wall values: zero normal velocity, zero tangential derivative, one-sided normal
    /// derivative; periodic duplicates copied from column 0.
    fn wall_derivatives(&mut self) {
        let g = self.grid;
        let (nx, ny) = (g.nx, g.ny);
        let h = 0.5 / g.dx;
        for j in 0..ny {
            if g.periodic_x {
                let (a, b) = (g.xu(0, j), g.xu(nx, j));
                self.u[b] = self.u[a];
                self.ux[b] = self.ux[a];
                self.uy[b] = self.uy[a];
            } else {
                let (k0, k1, k2) = (g.xu(0, j), g.xu(1, j), g.xu(2.min(nx), j));
                self.u[k0] = 0.0;
                self.uy[k0] = 0.0;
                self.ux[k0] = (4.0 * self.u[k1] - self.u[k2]) * h;
                let (k0, k1, k2) = (g.xu(nx, j), g.xu(nx - 1, j), g.xu(nx.saturating_sub(2), j));
                self.u[k0] = 0.0;
                self.uy[k0] = 0.0;
                self.ux[k0] = -(4.0 * self.u[k1] - self.u[k2]) * h;
            }
        }
        for i in 0..nx {
            let (k0, k1, k2) = (g.yv(i, 0), g.yv(i, 1), g.yv(i, 2.min(ny)));
            self.v[k0] = 0.0;
            self.vx[k0] = 0.0;
            self.vy[k0] = (4.0 * self.v[k1] - self.v[k2]) * h;
            let (k0, k1, k2) = (g.yv(i, ny), g.yv(i, ny - 1), g.yv(i, ny.saturating_sub(2)));
            self.v[k0] = 0.0;
            self.vx[k0] = 0.0;
            self.vy[k0] = -(4.0 * self.v[k1] - self.v[k2]) * h;
        }
    }

    fn check_finite(&self) -> Result<(), CipError> {
        let g = self.grid;
        let fields: [(&'static str, &[f64], usize); 4] = [
            ("u", &self.u, g.nx + 1),
            ("v", &self.v, g.nx),
            ("phi", self.phi.cells(), g.nx),
            ("p", &self.p, g.nx),
        ];
        for (field, a, ni) in fields {
            if let Some(k) = a.iter().position(|x| !x.is_finite()) {
                return Err(CipError::NonFinite {
                    field,
                    i: k % ni,
                    j: k / ni,
                    step: self.steps,
                    time: self.time,
                });
            }
        }
        Ok(())
    }

    /// The settings.
    pub fn config(&self) -> &CipConfig {
        &self.config
    }
    /// The grid.
    pub fn grid(&self) -> &Grid {
        &self.grid
    }
    /// Simulated time (s).
    pub fn time(&self) -> f64 {
        self.time
    }
    /// Steps taken.
    pub fn steps(&self) -> u64 {
        self.steps
    }
    /// Cell-centred φ (nx × ny, x fastest).
    pub fn phi(&self) -> &[f64] {
        self.phi.cells()
    }
    /// The colour-function state (CIP derivatives or CSL2 sub-cell values).
    pub fn phi_state(&self) -> &PhiState {
        &self.phi
    }
    /// u on the x-faces ((nx + 1) × ny) (m/s).
    pub fn u(&self) -> &[f64] {
        &self.u
    }
    /// v on the y-faces (nx × (ny + 1)) (m/s).
    pub fn v(&self) -> &[f64] {
        &self.v
    }
    /// Cell-centred pressure relative to the top-left cell (Pa).
    pub fn pressure(&self) -> &[f64] {
        &self.p
    }
    /// Cell-centred mixture viscosity of the last step, φ η' + (1 − φ) η_air (Pa·s).
    pub fn viscosity(&self) -> &[f64] {
        &self.eta
    }
}
