//! The heat balance of the grains of the aggregate, Eq. 10:
//! c_p m_i dT_i/dt = q_conv,i + q_rad,i + q_cond,i + q_mass,i,
//! with convection from the flow solution, radiation through the view factors
//! (Eq. 11, `crate::radiation`), conduction through the contacts (Eqs. 13–14)
//! and the heat of ablation (Eq. 15) with the mass loss of Eqs. 16–19.
//!
//! Thermal time scales (0.1–1 s for 50 µm grains) are far longer than the DEM
//! step, so the heat balance is integrated on its own step: backward Euler
//! (L-stable: no oscillation however stiff the ablation and the T⁴ emission),
//! solved by Jacobi sweeps over the grains, each a scalar Newton solve of the
//! grain's own implicit equation with its neighbours' latest iterates, until no
//! temperature changes by more than `tolerance` (relative). The coupling terms
//! are antisymmetric (conduction h_ij (T_j − T_i); radiation with the
//! estimated F themselves), so at convergence the grains exchange energy
//! exactly. First order in the thermal step: tests show the convergence.

use crate::constants::STEFAN_BOLTZMANN;
use crate::error::{Error, Result};
use crate::radiation::ViewFactors;
use crate::thermal::VapourLaw;
use std::f64::consts::PI;

/// Conductance of a contact, Eq. 14: h = 2k √(A_ij), A_ij = π δ r_red (W/K).
pub fn contact_conductance(conductivity_W_m_K: f64, overlap_m: f64, r_red_m: f64) -> f64 {
    2.0 * conductivity_W_m_K * (PI * overlap_m.max(0.0) * r_red_m).sqrt()
}

/// Material constants of the heat balance.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ThermalMaterial {
    pub specific_heat_J_kg_K: f64,
    pub density_kg_m3: f64,
    pub emissivity: f64,
    pub environment_temperature_K: f64,
    pub heat_of_ablation_J_kg: f64,
    /// The mass-loss law Φ(T) (kg m⁻² s⁻¹) of Eqs. 16–19.
    pub vapour: VapourLaw,
}

impl ThermalMaterial {
    pub fn from_config(cfg: &crate::Config) -> Self {
        let m = &cfg.material;
        ThermalMaterial {
            specific_heat_J_kg_K: m.specific_heat_J_kg_K,
            density_kg_m3: m.grain_density_kg_m3,
            emissivity: m.emissivity,
            environment_temperature_K: crate::thermal::environment_temperature_K(cfg),
            heat_of_ablation_J_kg: m.heat_of_ablation_J_kg,
            vapour: VapourLaw::new(m.condensation_coefficient, m.atomic_mass_u, m.boiling_temperature_K, m.heat_of_ablation_J_kg),
        }
    }
}

/// The grains' thermal state.
#[derive(Debug, Clone, PartialEq)]
pub struct ThermalGrains {
    pub temperature_K: Vec<f64>,
    pub mass_kg: Vec<f64>,
    pub radius_m: Vec<f64>,
}

/// What couples the grains during a thermal step, frozen over it.
#[derive(Debug, Clone, Copy)]
pub struct Couplings<'a> {
    /// Convective heat into each grain (W), from the flow solution.
    pub convective_W: &'a [f64],
    /// Contacts (i, j, conductance h_ij in W/K).
    pub contacts: &'a [(u32, u32, f64)],
    /// View factors; `None` treats every grain as seeing only the environment.
    pub view_factors: Option<&'a ViewFactors>,
}

/// Energy bookkeeping of one step (J).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct StepBudget {
    pub convective_J: f64,
    /// Net radiation from the environment (negative: the aggregate cools).
    pub radiative_J: f64,
    /// Heat consumed by ablation (negative).
    pub ablation_J: f64,
    pub mass_lost_kg: f64,
    pub sweeps: u32,
    /// Largest |residual| of a grain's implicit heat balance at the final
    /// temperatures, relative to the largest term of that balance: how well
    /// each grain's budget closes (the Jacobi sweeps' tolerance).
    pub max_relative_residual: f64,
}

