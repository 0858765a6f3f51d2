//! Rigid clumps inside the DEM (issue 19, `coupling.mechanics = "partial-rigid"`):
//! a set of bonded grains whose contacts all hold, carried as one rigid body
//! while the grains around it take DEM steps (Yade's clumps, rapier's islands).
//!
//! A clump's grains stay in the DEM's arrays with their true masses, but
//! with zero inverse mass and inertia: kinematic, moved by the clump's body.
//! The pairs inside a clump leave the neighbour list (their bonds are kept);
//! the pairs on its boundary stay, and what they exert on its grains goes to
//! the body:
//! - the normal forces, with the external loads, as the body's force and
//!   torque about its centre of mass (velocity Verlet, as the grains);
//! - the friction dampers' impulses of the sweep: each boundary pair relaxes
//!   its free grain against the clump grain as against a wall (the free
//!   grain's mobility only), and the clump takes the opposite impulse at the
//!   step's end. So momentum and angular momentum are exact; the clump's own
//!   recoil within the sweep is lagged by the sweep, an error of the order of
//!   the free grain's mass over the clump's (docs/model.md, "Partial-rigid").
//!
//! The kernel here is the load margin a clump is kept by: the creep its
//! bonds would carry if it were not rigid ([`margin`]).

use super::contact::ringl_urbassek::ContactLaw;
use super::rigid::RigidBody;
use super::system::Grains;
use crate::geometry::vec3::{cross, norm, V3};

/// A rigid clump of the DEM's grains.
#[derive(Debug, Clone)]
pub struct Clump {
    /// The grains, as indices of the DEM, ascending.
    pub members: Vec<u32>,
    pub body: RigidBody,
    /// Each member's true (1/m, 1/I), given back when the clump dissolves.
    pub(crate) inverse: Vec<(f64, f64)>,
    /// Its internal bonds (DEM indices, i < j): out of the neighbour list
    /// while it lasts, bonds again when it dissolves.
    pub bonds: Vec<(u32, u32)>,
    /// The largest distance from a grain centre to a contact point (m).
    pub extent_m: f64,
    pub weakest: Weakest,
    /// Its load margin at the last force evaluation.
    pub margin: Margin,
    /// Its grains' residual loads when it was formed, in its body frame (N),
    /// and the sum of their magnitudes: what the DEM found its bonds to hold.
    pub(crate) held: Vec<V3>,
    pub(crate) held_sum_N: f64,
    /// The force and torque about its centre of mass of the last force evaluation.
    pub(crate) force: V3,
    pub(crate) torque: V3,
}

/// Rigid acceleration of a member at `r` from the centre of mass: A + α × r + Ω × (Ω × r).
fn rigid_acceleration(acc: V3, alpha: V3, omega: V3, r: V3) -> V3 {
    let t = cross(alpha, r);
    let c = cross(omega, cross(omega, r));
    [acc[0] + t[0] + c[0], acc[1] + t[1] + c[1], acc[2] + t[2] + c[2]]
}

/// What a clump's internal bonds would have to carry to keep it rigid, as
/// fractions of what they can carry without moving (below 1: every bond holds).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Margin {
    /// Upper bound of the moment across any internal contact over the weakest
    /// bond's rolling cap (Eq. 29).
    pub rolling: f64,
    /// Upper bound of the tangential force over the weakest bond's sliding cap (Eq. 26).
    pub sliding: f64,
    /// The creep (m/s) that moment would drive through the weakest rolling
    /// damper below its cap, at the grain's radius.
    pub creep_m_s: f64,
    /// Σ|f − m a| of its grains (N).
    pub residual_sum_N: f64,
}

/// The weakest of a clump's bonds: the smallest rolling cap (N m), sliding
/// cap (N) and rolling damping η_roll (kg m² s⁻¹), with the grain radius
/// (m) at which a rolling creep is measured.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Weakest {
    pub rolling_cap: f64,
    pub sliding_cap: f64,
    pub rolling_damping: f64,
    pub radius_m: f64,
}

impl Weakest {
    /// Over the bonds (reduced radius, overlap) of grains of largest radius `r_max`.
    pub fn of(law: &ContactLaw, bonds: impl Iterator<Item = (f64, f64)>, r_max: f64) -> Self {
        let mut w = Weakest { rolling_cap: f64::INFINITY, sliding_cap: f64::INFINITY, rolling_damping: f64::INFINITY, radius_m: r_max };
        for (r_red, overlap) in bonds {
            w.rolling_cap = w.rolling_cap.min(law.rolling_cap(r_red));
            w.sliding_cap = w.sliding_cap.min(law.sliding_cap(r_red, overlap));
            w.rolling_damping = w.rolling_damping.min(law.rotational_damping(r_red));
        }
        w
    }
}

