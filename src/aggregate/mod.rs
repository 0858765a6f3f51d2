//! Stage 1's physics: the grain aggregate (Sects. 2.2–2.3). The stage itself
//! is `stage::aggregate`.

pub mod build;
pub mod mass;

pub use build::{build, build_once, Aggregate};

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
