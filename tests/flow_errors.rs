//! Are the statistical errors that the flow solvers report honest? Many
//! independent runs (seeds) of one case: the scatter of the results between
//! seeds over the reported 1σ must be 1 within 0.15, and the mean over the
//! seeds must agree with the closed form within its own error (no bias that
//! the batch-means error cannot see).
//!
//! With S seeds the sample standard deviation has a relative error of about
//! 1/√(2(S−1)); the seed counts below keep that at or under 5 %, a third of
//! the tolerance.

use dustball::flow::analytic::sphere_loads;
use dustball::flow::free_molecular::FreeMolecular;
use dustball::flow::FreeStream;
use dustball::geometry::grid::SphereGrid;

struct Calibration {
    /// scatter between seeds over the rms reported 1σ
    ratio: f64,
    /// (mean over seeds − exact) over the standard error of that mean
    bias_sigmas: f64,
}

fn calibrate(values: &[f64], reported_sigma: &[f64], exact: f64) -> Calibration {
    let s = values.len() as f64;
    let mean = values.iter().sum::<f64>() / s;
    let scatter = (values.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / (s - 1.0)).sqrt();
    let reported = (reported_sigma.iter().map(|e| e * e).sum::<f64>() / s).sqrt();
    Calibration { ratio: scatter / reported, bias_sigmas: (mean - exact) / (scatter / s.sqrt()) }
}

/// One sphere at s = 34.4 (the case of the issue that found the optimism):
/// drag and net heat over `seeds` runs of `molecules` molecules.
fn free_molecular_calibration(molecules: u64, seeds: u64) -> (Calibration, Calibration) {
    let r = 25e-6;
    let grid = SphereGrid::new(&[[0.0; 3]], &[r]);
    let fs = FreeStream::with_speed_ratio(34.4, 1e19, 200.0);
    let tw = 300.0;
    let (d_exact, q_exact) = sphere_loads(&fs, r, tw);
    let (mut d, mut de, mut q, mut qe) = (vec![], vec![], vec![], vec![]);
    for seed in 0..seeds {
        let sol = FreeMolecular { molecules, batches: 32, seed: 1000 + seed, max_reflections: 10_000 }.solve(&grid, &[tw], &fs).unwrap();
        d.push(sol.total_force_N[0]);
        de.push(sol.total_force_err_N[0]);
        q.push(sol.total_heat_W);
        qe.push(sol.total_heat_err_W);
    }
    (calibrate(&d, &de, d_exact), calibrate(&q, &qe, q_exact))
}

fn check(label: &str, c: &Calibration) {
    eprintln!("{label}: scatter / reported σ = {:.3}, bias = {:+.2} σ of the mean", c.ratio, c.bias_sigmas);
    assert!((c.ratio - 1.0).abs() < 0.15, "{label}: scatter over reported σ {:.3}", c.ratio);
    assert!(c.bias_sigmas.abs() < 3.5, "{label}: mean off the closed form by {:.2} σ", c.bias_sigmas);
}

#[test]
fn free_molecular_errors_match_the_scatter_between_seeds() {
    for (molecules, seeds) in [(100_000, 200), (400_000, 200)] {
        let (drag, heat) = free_molecular_calibration(molecules, seeds);
        check(&format!("{molecules} molecules, {seeds} seeds, drag"), &drag);
        check(&format!("{molecules} molecules, {seeds} seeds, heat"), &heat);
    }
}

/// The molecule counts where the scatter was first found optimistic (1.12 at
/// 1e6 over 60 seeds, 1.6 at 4e6 over 9 seeds): 3.5 minutes on 2 cores.
#[test]
#[ignore = "slow: 1e9 molecules; run by make test (--include-ignored)"]
fn free_molecular_errors_match_the_scatter_between_seeds_at_1e6_and_4e6_molecules() {
    for (molecules, seeds) in [(1_000_000, 200), (4_000_000, 200)] {
        let (drag, heat) = free_molecular_calibration(molecules, seeds);
        check(&format!("{molecules} molecules, {seeds} seeds, drag"), &drag);
        check(&format!("{molecules} molecules, {seeds} seeds, heat"), &heat);
    }
}

/// DSMC's batch-window errors: a sphere at Kn = 1 (M ≈ 20, collisions
/// matter), `seeds` runs. There is no closed form here, so only the scatter
/// is checked against the reported error (the bias is `tests/dsmc.rs`'s and
/// docs/validation.md's business).
fn dsmc_calibration(molecules_in_domain: u64, sample_flow_times: f64, batches: u32, seeds: u64) -> (Calibration, Calibration, f64) {
    use dustball::flow::dsmc::collision::Vhs;
    use dustball::flow::dsmc::Dsmc;
    let r = 1e-3;
    let grid = SphereGrid::new(&[[0.0; 3]], &[r]);
    let sp = Vhs::n2();
    let t_inf = 300.0;
    let n_inf = sp.mean_free_path(1.0, t_inf) / (1.0 * 2.0 * r);
    let fs = FreeStream::n2(8000.0, n_inf, t_inf);
    let mut cfg = dustball::config::Config::default().flow;
    cfg.domain_size_m = 8e-3;
    cfg.front_distance_m = 2e-3;
    cfg.dsmc.molecules_in_domain = molecules_in_domain;
    cfg.dsmc.sample_flow_times = sample_flow_times;
    cfg.batches = batches;
    let (mut d, mut de, mut q, mut qe) = (vec![], vec![], vec![], vec![]);
    let t0 = std::time::Instant::now();
    for seed in 0..seeds {
        cfg.seed = 500 + seed;
        let (sol, _) = Dsmc::from_config(&cfg).solve(&grid, &[500.0], &fs).unwrap();
        d.push(sol.total_force_N[0]);
        de.push(sol.total_force_err_N[0]);
        q.push(sol.total_heat_W);
        qe.push(sol.total_heat_err_W);
    }
    let per_run = t0.elapsed().as_secs_f64() / seeds as f64;
    let mean = |v: &[f64]| v.iter().sum::<f64>() / v.len() as f64;
    (calibrate(&d, &de, mean(&d)), calibrate(&q, &qe, mean(&q)), per_run)
}

/// 200 seeds of a small DSMC case (5,000 molecules, 10 flow times, 16
/// windows): 7 minutes on 2 cores. Measured 2026-12-17: drag 1.060, heat
/// 1.080 (and 1.048, 1.061 with 32 windows: no sign of correlated windows).
#[test]
#[ignore = "slow: DSMC over 200 seeds; run by make test (--include-ignored)"]
fn dsmc_batch_window_errors_match_the_scatter_between_seeds() {
    let (drag, heat, per_run) = dsmc_calibration(5_000, 10.0, 16, 200);
    eprintln!("DSMC, 5000 molecules, 10 flow times, 16 windows, 200 seeds: {per_run:.2} s per run");
    for (label, c) in [("drag", &drag), ("heat", &heat)] {
        eprintln!("  {label}: scatter / reported σ = {:.3}", c.ratio);
        assert!((c.ratio - 1.0).abs() < 0.15, "DSMC {label}: scatter over reported σ {:.3}", c.ratio);
    }
}
