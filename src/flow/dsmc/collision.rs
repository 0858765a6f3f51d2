//! Molecular collisions of Bird's DSMC: the variable hard sphere (VHS) model
//! of N2, isotropic scattering, Larsen–Borgnakke exchange of rotational
//! energy, and the no-time-counter (NTC) selection of collision pairs in a cell.
//! Plain functions of plain numbers; the verifications (collision rate, the
//! relaxation rates, conservation) are in `tests/dsmc.rs`.

use crate::constants::BOLTZMANN;
use crate::geometry::vec3::distance;
use rand::{Rng, RngExt};
use std::f64::consts::PI;

/// A VHS species (Bird 1994, Table A1; N2 by default).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Vhs {
    pub mass_kg: f64,
    /// Reference diameter at `reference_temperature_K` (m).
    pub reference_diameter_m: f64,
    pub reference_temperature_K: f64,
    /// Viscosity index ω (μ ∝ T^ω).
    pub viscosity_index: f64,
    /// Rotational relaxation collision number Z_rot of the Larsen–Borgnakke
    /// exchange (each molecule of a collision relaxes with probability 1/Z).
    pub rotational_collision_number: f64,
}

impl Vhs {
    /// N2: d_ref = 4.17e-10 m at 273 K, ω = 0.74, m = 46.5e-27 kg (Bird 1994), Z_rot = 5.
    pub fn n2() -> Self {
        Vhs {
            mass_kg: super::super::N2_MOLECULAR_MASS_KG,
            reference_diameter_m: 4.17e-10,
            reference_temperature_K: 273.0,
            viscosity_index: 0.74,
            rotational_collision_number: 5.0,
        }
    }

    /// ζ_t = 5/2 − ω: the relative translational energy's degrees of freedom
    /// (halved) in VHS collisions.
    fn zeta_t(&self) -> f64 {
        2.5 - self.viscosity_index
    }

    /// Total cross-section σ_T(g) = π d², d² = d_ref² [(2kT_ref/(m_r g²))^{ω−½} / Γ(5/2 − ω)] (Bird 4.63).
    pub fn cross_section(&self, g: f64) -> f64 {
        let m_r = 0.5 * self.mass_kg;
        let w = self.viscosity_index;
        let x = 2.0 * BOLTZMANN * self.reference_temperature_K / (m_r * g * g);
        PI * self.reference_diameter_m.powi(2) * x.powf(w - 0.5) / libm::tgamma(2.5 - w)
    }

    /// Equilibrium collision frequency of one molecule (s⁻¹), Bird 4.64:
    /// ν = 4 d_ref² n (π k T_ref/m)^{1/2} (T/T_ref)^{1−ω}.
    pub fn collision_frequency(&self, number_density_m3: f64, temperature_K: f64) -> f64 {
        4.0 * self.reference_diameter_m.powi(2)
            * number_density_m3
            * (PI * BOLTZMANN * self.reference_temperature_K / self.mass_kg).sqrt()
            * (temperature_K / self.reference_temperature_K).powf(1.0 - self.viscosity_index)
    }

    /// Mean free path (m): the mean thermal speed over ν.
    pub fn mean_free_path(&self, number_density_m3: f64, temperature_K: f64) -> f64 {
        let c_mean = (8.0 * BOLTZMANN * temperature_K / (PI * self.mass_kg)).sqrt();
        c_mean / self.collision_frequency(number_density_m3, temperature_K)
    }

    /// Viscosity (Pa s), Bird 4.62 with the temperature law μ ∝ T^ω.
    pub fn viscosity(&self, temperature_K: f64) -> f64 {
        let w = self.viscosity_index;
        let mu_ref = 15.0 * (PI * self.mass_kg * BOLTZMANN * self.reference_temperature_K).sqrt()
            / (2.0 * PI * self.reference_diameter_m.powi(2) * (5.0 - 2.0 * w) * (7.0 - 2.0 * w));
        mu_ref * (temperature_K / self.reference_temperature_K).powf(w)
    }

    /// Rate (s⁻¹) at which T_rot − T_tr decays in a gas at rest under the
    /// serial Larsen–Borgnakke exchange used here, near equilibrium at T:
    /// each selected molecule moves its rotational energy towards kT by the
    /// fraction ζ_t/(ζ_t + 1) (mean of the LB sample), a molecule is selected
    /// in ν/Z collisions per second, and the translational temperature moves
    /// the other way by 2/3 of it (3 translational against 2 rotational
    /// degrees of freedom): λ = (5/3) (ν/Z) ζ_t/(ζ_t + 1).
    pub fn rotational_relaxation_rate(&self, number_density_m3: f64, temperature_K: f64) -> f64 {
        let a = self.zeta_t();
        5.0 / 3.0 * self.collision_frequency(number_density_m3, temperature_K) / self.rotational_collision_number * a / (a + 1.0)
    }
}

