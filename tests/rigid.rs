//! The aggregate as one rigid body (`dem::rigid`): closed forms of rigid-body
//! motion and the consistency with the grains it stands for.

use dustball::dem::rigid::{symmetric_eigen, RigidBody};
use dustball::dem::system::Grains;
use rand::{RngExt, SeedableRng};

fn blob(n: usize, seed: u64, stretch: [f64; 3]) -> Grains {
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    let pos = (0..n)
        .map(|_| {
            [stretch[0] * (rng.random::<f64>() - 0.5), stretch[1] * (rng.random::<f64>() - 0.5), stretch[2] * (rng.random::<f64>() - 0.5)]
        })
        .collect();
    let radius = (0..n).map(|_| 20e-6 + 10e-6 * rng.random::<f64>()).collect();
    Grains::new(pos, radius, 3000.0)
}

fn norm(v: [f64; 3]) -> f64 {
    (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt()
}

#[test]
fn jacobi_eigen_decomposes_a_symmetric_matrix() {
    let a = [[4.0, 1.0, -2.0], [1.0, 3.0, 0.5], [-2.0, 0.5, 6.0]];
    let (l, v) = symmetric_eigen(a);
    for k in 0..3 {
        let x = [v[0][k], v[1][k], v[2][k]];
        for i in 0..3 {
            let ax = a[i][0] * x[0] + a[i][1] * x[1] + a[i][2] * x[2];
            assert!((ax - l[k] * x[i]).abs() < 1e-12, "eigenpair {k}");
        }
    }
    assert!((l.iter().sum::<f64>() - 13.0).abs() < 1e-12);
}

#[test]
fn the_rigid_body_carries_the_grains_momentum_and_angular_momentum() {
    let mut g = blob(300, 1, [1e-3, 6e-4, 3e-4]);
    // a rigid motion: V + ω × r for every grain
    let (v0, w0) = ([3.0, -1.0, 0.5], [200.0, -50.0, 120.0]);
    for i in 0..g.len() {
        let r = g.position[i];
        g.velocity[i] = [v0[0] + w0[1] * r[2] - w0[2] * r[1], v0[1] + w0[2] * r[0] - w0[0] * r[2], v0[2] + w0[0] * r[1] - w0[1] * r[0]];
        g.angular_velocity[i] = w0;
    }
    let b = RigidBody::from_grains(&g);
    let w = b.angular_velocity();
    for k in 0..3 {
        assert!((w[k] - w0[k]).abs() < 1e-9 * norm(w0), "ω {w:?} vs {w0:?}");
    }
    let p = g.momentum();
    for k in 0..3 {
        assert!((b.mass_kg * b.velocity_m_s[k] - p[k]).abs() < 1e-12 * norm(p));
    }
    // and writes them back
    let mut h = g.clone();
    b.write_grains(&mut h);
    for i in 0..g.len() {
        for k in 0..3 {
            assert!((h.position[i][k] - g.position[i][k]).abs() < 1e-15);
            assert!((h.velocity[i][k] - g.velocity[i][k]).abs() < 1e-9 * norm(v0));
        }
    }
}

#[test]
fn free_rotation_conserves_angular_momentum_exactly_and_energy_to_second_order() {
    let mut g = blob(200, 2, [1e-3, 6e-4, 3e-4]);
    for w in g.angular_velocity.iter_mut() {
        *w = [0.0; 3];
    }
    let mut b = RigidBody::from_grains(&g);
    // spin about a direction off every principal axis
    let w = [150.0, 300.0, -80.0];
    let iw = {
        // L = I ω with I from the principal frame
        let r = b.rotation_matrix();
        let body = [
            r[0][0] * w[0] + r[1][0] * w[1] + r[2][0] * w[2],
            r[0][1] * w[0] + r[1][1] * w[1] + r[2][1] * w[2],
            r[0][2] * w[0] + r[1][2] * w[1] + r[2][2] * w[2],
        ];
        let pi = [b.inertia[0] * body[0], b.inertia[1] * body[1], b.inertia[2] * body[2]];
        [
            r[0][0] * pi[0] + r[0][1] * pi[1] + r[0][2] * pi[2],
            r[1][0] * pi[0] + r[1][1] * pi[1] + r[1][2] * pi[2],
            r[2][0] * pi[0] + r[2][1] * pi[1] + r[2][2] * pi[2],
        ]
    };
    b.angular_momentum = iw;
    let (l0, e0) = (b.angular_momentum, b.kinetic_energy());
    let period = 2.0 * std::f64::consts::PI / norm(w);
    let run = |b0: &RigidBody, dt: f64, steps: usize| {
        let mut b = b0.clone();
        let mut worst: f64 = 0.0;
        for _ in 0..steps {
            b.step([0.0; 3], [0.0; 3], dt);
            worst = worst.max((b.kinetic_energy() / e0 - 1.0).abs());
        }
        (b, worst)
    };
    let (b1, de1) = run(&b, period / 200.0, 20_000);
    for k in 0..3 {
        assert!((b1.angular_momentum[k] - l0[k]).abs() < 1e-10 * norm(l0), "L drifted: {:?} vs {l0:?}", b1.angular_momentum);
    }
    let (_, de2) = run(&b, period / 400.0, 40_000);
    assert!(de1 < 1e-3, "energy error {de1}");
    assert!((de1 / de2 - 4.0).abs() < 0.8, "second order: {de1} / {de2}");
    // the grains stay a rigid body: distances unchanged
    let mut h = g.clone();
    b1.write_grains(&mut h);
    for (i, j) in [(0, 1), (5, 77), (150, 199)] {
        let d = |p: &Vec<[f64; 3]>| norm([p[i][0] - p[j][0], p[i][1] - p[j][1], p[i][2] - p[j][2]]);
        assert!((d(&h.position) / d(&g.position) - 1.0).abs() < 1e-10);
    }
}

#[test]
fn constant_force_and_torque_about_a_principal_axis_integrate_exactly() {
    let g = blob(100, 3, [1e-3, 1e-3, 1e-3]);
    let mut b = RigidBody::from_grains(&g);
    // the axis of the largest moment: rotation about it is stable (about the
    // middle one, round-off grows: the tennis-racket instability)
    let a = (0..3).max_by(|&x, &y| b.inertia[x].total_cmp(&b.inertia[y])).unwrap();
    let m = b.rotation_matrix();
    let axis = [m[0][a], m[1][a], m[2][a]];
    // ω dt stays below 0.1 rad (a step the coupled stage would take)
    let tau = 0.08 * b.inertia[a] / 1e-3;
    let f = [2e-6, 0.0, -1e-6];
    let x0 = b.centre_m;
    let dt = 1e-3;
    for _ in 0..1000 {
        b.step(f, [tau * axis[0], tau * axis[1], tau * axis[2]], dt);
    }
    let t = 1.0;
    let w = b.angular_velocity();
    let expect = tau * t / b.inertia[a];
    for k in 0..3 {
        assert!((w[k] - expect * axis[k]).abs() < 1e-9 * expect, "ω {w:?}");
        let x = x0[k] + 0.5 * f[k] / b.mass_kg * t * t;
        assert!((b.centre_m[k] - x).abs() < 1e-12 + 1e-9 * (x - x0[k]).abs(), "centre {k}");
    }
    // the loads of per-grain forces: a uniform field gives no torque about the centre of mass... only if ∝ mass
    let per: Vec<[f64; 3]> = g.mass.iter().map(|m| [m * 9.8, 0.0, 0.0]).collect();
    let (ft, tt) = RigidBody::from_grains(&g).loads(&per);
    assert!((ft[0] - g.mass.iter().sum::<f64>() * 9.8).abs() < 1e-12 * ft[0]);
    assert!(norm(tt) < 1e-12 * ft[0] * 1e-3, "gravity-like loads give no torque: {tt:?}");
}
