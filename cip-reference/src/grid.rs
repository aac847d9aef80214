//! The staggered (MAC, Harlow & Welch 1965) grid: layout, indexing, wall ghosts and bilinear
//! sampling.
//!
//! The domain `[0, lx] × [0, ly]` is cut into `nx × ny` square cells of side `dx`; y is up.
//! Every array is stored row by row with x fastest (the VTK ImageData order):
//!
//! | quantity | where | size | index of node (i, j) | position |
//! |---|---|---|---|---|
//! | φ, p, η' | cell centres | nx × ny | `i + nx j` | ((i + ½) dx, (j + ½) dx) |
//! | u | x-faces | (nx + 1) × ny | `i + (nx + 1) j` | (i dx, (j + ½) dx) |
//! | v | y-faces | nx × (ny + 1) | `i + nx j` | ((i + ½) dx, j dx) |
//! | τ_xy, η at vertices | cell corners | (nx + 1) × (ny + 1) | `i + (nx + 1) j` | (i dx, j dx) |
//!
//! Walls: the normal velocity is zero on the wall faces (u at i = 0 and nx, v at j = 0 and
//! ny). A value outside the domain is a mirror ghost of the value inside, times a parity per
//! axis: +1 for φ (zero normal gradient), −1 for the normal velocity, −1 (no-slip) or +1
//! (free-slip) for the tangential velocity. A derivative normal to the mirror takes the
//! opposite parity, a derivative along it the same. With `periodic_x` the x axis wraps and
//! node `nx` of a faced axis is the same node as node 0 (arrays keep the duplicate column,
//! kept equal to column 0).

use serde::{Deserialize, Serialize};

use crate::config::Boundary;

/// Rows per parallel task for rows of `row_len` nodes: at least ~4096 nodes per task, so
/// that small grids do not pay for thread hand-offs (which rows go together never changes
/// a result: every node is computed alone).
#[inline]
pub fn min_rows(row_len: usize) -> usize {
    (4096 / row_len.max(1)).max(1)
}

/// The grid: cell counts, spacing and boundary kind.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Grid {
    /// Cells in x.
    pub nx: usize,
    /// Cells in y.
    pub ny: usize,
    /// Cell size (m).
    pub dx: f64,
    /// Periodic in x (no left/right walls).
    pub periodic_x: bool,
    /// Wall condition for the tangential velocity.
    pub boundary: Boundary,
}

/// Which node set of the MAC grid a field lives on.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Place {
    /// Cell centres (φ, p).
    Cell,
    /// x-faces (u).
    XFace,
    /// y-faces (v).
    YFace,
    /// Cell corners.
    Vertex,
}

/// A node set together with the ghost parities of one field on it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Layout {
    /// Nodes in x (nx or nx + 1).
    pub ni: usize,
    /// Nodes in y (ny or ny + 1).
    pub nj: usize,
    /// Nodes in x sit on cell faces (x = i dx) rather than centres.
    pub x_faced: bool,
    /// Nodes in y sit on cell faces (y = j dx) rather than centres.
    pub y_faced: bool,
    /// The x axis wraps.
    pub periodic: bool,
    /// Cells in x (the period).
    pub nx: usize,
    /// Parity of the field's value across a left/right mirror.
    pub px: f64,
    /// Parity of the field's value across a bottom/top mirror.
    pub py: f64,
    /// Cell size (m).
    pub dx: f64,
}

/// Index of a (possibly ghost) node and the signs that turn the stored value, x-derivative
/// and y-derivative into the ghost's.
#[derive(Debug, Clone, Copy)]
pub struct Ghost {
    /// Index of the stored node.
    pub k: usize,
    /// Sign of the value.
    pub s: f64,
    /// Sign of the x-derivative.
    pub sx: f64,
    /// Sign of the y-derivative.
    pub sy: f64,
}

