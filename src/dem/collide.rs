//! Two grains colliding (Sect. 4.2.3): the calibration experiment of the
//! dissipation constant A, stepped as the many-grain DEM steps
//! ([`super::system`]): with implicit friction, half kick, the pair's dampers
//! by backward Euler, drift, normal force, half kick; with explicit friction,
//! velocity Verlet with every force of the half-step velocities.

use super::contact::implicit::{normal_damper, normal_state, relax_dampers, Body, DamperFactors, NormalState};
use super::contact::ringl_urbassek::{contact, normal_force_with, ContactLaw, ContactResult, Pair, PairConstants};
use super::contact::{adhesion_force, equilibrium_overlap, reduced_radius};
use crate::error::{Error, Result};
use crate::geometry::vec3::norm;

/// Relative energy gain over a collision that marks the step as unstable.
pub const ENERGY_GAIN_LIMIT: f64 = 1e-3;

/// A collision to simulate.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Collision {
    pub radius_i_m: f64,
    pub radius_j_m: f64,
    pub density_kg_m3: f64,
    /// Relative speed at first contact (m s⁻¹).
    pub speed_m_s: f64,
    /// Impact parameter (m): 0 for head-on.
    pub impact_parameter_m: f64,
    pub time_step_s: f64,
    /// Longest simulated time in contact before the pair counts as stuck (s).
    pub max_time_s: f64,
}

/// What came out of it.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct Outcome {
    pub stuck: bool,
    /// Normal relative speed after / before (0 if stuck).
    pub restitution: f64,
    /// Overlap at the end (m): the equilibrium overlap if stuck, 0 if separated.
    pub final_overlap_m: f64,
    /// Time in contact (s); for a stuck pair, the simulated time.
    pub contact_duration_s: f64,
    pub max_overlap_m: f64,
    /// δ_eq of Eq. 6 for this pair (m).
    pub equilibrium_overlap_m: f64,
    pub steps: u64,
    /// Total kinetic energy after / before (translation and rotation).
    pub kinetic_energy_ratio: f64,
}

fn kinetic(m: [f64; 2], inertia: [f64; 2], v: &[[f64; 3]; 2], w: &[[f64; 3]; 2]) -> f64 {
    let sq = |a: &[f64; 3]| a[0] * a[0] + a[1] * a[1] + a[2] * a[2];
    0.5 * (m[0] * sq(&v[0]) + m[1] * sq(&v[1]) + inertia[0] * sq(&w[0]) + inertia[1] * sq(&w[1]))
}

