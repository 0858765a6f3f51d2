//! Stage 3: every separated grain integrated on its own to full ablation
//! (Sect. 5.1), in parallel, then the meteor products (Sects. 5.2–5.6).

pub mod grain;
pub mod integrate;
pub mod single;

pub use integrate::{integrate, EndReason, GrainStart, Settings, Track};

use crate::atmosphere::AtmosphereTable;
use crate::config::Config;
use crate::entry::{read_separated, Separated};
use crate::error::{Error, Result};
use crate::io::schema::{SEPARATED, TRACKS};
use crate::io::{file_hash, ArtifactMeta, ColumnData};
use crate::trajectory::Earth;
use grain::{Env, GrainModel};
use rayon::prelude::*;
use std::path::Path;

pub const STAGE: &str = "dustball-ablate";
/// The files stage 3 owns in a run directory (replaced as one set).
pub const OUTPUTS: &[&str] = &[
    "tracks.parquet",
    "lightcurve.parquet",
    "lightcurve.png",
    "deceleration.parquet",
    "deceleration.png",
    "thi_scan.parquet",
    "thi_scan.png",
    "trail.parquet",
    "trail.png",
    "wake.parquet",
    "wake.png",
];
/// Sections stage 3 reads (flow: Γ and Λ; radiation: T_env).
pub const SECTIONS: &[&str] = &["material", "atmosphere", "trajectory", "flow", "radiation", "ablation", "products"];

/// Integrates every grain of `sep` (rayon; the result does not depend on the
/// thread count: grains are independent and kept in input order).
pub fn simulate(cfg: &Config, sep: &Separated, air: &AtmosphereTable, progress: &(dyn Fn() + Sync)) -> Result<Vec<Track>> {
    let model = GrainModel::new(cfg);
    let earth = Earth::new(&cfg.trajectory);
    let env = Env { model: &model, air, earth: &earth };
    let set = Settings::from_config(cfg);
    (0..sep.len())
        .into_par_iter()
        .map(|i| {
            let start = GrainStart {
                grain_id: sep.grain_id[i],
                time_s: sep.release_time_s[i],
                position_m: sep.position_m[i],
                velocity_m_s: sep.velocity_m_s[i],
                // the radius of the given mass at the grain density (Eq. 8)
                radius_m: crate::aggregate::mass::grain_radius(sep.mass_kg[i], model.grain_density),
                temperature_K: sep.temperature_K[i],
            };
            let r = integrate(&env, &set, &start);
            progress();
            r
        })
        .collect()
}

/// What the stage reports.
#[derive(Debug, Clone, serde::Serialize)]
pub struct Summary {
    pub grains: usize,
    pub track_rows: usize,
    pub steps: u64,
    pub rejected_steps: u64,
    pub ablated: usize,
    pub reached_min_height: usize,
    pub reached_max_time: usize,
    pub decelerated: usize,
    pub faded: usize,
    pub heat_of_ablation_J_kg: f64,
    pub luminous_efficiency: f64,
    pub peak_abs_mag: f64,
    pub peak_height_m: f64,
    pub integration_s: f64,
    pub write_tracks_s: f64,
    pub products_s: f64,
}

/// Reads `separated.parquet`, integrates, writes `tracks.parquet` and the products.
pub fn run(cfg: &Config, run_dir: &Path, progress: &(dyn Fn() + Sync), on_total: &dyn Fn(usize)) -> Result<Summary> {
    let lock = crate::io::RunDirLock::acquire(run_dir, STAGE)?;
    let input = run_dir.join(SEPARATED.file);
    let (sep, _) = read_separated(&input)?;
    if sep.is_empty() {
        return Err(Error::input(&input, "has no grains"));
    }
    on_total(sep.len());
    let air = AtmosphereTable::new(&cfg.atmosphere)?;
    // the inputs are good: the old outputs go now, so that a set is never a mix of two runs
    let set = lock.begin_outputs(STAGE, OUTPUTS)?;
    let t0 = std::time::Instant::now();
    let tracks = simulate(cfg, &sep, &air, progress)?;
    let integration_s = t0.elapsed().as_secs_f64();
    let mut meta = ArtifactMeta::new(STAGE, cfg, SECTIONS, None);
    meta.inputs.insert(SEPARATED.file.into(), file_hash(&input)?);
    let t1 = std::time::Instant::now();
    write_tracks(&run_dir.join(TRACKS.file), cfg, &tracks, &meta)?;
    let write_tracks_s = t1.elapsed().as_secs_f64();
    let t2 = std::time::Instant::now();
    let products = crate::products::compute(cfg, &tracks);
    crate::products::write(run_dir, cfg, &products, &meta)?;
    set.complete()?;
    let products_s = t2.elapsed().as_secs_f64();
    let peak = products.lightcurve.peak();
    Ok(Summary {
        grains: tracks.len(),
        track_rows: tracks.iter().map(|t| t.len()).sum(),
        steps: tracks.iter().map(|t| t.steps as u64).sum(),
        rejected_steps: tracks.iter().map(|t| t.rejected as u64).sum(),
        ablated: tracks.iter().filter(|t| t.end == Some(EndReason::Ablated)).count(),
        reached_min_height: tracks.iter().filter(|t| t.end == Some(EndReason::MinHeight)).count(),
        reached_max_time: tracks.iter().filter(|t| t.end == Some(EndReason::MaxTime)).count(),
        decelerated: tracks.iter().filter(|t| t.end == Some(EndReason::Decelerated)).count(),
        faded: tracks.iter().filter(|t| t.end == Some(EndReason::Faded)).count(),
        heat_of_ablation_J_kg: GrainModel::new(cfg).heat_of_ablation,
        luminous_efficiency: cfg.ablation.luminous_efficiency,
        peak_abs_mag: peak.map(|p| p.1).unwrap_or(f64::NAN).min(99.0),
        peak_height_m: peak.map(|p| p.0).unwrap_or(0.0),
        integration_s,
        write_tracks_s,
        products_s,
    })
}

pub fn write_tracks(path: &Path, cfg: &Config, tracks: &[Track], meta: &ArtifactMeta) -> Result<()> {
    let rows: usize = tracks.iter().map(|t| t.len()).sum();
    let dt = cfg.ablation.output_interval_s;
    let mut id = Vec::with_capacity(rows);
    let mut time = Vec::with_capacity(rows);
    let mut cols: [Vec<f64>; 6] = Default::default();
    for t in tracks {
        for k in 0..t.len() {
            id.push(t.grain_id);
            time.push((t.first_index + k) as f64 * dt);
        }
        cols[0].extend_from_slice(&t.height_m);
        cols[1].extend_from_slice(&t.distance_m);
        cols[2].extend_from_slice(&t.speed_m_s);
        cols[3].extend_from_slice(&t.mass_kg);
        cols[4].extend_from_slice(&t.temperature_K);
        cols[5].extend_from_slice(&t.luminosity_W);
    }
    let [h, d, s, m, temp, l] = cols;
    crate::io::write_named(
        path,
        &TRACKS,
        vec![
            ("grain_id", ColumnData::U32(id)),
            ("time_s", ColumnData::F64(time)),
            ("height_m", ColumnData::F64(h)),
            ("distance_m", ColumnData::F64(d)),
            ("speed_m_s", ColumnData::F64(s)),
            ("mass_kg", ColumnData::F64(m)),
            ("temperature_K", ColumnData::F64(temp)),
            ("luminosity_W", ColumnData::F64(l)),
        ],
        meta,
    )
}
