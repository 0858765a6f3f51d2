//! Artifacts: round trip of every schema, provenance, atomic writes, bad inputs.

use dustball::aggregate::read_aggregate;
use dustball::io::schema::{DType, AGGREGATE, ALL};
use dustball::io::{read_table, write_table, ArtifactMeta, ColumnData};
use dustball::{Config, Error};
use std::path::PathBuf;

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("dustball-io-{}-{name}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn sample(dtype: DType, n: usize) -> ColumnData {
    match dtype {
        DType::U32 => ColumnData::U32((0..n as u32).map(|i| i * 3).collect()),
        DType::I64 => ColumnData::I64((0..n as i64).map(|i| -i).collect()),
        DType::F64 => ColumnData::F64((0..n).map(|i| 1e-7 * i as f64 - 0.5).collect()),
        DType::Bool => ColumnData::Bool((0..n).map(|i| i % 2 == 0).collect()),
    }
}

#[test]
fn every_schema_round_trips_with_metadata() {
    let dir = tmp("rt");
    let cfg = Config::default();
    for schema in ALL {
        let cols: Vec<ColumnData> = schema.columns.iter().map(|c| sample(c.dtype, 17)).collect();
        let mut meta = ArtifactMeta::new("test-stage", &cfg, &["material"], Some(42));
        meta.inputs.insert("x.parquet".into(), "abc".into());
        let path = dir.join(schema.file);
        write_table(&path, schema, cols.clone(), &meta).unwrap();
        let back = read_table(&path, schema).unwrap();
        assert_eq!(back.rows, 17);
        for (c, data) in schema.columns.iter().zip(&cols) {
            assert_eq!(&back.columns[c.name], data, "{}", c.name);
        }
        assert_eq!(back.meta().unwrap(), meta);
    }
    // no temporary file is left behind
    let names: Vec<String> = std::fs::read_dir(&dir).unwrap().map(|e| e.unwrap().file_name().into_string().unwrap()).collect();
    assert!(names.iter().all(|n| !n.contains(".tmp")), "{names:?}");
}

#[test]
fn non_finite_values_are_never_written() {
    let dir = tmp("nan");
    let mut cols: Vec<ColumnData> = AGGREGATE.columns.iter().map(|c| sample(c.dtype, 5)).collect();
    cols[4] = ColumnData::F64(vec![1.0, 2.0, f64::NAN, 4.0, 5.0]);
    let path = dir.join("aggregate.parquet");
    let err = write_table(&path, &AGGREGATE, cols, &ArtifactMeta::default()).unwrap_err();
    assert!(matches!(err, Error::Numerical(_)), "{err}");
    assert!(err.to_string().contains("radius_m row 2"), "{err}");
    assert!(!path.exists());
    assert_eq!(std::fs::read_dir(&dir).unwrap().count(), 0);
}

#[test]
fn missing_corrupt_and_incomplete_inputs_name_the_file() {
    let dir = tmp("bad");
    let missing = dir.join("nope.parquet");
    let e = read_aggregate(&missing).unwrap_err();
    assert_eq!(e.exit_code(), 2);
    assert!(e.to_string().contains("nope.parquet") && e.to_string().contains("cannot open"), "{e}");

    let corrupt = dir.join("corrupt.parquet");
    std::fs::write(&corrupt, b"PAR1 this is not parquet").unwrap();
    let e = read_aggregate(&corrupt).unwrap_err();
    assert_eq!(e.exit_code(), 2);
    assert!(e.to_string().contains("corrupt.parquet") && e.to_string().contains("Parquet"), "{e}");

    // a file with a column missing: write the schema minus `radius_m`
    use dustball::io::schema::{Column, TableSchema};
    let cols: Vec<Column> = AGGREGATE.columns.iter().filter(|c| c.name != "radius_m").cloned().collect();
    let leaked: &'static [Column] = Box::leak(cols.into_boxed_slice());
    let partial = TableSchema { file: "partial.parquet", frame: "", columns: leaked };
    let data: Vec<ColumnData> = partial.columns.iter().map(|c| sample(c.dtype, 3)).collect();
    let p = dir.join("partial.parquet");
    write_table(&p, &partial, data, &ArtifactMeta::default()).unwrap();
    let e = read_aggregate(&p).unwrap_err();
    assert!(e.to_string().contains("partial.parquet") && e.to_string().contains("`radius_m` is missing"), "{e}");
}

/// Columns written by name land in the schema's order whatever order they are
/// given in; a missing, unknown, repeated or mistyped column is refused.
#[test]
fn named_columns_cannot_be_swapped_silently() {
    use dustball::io::schema::AGGREGATE;
    use dustball::io::write_named;
    let dir = tmp("named");
    let meta = ArtifactMeta::new("test-stage", &Config::default(), &[], None);
    let f = |v: f64| ColumnData::F64(vec![v; 3]);
    let given = || {
        vec![
            ("z_m", f(3.0)),
            ("x_m", f(1.0)),
            ("y_m", f(2.0)),
            ("grain_id", ColumnData::U32(vec![0, 1, 2])),
            ("mass_kg", f(5.0)),
            ("radius_m", f(4.0)),
            ("bonds", ColumnData::U32(vec![0; 3])),
        ]
    };
    let path = dir.join("aggregate.parquet");
    write_named(&path, &AGGREGATE, given(), &meta).unwrap();
    let back = read_table(&path, &AGGREGATE).unwrap();
    for (name, v) in [("x_m", 1.0), ("y_m", 2.0), ("z_m", 3.0), ("radius_m", 4.0), ("mass_kg", 5.0)] {
        assert_eq!(back.f64(name), &[v; 3], "{name}");
    }
    let mut missing = given();
    missing.retain(|(n, _)| *n != "y_m");
    assert!(write_named(&dir.join("m.parquet"), &AGGREGATE, missing, &meta).is_err());
    let mut extra = given();
    extra.push(("w_m", f(0.0)));
    assert!(write_named(&dir.join("e.parquet"), &AGGREGATE, extra, &meta).is_err());
    let mut twice = given();
    twice.push(("x_m", f(0.0)));
    assert!(write_named(&dir.join("t.parquet"), &AGGREGATE, twice, &meta).is_err());
    let mut mistyped = given();
    mistyped[3] = ("grain_id", f(0.0));
    assert!(write_named(&dir.join("y.parquet"), &AGGREGATE, mistyped, &meta).is_err());
    for p in ["m", "e", "t", "y"] {
        assert!(!dir.join(format!("{p}.parquet")).exists());
    }
}
