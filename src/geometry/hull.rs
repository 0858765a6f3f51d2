//! Convex hulls (parry3d's quickhull) and the convex hull of a union of spheres, which defines
//! the porosity of an aggregate (Sect. 2.3).

use super::vec3::{distance, norm};
use std::f64::consts::PI;

/// Volume of the convex hull of a point set (m³). `None` if the points span no volume.
pub fn hull_volume(points: &[[f64; 3]]) -> Option<f64> {
    hull_with_facets(points).map(|h| h.volume)
}

/// A convex hull: its volume and its facet planes (outward unit normal n,
/// offset o, with n·x + o ≤ 0 inside).
pub struct Hull {
    pub volume: f64,
    pub planes: Vec<([f64; 3], f64)>,
}

/// Convex hull with volume and facet planes (parry3d's quickhull, pure Rust;
/// it agrees with qhull's volumes to 4e-15 on the aggregates, docs/benchmarks.md).
pub fn hull_with_facets(points: &[[f64; 3]]) -> Option<Hull> {
    use parry3d_f64::math::Vector;
    if points.len() < 4 {
        return None;
    }
    let pts: Vec<Vector> = points.iter().map(|p| Vector::new(p[0], p[1], p[2])).collect();
    // parry panics on some degenerate sets instead of returning an error
    let hull = std::panic::catch_unwind(|| parry3d_f64::transformation::try_convex_hull(&pts)).ok()?.ok()?;
    let (verts, triangles) = hull;
    let n = points.len() as f64;
    let mut c = [0.0; 3];
    for p in points {
        for k in 0..3 {
            c[k] += p[k] / n;
        }
    }
    let mut volume = 0.0;
    let mut planes = Vec::with_capacity(triangles.len());
    for t in &triangles {
        let [p0, p1, p2] = t.map(|i| verts[i as usize]);
        let a = [p0.x - c[0], p0.y - c[1], p0.z - c[2]];
        let b = [p1.x - c[0], p1.y - c[1], p1.z - c[2]];
        let d = [p2.x - c[0], p2.y - c[1], p2.z - c[2]];
        let det = a[0] * (b[1] * d[2] - b[2] * d[1]) - a[1] * (b[0] * d[2] - b[2] * d[0]) + a[2] * (b[0] * d[1] - b[1] * d[0]);
        volume += det.abs() / 6.0;
        // facet plane: outward unit normal (pointing away from the centroid)
        let e1 = [b[0] - a[0], b[1] - a[1], b[2] - a[2]];
        let e2 = [d[0] - a[0], d[1] - a[1], d[2] - a[2]];
        let mut nrm = [e1[1] * e2[2] - e1[2] * e2[1], e1[2] * e2[0] - e1[0] * e2[2], e1[0] * e2[1] - e1[1] * e2[0]];
        let len = norm(nrm);
        if len == 0.0 {
            continue;
        }
        let side = nrm[0] * a[0] + nrm[1] * a[1] + nrm[2] * a[2];
        let s = if side < 0.0 { -1.0 / len } else { 1.0 / len };
        for k in 0..3 {
            nrm[k] *= s;
        }
        let offset = -(nrm[0] * p0.x + nrm[1] * p0.y + nrm[2] * p0.z);
        planes.push((nrm, offset));
    }
    (volume > 0.0).then_some(Hull { volume, planes })
}

/// `n` nearly uniform unit vectors (Fibonacci lattice).
pub fn fibonacci_directions(n: usize) -> Vec<[f64; 3]> {
    let golden = PI * (3.0 - 5f64.sqrt());
    (0..n)
        .map(|i| {
            let z = 1.0 - (2.0 * i as f64 + 1.0) / n as f64;
            let r = (1.0 - z * z).sqrt();
            let phi = golden * i as f64;
            [r * phi.cos(), r * phi.sin(), z]
        })
        .collect()
}

