//! Every Parquet table the pipeline passes, in one place. Units are SI and are
//! part of each column name; they are also stored in the field metadata
//! (`unit`), and `docs/artifacts.md` describes the same tables.

/// Logical column types used by the artifacts.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum DType {
    U32,
    I64,
    F64,
    Bool,
}

/// One column: name (with unit), type, unit string and description.
#[derive(Debug, Clone, Copy)]
pub struct Column {
    pub name: &'static str,
    pub dtype: DType,
    pub unit: &'static str,
    pub doc: &'static str,
}

/// One artifact table.
#[derive(Debug, Clone, Copy)]
pub struct TableSchema {
    /// File name inside the run directory.
    pub file: &'static str,
    /// The frame its positions and velocities are in, if any.
    pub frame: &'static str,
    pub columns: &'static [Column],
}

const fn col(name: &'static str, dtype: DType, unit: &'static str, doc: &'static str) -> Column {
    Column { name, dtype, unit, doc }
}

/// `aggregate.parquet`, written by `dustball-aggregate` (Sect. 2.3). Positions
/// are relative to the meteoroid's centre of mass, axes of the moving frame
/// (flow along +x, Sect. 3.4.2).
pub const AGGREGATE: TableSchema = TableSchema {
    file: "aggregate.parquet",
    frame: "moving frame (Sect. 3.4.2), origin at the aggregate's centre of mass, flow along +x",
    columns: &[
        col("grain_id", DType::U32, "", "grain index, 0..N-1"),
        col("x_m", DType::F64, "m", "centre x"),
        col("y_m", DType::F64, "m", "centre y"),
        col("z_m", DType::F64, "m", "centre z"),
        col("radius_m", DType::F64, "m", "grain radius r_i, Eq. 8"),
        col("mass_kg", DType::F64, "kg", "grain mass m_i"),
        col("bonds", DType::U32, "", "number of grains in contact (at the equilibrium overlap of Eq. 6)"),
    ],
};

/// All schemas, for documentation and round-trip tests.
pub const ALL: &[&TableSchema] = &[&AGGREGATE];