impl Grid {
    /// Number of cells.
    pub fn cells(&self) -> usize {
        self.nx * self.ny
    }
    /// Number of u nodes, (nx + 1) ny.
    pub fn nu(&self) -> usize {
        (self.nx + 1) * self.ny
    }
    /// Number of v nodes, nx (ny + 1).
    pub fn nv(&self) -> usize {
        self.nx * (self.ny + 1)
    }
    /// Number of vertices, (nx + 1)(ny + 1).
    pub fn nvert(&self) -> usize {
        (self.nx + 1) * (self.ny + 1)
    }
    /// Index of cell (i, j).
    #[inline]
    pub fn c(&self, i: usize, j: usize) -> usize {
        i + self.nx * j
    }
    /// Index of x-face (i, j).
    #[inline]
    pub fn xu(&self, i: usize, j: usize) -> usize {
        i + (self.nx + 1) * j
    }
    /// Index of y-face (i, j).
    #[inline]
    pub fn yv(&self, i: usize, j: usize) -> usize {
        i + self.nx * j
    }
    /// Index of vertex (i, j).
    #[inline]
    pub fn vx(&self, i: usize, j: usize) -> usize {
        i + (self.nx + 1) * j
    }
    /// Domain width (m).
    pub fn lx(&self) -> f64 {
        self.nx as f64 * self.dx
    }
    /// Domain height (m).
    pub fn ly(&self) -> f64 {
        self.ny as f64 * self.dx
    }

    /// The layout of a field on `place` with value parities `(px, py)`.
    pub fn layout(&self, place: Place, px: f64, py: f64) -> Layout {
        let (x_faced, y_faced) = match place {
            Place::Cell => (false, false),
            Place::XFace => (true, false),
            Place::YFace => (false, true),
            Place::Vertex => (true, true),
        };
        Layout {
            ni: self.nx + usize::from(x_faced),
            nj: self.ny + usize::from(y_faced),
            x_faced,
            y_faced,
            periodic: self.periodic_x,
            nx: self.nx,
            px,
            py,
            dx: self.dx,
        }
    }

    /// Layout of a cell-centred scalar (φ, p): even across every wall.
    pub fn cell_layout(&self) -> Layout {
        self.layout(Place::Cell, 1.0, 1.0)
    }
    /// Layout of u: odd across the left/right walls (no penetration), wall parity across
    /// the bottom/top walls.
    pub fn u_layout(&self) -> Layout {
        self.layout(Place::XFace, -1.0, self.boundary.parity())
    }
    /// Layout of v: wall parity across the left/right walls, odd across bottom/top.
    pub fn v_layout(&self) -> Layout {
        self.layout(Place::YFace, self.boundary.parity(), -1.0)
    }

    /// Whether u node (i, j) is a wall face (held at zero) or, periodic, the duplicate
    /// column `nx`.
    #[inline]
    pub fn u_fixed(&self, i: usize) -> bool {
        if self.periodic_x {
            i == self.nx
        } else {
            i == 0 || i == self.nx
        }
    }
    /// Whether v node (i, j) is a wall face (held at zero).
    #[inline]
    pub fn v_fixed(&self, j: usize) -> bool {
        j == 0 || j == self.ny
    }
}

impl Layout {
    #[inline]
    fn map_axis(k: isize, n_nodes: usize, faced: bool) -> (usize, bool) {
        let n = n_nodes as isize;
        if faced {
            // nodes 0..=n-1 with walls on nodes 0 and n-1: mirror about them
            if k < 0 {
                ((-k) as usize, true)
            } else if k >= n {
                ((2 * (n - 1) - k) as usize, true)
            } else {
                (k as usize, false)
            }
        } else if k < 0 {
            ((-1 - k) as usize, true)
        } else if k >= n {
            ((2 * n - 1 - k) as usize, true)
        } else {
            (k as usize, false)
        }
    }

