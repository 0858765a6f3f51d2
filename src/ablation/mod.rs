//! Stage 3's physics: every separated grain integrated on its own to full
//! ablation (Sect. 5.1), in parallel; the products are `products`, the stage
//! itself (files, pictures) `stage::ablate`.

pub mod grain;
pub mod integrate;
pub mod single;

pub use integrate::{integrate, EndReason, GrainStart, Settings, Track};

use crate::atmosphere::AtmosphereTable;
use crate::config::Config;
use crate::error::Result;
use crate::io::records::Separated;
use crate::io::schema::TRACKS;
use crate::io::{ArtifactMeta, ColumnData};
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