/// Simulates one collision.
pub fn collide(law: &ContactLaw, c: &Collision) -> Result<Outcome> {
    let (ri, rj) = (c.radius_i_m, c.radius_j_m);
    let m =
        [c.density_kg_m3 * 4.0 / 3.0 * std::f64::consts::PI * ri.powi(3), c.density_kg_m3 * 4.0 / 3.0 * std::f64::consts::PI * rj.powi(3)];
    let inertia = [0.4 * m[0] * ri * ri, 0.4 * m[1] * rj * rj];
    let total = m[0] + m[1];
    let b = c.impact_parameter_m;
    if b.is_nan() || b.abs() >= ri + rj {
        use crate::config::num;
        return Err(Error::Usage(format!("--impact-parameter-m {} must be smaller than the sum of the radii {} m", num(b), num(ri + rj))));
    }
    let sep = ((ri + rj) * (ri + rj) - b * b).sqrt();
    // j moves along −x towards i; first contact now
    let mut x = [[0.0; 3], [sep, b, 0.0]];
    let mut v = [[c.speed_m_s * m[1] / total, 0.0, 0.0], [-c.speed_m_s * m[0] / total, 0.0, 0.0]];
    let mut w = [[0.0; 3]; 2];
    let normal_speed = |x: &[[f64; 3]; 2], v: &[[f64; 3]; 2]| {
        let d = [x[1][0] - x[0][0], x[1][1] - x[0][1], x[1][2] - x[0][2]];
        let n = norm(d);
        ((v[0][0] - v[1][0]) * d[0] + (v[0][1] - v[1][1]) * d[1] + (v[0][2] - v[1][2]) * d[2]) / n
    };
    let vn_in = normal_speed(&x, &v);
    // a step too long for this impact is refused before it can jump through
    // the contact unseen (1 ms at 0.1 m/s moves the grains by 100 µm in one step)
    {
        let m_red = m[0] * m[1] / total;
        let k_h = PairConstants::new(ri, rj).k_hertz(law);
        let t_max = (5.0 * m_red * vn_in * vn_in / (4.0 * k_h)).powf(0.4) / vn_in;
        // (between one and MIN_COLLISION_STEPS steps the run itself stops
        // with a numerical error at first contact, naming the grains)
        let limit = t_max / super::system::min_collision_steps(law);
        if vn_in > 0.0 && c.time_step_s > t_max {
            return Err(Error::value(
                "dem.time_step_s",
                crate::config::num(c.time_step_s),
                &format!(
                    "must be at most {limit:.3e} s for a collision at {} m/s: it reaches its deepest overlap in {t_max:.3e} s, \
                     which needs at least {} steps",
                    crate::config::num(vn_in),
                    super::system::min_collision_steps(law)
                ),
            ));
        }
    }
    let e0 = kinetic(m, inertia, &v, &w);
    let dt = c.time_step_s;
    let mut a = [[0.0; 3]; 2];
    let mut alpha = [[0.0; 3]; 2];
    let mut t = 0.0;
    let mut steps = 0u64;
    let mut max_overlap: f64 = 0.0;
    let rr = reduced_radius(ri, rj);
    let eq = equilibrium_overlap(law.surface_energy, law.effective_modulus, rr);
    let bound = 0.5 * rr; // an overlap of half the reduced radius is a blown-up step
    let implicit = law.implicit_friction();
    let k_pair = PairConstants::new(ri, rj);
    let factors = DamperFactors::new(law, &k_pair, (ri, rj), (1.0 / m[0], 1.0 / inertia[0]), (1.0 / m[1], 1.0 / inertia[1]), dt);
    let overlap_of = |x: &[[f64; 3]; 2]| {
        let d_vec = [x[1][0] - x[0][0], x[1][1] - x[0][1], x[1][2] - x[0][2]];
        let d = norm(d_vec);
        (d_vec, d, ri + rj - d)
    };
    // velocity change of each grain by the last friction step (implicit)
    let mut fric = [[[0.0; 3]; 2]; 2];
    // the normal dissipation as an impulse from the path (`dem.normal_dissipation = "path"`)
    let path = law.path_dissipation();
    let mut normal = NormalState::default();
    let k_h = k_pair.k_hertz(law);
    let k_n = 1.0 / m[0] + 1.0 / m[1];
    let normal_impulse = |bi: &mut Body, bj: &mut Body, d_vec: [f64; 3], d: f64, s: &NormalState| {
        let n = d_vec.map(|c| c / d);
        let u = (0..3).map(|c| (bi.v[c] - bj.v[c]) * n[c]).sum::<f64>();
        let j = normal_damper(law.dissipation, k_h, s, u, k_n, dt);
        for c in 0..3 {
            bi.v[c] -= j * n[c] * bi.inv_mass;
            bj.v[c] += j * n[c] * bj.inv_mass;
        }
    };
    // the state of the normal dissipation at the positions after a drift, from the
    // velocity predicted for the step's end
    let next_state = |s: &NormalState, x: &[[f64; 3]; 2], vp: &[[f64; 3]; 2]| {
        let d_vec = [x[1][0] - x[0][0], x[1][1] - x[0][1], x[1][2] - x[0][2]];
        let d = norm(d_vec);
        let ov = ri + rj - d;
        let u = (0..3).map(|c| (vp[0][c] - vp[1][c]) * d_vec[c]).sum::<f64>() / d;
        let f = if ov > 0.0 { normal_force_with(law, &k_pair, ov, 0.0) } else { 0.0 };
        normal_state(law.dissipation, k_h, ov, s, true, u, f, k_n, dt)
    };
    loop {
        let mut vh = v;
        let mut wh = w;
        for g in 0..2 {
            for k in 0..3 {
                vh[g][k] += 0.5 * dt * a[g][k] - 0.5 * fric[0][g][k];
                wh[g][k] += 0.5 * dt * alpha[g][k] - 0.5 * fric[1][g][k];
            }
        }
        fric = [[[0.0; 3]; 2]; 2];
        if implicit {
            let (d_vec, d, ov) = overlap_of(&x);
            if (ov > 0.0 || (path && normal.last >= 0.0)) && d > 0.0 {
                let mut b = [0, 1].map(|g| Body { v: vh[g], w: wh[g], inv_mass: 1.0 / m[g], inv_inertia: 1.0 / inertia[g] });
                let [bi, bj] = &mut b;
                if path {
                    normal_impulse(&mut *bi, &mut *bj, d_vec, d, &normal);
                }
                if ov > 0.0 {
                    relax_dampers(law, &k_pair, &factors, d_vec, d, ov, dt, bi, bj);
                }
                for g in 0..2 {
                    for k in 0..3 {
                        fric[0][g][k] = b[g].v[k] - vh[g][k];
                        fric[1][g][k] = b[g].w[k] - wh[g][k];
                    }
                    (vh[g], wh[g]) = (b[g].v, b[g].w);
                }
            }
        }
        for g in 0..2 {
            for k in 0..3 {
                x[g][k] += dt * vh[g][k];
            }
        }
        t += dt;
        steps += 1;
        let touching = if implicit {
            // the normal force, with the velocity predicted for the step's end
            let (d_vec, d, ov) = overlap_of(&x);
            (ov > 0.0 && d > 0.0).then(|| {
                let vp = [0, 1].map(|g| [0, 1, 2].map(|k| vh[g][k] + 0.5 * dt * a[g][k] + 0.5 * fric[0][g][k]));
                let vn = if path { 0.0 } else { (0..3).map(|k| (vp[0][k] - vp[1][k]) * d_vec[k]).sum::<f64>() / d };
                if path {
                    normal = next_state(&normal, &x, &vp);
                }
                let f = normal_force_with(law, &k_pair, ov, vn) / d;
                ContactResult { overlap: ov, force_i: d_vec.map(|c| f * c), ..Default::default() }
            })
        } else {
            contact(law, &Pair { x_i: x[0], x_j: x[1], v_i: vh[0], v_j: vh[1], w_i: wh[0], w_j: wh[1], r_i: ri, r_j: rj })
        };
        match touching {
            None => {
                a = [[0.0; 3]; 2];
                alpha = [[0.0; 3]; 2];
                // apart: no force acts any more, the drift velocity is the velocity
                v = vh;
                w = wh;
                fric = [[[0.0; 3]; 2]; 2];
                if path {
                    normal = next_state(&normal, &x, &v);
                }
                if path && normal.last >= 0.0 {
                    // the second half of the last step's normal dissipation
                    let (d_vec, d, _) = overlap_of(&x);
                    let mut b = [0, 1].map(|g| Body { v: v[g], w: w[g], inv_mass: 1.0 / m[g], inv_inertia: 1.0 / inertia[g] });
                    let [bi, bj] = &mut b;
                    normal_impulse(bi, bj, d_vec, d, &normal);
                    (v[0], v[1]) = (b[0].v, b[1].v);
                }
                if normal_speed(&x, &v) < 0.0 || steps > 1 {
                    let vn_out = normal_speed(&x, &v);
                    let e1 = kinetic(m, inertia, &v, &w);
                    // the contact law only takes energy out: a gain is an unstable step
                    // (relative to the larger of the energy brought in and the work of
                    // adhesion over δ_eq: stepping onto the adhesion step at δ = 0 costs
                    // a little energy, which matters only for the slowest contacts)
                    let scale = e0.max(adhesion_force(law.surface_energy, rr) * eq);
                    if e1 - e0 > ENERGY_GAIN_LIMIT * scale {
                        return Err(Error::Numerical(format!(
                            "collision of grains 0 and 1: the kinetic energy grew by {:.3e} of its scale with time step {dt} s \
                             (more than {ENERGY_GAIN_LIMIT:e}); reduce dem.time_step_s",
                            (e1 - e0) / scale
                        )));
                    }
                    return Ok(Outcome {
                        stuck: false,
                        restitution: -vn_out / vn_in,
                        final_overlap_m: 0.0,
                        contact_duration_s: t,
                        max_overlap_m: max_overlap,
                        equilibrium_overlap_m: eq,
                        steps,
                        kinetic_energy_ratio: e1 / e0,
                    });
                }
            }
            Some(r) => {
                if max_overlap == 0.0 {
                    // first contact: is the impact resolved? (as the many-grain DEM checks it)
                    let k_h = k_pair.k_hertz(law);
                    let vn = normal_speed(&x, &vh);
                    let m_red = m[0] * m[1] / total;
                    let steps = (5.0 * m_red * vn * vn / (4.0 * k_h)).powf(0.4) / (vn * dt);
                    if vn > 0.0 && steps < super::system::min_collision_steps(law) {
                        return Err(Error::Numerical(format!(
                            "collision of grains 0 and 1 at {vn} m/s: time step {dt} s resolves it in only {steps:.1} steps \
                             to the deepest overlap (at least {} are needed); reduce dem.time_step_s",
                            super::system::min_collision_steps(law)
                        )));
                    }
                }
                max_overlap = max_overlap.max(r.overlap);
                if !r.overlap.is_finite() || r.overlap > bound {
                    return Err(Error::Numerical(format!(
                        "collision of grains 0 and 1: overlap {} m exceeds {bound} m at t = {t} s with time step {dt} s; \
                         reduce dem.time_step_s",
                        r.overlap
                    )));
                }
                for k in 0..3 {
                    a[0][k] = r.force_i[k] / m[0];
                    a[1][k] = -r.force_i[k] / m[1];
                    alpha[0][k] = r.torque_i[k] / inertia[0];
                    alpha[1][k] = r.torque_j[k] / inertia[1];
                }
                for g in 0..2 {
                    for k in 0..3 {
                        v[g][k] = vh[g][k] + 0.5 * dt * a[g][k] + 0.5 * fric[0][g][k];
                        w[g][k] = wh[g][k] + 0.5 * dt * alpha[g][k] + 0.5 * fric[1][g][k];
                    }
                }
                if t >= c.max_time_s {
                    return Ok(Outcome {
                        stuck: true,
                        restitution: 0.0,
                        final_overlap_m: r.overlap,
                        contact_duration_s: t,
                        max_overlap_m: max_overlap,
                        equilibrium_overlap_m: eq,
                        steps,
                        kinetic_energy_ratio: kinetic(m, inertia, &v, &w) / e0,
                    });
                }
            }
        }
    }
}

/// The critical sticking speed (m s⁻¹): below it the grains stick. Bisection to
/// `rel_tol` after a bracket grown by doubling from 1 mm/s.
pub fn sticking_speed(law: &ContactLaw, base: &Collision, rel_tol: f64) -> Result<f64> {
    let sticks = |v: f64| -> Result<bool> { Ok(collide(law, &Collision { speed_m_s: v, ..*base })?.stuck) };
    let mut lo = 0.0;
    let mut hi = 1e-3;
    while sticks(hi)? {
        lo = hi;
        hi *= 2.0;
        if hi > 1e4 {
            return Err(Error::Numerical("the grains stick even at 10 km/s".into()));
        }
    }
    if lo == 0.0 {
        // bounces at 1 mm/s: look lower
        let mut v = hi;
        while !sticks(v)? {
            hi = v;
            v *= 0.5;
            if v < 1e-9 {
                return Ok(0.0); // never sticks (no dissipation)
            }
        }
        lo = v;
    }
    while (hi - lo) > rel_tol * hi {
        let mid = 0.5 * (lo + hi);
        if sticks(mid)? {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    Ok(0.5 * (lo + hi))
}