    /// The stored node and signs for node (i, j), which may lie one or two nodes outside.
    #[inline]
    pub fn at(&self, i: isize, j: isize) -> Ghost {
        let (ii, fx) = if self.periodic {
            (i.rem_euclid(self.nx as isize) as usize, false)
        } else {
            Self::map_axis(i, self.ni, self.x_faced)
        };
        let (jj, fy) = Self::map_axis(j, self.nj, self.y_faced);
        let (mut s, mut sx, mut sy) = (1.0, 1.0, 1.0);
        if fx {
            s *= self.px;
            sx *= -self.px;
            sy *= self.px;
        }
        if fy {
            s *= self.py;
            sx *= self.py;
            sy *= -self.py;
        }
        Ghost {
            k: ii + self.ni * jj,
            s,
            sx,
            sy,
        }
    }

    /// The value of `a` at node (i, j), ghosts included.
    #[inline]
    pub fn value(&self, a: &[f64], i: isize, j: isize) -> f64 {
        let g = self.at(i, j);
        g.s * a[g.k]
    }

    /// Position (m) of node (i, j).
    #[inline]
    pub fn position(&self, i: usize, j: usize) -> [f64; 2] {
        let ox = if self.x_faced { 0.0 } else { 0.5 };
        let oy = if self.y_faced { 0.0 } else { 0.5 };
        [(i as f64 + ox) * self.dx, (j as f64 + oy) * self.dx]
    }

    /// Bilinear interpolation of `a` at the point (x, y) (m), ghosts included; the point
    /// may lie up to one cell outside the domain.
    #[inline]
    pub fn sample(&self, a: &[f64], x: f64, y: f64) -> f64 {
        let fx = x / self.dx - if self.x_faced { 0.0 } else { 0.5 };
        let fy = y / self.dx - if self.y_faced { 0.0 } else { 0.5 };
        let i0 = floor(fx);
        let j0 = floor(fy);
        let tx = fx - i0;
        let ty = fy - j0;
        let (i0, j0) = (i0 as isize, j0 as isize);
        if i0 >= 0 && j0 >= 0 && ((i0 + 1) as usize) < self.ni && ((j0 + 1) as usize) < self.nj {
            // all four nodes stored: no ghosts
            let k = i0 as usize + self.ni * j0 as usize;
            let (f00, f10) = (a[k], a[k + 1]);
            let (f01, f11) = (a[k + self.ni], a[k + self.ni + 1]);
            return (1.0 - ty) * ((1.0 - tx) * f00 + tx * f10) + ty * ((1.0 - tx) * f01 + tx * f11);
        }
        let f00 = self.value(a, i0, j0);
        let f10 = self.value(a, i0 + 1, j0);
        let f01 = self.value(a, i0, j0 + 1);
        let f11 = self.value(a, i0 + 1, j0 + 1);
        (1.0 - ty) * ((1.0 - tx) * f00 + tx * f10) + ty * ((1.0 - tx) * f01 + tx * f11)
    }
}

/// ⌊v⌋ for |v| < 2⁶³ (a sample point is at most a cell outside the grid), without the libm
/// call `f64::floor` is on the x86-64 baseline (SSE4.1's `roundsd` is not in it): truncation
/// toward zero, less one below zero where that was not exact. Equal to `f64::floor` there,
/// except that −0.0 gives +0.0 (the same cell and weight).
#[inline]
pub fn floor(v: f64) -> f64 {
    let t = v as i64 as f64;
    if t > v {
        t - 1.0
    } else {
        t
    }
}

/// A MAC velocity field, read-only, with its layouts: the advecting velocity of the CIP and
/// CSL2 steps.
#[derive(Debug, Clone, Copy)]
pub struct MacVelocity<'a> {
    /// u on the x-faces.
    pub u: &'a [f64],
    /// v on the y-faces.
    pub v: &'a [f64],
    /// Layout of u.
    pub lu: Layout,
    /// Layout of v.
    pub lv: Layout,
}

impl<'a> MacVelocity<'a> {
    /// Wraps the MAC arrays of `grid`.
    pub fn new(grid: &Grid, u: &'a [f64], v: &'a [f64]) -> Self {
        assert_eq!(u.len(), grid.nu(), "u has the wrong length");
        assert_eq!(v.len(), grid.nv(), "v has the wrong length");
        Self {
            u,
            v,
            lu: grid.u_layout(),
            lv: grid.v_layout(),
        }
    }

