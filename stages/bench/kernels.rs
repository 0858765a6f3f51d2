//! `dustball-bench kernels`: micro-benchmarks of the hot kernels (the
//! contact kernel of Eqs. 24–29, the DEM's pair loop, the sphere grid's
//! first-hit ray query, the DSMC's NTC collisions in a cell). Each is timed in
//! `--samples` batches after a warm-up batch; the median time per call and the
//! interquartile range are reported, as criterion does, without its build
//! cost. Last line: JSON.

use dustball::dem::contact::equilibrium_overlap;
use dustball::dem::contact::ringl_urbassek::{contact_with, ContactLaw, PairConstants};
use dustball::dem::system::{Dem, Grains};
use dustball::flow::dsmc::collision::{ntc_cell, sigma_g_max_guess, Molecule, Vhs};
use dustball::geometry::grid::{SphereGrid, NO_SPHERE};
use rand::{RngExt, SeedableRng};
use std::hint::black_box;
use std::time::Instant;

/// Median and interquartile range of the time per call (ns) over `samples`
/// batches of `calls` calls, after one batch of warm-up.
fn time_per_call(calls: u64, samples: usize, mut batch: impl FnMut(u64)) -> (f64, f64) {
    batch(calls);
    let mut t: Vec<f64> = (0..samples.max(3))
        .map(|_| {
            let t0 = Instant::now();
            batch(calls);
            t0.elapsed().as_secs_f64() * 1e9 / calls as f64
        })
        .collect();
    t.sort_by(f64::total_cmp);
    let q = |f: f64| t[((t.len() - 1) as f64 * f).round() as usize];
    (q(0.5), q(0.75) - q(0.25))
}

