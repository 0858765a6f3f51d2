//! Stage 1: the grain aggregate (Sects. 2.2–2.3).

pub mod build;
pub mod mass;

pub use build::{build, build_once, Aggregate};

use crate::config::Config;
use crate::error::Result;
use crate::io::schema::AGGREGATE;
use crate::io::{write_named, ArtifactMeta, ColumnData, TableData};
use std::path::Path;

/// Config sections stage 1 reads.
pub const SECTIONS: &[&str] = &["material", "aggregate"];
/// Stage name in the provenance.
pub const STAGE: &str = "dustball-aggregate";
/// The files stage 1 owns in a run directory (replaced as one set).
pub const OUTPUTS: &[&str] = &["aggregate.parquet", "aggregate.png"];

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

/// Writes an aggregate in the `aggregate.parquet` schema.
pub fn write_aggregate(path: &Path, agg: &Aggregate, meta: &ArtifactMeta) -> Result<()> {
    let n = agg.len();
    let cols = vec![
        ("grain_id", ColumnData::U32((0..n as u32).collect())),
        ("x_m", ColumnData::F64(agg.position.iter().map(|p| p[0]).collect())),
        ("y_m", ColumnData::F64(agg.position.iter().map(|p| p[1]).collect())),
        ("z_m", ColumnData::F64(agg.position.iter().map(|p| p[2]).collect())),
        ("radius_m", ColumnData::F64(agg.radius.clone())),
        ("mass_kg", ColumnData::F64(agg.mass.clone())),
        ("bonds", ColumnData::U32(agg.bonds.iter().map(|b| b.len() as u32).collect())),
    ];
    write_named(path, &AGGREGATE, cols, meta)
}

/// Grains read back from `aggregate.parquet`.
#[derive(Debug, Clone)]
pub struct Grains {
    pub id: Vec<u32>,
    pub position: Vec<[f64; 3]>,
    pub radius: Vec<f64>,
    pub mass: Vec<f64>,
    /// Contacts per grain: the file's `bonds` column, or, for a file without
    /// it (another generator's), the overlapping pairs of the geometry.
    pub bonds: Vec<u32>,
    /// Whether `bonds` was computed from the geometry.
    pub bonds_from_geometry: bool,
    pub table: TableData,
}

/// Reads `aggregate.parquet` (ours or a user's with the same columns; the
/// derived `bonds` column may be missing). Refuses an empty table, ids that
/// are not 0..N−1 in order, and non-finite positions or non-positive radii
/// and masses, naming the file, the row and the column.
pub fn read_aggregate(path: &Path) -> Result<Grains> {
    use crate::error::Error;
    let t = crate::io::read_table(path, &AGGREGATE)?;
    if t.rows == 0 {
        return Err(Error::input(path, "has no rows: an aggregate needs at least one grain".to_string()));
    }
    let (x, y, z) = (t.f64("x_m"), t.f64("y_m"), t.f64("z_m"));
    let (id, radius, mass) = (t.u32("grain_id"), t.f64("radius_m"), t.f64("mass_kg"));
    for i in 0..t.rows {
        let bad = |col: &str, v: f64, allowed: &str| Error::input(path, format!("row {i}: column `{col}` is {v}; allowed: {allowed}"));
        if id[i] as usize != i {
            return Err(Error::input(
                path,
                format!("row {i}: column `grain_id` is {}; allowed: the row index (ids 0..N−1 in order)", id[i]),
            ));
        }
        for (col, v) in [("x_m", x[i]), ("y_m", y[i]), ("z_m", z[i])] {
            if !v.is_finite() {
                return Err(bad(col, v, "a finite number"));
            }
        }
        if !(radius[i].is_finite() && radius[i] > 0.0) {
            return Err(bad("radius_m", radius[i], "finite and > 0"));
        }
        if !(mass[i].is_finite() && mass[i] > 0.0) {
            return Err(bad("mass_kg", mass[i], "finite and > 0"));
        }
    }
    let position: Vec<[f64; 3]> = (0..t.rows).map(|i| [x[i], y[i], z[i]]).collect();
    let (bonds, bonds_from_geometry) = if t.has("bonds") {
        (t.u32("bonds").to_vec(), false)
    } else {
        let mut count = vec![0u32; t.rows];
        for (i, j, _) in crate::geometry::spheres::contacts(&position, radius) {
            count[i as usize] += 1;
            count[j as usize] += 1;
        }
        (count, true)
    };
    Ok(Grains { id: id.to_vec(), position, radius: radius.to_vec(), mass: mass.to_vec(), bonds, bonds_from_geometry, table: t })
}
