//! A uniform grid over a set of (overlapping) spheres and the first-hit ray
//! query that the flow solvers and the view factors share.
//!
//! Robustness rules (the grains overlap at every contact, so a ray may start on
//! one grain's surface and, by round-off or at a contact neck, inside its
//! neighbour):
//! - a ray never hits the sphere it was emitted from (`skip`): it leaves that
//!   sphere's surface into the outer hemisphere and a sphere is convex;
//! - a ray starting inside (or on) another sphere hits it at t = 0 when it
//!   heads inwards (towards the centre), and ignores it when it heads out;
//! - the entry distance uses the cancellation-free form t = c/(−b + √(b²−c));
//! - tangent rays (zero discriminant) miss: a set of measure zero;
//! - spheres are registered in every cell their box overlaps, padded by a
//!   small fraction of a cell, so rays along cell faces and edges see them from
//!   both sides; cell boundaries are recomputed from the cell index at each
//!   step, never accumulated.

/// Nearest hit of a ray: sphere index and distance along the (unit) direction.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Hit {
    pub sphere: u32,
    pub t: f64,
}

/// No sphere to skip.
pub const NO_SPHERE: u32 = u32::MAX;

#[inline]
fn dot(a: [f64; 3], b: [f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

/// Entry distance of a ray (origin `o`, unit direction `d`) into a sphere, by
/// the rules of the module documentation; `None` for a miss.
#[inline]
pub fn ray_sphere_entry(o: [f64; 3], d: [f64; 3], c: [f64; 3], r: f64) -> Option<f64> {
    let oc = [o[0] - c[0], o[1] - c[1], o[2] - c[2]];
    let b = dot(oc, d);
    let cc = dot(oc, oc) - r * r;
    if cc > 0.0 {
        if b >= 0.0 {
            return None;
        }
        let disc = b * b - cc;
        if disc <= 0.0 {
            return None;
        }
        Some(cc / (-b + disc.sqrt()))
    } else if b < 0.0 {
        Some(0.0)
    } else {
        None
    }
}

/// Uniform grid of cells holding the indices of the spheres that overlap them.
#[derive(Debug, Clone)]
pub struct SphereGrid {
    centres: Vec<[f64; 3]>,
    radii: Vec<f64>,
    lo: [f64; 3],
    hi: [f64; 3],
    cell: f64,
    dims: [usize; 3],
    cell_start: Vec<u32>,
    items: Vec<u32>,
}

impl SphereGrid {
    /// Builds the grid; the cell edge is the mean grain diameter, enlarged if
    /// the grid would have more than 32 cells per sphere (a sparse cloud).
    pub fn new(centres: &[[f64; 3]], radii: &[f64]) -> Self {
        assert_eq!(centres.len(), radii.len());
        assert!(!centres.is_empty(), "a sphere grid needs at least one sphere");
        let n = centres.len();
        let mut lo = [f64::INFINITY; 3];
        let mut hi = [f64::NEG_INFINITY; 3];
        for (c, &r) in centres.iter().zip(radii) {
            for k in 0..3 {
                lo[k] = lo[k].min(c[k] - r);
                hi[k] = hi[k].max(c[k] + r);
            }
        }
        let mean_d = 2.0 * radii.iter().sum::<f64>() / n as f64;
        let span = (0..3).map(|k| hi[k] - lo[k]).fold(0.0, f64::max);
        let pad = 1e-9 * span.max(mean_d);
        for k in 0..3 {
            lo[k] -= pad;
            hi[k] += pad;
        }
        let mut cell = mean_d;
        let dims_for = |cell: f64| -> [usize; 3] {
            let mut d = [1usize; 3];
            for k in 0..3 {
                d[k] = (((hi[k] - lo[k]) / cell).ceil() as usize).max(1);
            }
            d
        };
        let mut dims = dims_for(cell);
        while dims[0] * dims[1] * dims[2] > 32 * n + 64 {
            cell *= 1.25;
            dims = dims_for(cell);
        }
        let ncell = dims[0] * dims[1] * dims[2];
        let eps = 1e-7 * cell;
        let range = |c: f64, r: f64, k: usize| -> (usize, usize) {
            let a = (((c - r - eps - lo[k]) / cell).floor().max(0.0) as usize).min(dims[k] - 1);
            let b = (((c + r + eps - lo[k]) / cell).floor().max(0.0) as usize).min(dims[k] - 1);
            (a, b)
        };
        // count, then fill (CSR)
        let mut count = vec![0u32; ncell + 1];
        let visit = |s: usize, f: &mut dyn FnMut(usize)| {
            let (c, r) = (centres[s], radii[s]);
            let (x0, x1) = range(c[0], r, 0);
            let (y0, y1) = range(c[1], r, 1);
            let (z0, z1) = range(c[2], r, 2);
            let re = r + eps;
            for ix in x0..=x1 {
                for iy in y0..=y1 {
                    for iz in z0..=z1 {
                        // sphere–box overlap: distance from the centre to the cell
                        let mut d2 = 0.0;
                        for (k, i) in [ix, iy, iz].into_iter().enumerate() {
                            let a = lo[k] + i as f64 * cell;
                            let b = a + cell;
                            let q = if c[k] < a { a - c[k] } else if c[k] > b { c[k] - b } else { 0.0 };
                            d2 += q * q;
                        }
                        if d2 <= re * re {
                            f((ix * dims[1] + iy) * dims[2] + iz);
                        }
                    }
                }
            }
        };
        for s in 0..n {
            visit(s, &mut |c| count[c + 1] += 1);
        }
        for c in 0..ncell {
            count[c + 1] += count[c];
        }
        let mut fill = count.clone();
        let mut items = vec![0u32; count[ncell] as usize];
        for s in 0..n {
            visit(s, &mut |c| {
                items[fill[c] as usize] = s as u32;
                fill[c] += 1;
            });
        }
        SphereGrid { centres: centres.to_vec(), radii: radii.to_vec(), lo, hi, cell, dims, cell_start: count, items }
    }

    pub fn len(&self) -> usize {
        self.centres.len()
    }

    pub fn is_empty(&self) -> bool {
        self.centres.is_empty()
    }

    pub fn centre(&self, s: u32) -> [f64; 3] {
        self.centres[s as usize]
    }

    pub fn radius(&self, s: u32) -> f64 {
        self.radii[s as usize]
    }

    /// The grid's box (the spheres' bounding box, slightly padded).
    pub fn bounds(&self) -> ([f64; 3], [f64; 3]) {
        (self.lo, self.hi)
    }

    pub fn cell_size(&self) -> f64 {
        self.cell
    }

    pub fn dims(&self) -> [usize; 3] {
        self.dims
    }

    /// First sphere hit by the ray from `o` along the unit vector `d`, never
    /// `skip`. Deterministic: equal distances resolve to the lower index.
    pub fn first_hit(&self, o: [f64; 3], d: [f64; 3], skip: u32) -> Option<Hit> {
        // clip to the grid's box
        let mut t0: f64 = 0.0;
        let mut t1 = f64::INFINITY;
        let mut inv = [0.0; 3];
        for k in 0..3 {
            if d[k] != 0.0 {
                inv[k] = 1.0 / d[k];
                let a = (self.lo[k] - o[k]) * inv[k];
                let b = (self.hi[k] - o[k]) * inv[k];
                let (a, b) = if a < b { (a, b) } else { (b, a) };
                t0 = t0.max(a);
                t1 = t1.min(b);
            } else {
                inv[k] = f64::INFINITY;
                if o[k] < self.lo[k] || o[k] > self.hi[k] {
                    return None;
                }
            }
        }
        if t0 > t1 {
            return None;
        }
        let mut idx = [0i64; 3];
        let mut step = [0i64; 3];
        for k in 0..3 {
            let p = o[k] + d[k] * t0;
            idx[k] = (((p - self.lo[k]) / self.cell).floor() as i64).clamp(0, self.dims[k] as i64 - 1);
            step[k] = if d[k] > 0.0 {
                1
            } else if d[k] < 0.0 {
                -1
            } else {
                0
            };
        }
        let next_boundary = |k: usize, i: i64| -> f64 {
            if step[k] == 0 {
                return f64::INFINITY;
            }
            let face = if step[k] > 0 { i + 1 } else { i };
            (self.lo[k] + face as f64 * self.cell - o[k]) * inv[k]
        };
        let mut tmax = [next_boundary(0, idx[0]), next_boundary(1, idx[1]), next_boundary(2, idx[2])];
        let mut best: Option<Hit> = None;
        let tol = 1e-9 * self.cell;
        loop {
            let c = ((idx[0] as usize * self.dims[1]) + idx[1] as usize) * self.dims[2] + idx[2] as usize;
            let (a, b) = (self.cell_start[c] as usize, self.cell_start[c + 1] as usize);
            for &s in &self.items[a..b] {
                if s == skip {
                    continue;
                }
                if let Some(t) = ray_sphere_entry(o, d, self.centres[s as usize], self.radii[s as usize]) {
                    let better = match best {
                        None => true,
                        Some(h) => t < h.t || (t == h.t && s < h.sphere),
                    };
                    if better {
                        best = Some(Hit { sphere: s, t });
                    }
                }
            }
            let k = if tmax[0] <= tmax[1] && tmax[0] <= tmax[2] {
                0
            } else if tmax[1] <= tmax[2] {
                1
            } else {
                2
            };
            let t_exit = tmax[k];
            if let Some(h) = best {
                if h.t <= t_exit + tol {
                    return best;
                }
            }
            if t_exit > t1 {
                return best;
            }
            idx[k] += step[k];
            if idx[k] < 0 || idx[k] >= self.dims[k] as i64 {
                return best;
            }
            tmax[k] = next_boundary(k, idx[k]);
        }
    }

    /// A sphere other than `skip` that strictly contains the point, if any
    /// (the point is buried in the solid, not on the union's surface).
    pub fn containing(&self, p: [f64; 3], skip: u32) -> Option<u32> {
        let mut idx = [0usize; 3];
        for k in 0..3 {
            if p[k] < self.lo[k] || p[k] > self.hi[k] {
                return None;
            }
            idx[k] = (((p[k] - self.lo[k]) / self.cell).floor() as usize).min(self.dims[k] - 1);
        }
        let c = (idx[0] * self.dims[1] + idx[1]) * self.dims[2] + idx[2];
        let (a, b) = (self.cell_start[c] as usize, self.cell_start[c + 1] as usize);
        self.items[a..b].iter().copied().find(|&s| {
            if s == skip {
                return false;
            }
            let q = self.centres[s as usize];
            let r = self.radii[s as usize];
            let d = [p[0] - q[0], p[1] - q[1], p[2] - q[2]];
            dot(d, d) < r * r
        })
    }

    /// Brute-force first hit over all spheres (the reference of the tests).
    pub fn first_hit_brute_force(&self, o: [f64; 3], d: [f64; 3], skip: u32) -> Option<Hit> {
        let mut best: Option<Hit> = None;
        for s in 0..self.centres.len() as u32 {
            if s == skip {
                continue;
            }
            if let Some(t) = ray_sphere_entry(o, d, self.centres[s as usize], self.radii[s as usize]) {
                if best.map_or(true, |h| t < h.t) {
                    best = Some(Hit { sphere: s, t });
                }
            }
        }
        best
    }
}
