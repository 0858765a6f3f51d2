//! `dustball-tools`: synthetic-observation.
#![allow(clippy::too_many_arguments)]

use dustball::cli::exit_on_error;
#[allow(unused_imports)]
use std::time::Instant;

/// Writes a synthetic observed light curve (height_km,abs_mag) from the
/// separated.parquet in --run-dir, for a known L, with Gaussian noise.
pub fn synthetic_observation(
    cfg: &dustball::Config,
    run_dir: &std::path::Path,
    heat_of_ablation_j_kg: f64,
    noise_mag: f64,
    limit_mag: f64,
    every: usize,
    seed: u64,
    out: std::path::PathBuf,
) {
    let (sep, _) = exit_on_error(dustball::io::records::read_separated(&run_dir.join("separated.parquet")));
    let obs = exit_on_error(dustball::fit::synthetic_observation(cfg, &sep, heat_of_ablation_j_kg, noise_mag, limit_mag, every, seed));
    let note = format!(
        "SYNTHETIC light curve made by dustball-tools synthetic-observation: L = {heat_of_ablation_j_kg:e} J/kg,\n\
         tau = {}, Gaussian noise {noise_mag} mag (seed {seed}), points brighter than {limit_mag} mag.\n\
         Not an observation of a real meteor.",
        cfg.ablation.luminous_efficiency
    );
    exit_on_error(dustball::fit::write_observation(&out, &obs, &note));
    println!("{} points written to {}", obs.height_m.len(), out.display());
}
