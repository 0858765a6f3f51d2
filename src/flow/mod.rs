//! The stationary flow solution of the coupling loop (Sects. 3.1 and 3.3):
//! aerodynamic force and convective heat per grain, for a free stream along +x
//! (the moving frame of Sect. 3.4.2).
//!
//! Models, behind the [`FlowModel`] trait and chosen by `flow.solver`
//! ([`model`]):
//! - `free-molecular`: collisionless test-particle Monte Carlo
//!   ([`free_molecular`]) — the exact free-molecular limit, with multiple
//!   diffuse reflections inside the porous aggregate;
//! - `shadowed-free-stream`: Eqs. 30–31 per grain times its unshadowed
//!   cross-section fraction ([`shadowed`]) — the cheap model;
//! - `dsmc`: direct simulation Monte Carlo with VHS N2 ([`dsmc`]) — gas
//!   collisions included, for the transition regime;
//! - `auto`: DSMC below `flow.auto_knudsen_threshold`, the collisionless
//!   solver above ([`Auto`], a composite of the two).
//!
//! The gas is N2 (Sect. 3.1.2). Taken from the atmosphere, its number density
//! is ρ_a / m_N2, so that the mass, momentum and energy fluxes — what the loads
//! scale with — are those of the real air (docs/model.md).

pub mod analytic;
pub mod dsmc;
pub mod free_molecular;
pub mod maxwell;
pub mod shadowed;

use crate::atmosphere::AirState;
use crate::config;
use crate::constants::{ATOMIC_MASS_UNIT, BOLTZMANN};
use crate::error::{Error, Result};
use crate::geometry::grid::SphereGrid;
use std::f64::consts::PI;

/// Mass of an N2 molecule (kg).
pub const N2_MOLECULAR_MASS_KG: f64 = 28.0134 * ATOMIC_MASS_UNIT;

/// The undisturbed gas: a Maxwellian drifting along +x. (`Default`: all
/// zero, "no free stream yet".)
#[derive(Debug, Clone, Copy, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct FreeStream {
    pub speed_m_s: f64,
    pub number_density_m3: f64,
    pub temperature_K: f64,
    pub molecular_mass_kg: f64,
}

impl FreeStream {
    /// N2 at the air's mass density and temperature.
    pub fn from_air(air: &AirState, speed_m_s: f64) -> Self {
        FreeStream {
            speed_m_s,
            number_density_m3: air.density_kg_m3 / N2_MOLECULAR_MASS_KG,
            temperature_K: air.temperature_K,
            molecular_mass_kg: N2_MOLECULAR_MASS_KG,
        }
    }

    /// N2 at the given number density.
    pub fn n2(speed_m_s: f64, number_density_m3: f64, temperature_K: f64) -> Self {
        FreeStream { speed_m_s, number_density_m3, temperature_K, molecular_mass_kg: N2_MOLECULAR_MASS_KG }
    }

    /// The free stream with speed ratio `s` at temperature T.
    pub fn with_speed_ratio(s: f64, number_density_m3: f64, temperature_K: f64) -> Self {
        let c = (2.0 * BOLTZMANN * temperature_K / N2_MOLECULAR_MASS_KG).sqrt();
        Self::n2(s * c, number_density_m3, temperature_K)
    }

    pub fn density(&self) -> f64 {
        self.number_density_m3 * self.molecular_mass_kg
    }

    /// c = √(2kT/m).
    pub fn most_probable_speed(&self) -> f64 {
        (2.0 * BOLTZMANN * self.temperature_K / self.molecular_mass_kg).sqrt()
    }

    /// s = U / c.
    pub fn speed_ratio(&self) -> f64 {
        self.speed_m_s / self.most_probable_speed()
    }

    /// ½ρU² (Pa).
    pub fn dynamic_pressure(&self) -> f64 {
        0.5 * self.density() * self.speed_m_s * self.speed_m_s
    }

    /// ½ρU³ (W m⁻²).
    pub fn energy_flux(&self) -> f64 {
        self.dynamic_pressure() * self.speed_m_s
    }

    pub fn validate(&self) -> Result<()> {
        for (k, v) in [
            ("speed_m_s", self.speed_m_s),
            ("number_density_m3", self.number_density_m3),
            ("temperature_K", self.temperature_K),
            ("molecular_mass_kg", self.molecular_mass_kg),
        ] {
            if !(v.is_finite() && v > 0.0) {
                return Err(Error::Usage(format!("free stream {k} = {v}: must be a finite number > 0")));
            }
        }
        Ok(())
    }
}

