//! Geometry of sphere sets: convex hulls, contacts, directions.

pub mod grid;
pub mod hull;
pub mod rigid_fit;
pub mod spheres;
pub mod vec3;

/// Indices of the points along a Morton (Z-order) curve on a grid of edge
/// `cell` (ties in index order): points close in space end up close in the
/// order, which keeps the data of one region in cache for loops over them.
pub fn morton_order(points: &[[f64; 3]], cell: f64) -> Vec<usize> {
    fn spread(mut v: u64) -> u64 {
        v &= 0x1f_ffff;
        v = (v | v << 32) & 0x1f00000000ffff;
        v = (v | v << 16) & 0x1f0000ff0000ff;
        v = (v | v << 8) & 0x100f00f00f00f00f;
        v = (v | v << 4) & 0x10c30c30c30c30c3;
        (v | v << 2) & 0x1249249249249249
    }
    let mut lo = [f64::INFINITY; 3];
    for p in points {
        for k in 0..3 {
            lo[k] = lo[k].min(p[k]);
        }
    }
    let key = |p: &[f64; 3]| {
        let i = |k: usize| ((p[k] - lo[k]) / cell).floor().max(0.0) as u64;
        spread(i(0)) << 2 | spread(i(1)) << 1 | spread(i(2))
    };
    let mut order: Vec<usize> = (0..points.len()).collect();
    order.sort_by_key(|&i| (key(&points[i]), i));
    order
}
