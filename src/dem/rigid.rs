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
use crate::geometry::vec3::{cross, mat_mul, mat_t_vec, mat_vec, V3};

/// The nearest-to-hand orthonormal matrix: Gram–Schmidt on the columns.
fn orthonormalized(m: &M3) -> M3 {
    let col = |k: usize| [m[0][k], m[1][k], m[2][k]];
    let unit = |v: V3| {
        let l = (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
        [v[0] / l, v[1] / l, v[2] / l]
    };
    let a = unit(col(0));
    let b0 = col(1);
    let d = a[0] * b0[0] + a[1] * b0[1] + a[2] * b0[2];
    let b = unit([b0[0] - d * a[0], b0[1] - d * a[1], b0[2] - d * a[2]]);
    let c = cross(a, b);
    [[a[0], b[0], c[0]], [a[1], b[1], c[1]], [a[2], b[2], c[2]]]
}

/// Rotation by angle θ about coordinate axis k.
fn axis_rotation(k: usize, theta: f64) -> M3 {
    let (s, c) = theta.sin_cos();
    let (a, b) = ((k + 1) % 3, (k + 2) % 3);
    let mut m = [[0.0; 3]; 3];
    m[k][k] = 1.0;
    m[a][a] = c;
    m[a][b] = -s;
    m[b][a] = s;
    m[b][b] = c;
    m
}

/// Eigenvalues and eigenvectors (columns) of a symmetric 3×3 matrix (cyclic Jacobi).
pub fn symmetric_eigen(mut a: M3) -> (V3, M3) {
    let mut v: M3 = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];
    for _ in 0..100 {
        let off = a[0][1].abs() + a[0][2].abs() + a[1][2].abs();
        let scale = a[0][0].abs() + a[1][1].abs() + a[2][2].abs();
        if off <= 1e-15 * scale {
            break;
        }
        for (p, q) in [(0, 1), (0, 2), (1, 2)] {
            if a[p][q] == 0.0 {
                continue;
            }
            let theta = 0.5 * (a[q][q] - a[p][p]) / a[p][q];
            let t = theta.signum() / (theta.abs() + (theta * theta + 1.0).sqrt());
            let t = if theta == 0.0 { 1.0 } else { t };
            let c = 1.0 / (t * t + 1.0).sqrt();
            let s = t * c;
            // A ← Jᵀ A J with J the rotation in the (p, q) plane
            let mut j: M3 = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];
            j[p][p] = c;
            j[q][q] = c;
            j[p][q] = s;
            j[q][p] = -s;
            let jt = [[j[0][0], j[1][0], j[2][0]], [j[0][1], j[1][1], j[2][1]], [j[0][2], j[1][2], j[2][2]]];
            a = mat_mul(&jt, &mat_mul(&a, &j));
            v = mat_mul(&v, &j);
        }
    }
    ([a[0][0], a[1][1], a[2][2]], v)
}