/// Per-grain loads of one stationary flow solution.
#[derive(Debug, Clone, PartialEq)]
pub struct FlowSolution {
    pub solver: config::FlowSolver,
    pub free_stream: FreeStream,
    pub force_N: Vec<[f64; 3]>,
    /// One standard error of each force component (N).
    pub force_err_N: Vec<[f64; 3]>,
    /// Net heat flux into the grain (W).
    pub heat_W: Vec<f64>,
    pub heat_err_W: Vec<f64>,
    /// Molecule–grain interactions on each grain (free-molecular), or rays
    /// that reached it unshadowed (shadowed-free-stream).
    pub hits: Vec<u64>,
    pub total_force_N: [f64; 3],
    pub total_force_err_N: [f64; 3],
    pub total_heat_W: f64,
    pub total_heat_err_W: f64,
    /// Simulated molecules (or shadow rays).
    pub molecules: u64,
    /// Molecule–grain interactions in all (or shadow rays traced).
    pub interactions: u64,
    /// Molecules still inside after `flow.max_reflections` reflections.
    pub trapped: u64,
    pub wall_time_s: f64,
}

impl FlowSolution {
    /// The same solution for another free stream. Exact (collisionless flow)
    /// for a change of density, and for a change of speed at the same speed
    /// ratio and wall-to-gas temperature ratio: forces scale with ρU², heats
    /// with ρU³. For small changes at fixed temperatures the error is of the
    /// order of the loads' sensitivity to s and T_w/T∞ (small at s ≫ 1).
    pub fn rescaled(&self, to: &FreeStream) -> FlowSolution {
        let from = &self.free_stream;
        let rho = to.density() / from.density();
        let u = to.speed_m_s / from.speed_m_s;
        let kf = rho * u * u;
        let kq = kf * u;
        let sf = |v: &[f64; 3]| [v[0] * kf, v[1] * kf, v[2] * kf];
        FlowSolution {
            solver: self.solver,
            free_stream: *to,
            force_N: self.force_N.iter().map(sf).collect(),
            force_err_N: self.force_err_N.iter().map(sf).collect(),
            heat_W: self.heat_W.iter().map(|q| q * kq).collect(),
            heat_err_W: self.heat_err_W.iter().map(|q| q * kq).collect(),
            hits: self.hits.clone(),
            total_force_N: sf(&self.total_force_N),
            total_force_err_N: sf(&self.total_force_err_N),
            total_heat_W: self.total_heat_W * kq,
            total_heat_err_W: self.total_heat_err_W * kq,
            molecules: self.molecules,
            interactions: self.interactions,
            trapped: self.trapped,
            wall_time_s: 0.0,
        }
    }

    /// Drag coefficient referred to ½ρU² A (A a projected area).
    pub fn drag_coefficient(&self, area_m2: f64) -> f64 {
        self.total_force_N[0] / (self.free_stream.dynamic_pressure() * area_m2)
    }

    /// Heat-transfer coefficient referred to ½ρU³ A.
    pub fn heat_transfer_coefficient(&self, area_m2: f64) -> f64 {
        self.total_heat_W / (self.free_stream.energy_flux() * area_m2)
    }
}

/// A solution from per-batch tallies: `batches[b][g]` = grain g's Σ Δv (3)
/// and Σ ΔE/m of batch b, `weight` turning a tally into N and W. Loads are the
/// sums over batches; the standard errors are batch means (estimate_b = B ×
/// batch b). Refuses a non-finite load. Shared by the Monte Carlo solvers.
#[allow(clippy::too_many_arguments)]
pub fn from_batch_tallies(
    solver: config::FlowSolver,
    fs: &FreeStream,
    batches: &[&[[f64; 4]]],
    weight: f64,
    hits: Vec<u64>,
    molecules: u64,
    interactions: u64,
    trapped: u64,
) -> Result<FlowSolution> {
    let n = hits.len();
    let bf = batches.len() as f64;
    let mut sol = FlowSolution {
        solver,
        free_stream: *fs,
        force_N: vec![[0.0; 3]; n],
        force_err_N: vec![[0.0; 3]; n],
        heat_W: vec![0.0; n],
        heat_err_W: vec![0.0; n],
        hits,
        total_force_N: [0.0; 3],
        total_force_err_N: [0.0; 3],
        total_heat_W: 0.0,
        total_heat_err_W: 0.0,
        molecules,
        interactions,
        trapped,
        wall_time_s: 0.0,
    };
    let mut totals = vec![[0.0f64; 4]; batches.len()];
    for (b, sums) in batches.iter().enumerate() {
        for g in 0..n {
            for q in 0..3 {
                sol.force_N[g][q] += weight * sums[g][q];
                totals[b][q] += weight * sums[g][q];
            }
            sol.heat_W[g] += weight * sums[g][3];
            totals[b][3] += weight * sums[g][3];
        }
    }
    let err = |total: f64, per_batch: &mut dyn Iterator<Item = f64>| -> f64 {
        (per_batch.map(|x| (bf * x - total).powi(2)).sum::<f64>() / (bf * (bf - 1.0))).sqrt()
    };
    for g in 0..n {
        for q in 0..3 {
            sol.force_err_N[g][q] = err(sol.force_N[g][q], &mut batches.iter().map(|s| weight * s[g][q]));
        }
        sol.heat_err_W[g] = err(sol.heat_W[g], &mut batches.iter().map(|s| weight * s[g][3]));
    }
    for q in 0..3 {
        sol.total_force_N[q] = totals.iter().map(|t| t[q]).sum();
        sol.total_force_err_N[q] = err(sol.total_force_N[q], &mut totals.iter().map(|t| t[q]));
    }
    sol.total_heat_W = totals.iter().map(|t| t[3]).sum();
    sol.total_heat_err_W = err(sol.total_heat_W, &mut totals.iter().map(|t| t[3]));
    if sol.force_N.iter().flatten().chain(&sol.heat_W).any(|v| !v.is_finite()) {
        return Err(Error::Numerical(format!("{} flow gave a non-finite load (free stream {fs:?})", solver.name())));
    }
    Ok(sol)
}

