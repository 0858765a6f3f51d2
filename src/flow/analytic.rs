//! Closed-form free-molecular loads for diffuse reflection with full thermal
//! accommodation (Schaaf & Chambré 1961; Bird 1994, Molecular Gas Dynamics,
//! Sect. 7.5): the flat-plate element fluxes, and the sphere obtained from them
//! by composite Gauss–Legendre quadrature over its surface (128 panels of 16
//! nodes: round-off accuracy up to s = 30 and beyond), plus Bird's closed-form sphere drag as a
//! cross-check of the element formulas.
//!
//! The gas is N2 with two rotational degrees of freedom (vibration frozen):
//! an incident molecule brings kT∞ of rotational energy, a re-emitted one takes
//! 2kT_w of translational and kT_w of rotational energy away.

use super::FreeStream;
use crate::constants::BOLTZMANN;
use std::f64::consts::PI;

/// ∫₀^∞ z^k e^{−(z−a)²} dz for k = 0..3.
pub fn half_moments(a: f64) -> [f64; 4] {
    let e = (-a * a).exp();
    let j0 = 0.5 * PI.sqrt() * (1.0 + libm::erf(a));
    let i1 = 0.5 * e + a * j0;
    let i2 = 0.5 * a * e + (a * a + 0.5) * j0;
    let i3 = 0.5 * (a * a + 1.0) * e + (a * a * a + 1.5 * a) * j0;
    [j0, i1, i2, i3]
}

/// Fluxes onto a surface element (per unit area) of the incident gas and its
/// diffuse re-emission.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ElementFlux {
    /// Incident number flux (m⁻² s⁻¹).
    pub number: f64,
    /// Normal pressure: incident plus re-emitted momentum flux (Pa), pushing into the surface.
    pub pressure: f64,
    /// Shear along the tangential drift direction (Pa).
    pub shear: f64,
    /// Net heat flux into the wall (W m⁻²).
    pub heat: f64,
}

/// Fluxes on an element whose inward normal makes angle θ with the drift
/// (`cos_theta` = cos θ; facing the flow for cos θ > 0) at wall temperature T_w.
pub fn element_flux(fs: &FreeStream, cos_theta: f64, wall_temperature_K: f64) -> ElementFlux {
    let m = fs.molecular_mass_kg;
    let n = fs.number_density_m3;
    let c = fs.most_probable_speed();
    let s = fs.speed_ratio();
    let sn = s * cos_theta;
    let ut = fs.speed_m_s * (1.0 - cos_theta * cos_theta).max(0.0).sqrt();
    let [_, i1, i2, i3] = half_moments(sn);
    let rsp = 1.0 / PI.sqrt();
    let number = n * c * i1 * rsp;
    let cw = (2.0 * BOLTZMANN * wall_temperature_K / m).sqrt();
    let pressure = m * n * c * c * i2 * rsp + m * number * 0.5 * PI.sqrt() * cw;
    let shear = m * ut * number;
    let e_tr = 0.5 * m * n * (c * c * c * i3 * rsp + (ut * ut + c * c) * c * i1 * rsp);
    let heat = e_tr + number * BOLTZMANN * (fs.temperature_K - 3.0 * wall_temperature_K);
    ElementFlux { number, pressure, shear, heat }
}

/// Loads on a sphere of radius r: drag (N, along the flow) and net heat (W).
pub fn sphere_loads(fs: &FreeStream, radius_m: f64, wall_temperature_K: f64) -> (f64, f64) {
    // composite Gauss–Legendre: the integrand turns sharply at μ ≈ 0 for s ≫ 1
    let (x, w) = gauss_legendre(16);
    let panels = 128;
    let h = 2.0 / panels as f64;
    let nodes = (0..panels).flat_map(|p| {
        let mid = -1.0 + (p as f64 + 0.5) * h;
        x.iter().zip(&w).map(move |(&xi, &wi)| (mid + 0.5 * h * xi, 0.5 * h * wi))
    });
    let (mut drag, mut heat) = (0.0, 0.0);
    for (mu, wt) in nodes {
        let f = element_flux(fs, mu, wall_temperature_K);
        let sin = (1.0 - mu * mu).max(0.0).sqrt();
        drag += wt * (f.pressure * mu + f.shear * sin);
        heat += wt * f.heat;
    }
    let a = 2.0 * PI * radius_m * radius_m;
    (a * drag, a * heat)
}

