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
//!   both sides; a hit is accepted once it lies before the current cell's exit
//!   (within 1e-9 of a cell), so accumulated boundary distances (round-off of
//!   1e-15 of a cell per step) cannot drop one.

/// Nearest hit of a ray: sphere index and distance along the (unit) direction.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Hit {
    pub sphere: u32,
    pub t: f64,
}

/// No sphere to skip.
pub const NO_SPHERE: u32 = u32::MAX;

use super::vec3::dot;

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

/// Storage index of cell (ix, iy, iz) in 4×4×4 bricks.
#[inline]
fn brick_index(bricks: [usize; 3], ix: usize, iy: usize, iz: usize) -> usize {
    let b = ((ix >> 2) * bricks[1] + (iy >> 2)) * bricks[2] + (iz >> 2);
    (b << 6) | ((ix & 3) << 4) | ((iy & 3) << 2) | (iz & 3)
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
    bricks: [usize; 3],
    /// A sphere enclosing all spheres: rays are clipped to it too.
    bound_centre: [f64; 3],
    bound_radius: f64,
    cell_start: Vec<u32>,
    items: Vec<u32>,
    /// Centre and radius of each item, in item order (sequential reads in the
    /// traversal).
    packed: Vec<[f64; 4]>,
    /// For each sphere, the spheres overlapping it (CSR).
    overlap_start: Vec<u32>,
    overlaps: Vec<u32>,
}

impl SphereGrid {
    /// Builds the grid with cells of 1.5 mean grain diameters: on draconid96
    /// the view factors are fastest there (of 1, 1.5 and 2) and the
    /// free-molecular solver is as fast as at 1 (docs/benchmarks.md).
    pub fn new(centres: &[[f64; 3]], radii: &[f64]) -> Self {
        Self::with_cell_factor(centres, radii, 1.5)
    }

