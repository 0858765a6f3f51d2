//! Helpers shared by the integration tests.
#![allow(dead_code)]

use std::path::Path;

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
