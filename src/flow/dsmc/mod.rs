//! Bird's direct simulation Monte Carlo (`flow.solver = "dsmc"`, Sects.
//! 3.1–3.1.3): simulated N2 molecules, each standing for F_N real ones, in the
//! cubic domain around the aggregate (`flow.domain_size_m`, the aggregate
//! `flow.front_distance_m` behind the front face), moving in time steps shorter
//! than the mean collision time and the cell crossing time; inflow of the
//! drifting Maxwellian through the six faces, outflow where they leave; NTC
//! collisions with the VHS model and Larsen–Borgnakke rotational exchange
//! (`collision.rs`) in cells smaller than the local mean free path (a uniform
//! grid of cells, each split into sub-cells where the sampled density of the
//! transient makes the local mean free path short — the compressed gas in
//! front of the meteoroid); the same diffuse, fully accommodating grain
//! surfaces and the same expected-value tally as the free-molecular solver.
//!
//! Steady state: after `flow.dsmc.transient_flow_times` residence times
//! L/c_w of the gas the grains re-emit (c_w = √(2kT_w/m), slower than the free
//! stream) the number of molecules in the domain must have settled (the last two
//! quarters of the transient within 2 %; the solver says so otherwise), then
//! the loads are sampled for `flow.dsmc.sample_flow_times` free-stream
//! flow-through times L/U, split into
//! `flow.batches` consecutive windows whose spread gives the statistical
//! errors. Every random stream is keyed by (seed, step, chunk or cell), and
//! every sum is taken in a fixed order, so the result does not depend on the
//! thread count.

pub mod collision;

use super::maxwell::{diffuse_reemission, flux_factor, inflow_normal_speed, normal_pair, rotational_energy};
use super::{FlowSolution, FreeStream};
use crate::config;
use crate::constants::BOLTZMANN;
use crate::error::{Error, Result};
use crate::geometry::grid::{SphereGrid, NO_SPHERE};
use crate::geometry::vec3::norm;
use collision::{ntc_cell, sigma_g_max_guess, Molecule, Vhs};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;
use std::f64::consts::PI;

/// The DSMC solver's settings.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Dsmc {
    pub species: Vhs,
    /// Simulated molecules in the domain at the free-stream density.
    pub molecules_in_domain: u64,
    /// Cells (or sub-cells) per local mean free path, at least.
    pub cells_per_mean_free_path: f64,
    /// Cells per extent of the meteoroid, at least: near a body smaller than λ
    /// the re-emitted gas varies on the body's scale, not on λ's.
    pub cells_per_body_size: f64,
    pub max_cells_per_axis: usize,
    /// Sub-cells per cell edge, at most.
    pub max_subcells_per_axis: usize,
    /// Simulated molecules per sub-cell, at least, on average: no more
    /// sub-cells than a cell's mean molecule count over this.
    pub min_molecules_per_subcell: f64,
    /// The step as a fraction of the smaller of the mean collision time and the cell crossing time.
    pub time_step_fraction: f64,
    pub transient_flow_times: f64,
    pub sample_flow_times: f64,
    pub batches: u32,
    pub seed: u64,
    pub max_reflections: u32,
    /// Edge of the cubic domain (m) and the meteoroid's distance from its front face (m).
    pub domain_size_m: f64,
    pub front_distance_m: f64,
}

/// What a DSMC run reports besides the loads.
#[derive(Debug, Clone, Copy, Default, PartialEq, serde::Serialize)]
pub struct DsmcStats {
    pub steps: u64,
    pub time_step_s: f64,
    pub weight: f64,
    pub cells: usize,
    pub collision_cells: usize,
    pub mean_molecules: f64,
    pub molecule_moves: u64,
    pub collisions: u64,
    pub candidates: u64,
    pub free_stream_mean_free_path_m: f64,
    /// Relative change of the molecule count between the last two quarters of the transient.
    pub transient_settling: f64,
    pub steady: bool,
    pub wall_time_s: f64,
}

#[derive(Clone, Copy)]
struct Particle {
    x: [f64; 3],
    m: Molecule,
}

struct Face {
    axis: usize,
    sign: f64,
    rate: f64,
    remainder: f64,
}