/// The aggregate as a rigid body.
#[derive(Debug, Clone, PartialEq)]
pub struct RigidBody {
    pub mass_kg: f64,
    pub centre_m: V3,
    pub velocity_m_s: V3,
    /// Body → space rotation (columns: the principal axes in space).
    pub rotation: M3,
    /// Angular momentum about the centre of mass, space frame (kg m² s⁻¹).
    pub angular_momentum: V3,
    /// Principal moments of inertia (kg m²).
    pub inertia: V3,
    /// Grain centres in the body frame (m).
    body_positions: Vec<V3>,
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
        let (inertia, mut axes) = symmetric_eigen(tensor);
        // a proper rotation (det = +1)
        let det = axes[0][0] * (axes[1][1] * axes[2][2] - axes[1][2] * axes[2][1])
            - axes[0][1] * (axes[1][0] * axes[2][2] - axes[1][2] * axes[2][0])
            + axes[0][2] * (axes[1][0] * axes[2][1] - axes[1][1] * axes[2][0]);
        if det < 0.0 {
            for row in axes.iter_mut() {
                row[2] = -row[2];
            }
        }
        let body_positions = g.position.iter().map(|x| mat_t_vec(&axes, [x[0] - com[0], x[1] - com[1], x[2] - com[2]])).collect();
        RigidBody {
            mass_kg: mass,
            centre_m: com,
            velocity_m_s: [p[0] / mass, p[1] / mass, p[2] / mass],
            rotation: axes,
            angular_momentum: l,
            inertia,
            body_positions,
        }
    }

    /// Angular velocity, space frame (s⁻¹).
    pub fn angular_velocity(&self) -> V3 {
        let pi = mat_t_vec(&self.rotation, self.angular_momentum);
        mat_vec(&self.rotation, [pi[0] / self.inertia[0], pi[1] / self.inertia[1], pi[2] / self.inertia[2]])
    }

    /// Translational plus rotational kinetic energy (J).
    pub fn kinetic_energy(&self) -> f64 {
        let v = self.velocity_m_s;
        let pi = mat_t_vec(&self.rotation, self.angular_momentum);
        0.5 * self.mass_kg * (v[0] * v[0] + v[1] * v[1] + v[2] * v[2])
            + 0.5 * (pi[0] * pi[0] / self.inertia[0] + pi[1] * pi[1] / self.inertia[1] + pi[2] * pi[2] / self.inertia[2])
    }

    /// Total force and torque about the centre of mass of per-grain forces
    /// applied at the grain centres (the paper neglects the aerodynamic moment
    /// of each grain).
    pub fn loads(&self, force_N: &[V3]) -> (V3, V3) {
        let mut f = [0.0; 3];
        let mut t = [0.0; 3];
        for (b, fi) in self.body_positions.iter().zip(force_N) {
            let r = mat_vec(&self.rotation, *b);
            let c = cross(r, *fi);
            for k in 0..3 {
                f[k] += fi[k];
                t[k] += c[k];
            }
        }
        (f, t)
    }

    /// One step of length dt under a force and torque held constant over it.
    pub fn step(&mut self, force_N: V3, torque_N_m: V3, dt: f64) {
        for k in 0..3 {
            self.velocity_m_s[k] += 0.5 * dt * force_N[k] / self.mass_kg;
            self.centre_m[k] += dt * self.velocity_m_s[k];
            self.velocity_m_s[k] += 0.5 * dt * force_N[k] / self.mass_kg;
            self.angular_momentum[k] += 0.5 * dt * torque_N_m[k];
        }
        // free rotation: exact rotations about the principal axes, symmetric order
        let mut pi = mat_t_vec(&self.rotation, self.angular_momentum);
        for (axis, frac) in [(0, 0.5), (1, 0.5), (2, 1.0), (1, 0.5), (0, 0.5)] {
            let theta = frac * dt * pi[axis] / self.inertia[axis];
            // the body turns by θ about its axis; the body-frame momentum turns back
            let r = axis_rotation(axis, theta);
            self.rotation = mat_mul(&self.rotation, &r);
            pi = mat_t_vec(&r, pi);
        }
        // L is invariant in free rotation: keep it (exactly conserved), and keep
        // the rotation orthonormal (Gram–Schmidt on its columns)
        let _ = pi;
        self.rotation = orthonormalized(&self.rotation);
        for k in 0..3 {
            self.angular_momentum[k] += 0.5 * dt * torque_N_m[k];
        }
    }

    /// Grain centre i in space (m).
    pub fn grain_position(&self, i: usize) -> V3 {
        let r = mat_vec(&self.rotation, self.body_positions[i]);
        [self.centre_m[0] + r[0], self.centre_m[1] + r[1], self.centre_m[2] + r[2]]
    }

    /// Writes the rigid motion into the grains: positions, velocities
    /// v = V + ω × r and angular velocities ω.
    pub fn write_grains(&self, g: &mut Grains) {
        let w = self.angular_velocity();
        for i in 0..g.len() {
            let x = self.grain_position(i);
            let r = [x[0] - self.centre_m[0], x[1] - self.centre_m[1], x[2] - self.centre_m[2]];
            let wr = cross(w, r);
            g.position[i] = x;
            g.velocity[i] = [self.velocity_m_s[0] + wr[0], self.velocity_m_s[1] + wr[1], self.velocity_m_s[2] + wr[2]];
            g.angular_velocity[i] = w;
        }
    }
}
