//! Stage 1, `dustball-aggregate`: builds the aggregate and writes
//! `aggregate.parquet` and its picture `aggregate.png`.

use crate::aggregate::{build, write_aggregate, OUTPUTS, SECTIONS, STAGE};
use crate::config::Config;
use crate::error::Result;
use crate::io::schema::AGGREGATE;
use crate::io::ArtifactMeta;
use std::path::Path;

/// What the stage reports (printed as JSON).
#[derive(Debug, Clone, serde::Serialize)]
pub struct Summary {
    pub grains: usize,
    pub mass_kg: f64,
    pub porosity: f64,
    pub hull_volume_m3: f64,
    pub bonds: usize,
    pub builds: u32,
    pub removed_grains: u32,
    pub sampling_radius_m: f64,
    pub file: String,
}

/// Builds the aggregate and writes `aggregate.parquet` and `aggregate.png` into `run_dir`.
pub fn run(cfg: &Config, run_dir: &Path, progress: crate::aggregate::build::Progress) -> Result<Summary> {
    let lock = crate::io::RunDirLock::acquire(run_dir, STAGE)?;
    let agg = build(cfg, progress)?;
    let set = lock.begin_outputs(STAGE, OUTPUTS)?;
    let path = run_dir.join(AGGREGATE.file);
    let mut meta = ArtifactMeta::new(STAGE, cfg, SECTIONS, Some(cfg.aggregate.seed));
    meta.extra.insert("porosity".into(), format!("{:.6}", agg.porosity));
    meta.extra.insert("hull_volume_m3".into(), format!("{:e}", agg.hull_volume_m3));
    meta.extra.insert("builds".into(), agg.builds.to_string());
    write_aggregate(&path, &agg, &meta)?;
    crate::plot::aggregate::write_png(&run_dir.join("aggregate.png"), &agg, cfg.aggregate.picture_size_px)?;
    set.complete()?;
    Ok(Summary {
        grains: agg.len(),
        mass_kg: agg.total_mass(),
        porosity: agg.porosity,
        hull_volume_m3: agg.hull_volume_m3,
        bonds: agg.bonds.iter().map(|b| b.len()).sum::<usize>() / 2,
        builds: agg.builds,
        removed_grains: agg.removed,
        sampling_radius_m: agg.sampling_radius_m,
        file: path.display().to_string(),
    })
}
