//! The best rigid motion between two labelled point sets (Kabsch): what a
//! deformation is measured against. The compression of issue 18 is the
//! displacement that is left after it.

use super::vec3::V3;
use nalgebra::{Matrix3, Vector3};

/// The rigid motion b ≈ R (a − c_a) + c_b that minimises Σ w |b − R(a − c_a) − c_b|²,
/// with the weighted centroids c_a and c_b.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RigidFit {
    pub rotation: [[f64; 3]; 3],
    pub centre_a: V3,
    pub centre_b: V3,
    /// The weighted rms of what is left, √(Σ w |b − R(a − c_a) − c_b|² / Σ w) (m).
    pub rms_residual: f64,
}

impl RigidFit {
    /// A point of set b mapped back into the frame of set a: Rᵀ (b − c_b) + c_a.
    pub fn to_a(&self, b: V3) -> V3 {
        let r = &self.rotation;
        let d = [b[0] - self.centre_b[0], b[1] - self.centre_b[1], b[2] - self.centre_b[2]];
        [0, 1, 2].map(|k| r[0][k] * d[0] + r[1][k] * d[1] + r[2][k] * d[2] + self.centre_a[k])
    }
}

/// Kabsch's fit of `b` to `a` (the same points in the same order, weights `w`,
/// e.g. masses). Returns `None` for fewer than 3 points or a zero weight sum.
pub fn rigid_fit(a: &[V3], b: &[V3], w: &[f64]) -> Option<RigidFit> {
    let total: f64 = w.iter().sum();
    if a.len() < 3 || a.len() != b.len() || a.len() != w.len() || total <= 0.0 {
        return None;
    }
    let centre = |p: &[V3]| [0, 1, 2].map(|k| p.iter().zip(w).map(|(x, wi)| wi * x[k]).sum::<f64>() / total);
    let (ca, cb) = (centre(a), centre(b));
    let mut h = Matrix3::zeros();
    for ((x, y), wi) in a.iter().zip(b).zip(w) {
        let pa = Vector3::new(x[0] - ca[0], x[1] - ca[1], x[2] - ca[2]);
        let pb = Vector3::new(y[0] - cb[0], y[1] - cb[1], y[2] - cb[2]);
        h += *wi * pa * pb.transpose();
    }
    let svd = h.svd(true, true);
    let (u, vt) = (svd.u?, svd.v_t?);
    // a reflection is not a motion: flip the weakest axis if det < 0
    let d = (vt.transpose() * u.transpose()).determinant().signum();
    let r = vt.transpose() * Matrix3::from_diagonal(&Vector3::new(1.0, 1.0, d)) * u.transpose();
    let rotation = [0, 1, 2].map(|i| [0, 1, 2].map(|j| r[(i, j)]));
    let mut sum = 0.0;
    for ((x, y), wi) in a.iter().zip(b).zip(w) {
        let pa = Vector3::new(x[0] - ca[0], x[1] - ca[1], x[2] - ca[2]);
        let res = Vector3::new(y[0] - cb[0], y[1] - cb[1], y[2] - cb[2]) - r * pa;
        sum += wi * res.norm_squared();
    }
    Some(RigidFit { rotation, centre_a: ca, centre_b: cb, rms_residual: (sum / total).sqrt() })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn rotate(r: &Matrix3<f64>, p: V3) -> V3 {
        let v = r * Vector3::new(p[0], p[1], p[2]);
        [v[0], v[1], v[2]]
    }

    #[test]
    fn a_rigid_motion_is_recovered_and_leaves_nothing() {
        let a: Vec<V3> = (0..50).map(|i| [(i as f64 * 0.37).sin(), (i as f64 * 0.91).cos(), 0.02 * i as f64]).collect();
        let w: Vec<f64> = (0..50).map(|i| 1.0 + (i % 3) as f64).collect();
        let rot = *nalgebra::Rotation3::from_euler_angles(0.3, -1.1, 2.0).matrix();
        let b: Vec<V3> = a.iter().map(|p| rotate(&rot, *p)).map(|p| [p[0] + 5.0, p[1] - 2.0, p[2] + 0.5]).collect();
        let f = rigid_fit(&a, &b, &w).unwrap();
        assert!(f.rms_residual < 1e-12, "{}", f.rms_residual);
        for i in 0..3 {
            for j in 0..3 {
                assert!((f.rotation[i][j] - rot[(i, j)]).abs() < 1e-12);
            }
        }
        for (p, q) in a.iter().zip(&b) {
            let back = f.to_a(*q);
            assert!((0..3).all(|k| (back[k] - p[k]).abs() < 1e-12), "{back:?} vs {p:?}");
        }
    }

    #[test]
    fn a_deformation_is_what_is_left_and_a_mirror_image_is_not_a_rotation() {
        // two points of four moved by ±e along z, symmetric: the fit is the identity, rms = e/√2
        let a: Vec<V3> = vec![[1.0, 0.0, 0.0], [-1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, -1.0, 0.0]];
        let e = 1e-3;
        let mut b = a.clone();
        b[0][0] += e;
        b[1][0] -= e;
        let f = rigid_fit(&a, &b, &[1.0; 4]).unwrap();
        assert!((f.rms_residual - e / 2f64.sqrt()).abs() < 1e-12, "{}", f.rms_residual);
        // a mirror image: the best rotation leaves a residual, det R = +1
        let a: Vec<V3> = vec![[1.0, 0.0, 0.0], [0.0, 2.0, 0.0], [0.0, 0.0, 3.0], [0.0, 0.0, 0.0]];
        let b: Vec<V3> = a.iter().map(|p| [-p[0], p[1], p[2]]).collect();
        let f = rigid_fit(&a, &b, &[1.0; 4]).unwrap();
        let r = Matrix3::from_fn(|i, j| f.rotation[i][j]);
        assert!((r.determinant() - 1.0).abs() < 1e-12);
        assert!(f.rms_residual > 0.1);
        assert!(rigid_fit(&a[..2], &b[..2], &[1.0; 2]).is_none());
    }
}