/// A tally event: grain, Δv (3), ΔE/m.
type Event = (u32, [f64; 4]);

impl Dsmc {
    pub fn from_config(cfg: &config::Flow) -> Self {
        Dsmc {
            species: Vhs::n2(),
            molecules_in_domain: cfg.dsmc.molecules_in_domain,
            cells_per_mean_free_path: cfg.dsmc.cells_per_mean_free_path,
            cells_per_body_size: cfg.dsmc.cells_per_body_size,
            max_cells_per_axis: cfg.dsmc.max_cells_per_axis as usize,
            max_subcells_per_axis: cfg.dsmc.max_subcells_per_axis as usize,
            min_molecules_per_subcell: cfg.dsmc.min_molecules_per_subcell,
            time_step_fraction: cfg.dsmc.time_step_fraction,
            transient_flow_times: cfg.dsmc.transient_flow_times,
            sample_flow_times: cfg.dsmc.sample_flow_times,
            batches: cfg.batches,
            seed: cfg.seed,
            max_reflections: cfg.max_reflections,
            domain_size_m: cfg.domain_size_m,
            front_distance_m: cfg.front_distance_m,
        }
    }

    /// The domain: a cube of `domain_size_m`, its front face `front_distance_m`
    /// ahead of the grains, centred on them across the flow.
    pub fn domain(&self, grid: &SphereGrid) -> Result<([f64; 3], [f64; 3])> {
        let (glo, ghi) = grid.bounds();
        let l = self.domain_size_m;
        let lo = [glo[0] - self.front_distance_m, 0.5 * (glo[1] + ghi[1]) - 0.5 * l, 0.5 * (glo[2] + ghi[2]) - 0.5 * l];
        let hi = [lo[0] + l, lo[1] + l, lo[2] + l];
        if (0..3).any(|k| ghi[k] > hi[k] || glo[k] < lo[k]) {
            return Err(Error::value(
                "flow.domain_size_m",
                l,
                &format!(
                    "must hold the aggregate ({:.3e} m along the flow, {:.3e} across) behind flow.front_distance_m",
                    ghi[0] - glo[0],
                    (ghi[1] - glo[1]).max(ghi[2] - glo[2])
                ),
            ));
        }
        Ok((lo, hi))
    }