/// Backward-Euler heat-balance step of length `dt` (s); `tolerance` is the
/// relative temperature change that ends the Jacobi sweeps.
pub fn step(
    mat: &ThermalMaterial,
    grains: &mut ThermalGrains,
    c: &Couplings,
    dt: f64,
    tolerance: f64,
    max_sweeps: u32,
) -> Result<StepBudget> {
    let n = grains.temperature_K.len();
    let se = STEFAN_BOLTZMANN * mat.emissivity;
    let t4_env = mat.environment_temperature_K.powi(4);
    let t_old = grains.temperature_K.clone();
    let area: Vec<f64> = grains.radius_m.iter().map(|r| 4.0 * PI * r * r).collect();
    let heat_cap: Vec<f64> = grains.mass_kg.iter().map(|m| mat.specific_heat_J_kg_K * m).collect();
    // per-grain contact lists (symmetric)
    let mut nbr: Vec<Vec<(usize, f64)>> = vec![Vec::new(); n];
    let mut h_sum = vec![0.0; n];
    for &(i, j, h) in c.contacts {
        nbr[i as usize].push((j as usize, h));
        nbr[j as usize].push((i as usize, h));
        h_sum[i as usize] += h;
        h_sum[j as usize] += h;
    }
    // radiation received per grain from the others' T⁴ (transpose of the rows)
    let (escape, emitting): (Vec<f64>, Vec<f64>) = match c.view_factors {
        Some(vf) => (vf.escape.clone(), (0..n).map(|i| 1.0 - vf.buried[i]).collect()),
        None => (vec![1.0; n], vec![1.0; n]),
    };
    let received = |t: &[f64]| -> Vec<f64> {
        let mut r = vec![0.0; n];
        if let Some(vf) = c.view_factors {
            for i in 0..n {
                let e = area[i] * t[i].powi(4);
                for (j, f) in vf.row(i) {
                    r[j as usize] += e * f;
                }
            }
        }
        r
    };
    let mut t = t_old.clone();
    let mut sweeps = 0;
    loop {
        sweeps += 1;
        let rec = received(&t);
        let mut change: f64 = 0.0;
        let mut next = t.clone();
        for i in 0..n {
            let cond_in: f64 = nbr[i].iter().map(|&(j, h)| h * t[j]).sum();
            // f(T) = C (T − T⁰)/dt − [q_conv + Σh T_j − Σh T + σε(rec + A e T_env⁴ − A(1−b) T⁴) − L A Φ(T)] = 0
            let fixed = c.convective_W[i] + cond_in + se * (rec[i] + area[i] * escape[i] * t4_env);
            let a_emit = se * area[i] * emitting[i];
            let la = mat.heat_of_ablation_J_kg * area[i];
            let cdt = heat_cap[i] / dt;
            if grains.mass_kg[i] <= 0.0 {
                // fully ablated: nothing left to heat
                next[i] = t[i];
                continue;
            }
            // f is increasing in T with f(0) < 0: bracketed Newton (bisection
            // whenever a Newton step would leave the bracket)
            let f = |x: f64| -> (f64, f64) {
                let (phi, dphi) = mat.vapour.flux_and_slope(x);
                (
                    cdt * (x - t_old[i]) - fixed + h_sum[i] * x + a_emit * x.powi(4) + la * phi,
                    cdt + h_sum[i] + 4.0 * a_emit * x.powi(3) + la * dphi,
                )
            };
            let (mut lo, mut hi) = (0.0, t[i].max(t_old[i]).max(1.0));
            while f(hi).0 < 0.0 {
                lo = hi;
                hi *= 2.0;
                if hi > 1e6 {
                    return Err(Error::Numerical(format!(
                        "heat balance: grain {i} would exceed 1e6 K (input {:.3e} W, thermal step {dt} s)",
                        fixed
                    )));
                }
            }
            let mut x = t[i].clamp(lo, hi);
            for _ in 0..200 {
                let (fx, dfx) = f(x);
                if fx < 0.0 {
                    lo = x;
                } else {
                    hi = x;
                }
                let mut xn = x - fx / dfx;
                if !(xn > lo && xn < hi) {
                    xn = 0.5 * (lo + hi);
                }
                let done = (xn - x).abs() <= 1e-14 * xn || hi - lo <= 1e-14 * hi;
                x = xn;
                if done {
                    break;
                }
            }
            if !x.is_finite() {
                return Err(Error::Numerical(format!("heat balance: grain {i} reached a non-finite temperature (thermal step {dt} s)")));
            }
            change = change.max((x - t[i]).abs() / x);
            next[i] = x;
        }
        t = next;
        if change <= tolerance || sweeps >= max_sweeps {
            break;
        }
    }
    // the budget and the mass loss at the new temperatures
    let rec = received(&t);
    let mut b = StepBudget { sweeps, ..Default::default() };
    for i in 0..n {
        let q_rad = se * (rec[i] + area[i] * escape[i] * t4_env - area[i] * emitting[i] * t[i].powi(4));
        if grains.mass_kg[i] > 0.0 {
            let q_cond: f64 = nbr[i].iter().map(|&(j, h)| h * (t[j] - t[i])).sum();
            let q_abl = mat.heat_of_ablation_J_kg * area[i] * mat.vapour.flux(t[i]);
            let storage = heat_cap[i] * (t[i] - t_old[i]) / dt;
            let res = storage - (c.convective_W[i] + q_cond + q_rad - q_abl);
            let scale = storage.abs().max(c.convective_W[i].abs()).max(q_rad.abs()).max(q_abl.abs()).max(se * area[i] * t[i].powi(4));
            if scale > 0.0 {
                b.max_relative_residual = b.max_relative_residual.max(res.abs() / scale);
            }
        }
        let dm = dt * area[i] * mat.vapour.flux(t[i]);
        let dm = dm.min(grains.mass_kg[i]);
        b.convective_J += dt * c.convective_W[i];
        b.radiative_J += dt * q_rad;
        b.ablation_J -= mat.heat_of_ablation_J_kg * dm;
        b.mass_lost_kg += dm;
        grains.mass_kg[i] -= dm;
        grains.radius_m[i] = (3.0 * grains.mass_kg[i] / (4.0 * PI * mat.density_kg_m3)).cbrt();
    }
    grains.temperature_K = t;
    Ok(b)
}