/// Volume of the convex hull of a union of spheres (m³).
///
/// Each sphere is represented by `directions` points on its surface; the hull
/// of those points is inscribed in the true hull, with a relative volume error
/// of about 3 (r/R) (1 − cos α) for grains of radius r on a hull of radius R,
/// α the largest angular gap of the directions (≈ 1e-4 for 100 directions and
/// the Draconid aggregate). Only spheres that can touch the hull are sampled:
/// a sphere whose centre lies deeper than the inscribed radius of the hull of
/// the centres, less (r_max − r_min), cannot (docs/model.md).
pub fn sphere_union_hull_volume(centres: &[[f64; 3]], radii: &[f64], directions: usize) -> Option<f64> {
    let dirs = fibonacci_directions(directions);
    let n = centres.len();
    if n == 0 {
        return None;
    }
    let r_min = radii.iter().cloned().fold(f64::INFINITY, f64::min);
    let mut candidates: Vec<usize> = (0..n).collect();
    if n >= 64 {
        if let Some(h) = hull_with_facets(centres) {
            let mut c = [0.0; 3];
            for p in centres {
                for k in 0..3 {
                    c[k] += p[k] / n as f64;
                }
            }
            // inscribed radius of the centre hull about the centroid
            let r_in = h.planes.iter().map(|(nrm, o)| -(nrm[0] * c[0] + nrm[1] * c[1] + nrm[2] * c[2] + o)).fold(f64::INFINITY, f64::min);
            if r_in.is_finite() && r_in > 0.0 {
                candidates.retain(|&i| {
                    let d = distance(centres[i], c);
                    d + radii[i] >= r_in + r_min
                });
            }
        }
    }
    let mut pts = Vec::with_capacity(candidates.len() * dirs.len());
    for &i in &candidates {
        for u in &dirs {
            pts.push([centres[i][0] + radii[i] * u[0], centres[i][1] + radii[i] * u[1], centres[i][2] + radii[i] * u[2]]);
        }
    }
    hull_volume(&pts)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn unit_cube_volume() {
        let mut pts = vec![];
        for x in [0.0, 1.0] {
            for y in [0.0, 1.0] {
                for z in [0.0, 1.0] {
                    pts.push([x, y, z]);
                }
            }
        }
        pts.push([0.5, 0.5, 0.5]);
        pts.push([0.5, 0.5, 1.0]); // on a face
        assert!((hull_volume(&pts).unwrap() - 1.0).abs() < 1e-12);
    }

    #[test]
    fn facet_planes_are_outward_and_touch_the_hull() {
        // 500 points in a ball: every point is inside or on every plane, every
        // plane passes through at least three points, and the planes' normals are unit
        let pts: Vec<[f64; 3]> = fibonacci_directions(500)
            .iter()
            .enumerate()
            .map(|(i, d)| {
                let s = 1.0 - 0.3 * ((i * 7919) % 11) as f64 / 11.0;
                [d[0] * s + 2.0, d[1] * s - 1.0, d[2] * s]
            })
            .collect();
        let h = hull_with_facets(&pts).unwrap();
        assert!(h.planes.len() >= 4);
        for (n, o) in &h.planes {
            assert!((norm(*n) - 1.0).abs() < 1e-12);
            let dist: Vec<f64> = pts.iter().map(|p| n[0] * p[0] + n[1] * p[1] + n[2] * p[2] + o).collect();
            assert!(dist.iter().all(|&d| d < 1e-12), "a point outside a facet plane");
            assert!(dist.iter().filter(|d| d.abs() < 1e-12).count() >= 3);
        }
        // the hull is inscribed in the unit ball at (2, -1, 0) and holds the ball of radius 0.7
        assert!(h.volume < 4.0 / 3.0 * PI && h.volume > 4.0 / 3.0 * PI * 0.7f64.powi(3), "{}", h.volume);
    }

    #[test]
    fn degenerate_sets_have_no_hull() {
        assert!(hull_volume(&[[0.0; 3], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]]).is_none());
        // four coplanar points
        assert!(hull_volume(&[[0.0; 3], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [1.0, 1.0, 0.0]]).is_none());
    }

    #[test]
    fn single_sphere_hull_approaches_sphere_volume() {
        let v = sphere_union_hull_volume(&[[0.0; 3]], &[1.0], 2000).unwrap();
        let exact = 4.0 / 3.0 * PI;
        assert!(v < exact && (exact - v) / exact < 5e-3, "{v}");
    }

    #[test]
    fn two_spheres_hull_is_a_capsule() {
        // hull of two unit spheres 2 apart: cylinder (π·1²·2) + sphere (4π/3)
        let v = sphere_union_hull_volume(&[[0.0; 3], [2.0, 0.0, 0.0]], &[1.0, 1.0], 4000).unwrap();
        let exact = 2.0 * PI + 4.0 / 3.0 * PI;
        assert!((exact - v) / exact < 5e-3, "{v} vs {exact}");
    }

    #[test]
    fn candidate_filter_does_not_change_the_volume() {
        // 300 spheres filling a ball: filtered and unfiltered hulls agree
        let dirs = fibonacci_directions(300);
        let centres: Vec<[f64; 3]> = dirs
            .iter()
            .enumerate()
            .map(|(i, d)| {
                let s = ((i % 7) as f64 + 1.0) / 7.0;
                [d[0] * s, d[1] * s, d[2] * s]
            })
            .collect();
        let radii: Vec<f64> = (0..300).map(|i| 0.05 + 0.01 * (i % 3) as f64).collect();
        let filtered = sphere_union_hull_volume(&centres, &radii, 50).unwrap();
        let mut pts = vec![];
        for (c, r) in centres.iter().zip(&radii) {
            for u in fibonacci_directions(50) {
                pts.push([c[0] + r * u[0], c[1] + r * u[1], c[2] + r * u[2]]);
            }
        }
        let full = hull_volume(&pts).unwrap();
        assert!((filtered - full).abs() < 1e-12 * full, "{filtered} vs {full}");
    }
}
