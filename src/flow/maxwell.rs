//! Sampling molecules: the inflow flux of a drifting Maxwellian through a
//! surface, and diffuse (cosine-law) re-emission from a wall with full thermal
//! accommodation. Velocities in units of the most probable speed
//! c = √(2kT/m) where noted; all samplers are exact (no truncation).

use rand::{Rng, RngExt};
use std::f64::consts::PI;

/// A uniform number in (0, 1]: safe under `ln`.
#[inline]
pub fn open_uniform<R: Rng + ?Sized>(rng: &mut R) -> f64 {
    1.0 - rng.random::<f64>()
}

/// Two independent standard normal numbers (Box–Muller).
#[inline]
pub fn normal_pair<R: Rng + ?Sized>(rng: &mut R) -> (f64, f64) {
    let r = (-2.0 * open_uniform(rng).ln()).sqrt();
    let phi = 2.0 * PI * rng.random::<f64>();
    (r * phi.cos(), r * phi.sin())
}

/// χ(s) = e^{−s²} + √π s (1 + erf s): the inflow number flux through a
/// surface is n c χ(s_n) / (2√π), s_n the drift speed ratio towards it.
pub fn flux_factor(s: f64) -> f64 {
    (-s * s).exp() + PI.sqrt() * s * (1.0 + libm::erf(s))
}

/// The normal velocity, in units of c, of a molecule crossing a surface from a
/// Maxwellian drifting towards it at speed ratio `s` (negative: away from it):
/// density ∝ z exp(−(z − s)²) on z > 0. Rejection from an envelope whose
/// acceptance is at least ½ for s ≥ 0 (sampled in w = z − s from
/// s e^{−w²} + |w| e^{−w²}); for s < 0 from w e^{−w²} on w > |s| (exact
/// inversion), accepting (w − |s|)/w.
pub fn inflow_normal_speed<R: Rng + ?Sized>(s: f64, rng: &mut R) -> f64 {
    if s >= 0.0 {
        let p_gauss = s * PI.sqrt() / (s * PI.sqrt() + 1.0);
        loop {
            let w = if rng.random::<f64>() < p_gauss {
                normal_pair(rng).0 * std::f64::consts::FRAC_1_SQRT_2
            } else {
                let m = (-open_uniform(rng).ln()).sqrt();
                if rng.random::<bool>() {
                    m
                } else {
                    -m
                }
            };
            if w <= -s {
                continue;
            }
            if rng.random::<f64>() * (s + w.abs()) < s + w {
                return s + w;
            }
        }
    } else {
        let a = -s;
        loop {
            let w = (a * a - open_uniform(rng).ln()).sqrt();
            if rng.random::<f64>() * w < w - a {
                return w - a;
            }
        }
    }
}

/// An orthonormal basis (t1, t2) perpendicular to the unit vector n
/// (Duff et al. 2017, branchless).
#[inline]
pub fn tangent_basis(n: [f64; 3]) -> ([f64; 3], [f64; 3]) {
    let sign = 1f64.copysign(n[2]);
    let a = -1.0 / (sign + n[2]);
    let b = n[0] * n[1] * a;
    ([1.0 + sign * n[0] * n[0] * a, sign * b, -sign * n[0]], [b, sign + n[1] * n[1] * a, -n[1]])
}

/// Velocity (m/s) of a molecule re-emitted diffusely from a wall with outward
/// unit normal `n`, fully accommodated to the wall temperature:
/// σ = √(kT_w/m); normal component Rayleigh (the flux-weighted half
/// Maxwellian), tangential components normal(0, σ).
#[inline]
pub fn diffuse_velocity<R: Rng + ?Sized>(n: [f64; 3], sigma: f64, rng: &mut R) -> [f64; 3] {
    let vn = sigma * (-2.0 * open_uniform(rng).ln()).sqrt();
    let (g1, g2) = normal_pair(rng);
    let (t1, t2) = tangent_basis(n);
    let (a, b) = (sigma * g1, sigma * g2);
    [vn * n[0] + a * t1[0] + b * t2[0], vn * n[1] + a * t1[1] + b * t2[1], vn * n[2] + a * t1[2] + b * t2[2]]
}

/// A uniform point of the unit disc (rejection from the square: no trigonometry).
#[inline]
pub fn unit_disc<R: Rng + ?Sized>(rng: &mut R) -> (f64, f64, f64) {
    loop {
        let a = 2.0 * rng.random::<f64>() - 1.0;
        let b = 2.0 * rng.random::<f64>() - 1.0;
        let q = a * a + b * b;
        if q < 1.0 {
            return (a, b, q);
        }
    }
}

/// A cosine-law (Lambertian) unit direction about the outward unit normal n
/// (Malley's method: a uniform point of the disc lifted to the hemisphere).
#[inline]
pub fn cosine_direction<R: Rng + ?Sized>(n: [f64; 3], rng: &mut R) -> [f64; 3] {
    let (a, b, q) = unit_disc(rng);
    let ct = (1.0 - q).max(0.0).sqrt();
    let (t1, t2) = tangent_basis(n);
    [ct * n[0] + a * t1[0] + b * t2[0], ct * n[1] + a * t1[1] + b * t2[1], ct * n[2] + a * t1[2] + b * t2[2]]
}

/// A uniformly random unit vector (Marsaglia 1972).
#[inline]
pub fn uniform_direction<R: Rng + ?Sized>(rng: &mut R) -> [f64; 3] {
    let (a, b, q) = unit_disc(rng);
    let f = 2.0 * (1.0 - q).max(0.0).sqrt();
    [a * f, b * f, 1.0 - 2.0 * q]
}

/// Rotational energy (J) of a diatomic molecule with two rotational degrees of
/// freedom in equilibrium at temperature T: exponential with mean kT.
#[inline]
pub fn rotational_energy<R: Rng + ?Sized>(k_t: f64, rng: &mut R) -> f64 {
    -k_t * open_uniform(rng).ln()
}

/// A molecule meeting a diffuse, fully accommodating wall (thermal speed
/// σ_w = √(kT_w/m), outward normal n): the tally of what it gives the wall
/// per unit molecular mass — its momentum and energy (translation plus
/// rotation e_rot, J/kg) minus the expectation of the re-emission (√(π/2) σ_w
/// along n, 3kT_w/m of energy) — and the re-emitted velocity and rotational
/// energy, sampled. The tally's mean equals that of the sample, with less
/// noise. Shared by the free-molecular and the DSMC solver.
pub fn diffuse_reemission<R: Rng + ?Sized>(
    v: [f64; 3],
    e_rot_per_kg: f64,
    n: [f64; 3],
    sigma_wall: f64,
    rng: &mut R,
) -> ([f64; 4], [f64; 3], f64) {
    let speed2 = v[0] * v[0] + v[1] * v[1] + v[2] * v[2];
    let vn_mean = (0.5 * PI).sqrt() * sigma_wall;
    let tally =
        [v[0] - vn_mean * n[0], v[1] - vn_mean * n[1], v[2] - vn_mean * n[2], 0.5 * speed2 + e_rot_per_kg - 3.0 * sigma_wall * sigma_wall];
    let v_out = diffuse_velocity(n, sigma_wall, rng);
    let e_out = rotational_energy(sigma_wall * sigma_wall, rng);
    (tally, v_out, e_out)
}
