//! Stage 1: the grain aggregate (Sects. 2.2–2.3).

pub mod build;
pub mod mass;

pub use build::{build, build_once, Aggregate};

use crate::config::Config;
use crate::error::Result;
use crate::io::schema::AGGREGATE;
use crate::io::{write_table, ArtifactMeta, ColumnData, TableData};
use std::path::Path;

/// Config sections stage 1 reads.
pub const SECTIONS: &[&str] = &["material", "aggregate"];
/// Stage name in the provenance.
pub const STAGE: &str = "dustball-aggregate";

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
pub fn run(cfg: &Config, run_dir: &Path, progress: build::Progress) -> Result<Summary> {
    let agg = build(cfg, progress)?;
    let path = run_dir.join(AGGREGATE.file);
    let mut meta = ArtifactMeta::new(STAGE, cfg, SECTIONS, Some(cfg.aggregate.seed));
    meta.extra.insert("porosity".into(), format!("{:.6}", agg.porosity));
    meta.extra.insert("hull_volume_m3".into(), format!("{:e}", agg.hull_volume_m3));
    meta.extra.insert("builds".into(), agg.builds.to_string());
    write_aggregate(&path, &agg, &meta)?;
    crate::plot::aggregate::write_png(&run_dir.join("aggregate.png"), &agg, cfg.aggregate.picture_size_px)?;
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

/// Writes an aggregate in the `aggregate.parquet` schema.
pub fn write_aggregate(path: &Path, agg: &Aggregate, meta: &ArtifactMeta) -> Result<()> {
    let n = agg.len();
    let cols = vec![
        ColumnData::U32((0..n as u32).collect()),
        ColumnData::F64(agg.position.iter().map(|p| p[0]).collect()),
        ColumnData::F64(agg.position.iter().map(|p| p[1]).collect()),
        ColumnData::F64(agg.position.iter().map(|p| p[2]).collect()),
        ColumnData::F64(agg.radius.clone()),
        ColumnData::F64(agg.mass.clone()),
        ColumnData::U32(agg.bonds.iter().map(|b| b.len() as u32).collect()),
    ];
    write_table(path, &AGGREGATE, cols, meta)
}

/// Grains read back from `aggregate.parquet`.
#[derive(Debug, Clone)]
pub struct Grains {
    pub id: Vec<u32>,
    pub position: Vec<[f64; 3]>,
    pub radius: Vec<f64>,
    pub mass: Vec<f64>,
    pub table: TableData,
}

/// Reads `aggregate.parquet` (ours or a user's with the same columns).
pub fn read_aggregate(path: &Path) -> Result<Grains> {
    let t = crate::io::read_table(path, &AGGREGATE)?;
    let (x, y, z) = (t.f64("x_m"), t.f64("y_m"), t.f64("z_m"));
    let position = (0..t.rows).map(|i| [x[i], y[i], z[i]]).collect();
    Ok(Grains { id: t.u32("grain_id").to_vec(), position, radius: t.f64("radius_m").to_vec(), mass: t.f64("mass_kg").to_vec(), table: t })
}
