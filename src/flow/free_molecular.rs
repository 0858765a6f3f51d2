//! Collisionless test-particle Monte Carlo (`flow.solver = "free-molecular"`).
//!
//! Simulated N2 molecules enter the box around the aggregate (the grid's box)
//! through its six faces with the inflow flux of the drifting Maxwellian, fly
//! in straight lines, and at every grain hit are re-emitted diffusely from
//! that grain with full accommodation to its temperature (translation and the
//! two rotational degrees of freedom; vibration frozen), until they leave the
//! box. In collisionless flow every line that reaches a grain crosses the box's
//! boundary inwards once, so the box's size does not change the result; the
//! tight box wastes the fewest molecules. Each simulated molecule stands for
//! Ṅ/N real molecules per second, Ṅ the inflow rate through the box.
//!
//! Each hit is tallied as the incident molecule's momentum and energy minus the
//! expectation of the re-emission (the wall's mean momentum √(π/2) σ_w along
//! the normal and 3kT_w of energy), while the molecule flies on with a sampled
//! velocity: the same mean as tallying the sample, with less noise.
//!
//! Statistical errors by batch means: the molecules are split into
//! `flow.batches` equal batches, each with its own random stream (seed,
//! batch), so the result is the same whatever the thread count.

use super::maxwell::{diffuse_reemission, flux_factor, inflow_normal_speed, normal_pair, rotational_energy};
use super::{FlowSolution, FreeStream};
use crate::config;
use crate::constants::BOLTZMANN;
use crate::error::Result;
use crate::geometry::grid::{SphereGrid, NO_SPHERE};
use crate::geometry::vec3::norm;
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;
use std::f64::consts::PI;

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FreeMolecular {
    pub molecules: u64,
    pub batches: u32,
    pub seed: u64,
    pub max_reflections: u32,
}

/// One face of the inflow box: its inward normal (axis and sign) and inflow rate.
#[derive(Debug, Clone, Copy)]
struct Face {
    axis: usize,
    sign: f64,
    rate: f64,
}

struct Batch {
    /// Per grain: Σ Δv (m/s, x y z) and Σ ΔE/m (J/kg), before the weight.
    sums: Vec<[f64; 4]>,
    hits: Vec<u32>,
    interactions: u64,
    trapped: u64,
}

impl FreeMolecular {
    pub fn from_config(cfg: &config::Flow) -> Self {
        FreeMolecular { molecules: cfg.molecules, batches: cfg.batches, seed: cfg.seed, max_reflections: cfg.max_reflections }
    }

