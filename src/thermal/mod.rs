//! Heat balance of a grain (Sects. 2.4–2.5). Pure kernel functions shared by the
//! entry stage and the separated-grain ablation stage.

use crate::constants::STEFAN_BOLTZMANN;

/// T_env of Eq. 12: the radiative-equilibrium temperature of a body at 1 au,
/// (E_0 / (4 ε σ))^(1/4) (K).
pub fn environment_temperature(solar_constant_w_m2: f64, emissivity: f64) -> f64 {
    (solar_constant_w_m2 / (4.0 * emissivity * STEFAN_BOLTZMANN)).powf(0.25)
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
