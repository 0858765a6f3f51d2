//! The record types of the pipeline's tables and their read and write:
//! `separated.parquet` ([`Separated`]), `entry_history.parquet`
//! ([`HistoryRow`]) and the snapshots ([`SnapshotView`], [`Snapshot`]). Stages
//! meet only through these files: stage 3 reads what stage 2 wrote with the
//! same types, and no stage imports another.

use super::schema::{ENTRY_HISTORY, SEPARATED, SNAPSHOT};
use super::{write_named, ArtifactMeta, ColumnData};
use crate::error::{Error, Result};
use crate::geometry::vec3::V3;
use serde::{Deserialize, Serialize};
use std::path::Path;

/// The separated grains, in the `separated.parquet` schema.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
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

/// One row of `entry_history.parquet`.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct HistoryRow {
    pub time_s: f64,
    pub height_m: f64,
    pub speed_m_s: f64,
    pub density_kg_m3: f64,
    pub centre_m: V3,
    pub deceleration_m_s2: f64,
    pub porosity: f64,
    pub radius_of_gyration_m: f64,
    pub creep_speed_m_s: f64,
    pub bonds: u32,
    pub bonds_formed: u32,
    pub bonds_broken: u32,
    pub supercritical_collisions: u32,
    pub yielding_contacts: u32,
    pub largest_fragment_grains: u32,
    pub fragments: u32,
    pub grains_in_domain: u32,
    pub rotation_frequency_Hz: f64,
    pub temperature_min_K: f64,
    pub temperature_mean_K: f64,
    pub temperature_max_K: f64,
    pub mass_lost_kg: f64,
    pub rigid: bool,
    /// Grains the DEM integrated in this step, rigid bodies that carried the
    /// others (the whole aggregate, or settled fragments under
    /// `"partial-rigid"`), and lone grains flown ballistic.
    pub dem_grains: u32,
    pub rigid_clusters: u32,
    pub ballistic_grains: u32,
    /// The DEM's step in this transient step (s), 0 without a DEM.
    pub dem_step_s: f64,
    /// Long DEM transient steps taken again at a shorter step since the start.
    pub dem_step_retries: u32,
    /// DEM steps taken since the start (the probes' not counted).
    pub dem_steps: u32,
    /// The most grains a long DEM step of this step took in substeps
    /// (`dem.local_step_max_grains`), 0 without.
    pub dem_local_grains: u32,
    pub flow_solutions: u32,
    pub flow_rescalings: u32,
    /// Solves answered by a stored solution at a nearby orientation (`coupling.flow_reuse_angle_deg`).
    pub flow_reuses: u32,
    pub view_factor_solutions: u32,
    pub wall: WallTimes,
}

/// Wall time per stage of the coupled step (s), cumulative; stamped by
/// [`super::timer::Timer`].
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct WallTimes {
    pub flow_s: f64,
    pub view_factors_s: f64,
    /// DEM steps, the DEM's set-up per transient, and the rigid-phase probes.
    pub dem_s: f64,
    pub rigid_s: f64,
    pub heat_s: f64,
    /// The per-grain loads: rescaled flow forces and the frame's fictitious force.
    pub loads_s: f64,
    /// Frame, history row, porosity and other measurements, renewal check, re-base, hand-over.
    pub bookkeeping_s: f64,
    /// Snapshots and checkpoints.
    pub output_s: f64,
    pub total_s: f64,
}