    /// Solves the flow past the spheres of `grid` with wall temperatures per grain.
    pub fn solve(&self, grid: &SphereGrid, wall_temperature_K: &[f64], fs: &FreeStream) -> Result<FlowSolution> {
        let start = std::time::Instant::now();
        let n = grid.len();
        let (lo, hi) = grid.bounds();
        let c = fs.most_probable_speed();
        let m = fs.molecular_mass_kg;
        let drift = [fs.speed_m_s, 0.0, 0.0];
        let mut faces = Vec::with_capacity(6);
        for axis in 0..3 {
            let (a, b) = ((axis + 1) % 3, (axis + 2) % 3);
            let area = (hi[a] - lo[a]) * (hi[b] - lo[b]);
            for sign in [1.0, -1.0] {
                let sn = sign * drift[axis] / c;
                let rate = area * fs.number_density_m3 * c * flux_factor(sn) / (2.0 * PI.sqrt());
                faces.push(Face { axis, sign, rate });
            }
        }
        let total_rate: f64 = faces.iter().map(|f| f.rate).sum();
        let batches = self.batches.max(2) as u64;
        let per_batch = self.molecules.div_ceil(batches).max(1);
        let molecules = per_batch * batches;
        let sigma_gas = (BOLTZMANN * fs.temperature_K / m).sqrt();
        let sigma_wall: Vec<f64> = wall_temperature_K.iter().map(|t| (BOLTZMANN * t / m).sqrt()).collect();
        let kt_gas_per_m = sigma_gas * sigma_gas;
        let cumulative: Vec<f64> = faces
            .iter()
            .scan(0.0, |acc, f| {
                *acc += f.rate / total_rate;
                Some(*acc)
            })
            .collect();

        let run_batch = |b: u64| -> Batch {
            let mut rng = ChaCha8Rng::seed_from_u64(self.seed);
            rng.set_stream(b);
            let mut sums = vec![[0.0f64; 4]; n];
            let mut hits = vec![0u32; n];
            let mut interactions = 0u64;
            let mut trapped = 0u64;
            for _ in 0..per_batch {
                // choose a face by its share of the inflow, a point on it
                let u: f64 = rng.random();
                let fi = cumulative.iter().position(|&cf| u < cf).unwrap_or(5);
                let f = faces[fi];
                let (a, bx) = ((f.axis + 1) % 3, (f.axis + 2) % 3);
                let mut o = [0.0; 3];
                o[f.axis] = if f.sign > 0.0 { lo[f.axis] } else { hi[f.axis] };
                o[a] = lo[a] + rng.random::<f64>() * (hi[a] - lo[a]);
                o[bx] = lo[bx] + rng.random::<f64>() * (hi[bx] - lo[bx]);
                // velocity: normal part from the inflow flux, tangential Maxwellian
                let sn = f.sign * drift[f.axis] / c;
                let mut v = [0.0; 3];
                v[f.axis] = f.sign * c * inflow_normal_speed(sn, &mut rng);
                let (g1, g2) = normal_pair(&mut rng);
                v[a] = drift[a] + sigma_gas * g1;
                v[bx] = drift[bx] + sigma_gas * g2;
                let mut e_rot = rotational_energy(kt_gas_per_m, &mut rng);
                let mut skip = NO_SPHERE;
                let mut bounces = 0u32;
                loop {
                    let speed = norm(v);
                    let d = [v[0] / speed, v[1] / speed, v[2] / speed];
                    let Some(h) = grid.first_hit(o, d, skip) else { break };
                    if bounces >= self.max_reflections {
                        trapped += 1;
                        break;
                    }
                    bounces += 1;
                    let g = h.sphere as usize;
                    let cg = grid.centre(h.sphere);
                    let rg = grid.radius(h.sphere);
                    let p = [o[0] + h.t * d[0], o[1] + h.t * d[1], o[2] + h.t * d[2]];
                    let q = [p[0] - cg[0], p[1] - cg[1], p[2] - cg[2]];
                    let ql = norm(q);
                    let nrm = [q[0] / ql, q[1] / ql, q[2] / ql];
                    // tally: what came in, minus the expectation of what the wall re-emits
                    let (tally, v_out, e_rot_out) = diffuse_reemission(v, e_rot, nrm, sigma_wall[g], &mut rng);
                    let acc = &mut sums[g];
                    for q in 0..4 {
                        acc[q] += tally[q];
                    }
                    hits[g] += 1;
                    interactions += 1;
                    o = [cg[0] + nrm[0] * rg, cg[1] + nrm[1] * rg, cg[2] + nrm[2] * rg];
                    v = v_out;
                    e_rot = e_rot_out;
                    skip = h.sphere;
                }
            }
            Batch { sums, hits, interactions, trapped }
        };
        let results: Vec<Batch> = (0..batches).into_par_iter().map(run_batch).collect();

        // weight: real molecules per second per simulated molecule, times m
        let w = total_rate / molecules as f64 * m;
        let mut hits = vec![0u64; n];
        for b in &results {
            for g in 0..n {
                hits[g] += b.hits[g] as u64;
            }
        }
        let tallies: Vec<&[[f64; 4]]> = results.iter().map(|b| b.sums.as_slice()).collect();
        let mut sol = super::from_batch_tallies(
            config::FlowSolver::FreeMolecular,
            fs,
            &tallies,
            w,
            hits,
            molecules,
            results.iter().map(|b| b.interactions).sum(),
            results.iter().map(|b| b.trapped).sum(),
        )?;
        sol.wall_time_s = start.elapsed().as_secs_f64();
        Ok(sol)
    }
}
