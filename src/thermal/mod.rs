//! Heat balance of a grain (Sects. 2.4–2.5). Pure kernel functions shared by the
//! entry stage and the separated-grain ablation stage.

pub mod network;

use crate::constants::STEFAN_BOLTZMANN;

/// T_env of Eq. 12: the radiative-equilibrium temperature of a body at 1 au,
/// (E_0 / (4 ε σ))^(1/4) (K).
pub fn environment_temperature(solar_constant_w_m2: f64, emissivity: f64) -> f64 {
    (solar_constant_w_m2 / (4.0 * emissivity * STEFAN_BOLTZMANN)).powf(0.25)
}

/// T_env of Eq. 12 for the config's solar constant and emissivity (K).
pub fn environment_temperature_K(cfg: &crate::Config) -> f64 {
    environment_temperature(cfg.radiation.solar_constant_W_m2, cfg.material.emissivity)
}

/// The grains' initial temperature: `thermal.initial_temperature_K`, else T_env.
pub fn initial_temperature_K(cfg: &crate::Config) -> f64 {
    cfg.thermal.initial_temperature_K.unwrap_or_else(|| environment_temperature_K(cfg))
}

#[cfg(test)]
mod tests {
    use super::*;
    #[test]
    fn environment_temperature_balances_absorbed_and_emitted() {
        let t = environment_temperature(1362.0, 0.8);
        // absorbed over the cross-section = emitted over the surface (4x larger)
        let absorbed = 1362.0;
        let emitted = 4.0 * 0.8 * STEFAN_BOLTZMANN * t.powi(4);
        assert!((absorbed - emitted).abs() < 1e-9 * absorbed);
        assert!((environment_temperature(1362.0, 1.0) - 278.4).abs() < 0.1);
    }
}

use crate::constants::{ATOMIC_MASS_UNIT, BOLTZMANN, SEA_LEVEL_PRESSURE};

/// The Knudsen–Langmuir / Clausius–Clapeyron mass-loss law of Eqs. 16–19 (and
/// 35) with the vapour pressure p_v neglected: the mass flux per unit area
/// Φ(T) = ψ P_a exp(Lμ/(k_B T_B) − Lμ/(k_B T)) √(μ/(2π k_B T)) (kg m⁻² s⁻¹),
/// so that dm/dt = −A Φ(T) and, for a sphere of density ρ, dr/dt = −Φ(T)/ρ.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct VapourLaw {
    /// ψ P_a √(μ/(2π k_B)) (kg m⁻² s⁻¹ K^½).
    prefactor: f64,
    /// Lμ/k_B (K).
    theta: f64,
    /// 1/T_B (K⁻¹).
    inv_boiling: f64,
}

impl VapourLaw {
    /// From ψ, μ (u), T_B (K) and the heat of ablation L (J kg⁻¹).
    pub fn new(condensation_coefficient: f64, atomic_mass_u: f64, boiling_temperature_K: f64, heat_of_ablation_J_kg: f64) -> Self {
        let mu = atomic_mass_u * ATOMIC_MASS_UNIT;
        VapourLaw {
            prefactor: condensation_coefficient * SEA_LEVEL_PRESSURE * (mu / (2.0 * std::f64::consts::PI * BOLTZMANN)).sqrt(),
            theta: heat_of_ablation_J_kg * mu / BOLTZMANN,
            inv_boiling: 1.0 / boiling_temperature_K,
        }
    }

    /// Φ(T) (kg m⁻² s⁻¹).
    #[inline]
    pub fn flux(&self, t: f64) -> f64 {
        self.prefactor * (self.theta * (self.inv_boiling - 1.0 / t)).exp() / t.sqrt()
    }

    /// Φ(T) and dΦ/dT.
    #[inline]
    pub fn flux_and_slope(&self, t: f64) -> (f64, f64) {
        let phi = self.flux(t);
        (phi, phi * (self.theta / (t * t) - 0.5 / t))
    }
}

#[cfg(test)]
mod vapour_tests {
    use super::*;

    #[test]
    fn flux_is_eq_19_and_its_slope_is_the_derivative() {
        let law = VapourLaw::new(0.5, 23.0, 2100.0, 3.5e6);
        let t = 1500.0;
        let mu = 23.0 * ATOMIC_MASS_UNIT;
        let l = 3.5e6;
        let k = BOLTZMANN;
        let eq19 =
            0.5 * 101325.0 * (l * mu / (k * 2100.0)).exp() * (-l * mu / (k * t)).exp() * (mu / (2.0 * std::f64::consts::PI * k * t)).sqrt();
        assert!((law.flux(t) / eq19 - 1.0).abs() < 1e-12);
        let (_, slope) = law.flux_and_slope(t);
        let fd = (law.flux(t + 1e-3) - law.flux(t - 1e-3)) / 2e-3;
        assert!((slope / fd - 1.0).abs() < 1e-6);
        // at T_B the pressure term is P_a
        let at_tb = law.flux(2100.0);
        let expect = 0.5 * 101325.0 * (mu / (2.0 * std::f64::consts::PI * k * 2100.0)).sqrt();
        assert!((at_tb / expect - 1.0).abs() < 1e-12);
    }
}
