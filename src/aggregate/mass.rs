//! Grain masses (Sect. 2.2): the power law of Eq. 7, a truncated Gaussian and a
//! constant (Sect. 6.4), and radii from Eq. 8.

use crate::config::{Aggregate, MassDistribution};
// the configured distribution's mean and the size estimate are derived
// quantities of the [aggregate] section, checked by the config: they live there
pub use crate::config::{estimated_grains, mean_grain_mass, power_law_norm, BUILD_BYTES_PER_GRAIN, BUILD_SECONDS_PER_GRAIN};
use rand::RngExt;

/// CDF of the power law of Eq. 7 on [m_l, m_u].
pub fn power_law_cdf(m: f64, m_l: f64, m_u: f64, s: f64) -> f64 {
    let m = m.clamp(m_l, m_u);
    power_law_norm(m_l, m, s) / power_law_norm(m_l, m_u, s)
}

/// Inverse CDF of Eq. 7: the mass with CDF u ∈ [0, 1].
pub fn power_law_quantile(u: f64, m_l: f64, m_u: f64, s: f64) -> f64 {
    let m = if (s - 1.0).abs() < 1e-12 {
        m_l * (m_u / m_l).powf(u)
    } else {
        let a = m_l.powf(1.0 - s);
        let b = m_u.powf(1.0 - s);
        (a + u * (b - a)).powf(1.0 / (1.0 - s))
    };
    m.clamp(m_l, m_u)
}

/// Radius of Eq. 8, r = (3 m / (4π ρ))^(1/3) (m).
pub fn grain_radius(mass: f64, density: f64) -> f64 {
    (3.0 * mass / (4.0 * std::f64::consts::PI * density)).cbrt()
}

/// Meteoroid radius of Eq. 9, r_Met = (3 m_Met / (4π ρ (1−p)))^(1/3) (m).
pub fn meteoroid_radius(mass: f64, density: f64, porosity: f64) -> f64 {
    grain_radius(mass / (1.0 - porosity), density)
}

/// Draws one grain mass from the configured distribution.
pub fn sample_mass<R: rand::Rng>(a: &Aggregate, rng: &mut R) -> f64 {
    match a.mass_distribution {
        MassDistribution::PowerLaw => power_law_quantile(rng.random::<f64>(), a.grain_mass_min_kg, a.grain_mass_max_kg, a.power_law_index),
        MassDistribution::Constant => a.constant_grain_mass_kg,
        MassDistribution::Gaussian => loop {
            // Box–Muller, truncated to [m_l, m_u] by rejection.
            let u1: f64 = 1.0 - rng.random::<f64>();
            let u2: f64 = rng.random::<f64>();
            let z = (-2.0 * u1.ln()).sqrt() * (2.0 * std::f64::consts::PI * u2).cos();
            let m = a.gaussian_mean_kg + a.gaussian_sd_kg * z;
            if m >= a.grain_mass_min_kg && m <= a.grain_mass_max_kg {
                break m;
            }
        },
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn quantile_inverts_cdf() {
        for s in [-1.0, 0.0, 1.0, 2.5, 6.0] {
            for u in [0.0, 0.1, 0.5, 0.93, 1.0] {
                let m = power_law_quantile(u, 2.8e-10, 5.5e-10, s);
                assert!((power_law_cdf(m, 2.8e-10, 5.5e-10, s) - u).abs() < 1e-9, "s={s} u={u}");
            }
        }
    }

    #[test]
    fn radius_and_mass_agree() {
        let r = grain_radius(4e-10, 3000.0);
        let m = 4.0 / 3.0 * std::f64::consts::PI * r.powi(3) * 3000.0;
        assert!((m - 4e-10).abs() < 1e-22);
        // the paper: 50–70 µm diameters for 2.8e-10 … 5.5e-10 kg
        assert!((2.0 * grain_radius(2.8e-10, 3000.0) - 56e-6).abs() < 1e-6);
        assert!((2.0 * grain_radius(5.5e-10, 3000.0) - 70e-6).abs() < 1e-6);
        // Sect. 4.1.1: diameter 4.5 mm for 1.35e-5 kg at porosity 0.9
        assert!((2.0 * meteoroid_radius(1.35e-5, 3000.0, 0.9) - 4.4e-3).abs() < 0.1e-3);
    }
}