/// The residual loads of a rigid `body`'s grains (position, mass, load: the
/// external force plus the contacts from outside it) under its total
/// `force` and `torque` about its centre of mass: f − m a, with each grain
/// accelerating as A + α × r + Ω × (Ω × r) and A and α those of the total
/// load (Euler: I α = T − Ω × L). What its bonds must supply to keep it rigid (N).
pub fn residuals(body: &RigidBody, force: V3, torque: V3, grains: impl Iterator<Item = (V3, f64, V3)>) -> Vec<V3> {
    let x0 = body.centre_m;
    let omega = body.angular_velocity();
    let acc = force.map(|f| f / body.mass_kg);
    let gyro = cross(omega, body.angular_momentum);
    let alpha = body.inverse_inertia_times([torque[0] - gyro[0], torque[1] - gyro[1], torque[2] - gyro[2]]);
    grains
        .map(|(x, m, f)| {
            let a = rigid_acceleration(acc, alpha, omega, [x[0] - x0[0], x[1] - x0[1], x[2] - x0[2]]);
            [f[0] - m * a[0], f[1] - m * a[1], f[2] - m * a[2]]
        })
        .collect()
}

/// A rigorous bound of what any bond of a clump carries, from its grains'
/// `residuals`, with `extent` the largest distance (m) from any of its grain
/// centres to any of its contact points, against its `weakest` bond.
///
/// The residuals sum to no force and no moment, so across any cut through
/// the bonds, which carries the residuals of one side, the force is at most
/// half their summed magnitude S and the moment about a contact point at
/// most S · extent / 2. Every bond of a tree of bonds carries its cut alone;
/// where bonds close loops they share it. Below its caps a bond carries a
/// moment only by creeping at moment / η_roll (the law has no tangential
/// spring): the creep it would take, at the grain's radius.
pub fn bound(residuals: &[V3], extent: f64, weakest: &Weakest) -> Margin {
    let s: f64 = residuals.iter().map(|r| norm(*r)).sum();
    let moment = 0.5 * s * extent;
    Margin {
        rolling: moment / weakest.rolling_cap,
        sliding: 0.5 * s / weakest.sliding_cap,
        creep_m_s: moment / weakest.rolling_damping * weakest.radius_m,
        residual_sum_N: s,
    }
}

/// The bound for a rigid `body` of `grains` under `force` and `torque` ([`residuals`], [`bound`]).
pub fn margin(
    body: &RigidBody,
    force: V3,
    torque: V3,
    grains: impl Iterator<Item = (V3, f64, V3)>,
    extent: f64,
    weakest: &Weakest,
) -> Margin {
    bound(&residuals(body, force, torque, grains), extent, weakest)
}

/// The largest distance from a grain centre of `g` to a point on any grain
/// of it (bounds the lever of a residual about a contact point) (m).
pub fn extent(g: &Grains) -> f64 {
    let mut c = [0.0; 3];
    let m: f64 = g.mass.iter().sum();
    for k in 0..g.len() {
        for d in 0..3 {
            c[d] += g.mass[k] * g.position[k][d] / m;
        }
    }
    let reach = (0..g.len())
        .map(|k| norm([g.position[k][0] - c[0], g.position[k][1] - c[1], g.position[k][2] - c[2]]) + g.radius[k])
        .fold(0.0, f64::max);
    2.0 * reach
}

/// The margin of the grains `g` taken as one rigid body under the per-grain
/// `loads` (N) and external torques (N m), with its bonds' weakest: what a
/// clump would have if it were formed now.
pub fn margin_of(g: &Grains, loads: &[V3], torques: &[V3], weakest: &Weakest) -> Margin {
    let body = RigidBody::from_grains(g);
    let x0 = body.centre_m;
    let mut f = [0.0; 3];
    let mut t = [0.0; 3];
    for k in 0..g.len() {
        let tk = cross([g.position[k][0] - x0[0], g.position[k][1] - x0[1], g.position[k][2] - x0[2]], loads[k]);
        for d in 0..3 {
            f[d] += loads[k][d];
            t[d] += tk[d] + torques[k][d];
        }
    }
    let it = (0..g.len()).map(|k| (g.position[k], g.mass[k], loads[k]));
    margin(&body, f, t, it, extent(g), weakest)
}

/// Whether two grains move together as one rigid body would, within `speed`
/// (m/s): the relative velocity of their centres less the pair's mean
/// rotation, and their relative spin at the contact's lever, both below it.
pub fn moves_rigidly(g: &Grains, i: usize, j: usize, speed: f64) -> bool {
    let (xi, xj) = (g.position[i], g.position[j]);
    let (wi, wj) = (g.angular_velocity[i], g.angular_velocity[j]);
    let w = [0.5 * (wi[0] + wj[0]), 0.5 * (wi[1] + wj[1]), 0.5 * (wi[2] + wj[2])];
    let rot = cross(w, [xj[0] - xi[0], xj[1] - xi[1], xj[2] - xi[2]]);
    let dv = [0, 1, 2].map(|k| g.velocity[j][k] - g.velocity[i][k] - rot[k]);
    let lever = 0.5 * (g.radius[i] + g.radius[j]);
    let dw = [0, 1, 2].map(|k| (wi[k] - wj[k]) * lever);
    norm(dv) < speed && norm(dw) < speed
}

