//! `dustball-bench`: fit.
#![allow(clippy::too_many_arguments)]

use dustball::cli::exit_on_error;
#[allow(unused_imports)]
use std::time::Instant;

/// Times a fit of L on the separated.parquet in --run-dir against --observed.
pub fn fit(cfg: &dustball::Config, run_dir: &std::path::Path, observed: std::path::PathBuf) {
    let t0 = Instant::now();
    let s = exit_on_error(dustball::stage::fit::run(cfg, run_dir, &observed, &|_| {}));
    println!(
        "{} evaluations in {:.2} s ({:.2} s each): L = {:.4e} J/kg, tau = {:.5}, RMS {:.4} mag",
        s.evaluations,
        t0.elapsed().as_secs_f64(),
        t0.elapsed().as_secs_f64() / s.evaluations as f64,
        s.heat_of_ablation_J_kg,
        s.luminous_efficiency,
        s.rms_mag
    );
}
