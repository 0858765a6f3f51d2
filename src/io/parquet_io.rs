//! The one Parquet writer and reader of the pipeline (arrow-rs).

use super::meta::ArtifactMeta;
use super::schema::{Column, DType, TableSchema};
use crate::error::{Error, Result};
use arrow_array::{Array, ArrayRef, BooleanArray, Float64Array, Int64Array, RecordBatch, UInt32Array};
use arrow_schema::{DataType, Field, Schema};
use parquet::arrow::arrow_reader::ParquetRecordBatchReaderBuilder;
use parquet::arrow::ArrowWriter;
use parquet::basic::{Compression, ZstdLevel};
use parquet::file::metadata::KeyValue;
use parquet::file::properties::WriterProperties;
use std::collections::{BTreeMap, HashMap};
use std::path::Path;
use std::sync::Arc;

/// One column's values.
#[derive(Debug, Clone, PartialEq)]
pub enum ColumnData {
    U32(Vec<u32>),
    I64(Vec<i64>),
    F64(Vec<f64>),
    Bool(Vec<bool>),
}

impl ColumnData {
    pub fn len(&self) -> usize {
        match self {
            ColumnData::U32(v) => v.len(),
            ColumnData::I64(v) => v.len(),
            ColumnData::F64(v) => v.len(),
            ColumnData::Bool(v) => v.len(),
        }
    }
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
    fn dtype(&self) -> DType {
        match self {
            ColumnData::U32(_) => DType::U32,
            ColumnData::I64(_) => DType::I64,
            ColumnData::F64(_) => DType::F64,
            ColumnData::Bool(_) => DType::Bool,
        }
    }
    fn into_arrow(self) -> ArrayRef {
        match self {
            ColumnData::U32(v) => Arc::new(UInt32Array::from(v)),
            ColumnData::I64(v) => Arc::new(Int64Array::from(v)),
            ColumnData::F64(v) => Arc::new(Float64Array::from(v)),
            ColumnData::Bool(v) => Arc::new(BooleanArray::from(v)),
        }
    }
}

fn arrow_type(d: DType) -> DataType {
    match d {
        DType::U32 => DataType::UInt32,
        DType::I64 => DataType::Int64,
        DType::F64 => DataType::Float64,
        DType::Bool => DataType::Boolean,
    }
}

/// A table read back: columns by name plus the provenance, if present.
#[derive(Debug, Clone, Default)]
pub struct TableData {
    pub columns: BTreeMap<String, ColumnData>,
    pub metadata: BTreeMap<String, String>,
    pub rows: usize,
}

impl TableData {
    /// Whether the file had this column (an optional column may be absent).
    pub fn has(&self, name: &str) -> bool {
        self.columns.contains_key(name)
    }

    pub fn meta(&self) -> Option<ArtifactMeta> {
        ArtifactMeta::from_pairs(&self.metadata)
    }
    pub fn f64(&self, name: &str) -> &[f64] {
        match self.columns.get(name) {
            Some(ColumnData::F64(v)) => v,
            _ => panic!("column {name} was checked to be f64"),
        }
    }
    pub fn u32(&self, name: &str) -> &[u32] {
        match self.columns.get(name) {
            Some(ColumnData::U32(v)) => v,
            _ => panic!("column {name} was checked to be u32"),
        }
    }
}

/// Key-value metadata holding the SHA-256 of the table's decoded values, and
/// the columns it covers (comma-separated, in order). The Parquet writer of the
/// `parquet` crate writes no page CRCs, so the reader checks this digest: a
/// flipped byte that still decodes changes a value, and the digest with it.
pub const VALUES_DIGEST_KEY: &str = "dustball.values_sha256";
pub const VALUES_COLUMNS_KEY: &str = "dustball.values_columns";

/// SHA-256 over the named columns' values (little-endian, logical types).
fn values_digest<'a>(cols: impl Iterator<Item = (&'a str, &'a ColumnData)>) -> String {
    use sha2::{Digest, Sha256};
    let mut h = Sha256::new();
    for (name, c) in cols {
        h.update(name.as_bytes());
        h.update([0u8]);
        match c {
            ColumnData::U32(v) => v.iter().for_each(|x| h.update(x.to_le_bytes())),
            ColumnData::I64(v) => v.iter().for_each(|x| h.update(x.to_le_bytes())),
            ColumnData::F64(v) => v.iter().for_each(|x| h.update(x.to_bits().to_le_bytes())),
            ColumnData::Bool(v) => v.iter().for_each(|&x| h.update([x as u8])),
        }
    }
    h.finalize().iter().map(|b| format!("{b:02x}")).collect()
}