    /// Solves the flow past the spheres of `grid`.
    pub fn solve(&self, grid: &SphereGrid, wall_temperature_K: &[f64], fs: &FreeStream) -> Result<(FlowSolution, DsmcStats)> {
        let start = std::time::Instant::now();
        let sp = Vhs { mass_kg: fs.molecular_mass_kg, ..self.species };
        let n_grains = grid.len();
        let (lo, hi) = self.domain(grid)?;
        let l = self.domain_size_m;
        let volume = l * l * l;
        let c = fs.most_probable_speed();
        let sigma_gas = (BOLTZMANN * fs.temperature_K / sp.mass_kg).sqrt();
        let kt_gas_per_m = sigma_gas * sigma_gas;
        let weight = fs.number_density_m3 * volume / self.molecules_in_domain.max(1) as f64;
        let lambda_inf = sp.mean_free_path(fs.number_density_m3, fs.temperature_K);
        // cells: at most max per axis, at least cells_per_mfp per free-stream λ
        // and cells_per_body_size per extent of the meteoroid (a cell much
        // larger than the body pairs the gas it re-emits with free-stream
        // molecules that pass far from it: +5 % drag on a sphere at Kn = 10
        // with 3.3 D cells, −2.4 % with 0.6 D cells; docs/validation.md)
        let body = grid.largest_extent();
        let per_lambda = l * self.cells_per_mean_free_path / lambda_inf;
        let per_body = if body > 0.0 { l * self.cells_per_body_size / body } else { 0.0 };
        let per_axis = (per_lambda.max(per_body).ceil() as usize).clamp(2, self.max_cells_per_axis.max(2));
        let h = l / per_axis as f64;
        let cells = per_axis.pow(3);
        // inflow faces
        let drift = [fs.speed_m_s, 0.0, 0.0];
        let mut faces: Vec<Face> = Vec::with_capacity(6);
        for axis in 0..3 {
            for sign in [1.0, -1.0] {
                let sn = sign * drift[axis] / c;
                let rate = l * l * fs.number_density_m3 * c * flux_factor(sn) / (2.0 * PI.sqrt());
                faces.push(Face { axis, sign, rate, remainder: 0.0 });
            }
        }
        // the free stream crosses the domain in L/U; the gas re-emitted by the
        // grains, at the walls' thermal speed, takes L/c_w to leave: the transient
        // is counted in the slower of the two
        let flow_time = l / fs.speed_m_s.max(c);
        let t_wall_max = wall_temperature_K.iter().cloned().fold(fs.temperature_K.min(1e30), f64::max);
        let residence_time = l / (2.0 * BOLTZMANN * t_wall_max / sp.mass_kg).sqrt().min(fs.speed_m_s.max(c));
        let nu_inf = sp.collision_frequency(fs.number_density_m3, fs.temperature_K);
        let mut dt = self.time_step_fraction * (h / (fs.speed_m_s + 3.0 * c)).min(1.0 / nu_inf);
        let transient_steps = ((self.transient_flow_times * residence_time / dt).ceil() as u64).max(8);
        let sigma_wall: Vec<f64> = wall_temperature_K.iter().map(|t| (BOLTZMANN * t / sp.mass_kg).sqrt()).collect();
        let inside = |x: &[f64; 3]| (0..3).all(|k| x[k] >= lo[k] && x[k] <= hi[k]);

        // initial fill: the free stream everywhere outside the grains
        let mut rng0 = ChaCha8Rng::seed_from_u64(self.seed);
        rng0.set_stream(u64::MAX);
        let mut particles: Vec<Particle> = Vec::with_capacity(self.molecules_in_domain as usize * 2);
        for _ in 0..self.molecules_in_domain {
            let x = [lo[0] + l * rng0.random::<f64>(), lo[1] + l * rng0.random::<f64>(), lo[2] + l * rng0.random::<f64>()];
            if grid.first_hit(x, [1.0, 0.0, 0.0], NO_SPHERE).is_some_and(|h| h.t == 0.0) {
                continue;
            }
            let (g1, g2) = normal_pair(&mut rng0);
            let (g3, _) = normal_pair(&mut rng0);
            let v = [drift[0] + sigma_gas * g1, sigma_gas * g2, sigma_gas * g3];
            particles.push(Particle {
                x,
                m: Molecule { velocity: v, rotational_energy_J: sp.mass_kg * rotational_energy(kt_gas_per_m, &mut rng0) },
            });
        }

        // collision cells: sub-cells per cell (1 until the transient has measured the density)
        let mut sub = vec![1usize; cells];
        let mut sub_start: Vec<usize> = (0..=cells).collect();
        // the gas volume of each collision cell: the cell less the grains in it
        let mut gas_volume = gas_volumes(grid, lo, h, per_axis, &sub, &sub_start, self.seed);
        let mut sgmax =
            vec![sigma_g_max_guess(&sp, fs.temperature_K.max(wall_temperature_K.iter().cloned().fold(0.0, f64::max))).max(1e-30); cells];
        let mut remainder = vec![0.0; cells];
        let mut stats = DsmcStats { weight, cells, free_stream_mean_free_path_m: lambda_inf, ..Default::default() };

        let batches = self.batches.max(2) as usize;
        let sample_steps_total = |dt: f64| ((self.sample_flow_times * flow_time / dt).ceil() as u64).max(batches as u64);
        let mut sample_steps = u64::MAX;
        let mut sums = vec![vec![[0.0f64; 4]; n_grains]; batches];
        let mut hits = vec![0u64; n_grains];
        let mut counts = vec![];
        let mut density = vec![0.0f64; cells];
        let mut density_samples = 0u64;
        let mut step: u64 = 0;
        let mut sampling_from = transient_steps;
        let max_refl = self.max_reflections;

        // moves one particle for time `t`, tallying grain hits; false when it left the domain
        let fly = |p: &mut Particle, mut t: f64, rng: &mut ChaCha8Rng, events: &mut Vec<Event>| -> bool {
            let mut skip = NO_SPHERE;
            let mut bounces = 0;
            loop {
                let v = p.m.velocity;
                let speed = norm(v);
                if speed == 0.0 {
                    return true;
                }
                let d = [v[0] / speed, v[1] / speed, v[2] / speed];
                let reach = speed * t;
                match grid.first_hit(p.x, d, skip) {
                    Some(hit) if hit.t < reach && bounces < max_refl => {
                        bounces += 1;
                        let g = hit.sphere as usize;
                        let cg = grid.centre(hit.sphere);
                        let rg = grid.radius(hit.sphere);
                        let q = [p.x[0] + hit.t * d[0] - cg[0], p.x[1] + hit.t * d[1] - cg[1], p.x[2] + hit.t * d[2] - cg[2]];
                        let ql = norm(q);
                        let nrm = [q[0] / ql, q[1] / ql, q[2] / ql];
                        let (tally, v_out, e_out) = diffuse_reemission(v, p.m.rotational_energy_J / sp.mass_kg, nrm, sigma_wall[g], rng);
                        events.push((hit.sphere, tally));
                        p.x = [cg[0] + nrm[0] * rg, cg[1] + nrm[1] * rg, cg[2] + nrm[2] * rg];
                        p.m.velocity = v_out;
                        p.m.rotational_energy_J = sp.mass_kg * e_out;
                        t -= hit.t / speed;
                        skip = hit.sphere;
                    }
                    _ => {
                        for k in 0..3 {
                            p.x[k] += v[k] * t;
                        }
                        return inside(&p.x);
                    }
                }
            }
        };

        const CHUNK: usize = 4096;
        loop {
            let sampling = step >= sampling_from;
            if sampling && sample_steps == u64::MAX {
                sample_steps = sample_steps_total(dt);
            }
            if sampling && step >= sampling_from + sample_steps {
                break;
            }
            // inflow, face by face, each molecule moved by a random part of the step
            let mut new: Vec<Particle> = vec![];
            let mut new_events: Vec<Event> = vec![];
            for (fi, f) in faces.iter_mut().enumerate() {
                let mut rng = ChaCha8Rng::seed_from_u64(self.seed);
                rng.set_stream((step << 4) | fi as u64);
                let expected = f.rate * dt / weight + f.remainder;
                let count = expected.floor();
                f.remainder = expected - count;
                let (a, b) = ((f.axis + 1) % 3, (f.axis + 2) % 3);
                let sn = f.sign * drift[f.axis] / c;
                for _ in 0..count as u64 {
                    let mut x = [0.0; 3];
                    x[f.axis] = if f.sign > 0.0 { lo[f.axis] } else { hi[f.axis] };
                    x[a] = lo[a] + rng.random::<f64>() * l;
                    x[b] = lo[b] + rng.random::<f64>() * l;
                    let mut v = [0.0; 3];
                    v[f.axis] = f.sign * c * inflow_normal_speed(sn, &mut rng);
                    let (g1, g2) = normal_pair(&mut rng);
                    v[a] = drift[a] + sigma_gas * g1;
                    v[b] = drift[b] + sigma_gas * g2;
                    let mut p = Particle {
                        x,
                        m: Molecule { velocity: v, rotational_energy_J: sp.mass_kg * rotational_energy(kt_gas_per_m, &mut rng) },
                    };
                    let frac: f64 = rng.random();
                    if fly(&mut p, frac * dt, &mut rng, &mut new_events) {
                        new.push(p);
                    }
                }
            }
            // move
            let moved: Vec<(Vec<bool>, Vec<Event>)> = particles
                .par_chunks_mut(CHUNK)
                .enumerate()
                .map(|(ci, chunk)| {
                    let mut rng = ChaCha8Rng::seed_from_u64(self.seed ^ 0x5eed);
                    rng.set_stream((step << 20) | ci as u64);
                    let mut ev = vec![];
                    let keep = chunk.iter_mut().map(|p| fly(p, dt, &mut rng, &mut ev)).collect();
                    (keep, ev)
                })
                .collect();
            stats.molecule_moves += particles.len() as u64;
            let mut keep_all = Vec::with_capacity(particles.len());
            for (k, ev) in &moved {
                keep_all.extend_from_slice(k);
                if sampling {
                    let w = (((step - sampling_from) * batches as u64) / sample_steps) as usize;
                    for (g, e) in ev {
                        let s = &mut sums[w.min(batches - 1)][*g as usize];
                        for q in 0..4 {
                            s[q] += e[q];
                        }
                        hits[*g as usize] += 1;
                    }
                }
            }
            if sampling {
                let w = (((step - sampling_from) * batches as u64) / sample_steps) as usize;
                for (g, e) in &new_events {
                    let s = &mut sums[w.min(batches - 1)][*g as usize];
                    for q in 0..4 {
                        s[q] += e[q];
                    }
                    hits[*g as usize] += 1;
                }
            }
            let mut idx = 0;
            particles.retain(|_| {
                idx += 1;
                keep_all[idx - 1]
            });
            particles.extend(new);
            // sort into cells (counting sort over the cells, then a stable sort by
            // collision cell inside each cell: the order of one counting sort over
            // the collision cells, at a cost that does not grow with the number of
            // sub-cells, most of them empty where the free stream is sparse)
            let keys: Vec<u32> = particles.par_iter().map(|p| cell_index(&p.x, lo, h, per_axis) as u32).collect();
            let mut start_of = vec![0usize; cells + 1];
            for &c in &keys {
                start_of[c as usize + 1] += 1;
            }
            for c in 0..cells {
                start_of[c + 1] += start_of[c];
            }
            let mut fill = start_of.clone();
            let mut sorted = vec![Particle { x: [0.0; 3], m: Molecule::default() }; particles.len()];
            for (p, &c) in particles.iter().zip(&keys) {
                sorted[fill[c as usize]] = *p;
                fill[c as usize] += 1;
            }
            particles = sorted;
            // collisions, cell by cell in parallel, in each collision cell of two or more
            let mut cell_parts: Vec<(&mut [Particle], &mut [f64], &mut [f64], usize)> = Vec::with_capacity(cells);
            {
                let (mut rest, mut rest_sg, mut rest_rem): (&mut [Particle], &mut [f64], &mut [f64]) =
                    (&mut particles, &mut sgmax, &mut remainder);
                for c in 0..cells {
                    let (a, b) = rest.split_at_mut(start_of[c + 1] - start_of[c]);
                    let (sa, sb) = rest_sg.split_at_mut(sub_start[c + 1] - sub_start[c]);
                    let (ra, rb) = rest_rem.split_at_mut(sub_start[c + 1] - sub_start[c]);
                    cell_parts.push((a, sa, ra, sub_start[c]));
                    rest = b;
                    rest_sg = sb;
                    rest_rem = rb;
                }
            }
            let results: Vec<(u64, u64)> = cell_parts
                .into_par_iter()
                .map(|(sl, sg, rem, first)| {
                    if sl.len() < 2 {
                        return (0, 0);
                    }
                    // NTC in collision cell k over the molecules `group`
                    let collide_in = |k: usize, group: &mut [Particle], sg: &mut f64, rem: &mut f64| {
                        let mut rng = ChaCha8Rng::seed_from_u64(self.seed ^ 0xc011);
                        rng.set_stream((step << 24) | k as u64);
                        let mut ms: Vec<Molecule> = group.iter().map(|p| p.m).collect();
                        let r = ntc_cell(&sp, &mut ms, gas_volume[k], weight, dt, sg, rem, &mut rng);
                        for (p, m) in group.iter_mut().zip(ms) {
                            p.m = m;
                        }
                        (r.candidates, r.collisions)
                    };
                    if sg.len() == 1 {
                        return collide_in(first, sl, &mut sg[0], &mut rem[0]);
                    }
                    // the cell's molecules in sub-cell order (stable)
                    let mut keyed: Vec<(usize, Particle)> =
                        sl.iter().map(|p| (collision_cell(&p.x, lo, h, per_axis, &sub, &sub_start), *p)).collect();
                    keyed.sort_by_key(|e| e.0);
                    for (q, e) in sl.iter_mut().zip(&keyed) {
                        *q = e.1;
                    }
                    let mut out = (0, 0);
                    let mut a = 0;
                    while a < sl.len() {
                        let k = keyed[a].0;
                        let mut b = a + 1;
                        while b < sl.len() && keyed[b].0 == k {
                            b += 1;
                        }
                        if b - a >= 2 {
                            let r = collide_in(k, &mut sl[a..b], &mut sg[k - first], &mut rem[k - first]);
                            out.0 += r.0;
                            out.1 += r.1;
                        }
                        a = b;
                    }
                    out
                })
                .collect();
            for (cand, col) in results {
                stats.candidates += cand;
                stats.collisions += col;
            }
            counts.push(particles.len());
            // density of the second half of the transient, per cell
            if !sampling && step >= transient_steps / 2 {
                for k in 0..cells {
                    density[k] += (start_of[k + 1] - start_of[k]) as f64;
                }
                density_samples += 1;
            }
            step += 1;
            // end of the transient: refine the collision cells where the gas is dense
            if step == transient_steps {
                let mut nu_max = nu_inf;
                for k in 0..cells {
                    let in_cell = density[k] / density_samples.max(1) as f64;
                    let n_local = in_cell * weight / gas_volume[k];
                    let lam = sp.mean_free_path(n_local.max(1.0), fs.temperature_K);
                    nu_max = nu_max.max(sp.collision_frequency(n_local, fs.temperature_K));
                    sub[k] = subcells_per_axis(
                        h,
                        lam,
                        in_cell,
                        self.cells_per_mean_free_path,
                        self.max_subcells_per_axis,
                        self.min_molecules_per_subcell,
                    );
                }
                let mut starts = vec![0usize; cells + 1];
                for k in 0..cells {
                    starts[k + 1] = starts[k] + sub[k].pow(3);
                }
                // (σg)_max and remainders carried to every sub-cell of a cell
                let old_sg = sgmax.clone();
                sgmax = (0..cells).flat_map(|k| std::iter::repeat_n(old_sg[sub_start[k]], sub[k].pow(3))).collect();
                remainder = vec![0.0; starts[cells]];
                sub_start = starts;
                gas_volume = gas_volumes(grid, lo, h, per_axis, &sub, &sub_start, self.seed);
                stats.collision_cells = sub_start[cells];
                // a shorter step if the dense gas collides faster: the step stays
                // a fraction of the shortest local mean collision time; sub-cells
                // only choose near partners and do not shorten it (Bird's DS2V)
                let dt_new = self.time_step_fraction * (h / (fs.speed_m_s + 3.0 * c)).min(1.0 / nu_max);
                if dt_new < dt {
                    dt = dt_new;
                }
                sampling_from = step;
                let q = counts.len() / 4;
                if q > 0 {
                    let mean = |s: &[usize]| s.iter().sum::<usize>() as f64 / s.len() as f64;
                    let (a, b) = (mean(&counts[2 * q..3 * q]), mean(&counts[3 * q..]));
                    stats.transient_settling = (b / a - 1.0).abs();
                    stats.steady = stats.transient_settling < 0.02;
                }
            }
        }
        stats.steps = step;
        stats.time_step_s = dt;
        stats.collision_cells = stats.collision_cells.max(cells);
        stats.mean_molecules =
            counts.iter().skip(sampling_from as usize).sum::<usize>() as f64 / (counts.len() as f64 - sampling_from as f64).max(1.0);
        // loads: Σ Δv m F_N / t_sample
        let t_sample = sample_steps as f64 * dt;
        let w = weight * sp.mass_kg / t_sample;
        let tallies: Vec<&[[f64; 4]]> = sums.iter().map(|v| v.as_slice()).collect();
        let interactions = hits.iter().sum();
        let mut sol = super::from_batch_tallies(config::FlowSolver::Dsmc, fs, &tallies, w, hits, stats.molecule_moves, interactions, 0)?;
        stats.wall_time_s = start.elapsed().as_secs_f64();
        sol.wall_time_s = stats.wall_time_s;
        Ok((sol, stats))
    }
}