/// Drag coefficient (referred to ½ρU²πr²) and heat-transfer coefficient
/// (referred to ½ρU³πr²) of a sphere.
pub fn sphere_coefficients(fs: &FreeStream, wall_temperature_K: f64) -> (f64, f64) {
    let r = 1.0;
    let (d, q) = sphere_loads(fs, r, wall_temperature_K);
    let rho = fs.density();
    let u = fs.speed_m_s;
    (d / (0.5 * rho * u * u * PI), q / (0.5 * rho * u * u * u * PI))
}

/// Bird's closed form of the sphere drag coefficient (diffuse, full accommodation).
pub fn sphere_drag_coefficient_closed_form(speed_ratio: f64, wall_over_free_stream_temperature: f64) -> f64 {
    let s = speed_ratio;
    let s2 = s * s;
    (-s2).exp() * (2.0 * s2 + 1.0) / (PI.sqrt() * s2 * s)
        + libm::erf(s) * (4.0 * s2 * s2 + 4.0 * s2 - 1.0) / (2.0 * s2 * s2)
        + 2.0 * PI.sqrt() / (3.0 * s) * wall_over_free_stream_temperature.sqrt()
}

/// Drag coefficient of a sphere from the empirical model of Loth (2008),
/// "Compressibility and rarefaction effects on drag of a spherical particle",
/// AIAA J. 46(9), 2219–2228, fitted to experiments and DSMC: a
/// rarefaction-dominated branch for Re ≤ 45 and a compression-dominated one
/// above, meeting at the "nexus" C_D ≈ 1.63 at Re = 45.
///
/// `mach` M = U/a∞, `reynolds` Re = ρ∞ U D/μ∞, `wall_over_gas_temperature`
/// T_p/T∞, `gamma` the gas's ratio of specific heats. Loth's Knudsen number is
/// Kn = √(πγ/2) M/Re.
pub fn sphere_drag_coefficient_loth2008(mach: f64, reynolds: f64, wall_over_gas_temperature: f64, gamma: f64) -> f64 {
    let (m, re) = (mach, reynolds);
    if re <= 45.0 {
        let s = m * (0.5 * gamma).sqrt();
        let kn = (0.5 * PI * gamma).sqrt() * m / re;
        let f_kn = 1.0 / (1.0 + kn * (2.514 + 0.8 * (-0.55 / kn).exp()));
        let cd_kn_re = 24.0 / re * (1.0 + 0.15 * re.powf(0.687)) * f_kn;
        let cd_fm = sphere_drag_coefficient_closed_form(s, wall_over_gas_temperature);
        let cd_fm_re = cd_fm / (1.0 + (cd_fm / 1.63 - 1.0) * (re / 45.0).sqrt());
        let m4 = m.powi(4);
        (cd_kn_re + m4 * cd_fm_re) / (1.0 + m4)
    } else {
        let c_m = if m <= 1.45 {
            5.0 / 3.0 + 2.0 / 3.0 * (3.0 * (m + 0.1).ln()).tanh()
        } else {
            2.044 + 0.2 * (-1.8 * (m / 1.5).ln().powi(2)).exp()
        };
        let g_m = if m < 0.89 { 1.0 - 1.525 * m.powi(4) } else { 0.0002 + 0.0008 * (12.77 * (m - 2.02)).tanh() };
        let h_m = 1.0 - 0.258 * c_m / (1.0 + 514.0 * g_m);
        24.0 / re * (1.0 + 0.15 * re.powf(0.687)) * h_m + 0.42 * c_m / (1.0 + 42500.0 * g_m / re.powf(1.16))
    }
}

/// Gauss–Legendre nodes and weights on [−1, 1] (Newton on P_n).
pub fn gauss_legendre(n: usize) -> (Vec<f64>, Vec<f64>) {
    let legendre = |z: f64| -> (f64, f64) {
        let (mut p0, mut p1) = (1.0, z);
        for k in 2..=n {
            let p2 = ((2 * k - 1) as f64 * z * p1 - (k - 1) as f64 * p0) / k as f64;
            p0 = p1;
            p1 = p2;
        }
        (p1, n as f64 * (z * p1 - p0) / (z * z - 1.0))
    };
    let mut x = vec![0.0; n];
    let mut w = vec![0.0; n];
    for i in 0..n {
        let mut z = (PI * (i as f64 + 0.75) / (n as f64 + 0.5)).cos();
        for _ in 0..100 {
            let (p, dp) = legendre(z);
            let dz = p / dp;
            z -= dz;
            if dz.abs() < 1e-15 {
                break;
            }
        }
        let (_, dp) = legendre(z);
        x[i] = z;
        w[i] = 2.0 / ((1.0 - z * z) * dp * dp);
    }
    (x, w)
}
