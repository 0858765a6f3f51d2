//! Stage 2: from the aggregate to the separated grains: the coupled
//! flow–DEM–heat simulation (`[entry] mode = "coupled"`, Sect. 3.3) or the
//! cheap model (`"instant-breakup"`).

pub mod coupled;
pub mod coupling;
pub mod instant_breakup;
pub mod output;

use crate::aggregate::read_aggregate;
use crate::config::{Config, EntryMode};
use crate::error::Result;
use crate::io::schema::{AGGREGATE, SEPARATED};
use crate::io::{file_hash, write_table, ArtifactMeta, ColumnData};
use std::path::Path;

pub const STAGE: &str = "dustball-entry";
/// Sections the entry stage reads (the coupled mode reads them all; the
/// instant break-up a subset, but one list keeps the Makefile's stamps simple).
pub const SECTIONS: &[&str] = &["material", "atmosphere", "trajectory", "flow", "radiation", "dem", "thermal", "coupling", "entry"];

/// The separated grains, in the `separated.parquet` schema.
#[derive(Debug, Clone, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Separated {
    pub grain_id: Vec<u32>,
    pub release_time_s: Vec<f64>,
    pub position_m: Vec<[f64; 3]>,
    pub velocity_m_s: Vec<[f64; 3]>,
    pub mass_kg: Vec<f64>,
    pub radius_m: Vec<f64>,
    pub temperature_K: Vec<f64>,
}

impl Separated {
    pub fn len(&self) -> usize {
        self.grain_id.len()
    }
    pub fn is_empty(&self) -> bool {
        self.grain_id.is_empty()
    }
}

#[derive(Debug, Clone, serde::Serialize)]
pub struct Summary {
    pub mode: String,
    pub grains: usize,
    pub release_time_s: f64,
    pub file: String,
    /// The coupled stage's account of its run (absent for the instant break-up).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub coupled: Option<output::CoupledSummary>,
}

/// Options of a run of the stage.
#[derive(Debug, Clone, Copy, Default)]
pub struct RunOptions {
    /// Continue from the run directory's checkpoint.
    pub resume: bool,
    /// Show the progress bar.
    pub progress: bool,
}

pub fn run(cfg: &Config, run_dir: &Path) -> Result<Summary> {
    run_with(cfg, run_dir, RunOptions::default())
}

pub fn run_with(cfg: &Config, run_dir: &Path, opts: RunOptions) -> Result<Summary> {
    let input = run_dir.join(AGGREGATE.file);
    let grains = read_aggregate(&input)?;
    let mut meta = ArtifactMeta::new(STAGE, cfg, SECTIONS, None);
    meta.inputs.insert(AGGREGATE.file.into(), file_hash(&input)?);
    let path = run_dir.join(SEPARATED.file);
    match cfg.entry.mode {
        EntryMode::InstantBreakup => {
            let sep = instant_breakup::release(cfg, &grains);
            write_separated(&path, &sep, &meta)?;
            Ok(Summary {
                mode: "instant-breakup".into(),
                grains: sep.len(),
                release_time_s: sep.release_time_s.first().copied().unwrap_or(0.0),
                file: path.display().to_string(),
                coupled: None,
            })
        }
        EntryMode::Coupled => {
            let c = output::run_coupled(cfg, run_dir, &grains, &meta, opts)?;
            Ok(Summary {
                mode: "coupled".into(),
                grains: c.grains_handed_over,
                release_time_s: c.last_release_time_s,
                file: path.display().to_string(),
                coupled: Some(c),
            })
        }
    }
}

pub fn write_separated(path: &Path, s: &Separated, meta: &ArtifactMeta) -> Result<()> {
    let c = |k: usize, v: &[[f64; 3]]| ColumnData::F64(v.iter().map(|p| p[k]).collect());
    write_table(
        path,
        &SEPARATED,
        vec![
            ColumnData::U32(s.grain_id.clone()),
            ColumnData::F64(s.release_time_s.clone()),
            c(0, &s.position_m),
            c(1, &s.position_m),
            c(2, &s.position_m),
            c(0, &s.velocity_m_s),
            c(1, &s.velocity_m_s),
            c(2, &s.velocity_m_s),
            ColumnData::F64(s.mass_kg.clone()),
            ColumnData::F64(s.radius_m.clone()),
            ColumnData::F64(s.temperature_K.clone()),
        ],
        meta,
    )
}

/// Reads `separated.parquet` (ours or a user's: any file with these columns).
pub fn read_separated(path: &Path) -> Result<(Separated, crate::io::TableData)> {
    let t = crate::io::read_table(path, &SEPARATED)?;
    let v3 = |a: &str, b: &str, c: &str| -> Vec<[f64; 3]> {
        let (x, y, z) = (t.f64(a), t.f64(b), t.f64(c));
        (0..t.rows).map(|i| [x[i], y[i], z[i]]).collect()
    };
    let s = Separated {
        grain_id: t.u32("grain_id").to_vec(),
        release_time_s: t.f64("release_time_s").to_vec(),
        position_m: v3("x_m", "y_m", "z_m"),
        velocity_m_s: v3("vx_m_s", "vy_m_s", "vz_m_s"),
        mass_kg: t.f64("mass_kg").to_vec(),
        radius_m: t.f64("radius_m").to_vec(),
        temperature_K: t.f64("temperature_K").to_vec(),
    };
    for (i, (&m, &r)) in s.mass_kg.iter().zip(&s.radius_m).enumerate() {
        let bad = |what: &str, v: f64| {
            crate::Error::input(path, format!("row {i} (grain {}): {what} = {v} must be finite and > 0", s.grain_id[i]))
        };
        if !(m.is_finite() && m > 0.0) {
            return Err(bad("mass_kg", m));
        }
        if !(r.is_finite() && r > 0.0) {
            return Err(bad("radius_m", r));
        }
        if !(s.temperature_K[i].is_finite() && s.temperature_K[i] > 0.0) {
            return Err(bad("temperature_K", s.temperature_K[i]));
        }
        if !s.release_time_s[i].is_finite() || s.release_time_s[i] < 0.0 {
            return Err(bad("release_time_s", s.release_time_s[i]));
        }
    }
    Ok((s, t))
}