/// Sub-cells per edge of a cell of edge `h` holding `molecules` simulated
/// molecules on average where the local mean free path is `lambda`: as fine
/// as `per_lambda` sub-cells per λ asks (at most `max_per_axis`), as coarse as
/// `min_molecules` per sub-cell needs — a sub-cell holding a molecule or two
/// pairs the same two molecules step after step, and those repeated
/// collisions carry nothing between the gas's molecules.
pub fn subcells_per_axis(h: f64, lambda: f64, molecules: f64, per_lambda: f64, max_per_axis: usize, min_molecules: f64) -> usize {
    let by_lambda = ((h * per_lambda / lambda).ceil() as usize).clamp(1, max_per_axis.max(1));
    let by_count = ((molecules / min_molecules).cbrt().floor() as usize).max(1);
    by_lambda.min(by_count)
}

/// Cell coordinates (i, j, k) of `x`.
fn cell_ijk(x: &[f64; 3], lo: [f64; 3], h: f64, per_axis: usize) -> [usize; 3] {
    [0, 1, 2].map(|a| (((x[a] - lo[a]) / h) as usize).min(per_axis - 1))
}

/// Index of the cell holding `x`.
fn cell_index(x: &[f64; 3], lo: [f64; 3], h: f64, per_axis: usize) -> usize {
    let [i, j, k] = cell_ijk(x, lo, h, per_axis);
    (i * per_axis + j) * per_axis + k
}