/// A stationary flow model: per-grain loads for a set of grains at given
/// wall temperatures in a free stream along +x. One signature for every
/// model; `flow.solver` picks one ([`model`]).
pub trait FlowModel: Send + Sync {
    /// The model's name, as `flow.solver` spells it.
    fn name(&self) -> &'static str;
    fn solve(&self, grid: &SphereGrid, wall_temperature_K: &[f64], fs: &FreeStream) -> Result<FlowSolution>;
}

impl FlowModel for free_molecular::FreeMolecular {
    fn name(&self) -> &'static str {
        config::FlowSolver::FreeMolecular.name()
    }
    fn solve(&self, grid: &SphereGrid, wall_temperature_K: &[f64], fs: &FreeStream) -> Result<FlowSolution> {
        free_molecular::FreeMolecular::solve(self, grid, wall_temperature_K, fs)
    }
}

impl FlowModel for shadowed::ShadowedFreeStream {
    fn name(&self) -> &'static str {
        config::FlowSolver::ShadowedFreeStream.name()
    }
    /// (Eqs. 30–31 do not depend on the wall temperature.)
    fn solve(&self, grid: &SphereGrid, _wall_temperature_K: &[f64], fs: &FreeStream) -> Result<FlowSolution> {
        Ok(shadowed::ShadowedFreeStream::solve(self, grid, fs))
    }
}

impl FlowModel for dsmc::Dsmc {
    fn name(&self) -> &'static str {
        config::FlowSolver::Dsmc.name()
    }
    /// The loads (the DSMC's own statistics: [`dsmc::Dsmc::solve`]).
    fn solve(&self, grid: &SphereGrid, wall_temperature_K: &[f64], fs: &FreeStream) -> Result<FlowSolution> {
        Ok(dsmc::Dsmc::solve(self, grid, wall_temperature_K, fs)?.0)
    }
}

/// `flow.solver = "auto"`: a composite of the two solvers, DSMC below
/// `flow.auto_knudsen_threshold`, the collisionless one above
/// ([`choose_solver`]).
pub struct Auto {
    pub knudsen_threshold: f64,
    pub free_molecular: free_molecular::FreeMolecular,
    pub dsmc: dsmc::Dsmc,
}

impl FlowModel for Auto {
    fn name(&self) -> &'static str {
        config::FlowSolver::Auto.name()
    }
    fn solve(&self, grid: &SphereGrid, wall_temperature_K: &[f64], fs: &FreeStream) -> Result<FlowSolution> {
        match choose(self.knudsen_threshold, grid, fs).solver {
            config::FlowSolver::Dsmc => FlowModel::solve(&self.dsmc, grid, wall_temperature_K, fs),
            _ => FlowModel::solve(&self.free_molecular, grid, wall_temperature_K, fs),
        }
    }
}

/// The model of `flow.solver`, with its settings.
pub fn model(cfg: &config::Flow) -> Box<dyn FlowModel> {
    match cfg.solver {
        config::FlowSolver::FreeMolecular => Box::new(free_molecular::FreeMolecular::from_config(cfg)),
        config::FlowSolver::ShadowedFreeStream => Box::new(shadowed::ShadowedFreeStream::from_config(cfg)),
        config::FlowSolver::Dsmc => Box::new(dsmc::Dsmc::from_config(cfg)),
        config::FlowSolver::Auto => Box::new(Auto {
            knudsen_threshold: cfg.auto_knudsen_threshold,
            free_molecular: free_molecular::FreeMolecular::from_config(cfg),
            dsmc: dsmc::Dsmc::from_config(cfg),
        }),
    }
}