#[cfg(test)]
mod tests {
    use super::*;

    fn law() -> ContactLaw {
        ContactLaw::new(&crate::Config::default())
    }

    fn line(n: usize) -> Grains {
        let r = 30e-6;
        Grains::new((0..n).map(|k| [k as f64 * 2.0 * r * 0.999, 0.0, 0.0]).collect(), vec![r; n], 1000.0)
    }

    fn weakest() -> Weakest {
        let r_red = 15e-6;
        Weakest::of(&law(), [(r_red, 1e-9)].into_iter(), 30e-6)
    }

    #[test]
    fn loads_in_proportion_to_mass_leave_no_residual() {
        let g = line(5);
        let loads: Vec<V3> = g.mass.iter().map(|m| [3.0 * m, -2.0 * m, 1e3 * m]).collect();
        let m = margin_of(&g, &loads, &[[0.0; 3]; 5], &weakest());
        assert!(m.rolling < 1e-12 && m.sliding < 1e-12 && m.creep_m_s < 1e-12, "{m:?}");
    }

    #[test]
    fn a_spinning_body_needs_the_centripetal_force_and_nothing_else() {
        let mut g = line(3);
        let w = 1e3;
        let c = g.position[1];
        for k in 0..3 {
            let r = [g.position[k][0] - c[0], 0.0, 0.0];
            g.velocity[k] = [0.0, w * r[0], 0.0];
            g.angular_velocity[k] = [0.0, 0.0, w];
        }
        let centripetal: Vec<V3> = (0..3).map(|k| [-g.mass[k] * w * w * (g.position[k][0] - c[0]), 0.0, 0.0]).collect();
        let none = [[0.0; 3]; 3];
        let held = margin_of(&g, &centripetal, &none, &weakest());
        let free = margin_of(&g, &none, &none, &weakest());
        // without the load the end grains' bonds must supply m ω² d each: S = 2 m ω² d
        let d = 2.0 * 30e-6 * 0.999;
        let s = 2.0 * g.mass[0] * w * w * d;
        let ext = 2.0 * (d + 30e-6);
        let wk = weakest();
        assert!(held.rolling < 1e-9 * free.rolling, "{held:?}");
        assert!((free.rolling / (0.5 * s * ext / wk.rolling_cap) - 1.0).abs() < 1e-9, "{free:?}");
        assert!((free.sliding / (0.5 * s / wk.sliding_cap) - 1.0).abs() < 1e-9);
        assert!((free.creep_m_s / (0.5 * s * ext / wk.rolling_damping * 30e-6) - 1.0).abs() < 1e-9);
    }

    #[test]
    fn opposite_forces_on_a_pair_load_its_bond_with_the_whole_force() {
        let g = line(2);
        let f = 1e-9;
        let m = margin_of(&g, &[[f, 0.0, 0.0], [-f, 0.0, 0.0]], &[[0.0; 3]; 2], &weakest());
        // S = 2f: the cut between the two carries f (half of S), the moment f × extent / 2 at most
        let wk = weakest();
        assert!((m.sliding / (f / wk.sliding_cap) - 1.0).abs() < 1e-12);
        let ext = 2.0 * (0.5 * 2.0 * 30e-6 * 0.999 + 30e-6);
        assert!((m.rolling / (f * ext / wk.rolling_cap) - 1.0).abs() < 1e-12);
        // the consistent reading: η_roll = 0.4 r_red² η_tang
        let eta = 0.4 * 15e-6 * 15e-6 * law().tangential_damping;
        assert!((m.creep_m_s / (f * ext / eta * 30e-6) - 1.0).abs() < 1e-12);
    }

    #[test]
    fn rigid_motion_is_rigid_and_a_sliding_pair_is_not() {
        let mut g = line(2);
        g.velocity = vec![[1.0, 2.0, 3.0]; 2];
        assert!(moves_rigidly(&g, 0, 1, 1e-9));
        let w = [0.0, 0.0, 50.0];
        g.angular_velocity = vec![w; 2];
        let d = g.position[1][0] - g.position[0][0];
        g.velocity[1] = [1.0, 2.0 + 50.0 * d, 3.0];
        assert!(moves_rigidly(&g, 0, 1, 1e-9));
        g.velocity[1][2] += 1e-4;
        assert!(!moves_rigidly(&g, 0, 1, 5e-5));
        assert!(moves_rigidly(&g, 0, 1, 2e-4));
    }
}
