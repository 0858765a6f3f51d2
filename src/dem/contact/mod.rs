//! Contact kernels: plain functions of plain numbers (Sect. 2.1).

pub mod implicit;
pub mod lanes;
pub mod ringl_urbassek;

/// Reduced radius of Eq. 2, 1/r_red = 1/r_i + 1/r_j (m).
pub fn reduced_radius(r_i: f64, r_j: f64) -> f64 {
    r_i * r_j / (r_i + r_j)
}

/// Effective modulus E/(1−ν²) of Eqs. 3 and 25 (Pa).
pub fn effective_modulus(youngs_modulus: f64, poisson_ratio: f64) -> f64 {
    youngs_modulus / (1.0 - poisson_ratio * poisson_ratio)
}

/// DMT adhesion of Eq. 1, F_adh = 4π γ r_red (N).
pub fn adhesion_force(surface_energy: f64, r_red: f64) -> f64 {
    4.0 * std::f64::consts::PI * surface_energy * r_red
}

/// Hertz repulsion of Eq. 3, F = (2/3) E/(1−ν²) √r_red δ^(3/2) (N).
pub fn hertz_force(e_eff: f64, r_red: f64, overlap: f64) -> f64 {
    let d = overlap.max(0.0);
    2.0 / 3.0 * e_eff * r_red.sqrt() * d * d.sqrt()
}

/// Equilibrium overlap of Eq. 6, δ_eq = [6π γ (1−ν²)/E]^(2/3) r_red^(1/3) (m),
/// where adhesion (Eq. 1) balances Hertz repulsion (Eq. 3).
pub fn equilibrium_overlap(surface_energy: f64, e_eff: f64, r_red: f64) -> f64 {
    (6.0 * std::f64::consts::PI * surface_energy / e_eff).powf(2.0 / 3.0) * r_red.cbrt()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn equilibrium_overlap_zeroes_the_normal_force() {
        let e = effective_modulus(54e9, 0.17);
        for (ri, rj) in [(25e-6, 25e-6), (28e-6, 35e-6), (1e-6, 1e-3)] {
            let rr = reduced_radius(ri, rj);
            let d = equilibrium_overlap(0.014, e, rr);
            let fa = adhesion_force(0.014, rr);
            let fh = hertz_force(e, rr, d);
            assert!(((fh - fa) / fa).abs() < 1e-12, "{fh} vs {fa}");
            // below it adhesion wins, above it repulsion wins
            assert!(hertz_force(e, rr, 0.9 * d) < fa && hertz_force(e, rr, 1.1 * d) > fa);
        }
    }

    #[test]
    fn reduced_radius_of_equal_spheres_is_half() {
        assert_eq!(reduced_radius(2.0, 2.0), 1.0);
        assert!((reduced_radius(1.0, 1e12) - 1.0).abs() < 1e-11);
    }
}