/// Index of the collision cell (cell or sub-cell) holding `x`.
fn collision_cell(x: &[f64; 3], lo: [f64; 3], h: f64, per_axis: usize, sub: &[usize], sub_start: &[usize]) -> usize {
    let [i, j, k] = cell_ijk(x, lo, h, per_axis);
    let cidx = (i * per_axis + j) * per_axis + k;
    let n = sub[cidx];
    if n == 1 {
        return sub_start[cidx];
    }
    let hs = h / n as f64;
    let fx = (((x[0] - lo[0] - i as f64 * h) / hs) as usize).min(n - 1);
    let fy = (((x[1] - lo[1] - j as f64 * h) / hs) as usize).min(n - 1);
    let fz = (((x[2] - lo[2] - k as f64 * h) / hs) as usize).min(n - 1);
    sub_start[cidx] + (fx * n + fy) * n + fz
}

/// Gas volume of every collision cell: its volume less the grains' volume in
/// it, estimated by binning points drawn uniformly in each grain (at least 64,
/// about 8 per finest collision cell the grain spans), never below 5 % of the
/// cell. The NTC rate and the density estimate of a cell cut by a grain use
/// it: the molecules only fill the gas.
fn gas_volumes(grid: &SphereGrid, lo: [f64; 3], h: f64, per_axis: usize, sub: &[usize], sub_start: &[usize], seed: u64) -> Vec<f64> {
    let cells = per_axis.pow(3);
    let n_cc = sub_start[cells];
    let mut volume: Vec<f64> = (0..cells).flat_map(|c| std::iter::repeat_n(h * h * h / sub[c].pow(3) as f64, sub[c].pow(3))).collect();
    let h_fine = h / sub.iter().cloned().max().unwrap_or(1) as f64;
    let solid: Vec<Vec<(usize, f64)>> = (0..grid.len() as u32)
        .into_par_iter()
        .map(|g| {
            let c = grid.centre(g);
            let r = grid.radius(g);
            let n = ((8.0 * (r / h_fine).powi(3)).ceil() as usize).clamp(64, 1 << 20);
            let dv = 4.0 / 3.0 * PI * r * r * r / n as f64;
            let mut rng = ChaCha8Rng::seed_from_u64(seed ^ 0x5011d);
            rng.set_stream(g as u64);
            let mut out: Vec<(usize, f64)> = Vec::new();
            let mut kept = 0;
            while kept < n {
                let p = [2.0 * rng.random::<f64>() - 1.0, 2.0 * rng.random::<f64>() - 1.0, 2.0 * rng.random::<f64>() - 1.0];
                if p[0] * p[0] + p[1] * p[1] + p[2] * p[2] > 1.0 {
                    continue;
                }
                kept += 1;
                let x = [c[0] + r * p[0], c[1] + r * p[1], c[2] + r * p[2]];
                let k = collision_cell(&x, lo, h, per_axis, sub, sub_start);
                match out.last_mut() {
                    Some((last, v)) if *last == k => *v += dv,
                    _ => out.push((k, dv)),
                }
            }
            out
        })
        .collect();
    let full = volume.clone();
    for list in &solid {
        for &(k, v) in list {
            volume[k] -= v;
        }
    }
    for k in 0..n_cc {
        volume[k] = volume[k].max(0.05 * full[k]);
    }
    volume
}
