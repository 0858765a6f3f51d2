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
use crate::io::{file_hash, ArtifactMeta, ColumnData};
use std::path::Path;

pub const STAGE: &str = "dustball-entry";
/// The files stage 2 owns in a run directory (replaced as one set by a fresh
/// run, in either mode; a resumed run keeps them). `snapshots/` is a folder.
pub const OUTPUTS: &[&str] = &[
    "separated.parquet",
    "entry_history.parquet",
    "snapshots/",
    coupled::CHECKPOINT_FILE,
    "entry_checkpoint.view_factors.bin",
    "rotation_vs_height.png",
    "porosity_vs_height.png",
    "bonds_vs_height.png",
    "temperature_vs_height.png",
    "temperature_cut.png",
    "grain_density.png",
];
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

/// Set by the stage's Ctrl-C handler: the coupled stage writes a checkpoint
/// at the next step boundary and stops (exit 130); `--resume` continues.
pub static INTERRUPTED: std::sync::atomic::AtomicBool = std::sync::atomic::AtomicBool::new(false);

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
    let lock = crate::io::RunDirLock::acquire(run_dir, STAGE)?;
    let input = run_dir.join(AGGREGATE.file);
    let grains = read_aggregate(&input)?;
    let mut meta = ArtifactMeta::new(STAGE, cfg, SECTIONS, None);
    meta.inputs.insert(AGGREGATE.file.into(), file_hash(&input)?);
    let path = run_dir.join(SEPARATED.file);
    // the checkpoint must exist and match before anything is touched
    let resumed = if opts.resume {
        if cfg.entry.mode == EntryMode::InstantBreakup {
            return Err(crate::Error::Usage("--resume continues a coupled run; entry.mode is \"instant-breakup\"".into()));
        }
        let ckpt = output::checkpoint_path(run_dir);
        let s = output::read_checkpoint(&ckpt)?;
        coupled::check_resumable(&s, cfg, &meta.inputs, &ckpt)?;
        Some(s)
    } else {
        None
    };
    // a fresh run clears what it owns; a resumed one keeps its files
    let set = lock.begin_outputs(STAGE, if opts.resume { &[] } else { OUTPUTS })?;
    let summary = match cfg.entry.mode {
        EntryMode::InstantBreakup => {
            let sep = instant_breakup::release(cfg, &grains);
            write_separated(&path, &sep, &meta)?;
            Summary {
                mode: "instant-breakup".into(),
                grains: sep.len(),
                release_time_s: sep.release_time_s.first().copied().unwrap_or(0.0),
                file: path.display().to_string(),
                coupled: None,
            }
        }
        EntryMode::Coupled => {
            let c = output::run_coupled(cfg, run_dir, &grains, &meta, resumed, opts)?;
            Summary {
                mode: "coupled".into(),
                grains: c.grains_handed_over,
                release_time_s: c.last_release_time_s,
                file: path.display().to_string(),
                coupled: Some(c),
            }
        }
    };
    set.complete()?;
    Ok(summary)
}

pub fn write_separated(path: &Path, s: &Separated, meta: &ArtifactMeta) -> Result<()> {
    let c = |k: usize, v: &[[f64; 3]]| ColumnData::F64(v.iter().map(|p| p[k]).collect());
    crate::io::write_named(
        path,
        &SEPARATED,
        vec![
            ("grain_id", ColumnData::U32(s.grain_id.clone())),
            ("release_time_s", ColumnData::F64(s.release_time_s.clone())),
            ("x_m", c(0, &s.position_m)),
            ("y_m", c(1, &s.position_m)),
            ("z_m", c(2, &s.position_m)),
            ("vx_m_s", c(0, &s.velocity_m_s)),
            ("vy_m_s", c(1, &s.velocity_m_s)),
            ("vz_m_s", c(2, &s.velocity_m_s)),
            ("mass_kg", ColumnData::F64(s.mass_kg.clone())),
            ("radius_m", ColumnData::F64(s.radius_m.clone())),
            ("temperature_K", ColumnData::F64(s.temperature_K.clone())),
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
    let mut seen = std::collections::HashMap::with_capacity(t.rows);
    for (i, &id) in s.grain_id.iter().enumerate() {
        if let Some(first) = seen.insert(id, i) {
            return Err(crate::Error::input(
                path,
                format!("column `grain_id`: grain {id} is in rows {first} and {i}; allowed: every grain once (it would merge two tracks)"),
            ));
        }
    }
    for (col, v) in [("x_m", &s.position_m), ("vx_m_s", &s.velocity_m_s)] {
        if let Some((i, k)) = v.iter().enumerate().find_map(|(i, p)| p.iter().position(|x| !x.is_finite()).map(|k| (i, k))) {
            let name = if col == "x_m" { ["x_m", "y_m", "z_m"][k] } else { ["vx_m_s", "vy_m_s", "vz_m_s"][k] };
            return Err(crate::Error::input(path, format!("row {i}: column `{name}` is {}; allowed: a finite number", v[i][k])));
        }
    }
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