pub fn write_separated(path: &Path, s: &Separated, meta: &ArtifactMeta) -> Result<()> {
    let c = |k: usize, v: &[[f64; 3]]| ColumnData::F64(v.iter().map(|p| p[k]).collect());
    write_named(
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
pub fn read_separated(path: &Path) -> Result<(Separated, super::TableData)> {
    let t = super::read_table(path, &SEPARATED)?;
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
            return Err(Error::input(
                path,
                format!("column `grain_id`: grain {id} is in rows {first} and {i}; allowed: every grain once (it would merge two tracks)"),
            ));
        }
    }
    for (col, v) in [("x_m", &s.position_m), ("vx_m_s", &s.velocity_m_s)] {
        if let Some((i, k)) = v.iter().enumerate().find_map(|(i, p)| p.iter().position(|x| !x.is_finite()).map(|k| (i, k))) {
            let name = if col == "x_m" { ["x_m", "y_m", "z_m"][k] } else { ["vx_m_s", "vy_m_s", "vz_m_s"][k] };
            return Err(Error::input(path, format!("row {i}: column `{name}` is {}; allowed: a finite number", v[i][k])));
        }
    }
    for (i, (&m, &r)) in s.mass_kg.iter().zip(&s.radius_m).enumerate() {
        let bad =
            |what: &str, v: f64| Error::input(path, format!("row {i} (grain {}): {what} = {v} must be finite and > 0", s.grain_id[i]));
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

/// Writes `entry_history.parquet`.
pub fn write_history(path: &Path, rows: &[HistoryRow], meta: &ArtifactMeta) -> Result<()> {
    let f = |g: &dyn Fn(&HistoryRow) -> f64| ColumnData::F64(rows.iter().map(g).collect());
    let u = |g: &dyn Fn(&HistoryRow) -> u32| ColumnData::U32(rows.iter().map(g).collect());
    write_named(
        path,
        &ENTRY_HISTORY,
        vec![
            ("time_s", f(&|r| r.time_s)),
            ("height_m", f(&|r| r.height_m)),
            ("speed_m_s", f(&|r| r.speed_m_s)),
            ("density_kg_m3", f(&|r| r.density_kg_m3)),
            ("x_m", f(&|r| r.centre_m[0])),
            ("y_m", f(&|r| r.centre_m[1])),
            ("z_m", f(&|r| r.centre_m[2])),
            ("deceleration_m_s2", f(&|r| r.deceleration_m_s2)),
            ("porosity", f(&|r| r.porosity)),
            ("radius_of_gyration_m", f(&|r| r.radius_of_gyration_m)),
            ("creep_speed_m_s", f(&|r| r.creep_speed_m_s)),
            ("bonds", u(&|r| r.bonds)),
            ("bonds_formed", u(&|r| r.bonds_formed)),
            ("bonds_broken", u(&|r| r.bonds_broken)),
            ("supercritical_collisions", u(&|r| r.supercritical_collisions)),
            ("yielding_contacts", u(&|r| r.yielding_contacts)),
            ("largest_fragment_grains", u(&|r| r.largest_fragment_grains)),
            ("fragments", u(&|r| r.fragments)),
            ("grains_in_domain", u(&|r| r.grains_in_domain)),
            ("rotation_frequency_Hz", f(&|r| r.rotation_frequency_Hz)),
            ("temperature_min_K", f(&|r| r.temperature_min_K)),
            ("temperature_mean_K", f(&|r| r.temperature_mean_K)),
            ("temperature_max_K", f(&|r| r.temperature_max_K)),
            ("mass_lost_kg", f(&|r| r.mass_lost_kg)),
            ("rigid", ColumnData::Bool(rows.iter().map(|r| r.rigid).collect())),
            ("dem_grains", u(&|r| r.dem_grains)),
            ("rigid_clusters", u(&|r| r.rigid_clusters)),
            ("ballistic_grains", u(&|r| r.ballistic_grains)),
            ("dem_step_s", f(&|r| r.dem_step_s)),
            ("dem_step_retries", u(&|r| r.dem_step_retries)),
            ("dem_steps", u(&|r| r.dem_steps)),
            ("dem_local_grains", u(&|r| r.dem_local_grains)),
            ("flow_solutions", u(&|r| r.flow_solutions)),
            ("flow_rescalings", u(&|r| r.flow_rescalings)),
            ("flow_reuses", u(&|r| r.flow_reuses)),
            ("view_factor_solutions", u(&|r| r.view_factor_solutions)),
            ("wall_flow_s", f(&|r| r.wall.flow_s)),
            ("wall_view_factors_s", f(&|r| r.wall.view_factors_s)),
            ("wall_dem_s", f(&|r| r.wall.dem_s)),
            ("wall_rigid_s", f(&|r| r.wall.rigid_s)),
            ("wall_heat_s", f(&|r| r.wall.heat_s)),
            ("wall_loads_s", f(&|r| r.wall.loads_s)),
            ("wall_bookkeeping_s", f(&|r| r.wall.bookkeeping_s)),
            ("wall_output_s", f(&|r| r.wall.output_s)),
            ("wall_total_s", f(&|r| r.wall.total_s)),
        ],
        meta,
    )
}

/// Reads `entry_history.parquet` (columns added since a file was written read as NaN).
pub fn read_history(path: &Path) -> Result<Vec<HistoryRow>> {
    let t = super::read_table(path, &ENTRY_HISTORY)?;
    let f = |c: &str| t.f64(c).to_vec();
    let u = |c: &str| t.u32(c).to_vec();
    let rigid = match t.columns.get("rigid") {
        Some(ColumnData::Bool(v)) => v.clone(),
        _ => return Err(Error::input(path, "column `rigid` must be boolean")),
    };
    let (time, h, v, rho, x, y, z, dec, por) = (
        f("time_s"),
        f("height_m"),
        f("speed_m_s"),
        f("density_kg_m3"),
        f("x_m"),
        f("y_m"),
        f("z_m"),
        f("deceleration_m_s2"),
        f("porosity"),
    );
    let (rg, creep) = (f("radius_of_gyration_m"), f("creep_speed_m_s"));
    let (bonds, formed, broken, sup, yielding, largest, frags, inside) = (
        u("bonds"),
        u("bonds_formed"),
        u("bonds_broken"),
        u("supercritical_collisions"),
        u("yielding_contacts"),
        u("largest_fragment_grains"),
        u("fragments"),
        u("grains_in_domain"),
    );
    let (rot, tmin, tmean, tmax, lost) =
        (f("rotation_frequency_Hz"), f("temperature_min_K"), f("temperature_mean_K"), f("temperature_max_K"), f("mass_lost_kg"));
    let (sol, resc, vfs) = (u("flow_solutions"), u("flow_rescalings"), u("view_factor_solutions"));
    let (wf, wv, wd, wr, wh, wt) =
        (f("wall_flow_s"), f("wall_view_factors_s"), f("wall_dem_s"), f("wall_rigid_s"), f("wall_heat_s"), f("wall_total_s"));
    // columns added since (a history of an older version lacks them)
    let opt = |c: &str, i: usize| if t.has(c) { t.f64(c)[i] } else { f64::NAN };
    let opt_u = |c: &str, i: usize| if t.has(c) { t.u32(c)[i] } else { 0 };
    Ok((0..t.rows)
        .map(|i| HistoryRow {
            time_s: time[i],
            height_m: h[i],
            speed_m_s: v[i],
            density_kg_m3: rho[i],
            centre_m: [x[i], y[i], z[i]],
            deceleration_m_s2: dec[i],
            porosity: por[i],
            radius_of_gyration_m: rg[i],
            creep_speed_m_s: creep[i],
            bonds: bonds[i],
            bonds_formed: formed[i],
            bonds_broken: broken[i],
            supercritical_collisions: sup[i],
            yielding_contacts: yielding[i],
            largest_fragment_grains: largest[i],
            fragments: frags[i],
            grains_in_domain: inside[i],
            rotation_frequency_Hz: rot[i],
            temperature_min_K: tmin[i],
            temperature_mean_K: tmean[i],
            temperature_max_K: tmax[i],
            mass_lost_kg: lost[i],
            rigid: rigid[i],
            dem_grains: opt_u("dem_grains", i),
            rigid_clusters: opt_u("rigid_clusters", i),
            ballistic_grains: opt_u("ballistic_grains", i),
            dem_step_s: if t.has("dem_step_s") { t.f64("dem_step_s")[i] } else { 0.0 },
            dem_step_retries: opt_u("dem_step_retries", i),
            dem_steps: opt_u("dem_steps", i),
            dem_local_grains: opt_u("dem_local_grains", i),
            flow_solutions: sol[i],
            flow_rescalings: resc[i],
            flow_reuses: opt_u("flow_reuses", i),
            view_factor_solutions: vfs[i],
            wall: WallTimes {
                flow_s: wf[i],
                view_factors_s: wv[i],
                dem_s: wd[i],
                rigid_s: wr[i],
                heat_s: wh[i],
                loads_s: opt("wall_loads_s", i),
                bookkeeping_s: opt("wall_bookkeeping_s", i),
                output_s: opt("wall_output_s", i),
                total_s: wt[i],
            },
        })
        .collect())
}

/// A snapshot of the grains in the domain, borrowed from the coupled stage's
/// state (positions and velocities in the following frame).
pub struct SnapshotView<'a> {
    pub grain_id: &'a [u32],
    pub time_s: f64,
    pub height_m: f64,
    pub position: &'a [V3],
    pub velocity: &'a [V3],
    pub angular_velocity: &'a [V3],
    pub temperature_K: &'a [f64],
    pub mass_kg: &'a [f64],
    pub radius_m: &'a [f64],
    pub fragment_id: &'a [u32],
}

/// Writes one `snapshots/snapshot_NNNNNN.parquet`.
pub fn write_snapshot(path: &Path, s: &SnapshotView, meta: &ArtifactMeta) -> Result<()> {
    let n = s.grain_id.len();
    let c = |v: &[[f64; 3]], k: usize| ColumnData::F64(v.iter().map(|p| p[k]).collect());
    write_named(
        path,
        &SNAPSHOT,
        vec![
            ("grain_id", ColumnData::U32(s.grain_id.to_vec())),
            ("time_s", ColumnData::F64(vec![s.time_s; n])),
            ("height_m", ColumnData::F64(vec![s.height_m; n])),
            ("x_m", c(s.position, 0)),
            ("y_m", c(s.position, 1)),
            ("z_m", c(s.position, 2)),
            ("vx_m_s", c(s.velocity, 0)),
            ("vy_m_s", c(s.velocity, 1)),
            ("vz_m_s", c(s.velocity, 2)),
            ("wx_rad_s", c(s.angular_velocity, 0)),
            ("wy_rad_s", c(s.angular_velocity, 1)),
            ("wz_rad_s", c(s.angular_velocity, 2)),
            ("temperature_K", ColumnData::F64(s.temperature_K.to_vec())),
            ("mass_kg", ColumnData::F64(s.mass_kg.to_vec())),
            ("radius_m", ColumnData::F64(s.radius_m.to_vec())),
            ("fragment_id", ColumnData::U32(s.fragment_id.to_vec())),
        ],
        meta,
    )
}

/// What the pictures need of a snapshot: centres, radii, temperatures and fragments.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Snapshot {
    pub position: Vec<V3>,
    pub radius_m: Vec<f64>,
    pub temperature_K: Vec<f64>,
    pub fragment_id: Vec<u32>,
}

/// Reads a snapshot's grains.
pub fn read_snapshot(path: &Path) -> Result<Snapshot> {
    let t = super::read_table(path, &SNAPSHOT)?;
    Ok(Snapshot {
        position: (0..t.rows).map(|i| [t.f64("x_m")[i], t.f64("y_m")[i], t.f64("z_m")[i]]).collect(),
        radius_m: t.f64("radius_m").to_vec(),
        temperature_K: t.f64("temperature_K").to_vec(),
        fragment_id: t.u32("fragment_id").to_vec(),
    })
}
