//! The aggregate as one rigid body: the cheap model of the DEM for the stretches
//! of the flight where no contact moves (Sect. 4.3.1: "after compression and
//! until disintegration the meteoroid nearly behaves as a rigid body").
//!
//! Translation by velocity Verlet; rotation by the symplectic splitting of
//! Dullweber, Leimkuhler & McLachlan (1997): half a torque kick of the
//! angular momentum, free rotation split into exact rotations about the
//! principal axes (x/2, y/2, z, y/2, x/2), half a kick. |L| is conserved
//! exactly in free rotation and the energy error stays bounded (second order).
//! The step must resolve the rotation (ω dt well below 1 rad): at tens of
//! radians per step the splitting aliases the precession.
//! Built for the coupled stage (issue 7); `Grains` are written back from it.

use super::system::Grains;

pub use crate::geometry::vec3::M3;
use crate::geometry::vec3::{cross, V3};
use nalgebra::{Matrix3, SymmetricEigen, UnitQuaternion, Vector3};

fn v(a: V3) -> Vector3<f64> {
    Vector3::from(a)
}

fn arr(a: Vector3<f64>) -> V3 {
    [a.x, a.y, a.z]
}

/// Eigenvalues and eigenvectors (columns) of a symmetric 3×3 matrix
/// (nalgebra's `SymmetricEigen`).
pub fn symmetric_eigen(a: M3) -> (V3, M3) {
    let e = SymmetricEigen::new(Matrix3::from_fn(|i, j| a[i][j]));
    let m = e.eigenvectors;
    (arr(e.eigenvalues), [[m[(0, 0)], m[(0, 1)], m[(0, 2)]], [m[(1, 0)], m[(1, 1)], m[(1, 2)]], [m[(2, 0)], m[(2, 1)], m[(2, 2)]]])
}

/// The aggregate as a rigid body.
#[derive(Debug, Clone, PartialEq)]
pub struct RigidBody {
    pub mass_kg: f64,
    pub centre_m: V3,
    pub velocity_m_s: V3,
    /// Body → space rotation (the principal axes in space are its columns).
    pub rotation: UnitQuaternion<f64>,
    /// Angular momentum about the centre of mass, space frame (kg m² s⁻¹).
    pub angular_momentum: V3,
    /// Principal moments of inertia (kg m²).
    pub inertia: V3,
    /// Grain centres in the body frame (m).
    body_positions: Vec<Vector3<f64>>,
}

impl RigidBody {
    /// The rigid body of the grains: mass, centre of mass, inertia (each grain
    /// a solid sphere, 0.4 m r², plus the parallel-axis term), and the rigid
    /// motion that carries the grains' total momentum and angular momentum.
    pub fn from_grains(g: &Grains) -> Self {
        let n = g.len();
        let mass: f64 = g.mass.iter().sum();
        let mut com = [0.0; 3];
        let mut p = [0.0; 3];
        for i in 0..n {
            for k in 0..3 {
                com[k] += g.mass[i] * g.position[i][k] / mass;
                p[k] += g.mass[i] * g.velocity[i][k];
            }
        }
        let mut tensor: M3 = [[0.0; 3]; 3];
        let mut l = [0.0; 3];
        for i in 0..n {
            let r = [g.position[i][0] - com[0], g.position[i][1] - com[1], g.position[i][2] - com[2]];
            let r2 = r[0] * r[0] + r[1] * r[1] + r[2] * r[2];
            let own = 0.4 * g.mass[i] * g.radius[i] * g.radius[i];
            for a in 0..3 {
                for b in 0..3 {
                    let delta = if a == b { 1.0 } else { 0.0 };
                    tensor[a][b] += g.mass[i] * (r2 * delta - r[a] * r[b]) + own * delta;
                }
            }
            let rv = cross(r, g.velocity[i]);
            for k in 0..3 {
                l[k] += g.mass[i] * rv[k] + own * g.angular_velocity[i][k];
            }
        }
        let eigen = SymmetricEigen::new(Matrix3::from_fn(|a, b| tensor[a][b]));
        let mut axes = eigen.eigenvectors;
        // a proper rotation (det = +1)
        if axes.determinant() < 0.0 {
            axes.set_column(2, &(-axes.column(2)));
        }
        let rotation = UnitQuaternion::from_matrix(&axes);
        let r_t = rotation.to_rotation_matrix().transpose();
        let body_positions = g.position.iter().map(|x| r_t * (v(*x) - v(com))).collect();
        RigidBody {
            mass_kg: mass,
            centre_m: com,
            velocity_m_s: [p[0] / mass, p[1] / mass, p[2] / mass],
            rotation,
            angular_momentum: l,
            inertia: arr(eigen.eigenvalues),
            body_positions,
        }
    }

    /// Angular velocity, space frame (s⁻¹).
    pub fn angular_velocity(&self) -> V3 {
        let pi = self.rotation.inverse_transform_vector(&v(self.angular_momentum));
        arr(self.rotation * pi.component_div(&v(self.inertia)))
    }