/// Writes a table atomically from columns named as in `schema`, in any order:
/// every schema column exactly once, with its type, and no other. Two columns
/// of the same type cannot be swapped silently, as they could by position.
pub fn write_named(path: &Path, schema: &TableSchema, mut columns: Vec<(&str, ColumnData)>, meta: &ArtifactMeta) -> Result<()> {
    let mut ordered = Vec::with_capacity(schema.columns.len());
    for c in schema.columns {
        let k = columns
            .iter()
            .position(|(name, _)| *name == c.name)
            .ok_or_else(|| Error::Internal(format!("{}: column {} was not given", schema.file, c.name)))?;
        let (_, data) = columns.swap_remove(k);
        if data.dtype() != c.dtype {
            return Err(Error::Internal(format!(
                "{}: column {} given as {:?}, the schema has {:?}",
                schema.file,
                c.name,
                data.dtype(),
                c.dtype
            )));
        }
        ordered.push(data);
    }
    if let Some((name, _)) = columns.first() {
        return Err(Error::Internal(format!("{}: column {name} is not in the schema (or was given twice)", schema.file)));
    }
    write_table(path, schema, ordered, meta)
}

/// Writes a table atomically. `columns` follow `schema.columns` in order; NaN
/// or infinite values are refused (a stage never writes NaN).
pub fn write_table(path: &Path, schema: &TableSchema, columns: Vec<ColumnData>, meta: &ArtifactMeta) -> Result<()> {
    if columns.len() != schema.columns.len() {
        return Err(Error::Internal(format!("{}: {} columns given, schema has {}", schema.file, columns.len(), schema.columns.len())));
    }
    let rows = columns.first().map(|c| c.len()).unwrap_or(0);
    let mut fields = Vec::new();
    for (c, data) in schema.columns.iter().zip(&columns) {
        if data.dtype() != c.dtype || data.len() != rows {
            return Err(Error::Internal(format!("{}: column {} has the wrong type or length", schema.file, c.name)));
        }
        if let ColumnData::F64(v) = data {
            if let Some(i) = v.iter().position(|x| !x.is_finite()) {
                return Err(Error::Numerical(format!(
                    "{}: column {} row {i} is {} — refusing to write a non-finite value",
                    schema.file, c.name, v[i]
                )));
            }
        }
        let mut md = HashMap::new();
        md.insert("unit".to_string(), c.unit.to_string());
        md.insert("description".to_string(), c.doc.to_string());
        fields.push(Field::new(c.name, arrow_type(c.dtype), false).with_metadata(md));
    }
    let mut smd = HashMap::new();
    smd.insert("dustball.frame".to_string(), schema.frame.to_string());
    let arrow_schema = Arc::new(Schema::new(fields).with_metadata(smd));
    let digest = values_digest(schema.columns.iter().map(|c| c.name).zip(&columns));
    let names: Vec<&str> = schema.columns.iter().map(|c| c.name).collect();
    let arrays: Vec<ArrayRef> = columns.into_iter().map(|c| c.into_arrow()).collect();
    let batch = RecordBatch::try_new(arrow_schema.clone(), arrays).map_err(|e| Error::Internal(e.to_string()))?;
    let mut kv: Vec<KeyValue> = meta.to_pairs().into_iter().map(|(k, v)| KeyValue::new(k, v)).collect();
    kv.push(KeyValue::new(VALUES_DIGEST_KEY.to_string(), digest));
    kv.push(KeyValue::new(VALUES_COLUMNS_KEY.to_string(), names.join(",")));
    let props = WriterProperties::builder()
        .set_compression(Compression::ZSTD(ZstdLevel::try_new(1).expect("level")))
        .set_key_value_metadata(Some(kv))
        .set_created_by(format!("dustball {}", env!("CARGO_PKG_VERSION")))
        .build();
    super::write_atomic(path, |f| {
        let mut w = ArrowWriter::try_new(f, arrow_schema, Some(props)).map_err(|e| Error::io(path, e))?;
        w.write(&batch).map_err(|e| Error::io(path, e))?;
        w.close().map_err(|e| Error::io(path, e))?;
        Ok(())
    })
}