    /// Builds the grid with a cell edge of `factor` mean grain diameters,
    /// enlarged if the grid would have more than 32 cells per sphere (a sparse
    /// cloud).
    pub fn with_cell_factor(centres: &[[f64; 3]], radii: &[f64], factor: f64) -> Self {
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
        let mut cell = factor * mean_d;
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
        // cells are stored in 4×4×4 bricks (locality for rays in any direction)
        let bricks = [dims[0].div_ceil(4), dims[1].div_ceil(4), dims[2].div_ceil(4)];
        let ncell = bricks[0] * bricks[1] * bricks[2] * 64;
        let cell_index = |ix: usize, iy: usize, iz: usize| brick_index(bricks, ix, iy, iz);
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
                            let q = if c[k] < a {
                                a - c[k]
                            } else if c[k] > b {
                                c[k] - b
                            } else {
                                0.0
                            };
                            d2 += q * q;
                        }
                        if d2 <= re * re {
                            f(cell_index(ix, iy, iz));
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
        let packed = items
            .iter()
            .map(|&s| {
                let c = centres[s as usize];
                [c[0], c[1], c[2], radii[s as usize]]
            })
            .collect();
        // overlapping pairs: candidates share a cell
        let mut overlap_start = Vec::with_capacity(n + 1);
        let mut overlaps = Vec::new();
        overlap_start.push(0u32);
        let mut seen: Vec<u32> = Vec::new();
        for s in 0..n {
            seen.clear();
            let (c, r) = (centres[s], radii[s]);
            let (x0, x1) = range(c[0], r, 0);
            let (y0, y1) = range(c[1], r, 1);
            let (z0, z1) = range(c[2], r, 2);
            for ix in x0..=x1 {
                for iy in y0..=y1 {
                    for iz in z0..=z1 {
                        let cc = cell_index(ix, iy, iz);
                        for &o in &items[count[cc] as usize..count[cc + 1] as usize] {
                            if o as usize == s {
                                continue;
                            }
                            let q = centres[o as usize];
                            let d = [q[0] - c[0], q[1] - c[1], q[2] - c[2]];
                            let rr = r + radii[o as usize];
                            if dot(d, d) < rr * rr {
                                seen.push(o);
                            }
                        }
                    }
                }
            }
            seen.sort_unstable();
            seen.dedup();
            overlaps.extend_from_slice(&seen);
            overlap_start.push(overlaps.len() as u32);
        }
        let bound_centre = [0.5 * (lo[0] + hi[0]), 0.5 * (lo[1] + hi[1]), 0.5 * (lo[2] + hi[2])];
        let bound_radius = centres
            .iter()
            .zip(radii)
            .map(|(c, r)| {
                let d = [c[0] - bound_centre[0], c[1] - bound_centre[1], c[2] - bound_centre[2]];
                dot(d, d).sqrt() + r
            })
            .fold(0.0, f64::max)
            * (1.0 + 1e-9)
            + pad;
        SphereGrid {
            bound_centre,
            bound_radius,
            centres: centres.to_vec(),
            radii: radii.to_vec(),
            lo,
            hi,
            cell,
            dims,
            bricks,
            cell_start: count,
            items,
            packed,
            overlap_start,
            overlaps,
        }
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

    /// The largest edge of the grid's box: the meteoroid's size D of its
    /// Knudsen number and of the DSMC cell criterion.
    pub fn largest_extent(&self) -> f64 {
        (0..3).map(|k| self.hi[k] - self.lo[k]).fold(0.0, f64::max)
    }

    pub fn item_count(&self) -> usize {
        self.items.len()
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
        // and to the bounding sphere
        let oc = [o[0] - self.bound_centre[0], o[1] - self.bound_centre[1], o[2] - self.bound_centre[2]];
        let b = dot(oc, d);
        let disc = b * b - (dot(oc, oc) - self.bound_radius * self.bound_radius);
        if disc <= 0.0 {
            return None;
        }
        let sq = disc.sqrt();
        t0 = t0.max(-b - sq);
        t1 = t1.min(-b + sq);
        if t0 > t1 {
            return None;
        }
        let mut idx = [0usize; 3];
        let mut step = [0isize; 3];
        let mut tmax = [f64::INFINITY; 3];
        let mut tdelta = [f64::INFINITY; 3];
        // steps left along each axis before leaving the grid
        let mut left = [usize::MAX; 3];
        for k in 0..3 {
            let p = o[k] + d[k] * t0;
            idx[k] = (((p - self.lo[k]) / self.cell).floor().max(0.0) as usize).min(self.dims[k] - 1);
            if d[k] > 0.0 {
                step[k] = 1;
                left[k] = self.dims[k] - 1 - idx[k];
                tmax[k] = (self.lo[k] + (idx[k] + 1) as f64 * self.cell - o[k]) * inv[k];
                tdelta[k] = self.cell * inv[k];
            } else if d[k] < 0.0 {
                step[k] = -1;
                left[k] = idx[k];
                tmax[k] = (self.lo[k] + idx[k] as f64 * self.cell - o[k]) * inv[k];
                tdelta[k] = -self.cell * inv[k];
            }
        }
        let mut c = brick_index(self.bricks, idx[0], idx[1], idx[2]);
        let mut best_t = f64::INFINITY;
        let mut best_s = NO_SPHERE;
        let tol = 1e-9 * self.cell;
        loop {
            let (a, b) = (self.cell_start[c] as usize, self.cell_start[c + 1] as usize);
            for k in a..b {
                let q = &self.packed[k];
                let s = self.items[k];
                if s == skip {
                    continue;
                }
                if let Some(t) = ray_sphere_entry(o, d, [q[0], q[1], q[2]], q[3]) {
                    if t < best_t || (t == best_t && s < best_s) {
                        best_t = t;
                        best_s = s;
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
            if best_t <= t_exit + tol || t_exit > t1 || left[k] == 0 {
                break;
            }
            left[k] -= 1;
            idx[k] = (idx[k] as isize + step[k]) as usize;
            c = brick_index(self.bricks, idx[0], idx[1], idx[2]);
            tmax[k] += tdelta[k];
        }
        (best_s != NO_SPHERE).then_some(Hit { sphere: best_s, t: best_t })
    }

    /// The spheres overlapping sphere `s`.
    pub fn overlapping(&self, s: u32) -> &[u32] {
        &self.overlaps[self.overlap_start[s as usize] as usize..self.overlap_start[s as usize + 1] as usize]
    }

    /// A sphere overlapping sphere `s` that strictly contains the point `p`
    /// (a point of s's surface buried in a contact cap).
    pub fn buried_in(&self, p: [f64; 3], s: u32) -> Option<u32> {
        self.overlapping(s).iter().copied().find(|&o| {
            let q = self.centres[o as usize];
            let r = self.radii[o as usize];
            let d = [p[0] - q[0], p[1] - q[1], p[2] - q[2]];
            dot(d, d) < r * r
        })
    }

    /// The sphere indices in Morton order of their centres on the grid's
    /// cells: tracing the spheres in this order keeps the grid's data of one
    /// region in cache.
    pub fn spatial_order(&self) -> Vec<u32> {
        crate::geometry::morton_order(&self.centres, self.cell).into_iter().map(|i| i as u32).collect()
    }

    /// Brute-force first hit over all spheres (the reference of the tests).
    pub fn first_hit_brute_force(&self, o: [f64; 3], d: [f64; 3], skip: u32) -> Option<Hit> {
        let mut best: Option<Hit> = None;
        for s in 0..self.centres.len() as u32 {
            if s == skip {
                continue;
            }
            if let Some(t) = ray_sphere_entry(o, d, self.centres[s as usize], self.radii[s as usize]) {
                if best.is_none_or(|h| t < h.t) {
                    best = Some(Hit { sphere: s, t });
                }
            }
        }
        best
    }
}
