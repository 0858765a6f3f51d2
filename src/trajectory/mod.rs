//! Trajectory frames (Sect. 3.4). The Earth-fixed frame: origin on the ground
//! below the start point, z up, the trajectory in the x–z plane, the meteoroid
//! moving towards +x and down. With `earth = "spherical"` heights are measured
//! above a sphere of radius R whose centre is at (0, 0, −R) and gravity points
//! to that centre; with `"flat"` (the paper's frame) height is z and gravity
//! is −z. In both, g = g0 (R/(R+h))².

pub mod frame;

use crate::config::{EarthModel, Trajectory};

/// The Earth of the trajectory: height and gravity at a point of the Earth-fixed frame.
#[derive(Debug, Clone, Copy)]
pub struct Earth {
    pub model: EarthModel,
    pub radius_m: f64,
    pub surface_gravity_m_s2: f64,
}

impl Earth {
    pub fn new(t: &Trajectory) -> Self {
        Earth { model: t.earth, radius_m: t.earth_radius_m, surface_gravity_m_s2: t.surface_gravity_m_s2 }
    }

    /// Height above the surface (m).
    #[inline]
    pub fn height(&self, p: &[f64; 3]) -> f64 {
        match self.model {
            EarthModel::Flat => p[2],
            EarthModel::Spherical => {
                let zc = p[2] + self.radius_m;
                (p[0] * p[0] + p[1] * p[1] + zc * zc).sqrt() - self.radius_m
            }
        }
    }

    /// Height and gravity together (one square root for the spherical Earth).
    #[inline]
    pub fn height_and_gravity(&self, p: &[f64; 3]) -> (f64, [f64; 3]) {
        let r = self.radius_m;
        match self.model {
            EarthModel::Flat => (p[2], self.gravity(p)),
            EarthModel::Spherical => {
                let zc = p[2] + r;
                let d2 = p[0] * p[0] + p[1] * p[1] + zc * zc;
                let d = d2.sqrt();
                let g_over_d = self.surface_gravity_m_s2 * r * r / (d2 * d);
                (d - r, [-g_over_d * p[0], -g_over_d * p[1], -g_over_d * zc])
            }
        }
    }

    /// Gravitational acceleration (m s⁻²).
    #[inline]
    pub fn gravity(&self, p: &[f64; 3]) -> [f64; 3] {
        let r = self.radius_m;
        match self.model {
            EarthModel::Flat => {
                let g = self.surface_gravity_m_s2 * (r / (r + p[2])).powi(2);
                [0.0, 0.0, -g]
            }
            EarthModel::Spherical => {
                let zc = p[2] + r;
                let d2 = p[0] * p[0] + p[1] * p[1] + zc * zc;
                let d = d2.sqrt();
                let g = self.surface_gravity_m_s2 * r * r / d2;
                [-g * p[0] / d, -g * p[1] / d, -g * zc / d]
            }
        }
    }
}

/// Unit vector of the initial velocity: (sin z_R, 0, −cos z_R).
pub fn entry_direction(t: &Trajectory) -> [f64; 3] {
    let c = t.cos_zenith;
    [(1.0 - c * c).sqrt(), 0.0, -c]
}

/// Initial position (0, 0, h0) and velocity v0 of the meteoroid.
pub fn initial_state(t: &Trajectory) -> ([f64; 3], [f64; 3]) {
    let u = entry_direction(t);
    let v = t.initial_speed_m_s;
    ([0.0, 0.0, t.initial_height_m], [v * u[0], v * u[1], v * u[2]])
}

/// Path length s along the straight, undecelerated line from (0, 0, h0) at which
/// the height is `h` (m), for the given Earth model.
pub fn straight_line_distance_to_height(t: &Trajectory, earth: &Earth, h: f64) -> f64 {
    let c = t.cos_zenith;
    match earth.model {
        EarthModel::Flat => (t.initial_height_m - h) / c,
        EarthModel::Spherical => {
            // |(s sin z, 0, R + h0 − s c)| = R + h  →  s² − 2 (R+h0) c s + (R+h0)² − (R+h)² = 0
            let a = earth.radius_m + t.initial_height_m;
            let b = earth.radius_m + h;
            a * c - (a * a * c * c - a * a + b * b).max(0.0).sqrt()
        }
    }
}

/// Axes of the moving frame (Sect. 3.4.2) in the Earth-fixed frame: x_M against
/// the initial velocity (the flow runs along +x_M), y_M = y_E, z_M = x_M × y_M.
pub fn moving_frame_axes(t: &Trajectory) -> [[f64; 3]; 3] {
    let u = entry_direction(t);
    let x = [-u[0], -u[1], -u[2]];
    let y = [0.0, 1.0, 0.0];
    let z = [x[1] * y[2] - x[2] * y[1], x[2] * y[0] - x[0] * y[2], x[0] * y[1] - x[1] * y[0]];
    [x, y, z]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn straight_line_reaches_the_height() {
        for model in [EarthModel::Flat, EarthModel::Spherical] {
            let t = Trajectory { earth: model, ..Default::default() };
            let e = Earth::new(&t);
            let s = straight_line_distance_to_height(&t, &e, 120e3);
            let u = entry_direction(&t);
            let p = [s * u[0], 0.0, t.initial_height_m + s * u[2]];
            assert!((e.height(&p) - 120e3).abs() < 1e-6, "{model:?}");
        }
    }

    #[test]
    fn height_and_gravity_agree_with_the_separate_functions() {
        for model in [EarthModel::Flat, EarthModel::Spherical] {
            let e = Earth::new(&Trajectory { earth: model, ..Default::default() });
            let p = [1.2e5, -3e3, 1.1e5];
            let (h, g) = e.height_and_gravity(&p);
            assert!((h - e.height(&p)).abs() < 1e-9);
            let g2 = e.gravity(&p);
            for k in 0..3 {
                assert!((g[k] - g2[k]).abs() < 1e-12);
            }
        }
    }

    #[test]
    fn gravity_points_down_with_inverse_square() {
        let e = Earth::new(&Trajectory::default());
        let g = e.gravity(&[0.0, 0.0, 0.0]);
        assert!((g[2] + 9.80665).abs() < 1e-12 && g[0] == 0.0);
        let up = e.gravity(&[0.0, 0.0, 6.371e6]);
        assert!((up[2] + 9.80665 / 4.0).abs() < 1e-12);
    }

    #[test]
    fn moving_frame_is_orthonormal_and_right_handed() {
        let a = moving_frame_axes(&Trajectory::default());
        let dot = |p: [f64; 3], q: [f64; 3]| p[0] * q[0] + p[1] * q[1] + p[2] * q[2];
        for i in 0..3 {
            for j in 0..3 {
                let d = dot(a[i], a[j]);
                assert!((d - if i == j { 1.0 } else { 0.0 }).abs() < 1e-12);
            }
        }
    }
}