    /// The body → space rotation as a matrix (columns: the principal axes in space).
    pub fn rotation_matrix(&self) -> M3 {
        let m = self.rotation.to_rotation_matrix();
        let m = m.matrix();
        [[m[(0, 0)], m[(0, 1)], m[(0, 2)]], [m[(1, 0)], m[(1, 1)], m[(1, 2)]], [m[(2, 0)], m[(2, 1)], m[(2, 2)]]]
    }

    /// Translational plus rotational kinetic energy (J).
    pub fn kinetic_energy(&self) -> f64 {
        let pi = self.rotation.inverse_transform_vector(&v(self.angular_momentum));
        0.5 * self.mass_kg * v(self.velocity_m_s).norm_squared() + 0.5 * pi.component_mul(&pi).component_div(&v(self.inertia)).sum()
    }

    /// Total force and torque about the centre of mass of per-grain forces
    /// applied at the grain centres (the paper neglects the aerodynamic moment
    /// of each grain).
    pub fn loads(&self, force_N: &[V3]) -> (V3, V3) {
        let r = self.rotation.to_rotation_matrix();
        let mut f = Vector3::zeros();
        let mut t = Vector3::zeros();
        for (b, fi) in self.body_positions.iter().zip(force_N) {
            let fi = v(*fi);
            f += fi;
            t += (r * b).cross(&fi);
        }
        (arr(f), arr(t))
    }

    /// One step of length dt under a force and torque held constant over it:
    /// half a kick, the drift, half a kick.
    pub fn step(&mut self, force_N: V3, torque_N_m: V3, dt: f64) {
        self.kick(force_N, torque_N_m, 0.5 * dt);
        self.drift(dt);
        self.kick(force_N, torque_N_m, 0.5 * dt);
    }

    /// Momentum and angular momentum changed by a force and torque over `h` (a kick).
    pub fn kick(&mut self, force_N: V3, torque_N_m: V3, h: f64) {
        for k in 0..3 {
            self.velocity_m_s[k] += h * force_N[k] / self.mass_kg;
            self.angular_momentum[k] += h * torque_N_m[k];
        }
    }

    /// An impulse `linear` (N s) and an angular impulse about the centre of mass (N m s).
    pub fn apply_impulse(&mut self, linear: V3, angular: V3) {
        for k in 0..3 {
            self.velocity_m_s[k] += linear[k] / self.mass_kg;
            self.angular_momentum[k] += angular[k];
        }
    }

    /// A space-frame vector in the body frame.
    pub fn to_body_frame(&self, a: V3) -> V3 {
        arr(self.rotation.inverse_transform_vector(&v(a)))
    }

    /// I⁻¹ a in the space frame (a torque to an angular acceleration, or an
    /// angular momentum to an angular velocity).
    pub fn inverse_inertia_times(&self, a: V3) -> V3 {
        let pi = self.rotation.inverse_transform_vector(&v(a));
        arr(self.rotation * pi.component_div(&v(self.inertia)))
    }

    /// The free motion over `dt`: translation at the body's velocity, and the
    /// free rotation at its angular momentum.
    pub fn drift(&mut self, dt: f64) {
        for k in 0..3 {
            self.centre_m[k] += dt * self.velocity_m_s[k];
        }
        // free rotation: exact rotations about the principal axes, symmetric
        // order; the body-frame momentum turns back with each
        let mut pi = self.rotation.inverse_transform_vector(&v(self.angular_momentum));
        for (axis, frac) in [(0, 0.5), (1, 0.5), (2, 1.0), (1, 0.5), (0, 0.5)] {
            let theta = frac * dt * pi[axis] / self.inertia[axis];
            let r = UnitQuaternion::from_axis_angle(&Vector3::ith_axis(axis), theta);
            self.rotation *= r;
            pi = r.inverse_transform_vector(&pi);
        }
        // L is invariant in free rotation: it is kept (exactly conserved); the
        // quaternion is kept of unit length
        self.rotation.renormalize();
    }

    /// Writes the rigid motion into the grains: positions, velocities
    /// v = V + ω × r and angular velocities ω.
    pub fn write_grains(&self, g: &mut Grains) {
        self.write_grains_at(g, &(0..g.len()).collect::<Vec<_>>());
    }

    /// The same into the grains `idx` of a larger set (the body's grains, in
    /// the order it was made from).
    pub fn write_grains_at(&self, g: &mut Grains, idx: &[usize]) {
        let w = v(self.angular_velocity());
        let (c, vc) = (v(self.centre_m), v(self.velocity_m_s));
        let m = self.rotation.to_rotation_matrix();
        for (b, &i) in self.body_positions.iter().zip(idx) {
            let r = m * b;
            g.position[i] = arr(c + r);
            g.velocity[i] = arr(vc + w.cross(&r));
            g.angular_velocity[i] = arr(w);
        }
    }
}