/// Checks a flow problem: a valid free stream, one finite positive wall
/// temperature per grain.
pub fn check_inputs(grid: &SphereGrid, wall_temperature_K: &[f64], fs: &FreeStream) -> Result<()> {
    fs.validate()?;
    if wall_temperature_K.len() != grid.len() {
        return Err(Error::Usage(format!("{} wall temperatures for {} grains", wall_temperature_K.len(), grid.len())));
    }
    if let Some(t) = wall_temperature_K.iter().find(|t| !(t.is_finite() && **t > 0.0)) {
        return Err(Error::Usage(format!("wall temperature {t} K: must be a finite number > 0")));
    }
    Ok(())
}

/// Solves the flow with the model of `flow.solver` (inputs checked).
pub fn solve(cfg: &config::Flow, grid: &SphereGrid, wall_temperature_K: &[f64], fs: &FreeStream) -> Result<FlowSolution> {
    solve_with(&*model(cfg), grid, wall_temperature_K, fs)
}

/// Solves the flow with `model` (inputs checked).
pub fn solve_with(model: &dyn FlowModel, grid: &SphereGrid, wall_temperature_K: &[f64], fs: &FreeStream) -> Result<FlowSolution> {
    check_inputs(grid, wall_temperature_K, fs)?;
    model.solve(grid, wall_temperature_K, fs)
}

/// Projected area (m²) of the union of spheres seen along +x, by a
/// `resolution`² grid of rays over the bounding rectangle (cell-centred).
pub fn projected_area(grid: &SphereGrid, resolution: usize) -> f64 {
    use rayon::prelude::*;
    let (lo, hi) = grid.bounds();
    let (dy, dz) = ((hi[1] - lo[1]) / resolution as f64, (hi[2] - lo[2]) / resolution as f64);
    let x0 = lo[0] - grid.cell_size();
    let hits: usize = (0..resolution)
        .into_par_iter()
        .map(|iy| {
            let y = lo[1] + (iy as f64 + 0.5) * dy;
            (0..resolution)
                .filter(|&iz| {
                    let z = lo[2] + (iz as f64 + 0.5) * dz;
                    grid.first_hit([x0, y, z], [1.0, 0.0, 0.0], crate::geometry::grid::NO_SPHERE).is_some()
                })
                .count()
        })
        .sum();
    hits as f64 * dy * dz
}

/// Projected area of one sphere.
pub fn sphere_area(radius_m: f64) -> f64 {
    PI * radius_m * radius_m
}

/// The choice of `flow.solver = "auto"`.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct SolverChoice {
    pub solver: config::FlowSolver,
    /// λ∞ / D, D the largest extent of the aggregate.
    pub knudsen_number: f64,
    /// Estimated relative error of the drag from neglecting gas collisions
    /// (`COLLISION_DRAG_COEFFICIENT` / Kn, docs/validation.md).
    pub estimated_collision_error: f64,
}

/// Magnitude of the relative change of a sphere's drag by gas collisions,
/// times Kn, in the near-free-molecular range: with this DSMC, Kn × ΔC_D/C_D
/// at Kn = 10, 3, 1 is 0.00, −0.13, −0.09 on a sphere at M = 22.7 with a cold
/// wall, −0.11, −0.15, −0.13 at M = 6 with a hot one, −0.22, −0.14, −0.13 at
/// M = 4: 0.25 is an upper estimate down to Kn ≈ 1 (docs/validation.md).
pub const COLLISION_DRAG_COEFFICIENT: f64 = 0.25;

/// DSMC below `flow.auto_knudsen_threshold`, the collisionless solver above.
pub fn choose_solver(cfg: &config::Flow, grid: &SphereGrid, fs: &FreeStream) -> SolverChoice {
    choose(cfg.auto_knudsen_threshold, grid, fs)
}

fn choose(knudsen_threshold: f64, grid: &SphereGrid, fs: &FreeStream) -> SolverChoice {
    let d = grid.largest_extent();
    let sp = dsmc::collision::Vhs { mass_kg: fs.molecular_mass_kg, ..dsmc::collision::Vhs::n2() };
    let kn = sp.mean_free_path(fs.number_density_m3, fs.temperature_K) / d;
    let solver = if kn < knudsen_threshold { config::FlowSolver::Dsmc } else { config::FlowSolver::FreeMolecular };
    SolverChoice { solver, knudsen_number: kn, estimated_collision_error: COLLISION_DRAG_COEFFICIENT / kn }
}