pub fn kernels(cfg: &dustball::Config, samples: usize) {
    let mut rows = vec![];
    let mut row = |name: &str, per: &str, (median, iqr): (f64, f64), note: String| {
        println!("| {name} | {median:.2} | {iqr:.2} | {per} | {note} |");
        rows.push(serde_json::json!({"kernel": name, "ns_per_call": median, "iqr_ns": iqr, "call": per, "note": note}));
    };
    println!("| kernel | median (ns per call) | interquartile range (ns) | call | setting |");
    println!("|---|---|---|---|---|");

    // the contact kernel: one bonded pair of 30 µm grains at δ_eq, sliding, rolling and twisting
    let law = ContactLaw::new(cfg);
    let r = 30e-6;
    let k = PairConstants::new(r, r);
    let overlap = equilibrium_overlap(law.surface_energy, law.effective_modulus, k.r_red);
    let d = 2.0 * r - overlap;
    let inputs: Vec<([f64; 3], [f64; 3], [f64; 3])> = (0..64)
        .map(|i| {
            let s = 1e-3 * (i as f64 - 32.0);
            ([s, 0.02 * s, 1e-3], [0.0, 10.0 * s, 3.0], [1.0, -5.0 * s, 0.0])
        })
        .collect();
    let contact = time_per_call(1 << 20, samples, |n| {
        for c in 0..n {
            let (v, wi, wj) = inputs[(c & 63) as usize];
            black_box(contact_with(&law, &k, black_box([d, 0.0, 0.0]), d, overlap, v, wi, wj));
        }
    });
    row("contact kernel (Eqs. 24–29)", "one pair", contact, "30 µm pair at δ_eq, sliding, rolling, twisting".into());

    // the DEM's pair loop: one step of the small scene's aggregate, at the default step
    let mut c = cfg.clone();
    c.aggregate.mass_kg = 1.5e-7;
    c.aggregate.porosity_tolerance = 0.01;
    let agg = dustball::cli::exit_on_error(dustball::aggregate::build(&c, &|_, _| {}));
    let grains = Grains::new(agg.position.clone(), agg.radius.clone(), cfg.material.grain_density_kg_m3);
    let mut dem = Dem::new(law, grains, cfg.dem.time_step_s, 0.17);
    let (n_grains, pairs) = (dem.grains.len(), dem.pair_count());
    let step = time_per_call(200, samples, |n| dustball::cli::exit_on_error(dem.run(n)));
    row(
        "DEM step (pair loop, friction sweep, kicks, drift)",
        "one step",
        step,
        format!(
            "{n_grains} grains, {pairs} pairs, dt = {:e} s, {} threads: {:.1} ns per pair, {:.3e} grain-steps/s",
            cfg.dem.time_step_s,
            rayon::current_num_threads(),
            step.0 / pairs as f64,
            n_grains as f64 / (step.0 * 1e-9)
        ),
    );

    // the first-hit ray query through the same aggregate, from random points around it, inwards
    let grid = SphereGrid::new(&agg.position, &agg.radius);
    let extent = agg.position.iter().map(|p| (p[0] * p[0] + p[1] * p[1] + p[2] * p[2]).sqrt()).fold(0.0, f64::max) * 1.5;
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(7);
    let rays: Vec<([f64; 3], [f64; 3])> = (0..4096)
        .map(|_| {
            let u = dustball::flow::maxwell::uniform_direction(&mut rng);
            let aim = [0.3 * extent * (rng.random::<f64>() - 0.5), 0.3 * extent * (rng.random::<f64>() - 0.5), 0.0];
            let o = [extent * u[0], extent * u[1], extent * u[2]];
            let dvec = [aim[0] - o[0], aim[1] - o[1], aim[2] - o[2]];
            let l = (dvec[0] * dvec[0] + dvec[1] * dvec[1] + dvec[2] * dvec[2]).sqrt();
            (o, [dvec[0] / l, dvec[1] / l, dvec[2] / l])
        })
        .collect();
    let hits = rays.iter().filter(|(o, d)| grid.first_hit(*o, *d, NO_SPHERE).is_some()).count();
    let ray = time_per_call(1 << 16, samples, |n| {
        for c in 0..n {
            let (o, d) = rays[(c & 4095) as usize];
            black_box(grid.first_hit(black_box(o), d, NO_SPHERE));
        }
    });
    row(
        "first-hit ray query (sphere grid)",
        "one ray",
        ray,
        format!("{n_grains} grains, {:.0} % of the rays hit", 100.0 * hits as f64 / 4096.0),
    );

    // NTC collisions in one cell of N2 at 300 K: 40 molecules, ~10 candidate pairs per call
    let sp = Vhs::n2();
    let t_gas = 300.0;
    let c_mp = (2.0 * dustball::constants::BOLTZMANN * t_gas / sp.mass_kg).sqrt();
    let mut cell: Vec<Molecule> = (0..40)
        .map(|_| {
            let (a, b) = dustball::flow::maxwell::normal_pair(&mut rng);
            let (e, _) = dustball::flow::maxwell::normal_pair(&mut rng);
            let s = c_mp / std::f64::consts::SQRT_2;
            Molecule { velocity: [s * a, s * b, s * e], rotational_energy_J: dustball::constants::BOLTZMANN * t_gas }
        })
        .collect();
    let mut sg_max = sigma_g_max_guess(&sp, t_gas);
    let (volume, weight) = (1e-9, 1e12);
    let dt = 10.0 / (0.5 * 40.0 * 39.0 * weight * sg_max / volume);
    let mut remainder = 0.0;
    let mut counts = (0u64, 0u64, 0u64);
    let ntc = time_per_call(1 << 14, samples, |n| {
        for _ in 0..n {
            let r = ntc_cell(&sp, &mut cell, volume, weight, dt, &mut sg_max, &mut remainder, &mut rng);
            counts.0 += r.candidates;
            counts.1 += r.collisions;
            counts.2 += 1;
        }
    });
    row(
        "NTC collisions in a cell",
        "one cell",
        ntc,
        format!(
            "40 N2 molecules at 300 K: {:.1} candidate pairs and {:.2} collisions per call",
            counts.0 as f64 / counts.2 as f64,
            counts.1 as f64 / counts.2 as f64
        ),
    );
    println!("{}", serde_json::json!({"samples": samples, "threads": rayon::current_num_threads(), "kernels": rows}));
}