/// Reads a table and checks that every column of `schema` is present with a
/// usable type. Integer columns of any width and f32 columns are accepted and
/// converted (files from pandas or polars); anything else names the column.
pub fn read_table(path: &Path, schema: &TableSchema) -> Result<TableData> {
    let file = std::fs::File::open(path).map_err(|e| Error::input(path, format!("cannot open: {e}")))?;
    let builder =
        ParquetRecordBatchReaderBuilder::try_new(file).map_err(|e| Error::input(path, format!("not a readable Parquet file: {e}")))?;
    let mut metadata = BTreeMap::new();
    if let Some(kv) = builder.metadata().file_metadata().key_value_metadata() {
        for p in kv {
            metadata.insert(p.key.clone(), p.value.clone().unwrap_or_default());
        }
    }
    let file_schema = builder.schema().clone();
    let present: Vec<&Column> = schema.columns.iter().filter(|c| !c.optional || file_schema.field_with_name(c.name).is_ok()).collect();
    for c in &present {
        match file_schema.field_with_name(c.name) {
            Err(_) => return Err(Error::input(path, format!("column `{}` is missing (expected {:?})", c.name, c.dtype))),
            Ok(f) => {
                if !compatible(f.data_type(), c.dtype) {
                    return Err(Error::input(path, format!("column `{}` has type {}, expected {:?}", c.name, f.data_type(), c.dtype)));
                }
            }
        }
    }
    let reader = builder.build().map_err(|e| Error::input(path, format!("corrupt Parquet file: {e}")))?;
    let mut cols: BTreeMap<String, ColumnData> = present
        .iter()
        .map(|c| {
            let empty = match c.dtype {
                DType::U32 => ColumnData::U32(vec![]),
                DType::I64 => ColumnData::I64(vec![]),
                DType::F64 => ColumnData::F64(vec![]),
                DType::Bool => ColumnData::Bool(vec![]),
            };
            (c.name.to_string(), empty)
        })
        .collect();
    let mut rows = 0;
    for batch in reader {
        let batch = batch.map_err(|e| Error::input(path, format!("corrupt Parquet file: {e}")))?;
        rows += batch.num_rows();
        for c in &present {
            let arr = batch.column_by_name(c.name).expect("checked above");
            if arr.null_count() > 0 {
                return Err(Error::input(path, format!("column `{}` has missing (null) values", c.name)));
            }
            append(cols.get_mut(c.name).expect("present"), arr, c.name, path)?;
        }
    }
    // a file of ours carries the digest of its values: verify it (a user's
    // file without one, or one whose columns we did not all read, is taken as is)
    if let (Some(want), Some(names)) = (metadata.get(VALUES_DIGEST_KEY), metadata.get(VALUES_COLUMNS_KEY)) {
        let names: Vec<&str> = names.split(',').collect();
        if names.iter().all(|n| cols.contains_key(*n)) {
            let got = values_digest(names.iter().map(|n| (*n, &cols[*n])));
            if &got != want {
                return Err(Error::input(
                    path,
                    "is corrupt: its values do not match the checksum written with them (metadata dustball.values_sha256); \
                     re-run the stage that wrote it"
                        .to_string(),
                ));
            }
        }
    }
    Ok(TableData { columns: cols, metadata, rows })
}

fn compatible(dt: &DataType, want: DType) -> bool {
    use DataType::*;
    match want {
        DType::U32 | DType::I64 => matches!(dt, UInt8 | UInt16 | UInt32 | UInt64 | Int8 | Int16 | Int32 | Int64),
        DType::F64 => matches!(dt, Float32 | Float64),
        DType::Bool => matches!(dt, Boolean),
    }
}

fn append(dst: &mut ColumnData, arr: &ArrayRef, name: &str, path: &Path) -> Result<()> {
    let casted = arrow_cast(arr, dst)?;
    match (dst, casted) {
        (ColumnData::F64(v), Casted::F(x)) => v.extend(x),
        (ColumnData::U32(v), Casted::I(x)) => {
            for i in x {
                v.push(
                    u32::try_from(i).map_err(|_| Error::input(path, format!("column `{name}` has value {i} outside the range of u32")))?,
                );
            }
        }
        (ColumnData::I64(v), Casted::I(x)) => v.extend(x),
        (ColumnData::Bool(v), Casted::B(x)) => v.extend(x),
        _ => return Err(Error::input(path, format!("column `{name}` has an unusable type"))),
    }
    Ok(())
}

enum Casted {
    F(Vec<f64>),
    I(Vec<i64>),
    B(Vec<bool>),
}

fn arrow_cast(arr: &ArrayRef, _dst: &ColumnData) -> Result<Casted> {
    use arrow_array::cast::AsArray;
    use arrow_array::types::*;
    macro_rules! ints {
        ($t:ty) => {
            Casted::I(arr.as_primitive::<$t>().values().iter().map(|&x| x as i64).collect())
        };
    }
    Ok(match arr.data_type() {
        DataType::Float64 => Casted::F(arr.as_primitive::<Float64Type>().values().to_vec()),
        DataType::Float32 => Casted::F(arr.as_primitive::<Float32Type>().values().iter().map(|&x| x as f64).collect()),
        DataType::UInt8 => ints!(UInt8Type),
        DataType::UInt16 => ints!(UInt16Type),
        DataType::UInt32 => ints!(UInt32Type),
        DataType::UInt64 => {
            Casted::I(arr.as_primitive::<UInt64Type>().values().iter().map(|&x| i64::try_from(x).unwrap_or(i64::MAX)).collect())
        }
        DataType::Int8 => ints!(Int8Type),
        DataType::Int16 => ints!(Int16Type),
        DataType::Int32 => ints!(Int32Type),
        DataType::Int64 => ints!(Int64Type),
        DataType::Boolean => Casted::B(arr.as_boolean().iter().map(|b| b.unwrap_or(false)).collect()),
        other => return Err(Error::Internal(format!("unexpected arrow type {other}"))),
    })
}
