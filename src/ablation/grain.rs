//! One separated grain (Sect. 5.1): drag (Eq. 32) with gravity, heating with
//! radiation to the environment (Eq. 34, T_env of Eq. 12) and mass loss
//! (Eq. 35), written for the radius r instead of the mass (dr/dt = −Φ(T)/ρ is
//! smooth and ends cleanly at r = 0), plus the energy quadratures of the budget.

use crate::atmosphere::AtmosphereTable;
use crate::constants::STEFAN_BOLTZMANN;
use crate::thermal::VapourLaw;
use crate::trajectory::Earth;

/// State: position (3), velocity (3), radius, temperature.
pub const NS: usize = 8;
/// Energy quadratures (J): drag work, convective heat in, net radiation out,
/// ablation heat, kinetic and thermal energy carried off by the vapour, light,
/// gravity work.
pub const NQ: usize = 8;
pub const N: usize = NS + NQ;
pub const R: usize = 6;
pub const T: usize = 7;
pub const Q_DRAG: usize = 8;
pub const Q_CONV: usize = 9;
pub const Q_RAD: usize = 10;
pub const Q_ABL: usize = 11;
pub const Q_VAP_KIN: usize = 12;
pub const Q_VAP_TH: usize = 13;
pub const Q_LIGHT: usize = 14;
pub const Q_GRAV: usize = 15;

/// Everything the right-hand side needs, fixed for a run.
#[derive(Debug, Clone, Copy)]
pub struct GrainModel {
    /// ρ_Grains (kg m⁻³).
    pub grain_density: f64,
    /// c_p (J kg⁻¹ K⁻¹).
    pub specific_heat: f64,
    /// σ ε (W m⁻² K⁻⁴).
    pub sigma_eps: f64,
    /// T_env⁴ (K⁴).
    pub t_env4: f64,
    /// L (J kg⁻¹), in the heat balance (Eq. 15) and in Φ.
    pub heat_of_ablation: f64,
    pub vapour: VapourLaw,
    /// Γ of Eq. 32.
    pub drag_coefficient: f64,
    /// Λ of Eq. 34.
    pub heat_transfer_coefficient: f64,
    /// τ of Eq. 20.
    pub luminous_efficiency: f64,
}

impl GrainModel {
    pub fn new(cfg: &crate::Config) -> Self {
        let m = &cfg.material;
        let l = cfg.ablation.heat_of_ablation_J_kg.unwrap_or(m.heat_of_ablation_J_kg);
        let t_env = crate::thermal::environment_temperature_K(cfg);
        GrainModel {
            grain_density: m.grain_density_kg_m3,
            specific_heat: m.specific_heat_J_kg_K,
            sigma_eps: STEFAN_BOLTZMANN * m.emissivity,
            t_env4: t_env.powi(4),
            heat_of_ablation: l,
            vapour: VapourLaw::new(m.condensation_coefficient, m.atomic_mass_u, m.boiling_temperature_K, l),
            drag_coefficient: cfg.flow.drag_coefficient,
            heat_transfer_coefficient: cfg.flow.heat_transfer_coefficient,
            luminous_efficiency: cfg.ablation.luminous_efficiency,
        }
    }

    pub fn mass(&self, r: f64) -> f64 {
        4.0 / 3.0 * std::f64::consts::PI * self.grain_density * r * r * r
    }
}

/// The environment of the right-hand side.
pub struct Env<'a> {
    pub model: &'a GrainModel,
    pub air: &'a AtmosphereTable,
    pub earth: &'a Earth,
}

/// Right-hand side f(y) and the stiff (r, T) block of its Jacobian
/// [[∂ṙ/∂r, ∂ṙ/∂T], [∂Ṫ/∂r, ∂Ṫ/∂T]].
#[inline]
pub fn rhs(env: &Env, y: &[f64; N], f: &mut [f64; N]) -> [[f64; 2]; 2] {
    let g = env.model;
    let p = [y[0], y[1], y[2]];
    let v = [y[3], y[4], y[5]];
    let r = y[R].max(0.0);
    let temp = y[T];
    let (h, grav) = env.earth.height_and_gravity(&p);
    let rho_a = env.air.density(h);
    let speed2 = v[0] * v[0] + v[1] * v[1] + v[2] * v[2];
    let speed = speed2.sqrt();
    let area = 4.0 * std::f64::consts::PI * r * r;
    let mass = g.mass(r);
    // Eq. 32: m dv/dt = −Γ S ρ_a v² v̂, S = π r²; per unit mass 3Γρ_a|v|/(4 ρ r)
    let drag = if r > 0.0 { 3.0 * g.drag_coefficient * rho_a * speed / (4.0 * g.grain_density * r) } else { 0.0 };
    for k in 0..3 {
        f[k] = v[k];
        f[3 + k] = -drag * v[k] + grav[k];
    }
    // Eq. 35 as dr/dt = −Φ/ρ
    let (phi, dphi) = g.vapour.flux_and_slope(temp);
    f[R] = -phi / g.grain_density;
    // Eq. 34 per unit area: q = Λ ρ_a v³/8 + σε(T_env⁴ − T⁴) − LΦ; dT/dt = 3q/(c_p ρ r)
    let t4 = temp * temp * temp * temp;
    let q_conv = g.heat_transfer_coefficient * rho_a * speed2 * speed / 8.0;
    let q_rad = g.sigma_eps * (t4 - g.t_env4);
    let q_abl = g.heat_of_ablation * phi;
    let q = q_conv - q_rad - q_abl;
    let c = 3.0 / (g.specific_heat * g.grain_density * r.max(1e-300));
    f[T] = c * q;
    // energy quadratures (W)
    let mdot = area * phi; // mass-loss rate, positive
    f[Q_DRAG] = mass * drag * speed2;
    f[Q_CONV] = q_conv * area;
    f[Q_RAD] = q_rad * area;
    f[Q_ABL] = q_abl * area;
    f[Q_VAP_KIN] = 0.5 * speed2 * mdot;
    f[Q_VAP_TH] = g.specific_heat * temp * mdot;
    f[Q_LIGHT] = g.luminous_efficiency * 0.5 * speed2 * mdot;
    f[Q_GRAV] = mass * (grav[0] * v[0] + grav[1] * v[1] + grav[2] * v[2]);
    let dq_dt = -4.0 * g.sigma_eps * temp * temp * temp - g.heat_of_ablation * dphi;
    [[0.0, -dphi / g.grain_density], [-f[T] / r.max(1e-300), c * dq_dt]]
}

/// Luminosity of Eq. 20 for one grain, −τ v²/2 dm/dt (W).
#[inline]
pub fn luminosity(model: &GrainModel, speed: f64, r: f64, temp: f64) -> f64 {
    model.luminous_efficiency * 0.5 * speed * speed * 4.0 * std::f64::consts::PI * r * r * model.vapour.flux(temp)
}
