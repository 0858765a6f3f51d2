//! The cheap model (`flow.solver = "shadowed-free-stream"`): Eqs. 30–31 for
//! each grain, F_i = Γ S_i ρ U² x̂ and q_i = Λ S_i ρ U³ / 2, times the fraction
//! of the grain's cross-section S_i = π r_i² that no grain upstream shadows.
//! The fraction is a deterministic quadrature: rays along the flow through a
//! sunflower pattern of points on the grain's projected disc, each counted when
//! the first grain it meets is this one. Re-emitted molecules and the thermal
//! spread of the free stream are neglected (its error against the
//! free-molecular solution is in docs/benchmarks.md).

use super::{FlowSolution, FreeStream};
use crate::config;
use crate::geometry::grid::{SphereGrid, NO_SPHERE};
use rayon::prelude::*;
use std::f64::consts::PI;

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ShadowedFreeStream {
    /// Γ of Eq. 30.
    pub drag_coefficient: f64,
    /// Λ of Eq. 31.
    pub heat_transfer_coefficient: f64,
    pub rays_per_grain: u32,
}

/// The unshadowed fraction of each grain's cross-section seen along +x, and
/// the rays that reached it.
pub fn unshadowed_fraction(grid: &SphereGrid, rays_per_grain: u32) -> Vec<(f64, u64)> {
    let k = rays_per_grain.max(1);
    let golden = PI * (3.0 - 5f64.sqrt());
    let (lo, _) = grid.bounds();
    let x0 = lo[0] - grid.cell_size();
    (0..grid.len() as u32)
        .into_par_iter()
        .map(|i| {
            let c = grid.centre(i);
            let r = grid.radius(i);
            let mut seen = 0u64;
            for j in 0..k {
                let rho = r * ((j as f64 + 0.5) / k as f64).sqrt();
                let phi = j as f64 * golden;
                let o = [x0, c[1] + rho * phi.cos(), c[2] + rho * phi.sin()];
                if grid.first_hit(o, [1.0, 0.0, 0.0], NO_SPHERE).is_some_and(|h| h.sphere == i) {
                    seen += 1;
                }
            }
            (seen as f64 / k as f64, seen)
        })
        .collect()
}

impl ShadowedFreeStream {
    pub fn from_config(cfg: &config::Flow) -> Self {
        ShadowedFreeStream {
            drag_coefficient: cfg.drag_coefficient,
            heat_transfer_coefficient: cfg.heat_transfer_coefficient,
            rays_per_grain: cfg.shadow_rays_per_grain,
        }
    }

    pub fn solve(&self, grid: &SphereGrid, fs: &FreeStream) -> FlowSolution {
        let start = std::time::Instant::now();
        let n = grid.len();
        let frac = unshadowed_fraction(grid, self.rays_per_grain);
        let rho = fs.density();
        let u = fs.speed_m_s;
        let mut force_N = Vec::with_capacity(n);
        let mut heat_W = Vec::with_capacity(n);
        for (i, (f, _)) in frac.iter().enumerate() {
            let r = grid.radius(i as u32);
            let s = PI * r * r * f;
            force_N.push([self.drag_coefficient * s * rho * u * u, 0.0, 0.0]);
            heat_W.push(self.heat_transfer_coefficient * s * rho * u * u * u / 2.0);
        }
        let total_force_N = [force_N.iter().map(|f| f[0]).sum(), 0.0, 0.0];
        let total_heat_W = heat_W.iter().sum();
        FlowSolution {
            solver: config::FlowSolver::ShadowedFreeStream,
            free_stream: *fs,
            force_N,
            force_err_N: vec![[0.0; 3]; n],
            heat_W,
            heat_err_W: vec![0.0; n],
            hits: frac.iter().map(|(_, k)| *k).collect(),
            total_force_N,
            total_force_err_N: [0.0; 3],
            total_heat_W,
            total_heat_err_W: 0.0,
            molecules: n as u64 * self.rays_per_grain as u64,
            interactions: n as u64 * self.rays_per_grain as u64,
            trapped: 0,
            wall_time_s: start.elapsed().as_secs_f64(),
        }
    }
}
