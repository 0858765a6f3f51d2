//! Helpers shared by the integration tests.
#![allow(dead_code)]

use std::path::Path;

/// A small, fast coupled run for the CLI tests: ~130 grains from 130 km, in
/// the DEM from the first step, 0.3 ms of DEM (tests/entry_coupled.rs,
/// tests/robustness.rs).
pub const SMALL_DEM_RUN: &[&str] = &[
    "aggregate.mass_kg=5e-8",
    "aggregate.porosity_tolerance=0.05",
    "trajectory.initial_height_m=130e3",
    "flow.molecules=20000",
    "flow.batches=8",
    "radiation.rays_per_grain=400",
    "entry.min_height_m=120e3",
    "entry.snapshot_interval_s=2e-5",
    "entry.checkpoint_interval_s=0",
    "entry.max_dem_time_s=3e-4",
    "coupling.mechanics=\"dem\"",
];

/// Every column of a Parquet file but the wall times (`wall_*`), as f64
/// (integers and booleans converted), in file order.
pub fn table(path: &Path) -> Vec<(String, Vec<f64>)> {
    // compare every column but the wall times
    let file = std::fs::File::open(path).unwrap();
    let reader = parquet::file::reader::SerializedFileReader::new(file).unwrap();
    use parquet::file::reader::FileReader;
    let schema = reader.metadata().file_metadata().schema_descr_ptr();
    let mut out = vec![];
    for (k, col) in schema.columns().iter().enumerate() {
        let name = col.name().to_string();
        if name.starts_with("wall_") {
            continue;
        }
        let mut vals = vec![];
        for row in reader.get_row_iter(None).unwrap() {
            let row = row.unwrap();
            let v = match row.get_column_iter().nth(k).unwrap().1 {
                parquet::record::Field::Double(x) => *x,
                parquet::record::Field::UInt(x) => *x as f64,
                parquet::record::Field::Int(x) => *x as f64,
                parquet::record::Field::Long(x) => *x as f64,
                parquet::record::Field::Bool(b) => *b as u8 as f64,
                f => panic!("unexpected {f:?}"),
            };
            vals.push(v);
        }
        out.push((name, vals));
    }
    out
}

/// The key-value metadata of a Parquet file.
pub fn metadata(path: &Path) -> std::collections::HashMap<String, String> {
    use parquet::file::reader::FileReader;
    let file = std::fs::File::open(path).unwrap();
    let reader = parquet::file::reader::SerializedFileReader::new(file).unwrap();
    reader
        .metadata()
        .file_metadata()
        .key_value_metadata()
        .map(|kv| kv.iter().map(|p| (p.key.clone(), p.value.clone().unwrap_or_default())).collect())
        .unwrap_or_default()
}

/// An aggregate of the default material of `mass` (kg) built with `seed`
/// (porosity within 0.02 of the default), as DEM grains of 3000 kg/m³
/// (tests/dem_system.rs, tests/dem_local.rs).
pub fn small_aggregate(mass: f64, seed: u64) -> dustball::dem::system::Grains {
    let mut c = dustball::config::Config::default();
    c.aggregate.mass_kg = mass;
    c.aggregate.seed = seed;
    c.aggregate.porosity_tolerance = 0.02;
    let a = dustball::aggregate::build(&c, &|_, _| {}).unwrap();
    dustball::dem::system::Grains::new(a.position, a.radius, 3000.0)
}
