//! Stage 3, `dustball-ablate`: reads `separated.parquet`, integrates every
//! grain (`tracks.parquet`), computes the products and draws them.

use crate::ablation::grain::GrainModel;
use crate::ablation::{simulate, write_tracks, EndReason, OUTPUTS, SECTIONS, STAGE};
use crate::atmosphere::AtmosphereTable;
use crate::config::Config;
use crate::error::{Error, Result};
use crate::io::records::read_separated;
use crate::io::schema::{SEPARATED, TRACKS};
use crate::io::{file_hash, ArtifactMeta};
use std::path::Path;

/// What the stage reports.
#[derive(Debug, Clone, serde::Serialize)]
pub struct Summary {
    pub grains: usize,
    pub track_rows: usize,
    pub steps: u64,
    pub rejected_steps: u64,
    pub ablated: usize,
    pub reached_min_height: usize,
    pub reached_max_time: usize,
    pub decelerated: usize,
    pub faded: usize,
    pub heat_of_ablation_J_kg: f64,
    pub luminous_efficiency: f64,
    pub peak_abs_mag: f64,
    pub peak_height_m: f64,
    pub integration_s: f64,
    pub write_tracks_s: f64,
    pub products_s: f64,
}

/// Reads `separated.parquet`, integrates, writes `tracks.parquet` and the products.
pub fn run(cfg: &Config, run_dir: &Path, progress: &(dyn Fn() + Sync), on_total: &dyn Fn(usize)) -> Result<Summary> {
    let lock = crate::io::RunDirLock::acquire(run_dir, STAGE)?;
    let input = run_dir.join(SEPARATED.file);
    let (sep, _) = read_separated(&input)?;
    if sep.is_empty() {
        return Err(Error::input(&input, "has no grains"));
    }
    on_total(sep.len());
    let air = AtmosphereTable::new(&cfg.atmosphere)?;
    // the inputs are good: the old outputs go now, so that a set is never a mix of two runs
    let set = lock.begin_outputs(STAGE, OUTPUTS)?;
    let t0 = std::time::Instant::now();
    let tracks = simulate(cfg, &sep, &air, progress)?;
    let integration_s = t0.elapsed().as_secs_f64();
    let mut meta = ArtifactMeta::new(STAGE, cfg, SECTIONS, None);
    meta.inputs.insert(SEPARATED.file.into(), file_hash(&input)?);
    let t1 = std::time::Instant::now();
    write_tracks(&run_dir.join(TRACKS.file), cfg, &tracks, &meta)?;
    let write_tracks_s = t1.elapsed().as_secs_f64();
    let t2 = std::time::Instant::now();
    let products = crate::products::compute(cfg, &tracks);
    crate::products::write(run_dir, &products, &meta)?;
    crate::plot::charts::products(run_dir, cfg, &products)?;
    set.complete()?;
    let products_s = t2.elapsed().as_secs_f64();
    let peak = products.lightcurve.peak();
    Ok(Summary {
        grains: tracks.len(),
        track_rows: tracks.iter().map(|t| t.len()).sum(),
        steps: tracks.iter().map(|t| t.steps as u64).sum(),
        rejected_steps: tracks.iter().map(|t| t.rejected as u64).sum(),
        ablated: tracks.iter().filter(|t| t.end == Some(EndReason::Ablated)).count(),
        reached_min_height: tracks.iter().filter(|t| t.end == Some(EndReason::MinHeight)).count(),
        reached_max_time: tracks.iter().filter(|t| t.end == Some(EndReason::MaxTime)).count(),
        decelerated: tracks.iter().filter(|t| t.end == Some(EndReason::Decelerated)).count(),
        faded: tracks.iter().filter(|t| t.end == Some(EndReason::Faded)).count(),
        heat_of_ablation_J_kg: GrainModel::new(cfg).heat_of_ablation,
        luminous_efficiency: cfg.ablation.luminous_efficiency,
        peak_abs_mag: peak.map(|p| p.1).unwrap_or(f64::NAN).min(99.0),
        peak_height_m: peak.map(|p| p.0).unwrap_or(0.0),
        integration_s,
        write_tracks_s,
        products_s,
    })
}