    /// Velocity (m/s) at the point (x, y), bilinear in each component.
    #[inline]
    pub fn sample(&self, x: f64, y: f64) -> [f64; 2] {
        [self.lu.sample(self.u, x, y), self.lv.sample(self.v, x, y)]
    }

    /// Largest |u| and |v| over the faces (m/s).
    pub fn max_speed(&self) -> f64 {
        self.u
            .iter()
            .chain(self.v.iter())
            .fold(0.0f64, |m, &a| m.max(a.abs()))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn floor_matches_the_library_floor() {
        // Reference: f64::floor, on integers, halves, values next to integers and random
        // values of both signs (−0.0 → +0.0 is the one documented difference).
        let mut v = vec![
            0.0,
            1.0,
            -1.0,
            0.5,
            -0.5,
            1e-300,
            -1e-300,
            1e15 + 0.5,
            -1e15 - 0.5,
        ];
        for k in -300i64..300 {
            let x = k as f64;
            v.extend([x, x + 0.25, x - 0.25, x.next_up(), x.next_down()]);
        }
        let mut rnd = crate::xorshift(0x9e37_79b9_7f4a_7c15);
        for _ in 0..10_000 {
            v.push(rnd() * 2e6 - 1e6);
        }
        for x in v {
            assert_eq!(floor(x), x.floor(), "floor({x:e})");
        }
        assert_eq!(floor(-0.0).to_bits(), 0.0f64.to_bits());
    }

    fn grid(periodic: bool, boundary: Boundary) -> Grid {
        Grid {
            nx: 4,
            ny: 3,
            dx: 0.5,
            periodic_x: periodic,
            boundary,
        }
    }

    #[test]
    fn ghosts_mirror_with_parity() {
        // Cost: nothing. Reference: the ghost rules in the module doc.
        let g = grid(false, Boundary::NoSlip);
        let lu = g.u_layout();
        // u below the bottom wall: no-slip mirror of row 0, tangential derivative even
        let gh = lu.at(2, -1);
        assert_eq!(gh.k, g.xu(2, 0));
        assert_eq!((gh.s, gh.sx, gh.sy), (-1.0, -1.0, 1.0));
        // u left of the left wall: mirror about face 0, odd
        let gh = lu.at(-1, 1);
        assert_eq!(gh.k, g.xu(1, 1));
        assert_eq!((gh.s, gh.sx, gh.sy), (-1.0, 1.0, -1.0));
        // u right of the right wall (face nx = 4): face 3
        assert_eq!(lu.at(5, 0).k, g.xu(3, 0));
        // φ is even, its normal derivative odd
        let lc = g.cell_layout();
        let gh = lc.at(4, 2);
        assert_eq!(gh.k, g.c(3, 2));
        assert_eq!((gh.s, gh.sx, gh.sy), (1.0, -1.0, 1.0));
        let gp = grid(true, Boundary::FreeSlip).u_layout();
        assert_eq!(gp.at(-1, 0).k, g.xu(3, 0));
        assert_eq!(gp.at(4, 0).k, g.xu(0, 0));
        assert_eq!(gp.at(0, 3).s, 1.0);
    }

    #[test]
    fn bilinear_sampling_is_exact_for_linear_fields() {
        // Cost: nothing. Reference: bilinear interpolation reproduces a x + b y + c.
        let g = grid(true, Boundary::FreeSlip);
        let l = g.layout(Place::Cell, 1.0, 1.0);
        let mut a = vec![0.0; g.cells()];
        for j in 0..g.ny {
            for i in 0..g.nx {
                let [_, y] = l.position(i, j);
                a[g.c(i, j)] = 2.0 * y + 1.0;
            }
        }
        for &(x, y) in &[(0.3, 0.4), (1.1, 0.9), (1.9, 1.2)] {
            assert!((l.sample(&a, x, y) - (2.0 * y + 1.0)).abs() < 1e-12);
        }
    }
}
