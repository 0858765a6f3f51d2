//! The two-grain checks of the DEM time step (docs/validation.md, "The DEM
//! time step"): each returns what the integrator gives at a step, so that the
//! tests can hold it to its tolerance at the default step and
//! `dustball-bench dem-timestep` can tabulate it against dt.

use super::collide::{collide, sticking_speed, Collision};
use super::contact::ringl_urbassek::ContactLaw;
use super::contact::{equilibrium_overlap, reduced_radius};
use super::system::{Dem, Grains};
use crate::error::Result;

/// Two equal grains of `diameter_m` and `density` colliding head-on at
/// `speed_m_s` with step `dt`.
pub fn head_on(diameter_m: f64, density: f64, speed_m_s: f64, dt: f64) -> Collision {
    Collision {
        radius_i_m: 0.5 * diameter_m,
        radius_j_m: 0.5 * diameter_m,
        density_kg_m3: density,
        speed_m_s,
        impact_parameter_m: 0.0,
        time_step_s: dt,
        max_time_s: 2e-5,
    }
}

/// The critical sticking speed of two 50 µm grains (m/s), bisected to 1e-5.
pub fn sticking(law: &ContactLaw, density: f64, dt: f64) -> Result<f64> {
    sticking_speed(law, &head_on(50e-6, density, 0.1, dt), 1e-5)
}

/// Normal restitution of two 50 µm grains at `speed_m_s`.
pub fn restitution(law: &ContactLaw, density: f64, speed_m_s: f64, dt: f64) -> Result<f64> {
    Ok(collide(law, &head_on(50e-6, density, speed_m_s, dt))?.restitution)
}

/// Which friction term a creep check loads.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Friction {
    Sliding,
    Twisting,
    Rolling,
}

/// A grain of radius `r` bonded at its equilibrium overlap to a fixed one,
/// loaded by `fraction` of the cap of `which` (a tangential force for sliding,
/// a moment about the bond for twisting, about a tangent for rolling), run
/// for `time_s` with step `dt`. Returns (measured, expected): below the cap
/// the creep speed against F/η (sliding, from the displacement; twisting and
/// rolling, from the angular velocity) against M/η; above it the
/// acceleration against (load − cap) over the inertia (for rolling over the
/// fixed grain, I + m r²).
pub fn creep(law: &ContactLaw, density: f64, r: f64, which: Friction, fraction: f64, dt: f64, time_s: f64) -> Result<(f64, f64)> {
    let rr = reduced_radius(r, r);
    let eq = equilibrium_overlap(law.surface_energy, law.effective_modulus, rr);
    let mut g = Grains::new(vec![[0.0; 3], [2.0 * r - eq, 0.0, 0.0]], vec![r, r], density);
    g.inv_mass[1] = 0.0;
    g.inv_inertia[1] = 0.0;
    let m = g.mass[0];
    let inertia = 0.4 * m * r * r;
    let eta_r = law.rotational_damping(rr);
    let (cap, eta, moving_inertia) = match which {
        Friction::Sliding => {
            g.inv_inertia[0] = 0.0; // pure sliding
            (law.sliding_cap(rr, eq), law.tangential_damping, m)
        }
        Friction::Twisting => {
            g.inv_mass[0] = 0.0; // twist in place
            (law.twisting_cap(rr, eq), eta_r, inertia)
        }
        Friction::Rolling => (law.rolling_cap(rr), eta_r, inertia + m * r * r),
    };
    let load = fraction * cap;
    match which {
        Friction::Sliding => g.external_force[0] = [0.0, load, 0.0],
        Friction::Twisting => g.external_torque[0] = [load, 0.0, 0.0],
        Friction::Rolling => g.external_torque[0] = [0.0, 0.0, load],
    }
    let mut dem = Dem::new(*law, g, dt, 0.17);
    let half = (0.5 * time_s / dt).round().max(1.0) as u64;
    dem.run(half)?;
    let (x1, v1, w1, t1) = (dem.grains.position[0][1], dem.grains.velocity[0][1], dem.grains.angular_velocity[0], dem.time_s);
    dem.run(half)?;
    let (x2, v2, w2, t2) = (dem.grains.position[0][1], dem.grains.velocity[0][1], dem.grains.angular_velocity[0], dem.time_s);
    let span = t2 - t1;
    let axis = if which == Friction::Twisting { 0 } else { 2 };
    if fraction < 1.0 {
        let measured = match which {
            Friction::Sliding => (x2 - x1) / span,
            _ => w2[axis],
        };
        Ok((measured, load / eta))
    } else {
        let measured = match which {
            Friction::Sliding => (v2 - v1) / span,
            _ => (w2[axis] - w1[axis]) / span,
        };
        Ok((measured, (load - cap) / moving_inertia))
    }
}