/// One molecule: velocity (m/s) and rotational energy (J).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Molecule {
    pub velocity: [f64; 3],
    pub rotational_energy_J: f64,
}

fn uniform_direction<R: Rng + ?Sized>(rng: &mut R) -> [f64; 3] {
    let z: f64 = 2.0 * rng.random::<f64>() - 1.0;
    let phi = 2.0 * PI * rng.random::<f64>();
    let s = (1.0 - z * z).max(0.0).sqrt();
    [s * phi.cos(), s * phi.sin(), z]
}

/// A VHS collision of two molecules of the same species, with the
/// Larsen–Borgnakke exchange of rotational energy (two rotational degrees of
/// freedom), applied serially to each molecule with probability 1/Z_rot.
/// Momentum and total energy are conserved to round-off.
pub fn collide<R: Rng + ?Sized>(sp: &Vhs, a: &mut Molecule, b: &mut Molecule, rng: &mut R) {
    let m_r = 0.5 * sp.mass_kg;
    let cm = [0.5 * (a.velocity[0] + b.velocity[0]), 0.5 * (a.velocity[1] + b.velocity[1]), 0.5 * (a.velocity[2] + b.velocity[2])];
    let gv = [a.velocity[0] - b.velocity[0], a.velocity[1] - b.velocity[1], a.velocity[2] - b.velocity[2]];
    let mut e_tr = 0.5 * m_r * (gv[0] * gv[0] + gv[1] * gv[1] + gv[2] * gv[2]);
    let zt = sp.zeta_t();
    let p_rot = 1.0 / sp.rotational_collision_number;
    for m in [&mut *a, &mut *b] {
        if rng.random::<f64>() < p_rot {
            // LB for ζ_rot = 2: E_rot/E_c has density ∝ (1 − x)^{ζ_t − 1}
            let e_c = e_tr + m.rotational_energy_J;
            let u: f64 = rng.random();
            let e_rot = e_c * (1.0 - u.powf(1.0 / zt));
            m.rotational_energy_J = e_rot;
            e_tr = e_c - e_rot;
        }
    }
    let g = (2.0 * e_tr / m_r).sqrt();
    let d = uniform_direction(rng);
    for k in 0..3 {
        a.velocity[k] = cm[k] + 0.5 * g * d[k];
        b.velocity[k] = cm[k] - 0.5 * g * d[k];
    }
}

/// What the NTC selection did in one cell.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct CellCollisions {
    pub candidates: u64,
    pub collisions: u64,
}

/// No-time-counter collisions in one cell of volume V over dt: ½ N(N−1) F_N
/// (σg)_max dt / V candidate pairs (the fraction carried in `remainder`), each
/// colliding with probability σg/(σg)_max; (σg)_max grows when exceeded.
#[allow(clippy::too_many_arguments)]
pub fn ntc_cell<R: Rng + ?Sized>(
    sp: &Vhs,
    molecules: &mut [Molecule],
    volume_m3: f64,
    weight: f64,
    dt: f64,
    sigma_g_max: &mut f64,
    remainder: &mut f64,
    rng: &mut R,
) -> CellCollisions {
    let n = molecules.len();
    let mut out = CellCollisions::default();
    if n < 2 {
        return out;
    }
    let expected = 0.5 * (n * (n - 1)) as f64 * weight * *sigma_g_max * dt / volume_m3 + *remainder;
    let pairs = expected.floor();
    *remainder = expected - pairs;
    for _ in 0..pairs as u64 {
        let i = rng.random_range(0..n);
        let mut j = rng.random_range(0..n - 1);
        if j >= i {
            j += 1;
        }
        out.candidates += 1;
        let (va, vb) = (molecules[i].velocity, molecules[j].velocity);
        let g = distance(va, vb);
        if g == 0.0 {
            continue;
        }
        let sg = sp.cross_section(g) * g;
        if sg > *sigma_g_max {
            *sigma_g_max = sg;
        }
        if rng.random::<f64>() * *sigma_g_max < sg {
            let (lo, hi) = if i < j { (i, j) } else { (j, i) };
            let (left, right) = molecules.split_at_mut(hi);
            collide(sp, &mut left[lo], &mut right[0], rng);
            out.collisions += 1;
        }
    }
    out
}

/// A first guess of (σg)_max for a gas at temperature T drifting or not:
/// σ at a relative speed of 3 thermal speeds (the NTC grows it when exceeded).
pub fn sigma_g_max_guess(sp: &Vhs, temperature_K: f64) -> f64 {
    let g = 3.0 * (2.0 * BOLTZMANN * temperature_K / sp.mass_kg).sqrt();
    sp.cross_section(g) * g
}
