//! The coupled stage's files: checkpoint (`entry_checkpoint.bin`),
//! `entry_history.parquet`, `snapshots/*.parquet`, `separated.parquet` and the
//! plots (rotation, porosity and bonds against height, temperature cut, grain
//! number density).

use super::coupled::{self, HistoryRow, Setup, State, CHECKPOINT_FILE};
use super::write_separated;
use crate::aggregate::Grains;
use crate::config::Config;
use crate::error::{Error, Result};
use crate::io::schema::{ENTRY_HISTORY, SEPARATED, SNAPSHOT};
use crate::io::{write_atomic, write_named, ArtifactMeta, ColumnData};
use crate::plot::charts::{line_chart, Series, PALETTE};
use crate::plot::raster::{colormap, Raster};
use std::path::{Path, PathBuf};
use std::time::Instant;

/// What the coupled stage reports (JSON on stdout).
#[derive(Debug, Clone, serde::Serialize)]
pub struct CoupledSummary {
    pub ending: String,
    pub grains_handed_over: usize,
    pub last_release_time_s: f64,
    pub final_height_m: f64,
    pub simulated_time_s: f64,
    pub dem_time_s: f64,
    pub transient_steps: usize,
    pub rigid_steps: usize,
    pub flow_solutions: u64,
    pub flow_rescalings: u64,
    pub view_factor_solutions: u64,
    pub rigid_probes: u64,
    /// Creep speed the last rigid-body probe measured (m/s).
    pub last_probe_creep_speed_m_s: f64,
    pub last_probe_yielding_fraction: f64,
    pub bonds_broken: u64,
    pub snapshots: u32,
    pub initial_mass_kg: f64,
    pub mass_handed_over_kg: f64,
    pub mass_ablated_kg: f64,
    /// (initial − handed over − ablated) / initial.
    pub mass_balance_error: f64,
    /// Heat budget of the aggregate: (content now − initial − net heat in) / (total heat in).
    pub heat_balance_error: f64,
    pub max_grain_heat_residual: f64,
    pub wall_time_s: f64,
    pub wall_flow_s: f64,
    pub wall_view_factors_s: f64,
    pub wall_dem_s: f64,
    pub wall_rigid_s: f64,
    pub wall_heat_s: f64,
    /// The per-grain loads of the transient steps.
    pub wall_loads_s: f64,
    /// Frame, history, renewal checks, re-bases, hand-overs, contact lists.
    pub wall_bookkeeping_s: f64,
    /// Snapshots and checkpoints.
    pub wall_output_s: f64,
    pub resumed: bool,
    pub history_file: String,
}

pub fn checkpoint_path(run_dir: &Path) -> PathBuf {
    run_dir.join(CHECKPOINT_FILE)
}

/// The view factors of a checkpoint, beside it.
fn view_factor_path(ckpt: &Path) -> PathBuf {
    ckpt.with_extension("view_factors.bin")
}

/// Writes the checkpoint; the view factors only when `vf_changed`.
pub fn write_checkpoint(path: &Path, s: &State, vf_changed: bool) -> Result<()> {
    if vf_changed {
        let vp = view_factor_path(path);
        write_atomic(&vp, |f| {
            bincode::serialize_into(std::io::BufWriter::new(f), &(s.radiation.version, &s.radiation.view_factors))
                .map_err(|e| Error::io(&vp, format!("checkpoint: {e}")))
        })?;
    }
    write_atomic(path, |f| bincode::serialize_into(std::io::BufWriter::new(f), s).map_err(|e| Error::io(path, format!("checkpoint: {e}"))))
}

pub fn read_checkpoint(path: &Path) -> Result<State> {
    let f = std::fs::File::open(path).map_err(|e| Error::input(path, format!("cannot open the checkpoint to resume from: {e}")))?;
    let mut s: State =
        bincode::deserialize_from(std::io::BufReader::new(f)).map_err(|e| Error::input(path, format!("not a readable checkpoint: {e}")))?;
    let vp = view_factor_path(path);
    let f = std::fs::File::open(&vp).map_err(|e| Error::input(&vp, format!("cannot open the checkpoint's view factors: {e}")))?;
    let (count, vf): (u64, Option<crate::radiation::ViewFactors>) =
        bincode::deserialize_from(std::io::BufReader::new(f)).map_err(|e| Error::input(&vp, format!("not readable view factors: {e}")))?;
    if count != s.radiation.version {
        return Err(Error::input(&vp, format!("view factors of version {count}, the checkpoint needs version {}", s.radiation.version)));
    }
    s.radiation.view_factors = vf;
    Ok(s)
}

/// Runs the coupled stage in `run_dir` and writes its files.
/// `resumed`: the checkpoint's state, read and checked by the caller
/// (`check_resumable`), to continue from; `None` starts afresh.
pub fn run_coupled(
    cfg: &Config,
    run_dir: &Path,
    agg: &Grains,
    meta: &ArtifactMeta,
    resumed: Option<State>,
    opts: super::RunOptions,
) -> Result<CoupledSummary> {
    let ckpt = checkpoint_path(run_dir);
    let mut state = match resumed {
        Some(s) => s,
        None => {
            let mut s = State::start(cfg, agg);
            s.input_hashes = meta.inputs.clone();
            s
        }
    };
    let r_mean = agg.radius.iter().sum::<f64>() / agg.radius.len().max(1) as f64;
    let setup = Setup::new(cfg, r_mean)?;
    let snap_dir = run_dir.join("snapshots");
    std::fs::create_dir_all(&snap_dir).map_err(|e| Error::io(&snap_dir, e))?;
    let h0 = cfg.trajectory.initial_height_m;
    let span = (h0 - cfg.entry.min_height_m).max(1.0);
    let pb = if opts.progress { indicatif::ProgressBar::new(span as u64) } else { indicatif::ProgressBar::hidden() };
    pb.set_style(indicatif::ProgressStyle::with_template("{bar:30} {msg}  {elapsed_precise} (eta {eta})").expect("template"));
    let mut last_ckpt = Instant::now();
    let interval = cfg.entry.checkpoint_interval_s;
    let mut final_snapshot: Option<(Vec<[f64; 3]>, Vec<f64>, Vec<f64>, Vec<u32>)> = None;
    {
        let hist = run_dir.join(ENTRY_HISTORY.file);
        let mut vf_written = if opts.resume { state.radiation.version } else { u64::MAX };
        let mut on_boundary = |s: &State| -> Result<()> {
            let interrupted = super::INTERRUPTED.load(std::sync::atomic::Ordering::SeqCst);
            if s.ending.is_none() && (interrupted || last_ckpt.elapsed().as_secs_f64() >= interval) {
                write_checkpoint(&ckpt, s, vf_written != s.radiation.version)?;
                vf_written = s.radiation.version;
                // the history so far, readable while a long run goes on
                write_history(&hist, &s.record.history, meta)?;
                last_ckpt = Instant::now();
            }
            if interrupted {
                return Err(Error::Interrupted(format!(
                    "checkpoint written at t = {:.6} s of flight ({}); continue with --resume (make entry-resume)",
                    s.time_s,
                    ckpt.display()
                )));
            }
            Ok(())
        };
        let mut on_step = |p: &coupled::Progress| {
            pb.set_position(((h0 - p.height_m).clamp(0.0, span)) as u64);
            pb.set_message(format!(
                "{:.2} km  {} grains  {} bonds  {}  {} flow solutions",
                p.height_m / 1e3,
                p.grains,
                p.bonds,
                if p.rigid { "rigid" } else { "DEM" },
                p.state.counts.flow_solutions
            ));
        };
        let mut on_snapshot = |s: &State, labels: &[u32]| -> Result<()> {
            write_snapshot(&snap_dir.join(format!("snapshot_{:06}.parquet", s.record.snapshots)), s, labels, meta)?;
            final_snapshot = Some((s.grains.position().to_vec(), s.grains.radius.clone(), s.grains.temperature.clone(), labels.to_vec()));
            Ok(())
        };
        coupled::run(&setup, &mut state, &mut on_boundary, &mut on_step, &mut on_snapshot)?;
    }
    pb.finish_and_clear();
    // outputs
    let mut m = meta.clone();
    m.extra.insert("ending".into(), state.ending.map(|e| e.name()).unwrap_or("none").into());
    write_separated(&run_dir.join(SEPARATED.file), &state.record.separated, &m)?;
    write_history(&run_dir.join(ENTRY_HISTORY.file), &state.record.history, &m)?;
    plots(run_dir, cfg, &state, final_snapshot.as_ref())?;
    let _ = std::fs::remove_file(&ckpt);
    let _ = std::fs::remove_file(view_factor_path(&ckpt));
    Ok(summary(&state, opts.resume, run_dir))
}

fn summary(s: &State, resumed: bool, run_dir: &Path) -> CoupledSummary {
    let b = &s.budget;
    let heat_in = b.convective_J + b.radiative_J + b.ablation_J;
    // everything left the domain at the end: the heat content left with the grains
    let heat_err = (b.heat_carried_away_J - b.initial_heat_content_J - heat_in)
        / (b.convective_J.abs() + b.radiative_J.abs() + b.ablation_J.abs()).max(1e-300);
    let last = s.record.history.last();
    CoupledSummary {
        ending: s.ending.map(|e| e.name()).unwrap_or("none").into(),
        grains_handed_over: s.record.separated.len(),
        last_release_time_s: s.record.separated.release_time_s.iter().cloned().fold(0.0, f64::max),
        final_height_m: last.map(|r| r.height_m).unwrap_or(f64::NAN),
        simulated_time_s: s.time_s,
        dem_time_s: s.dem_time_s,
        transient_steps: s.record.history.len(),
        rigid_steps: s.record.history.iter().filter(|r| r.rigid).count(),
        flow_solutions: s.counts.flow_solutions,
        flow_rescalings: s.counts.rescalings,
        view_factor_solutions: s.counts.view_factor_solutions,
        rigid_probes: s.counts.probes,
        last_probe_creep_speed_m_s: s.mechanics.creep_speed_m_s,
        last_probe_yielding_fraction: s.mechanics.probe_yielding_fraction,
        bonds_broken: s.counts.bonds_broken,
        snapshots: s.record.snapshots,
        initial_mass_kg: b.initial_mass_kg,
        mass_handed_over_kg: b.mass_handed_over_kg,
        mass_ablated_kg: b.mass_ablated_kg,
        mass_balance_error: (b.initial_mass_kg - b.mass_handed_over_kg - b.mass_ablated_kg) / b.initial_mass_kg,
        heat_balance_error: heat_err,
        max_grain_heat_residual: b.max_heat_residual,
        wall_time_s: s.wall.total_s,
        wall_flow_s: s.wall.flow_s,
        wall_view_factors_s: s.wall.view_factors_s,
        wall_dem_s: s.wall.dem_s,
        wall_rigid_s: s.wall.rigid_s,
        wall_heat_s: s.wall.heat_s,
        wall_loads_s: s.wall.loads_s,
        wall_bookkeeping_s: s.wall.bookkeeping_s,
        wall_output_s: s.wall.output_s,
        resumed,
        history_file: run_dir.join(ENTRY_HISTORY.file).display().to_string(),
    }
}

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
            ("flow_solutions", u(&|r| r.flow_solutions)),
            ("flow_rescalings", u(&|r| r.flow_rescalings)),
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

fn write_snapshot(path: &Path, s: &State, labels: &[u32], meta: &ArtifactMeta) -> Result<()> {
    let n = s.len();
    let c = |v: &[[f64; 3]], k: usize| ColumnData::F64(v.iter().map(|p| p[k]).collect());
    let h = s.record.history.last().map(|r| r.height_m).unwrap_or(f64::NAN);
    write_named(
        path,
        &SNAPSHOT,
        vec![
            ("grain_id", ColumnData::U32(s.grains.id.clone())),
            ("time_s", ColumnData::F64(vec![s.time_s; n])),
            ("height_m", ColumnData::F64(vec![h; n])),
            ("x_m", c(&s.grains.body.position, 0)),
            ("y_m", c(&s.grains.body.position, 1)),
            ("z_m", c(&s.grains.body.position, 2)),
            ("vx_m_s", c(&s.grains.body.velocity, 0)),
            ("vy_m_s", c(&s.grains.body.velocity, 1)),
            ("vz_m_s", c(&s.grains.body.velocity, 2)),
            ("wx_rad_s", c(&s.grains.body.angular_velocity, 0)),
            ("wy_rad_s", c(&s.grains.body.angular_velocity, 1)),
            ("wz_rad_s", c(&s.grains.body.angular_velocity, 2)),
            ("temperature_K", ColumnData::F64(s.grains.temperature.clone())),
            ("mass_kg", ColumnData::F64(s.grains.body.mass.clone())),
            ("radius_m", ColumnData::F64(s.grains.radius.clone())),
            ("fragment_id", ColumnData::U32(labels.to_vec())),
        ],
        meta,
    )
}

type Snapshot = (Vec<[f64; 3]>, Vec<f64>, Vec<f64>, Vec<u32>);

fn plots(run_dir: &Path, cfg: &Config, s: &State, last: Option<&Snapshot>) -> Result<()> {
    let size = (cfg.products.plot_width_px, cfg.products.plot_height_px);
    let km = |r: &HistoryRow| r.height_m / 1e3;
    let series = |name: &str, g: &dyn Fn(&HistoryRow) -> f64, k: usize| Series {
        name: name.into(),
        points: s.record.history.iter().map(|r| (km(r), g(r))).collect(),
        color: PALETTE[k],
        dots: false,
    };
    line_chart(
        &run_dir.join("rotation_vs_height.png"),
        size,
        "Rotation of the largest fragment (Fig. 4)",
        "height (km)",
        "rotation frequency (Hz)",
        &[series("", &|r| r.rotation_frequency_Hz, 0)],
        true,
    )?;
    line_chart(
        &run_dir.join("porosity_vs_height.png"),
        size,
        "Porosity of the largest fragment",
        "height (km)",
        "porosity",
        &[series("", &|r| r.porosity, 0)],
        true,
    )?;
    line_chart(
        &run_dir.join("bonds_vs_height.png"),
        size,
        "Grain contacts",
        "height (km)",
        "count",
        &[
            series("bonds", &|r| r.bonds as f64, 0),
            series("broken (cumulative)", &|r| r.bonds_broken as f64, 1),
            series("formed (cumulative)", &|r| r.bonds_formed as f64, 2),
        ],
        true,
    )?;
    line_chart(
        &run_dir.join("temperature_vs_height.png"),
        size,
        "Grain temperatures",
        "height (km)",
        "temperature (K)",
        &[
            series("max", &|r| r.temperature_max_K, 1),
            series("mean", &|r| r.temperature_mean_K, 0),
            series("min", &|r| r.temperature_min_K, 2),
        ],
        true,
    )?;
    if let Some((pos, rad, temp, _)) = last {
        temperature_cut(&run_dir.join("temperature_cut.png"), pos, rad, temp, 800)?;
        // about 4 grains per bin on average over the bounding square's bins
        let bins = ((pos.len() as f64 / 4.0).sqrt().round() as u32).clamp(8, 400);
        number_density(&run_dir.join("grain_density.png"), pos, bins)?;
    }
    Ok(())
}

/// A cut through the middle of the meteoroid (grains with |y − ȳ| < 2 mean
/// radii), flow from left to right, coloured by temperature (Fig. 3c); axes in
/// mm from the centre, the colour bar in K from the coldest to the hottest
/// grain of the cut.
pub fn temperature_cut(path: &Path, centres: &[[f64; 3]], radii: &[f64], temp: &[f64], size: u32) -> Result<()> {
    use crate::plot::maps::{panels, spheres, ColourBar, Panel};
    let n = centres.len();
    let mean = |k: usize| if n == 0 { 0.0 } else { centres.iter().map(|c| c[k]).sum::<f64>() / n as f64 };
    let (cx, cy, cz) = (mean(0), mean(1), mean(2));
    let r_mean = if n == 0 { 0.0 } else { radii.iter().sum::<f64>() / n as f64 };
    let cut: Vec<usize> = (0..n).filter(|&i| (centres[i][1] - cy).abs() < 2.0 * r_mean).collect();
    let extent_mm =
        cut.iter().map(|&i| (centres[i][0] - cx).abs().max((centres[i][2] - cz).abs()) + radii[i]).fold(1e-9, f64::max) * 1e3 * 1.05;
    let (t0, t1) = cut.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |a, &i| (a.0.min(temp[i]), a.1.max(temp[i])));
    let bar = if t0.is_finite() {
        ColourBar { lo: t0, hi: t1, label: "temperature (K)".into() }
    } else {
        ColourBar { lo: 0.0, hi: 1.0, label: "temperature (K)".into() }
    };
    let draw = |f: &crate::plot::maps::Frame| {
        spheres(f, cut.iter().map(|&i| ((centres[i][0] - cx) * 1e3, (centres[i][2] - cz) * 1e3, radii[i] * 1e3, bar.t(temp[i]))))
    };
    panels(
        path,
        (size + 130, size),
        "Grain temperature, cut |y - y_c| < 2 mean radii (flow +x)",
        "x (mm)",
        "z (mm)",
        (-extent_mm, extent_mm),
        (-extent_mm, extent_mm),
        &[Panel { caption: "", draw: &draw }],
        &bar,
    )
}

/// Number density of the grains in the x–z plane (Fig. 6), log colour scale
/// (log10 of 1 + grains per bin), over the grains' bounding square; axes in mm.
pub fn number_density(path: &Path, centres: &[[f64; 3]], bins: u32) -> Result<()> {
    use crate::plot::maps::{panels, ColourBar, Frame, Panel};
    let (mut lo, mut hi) = ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]);
    for p in centres {
        for (k, c) in [p[0], p[2]].into_iter().enumerate() {
            lo[k] = lo[k].min(c);
            hi[k] = hi[k].max(c);
        }
    }
    if centres.is_empty() {
        (lo, hi) = ([-1e-3; 2], [1e-3; 2]);
    }
    let side = (hi[0] - lo[0]).max(hi[1] - lo[1]).max(1e-9) * 1.05;
    let (mx, mz) = (0.5 * (lo[0] + hi[0]), 0.5 * (lo[1] + hi[1]));
    let mut count = vec![0u32; (bins * bins) as usize];
    for p in centres {
        let ix = (((p[0] - mx) / side + 0.5) * bins as f64) as i64;
        let iz = (((p[2] - mz) / side + 0.5) * bins as f64) as i64;
        if ix >= 0 && iz >= 0 && (ix as u32) < bins && (iz as u32) < bins {
            count[(iz as u32 * bins + ix as u32) as usize] += 1;
        }
    }
    let max = count.iter().cloned().max().unwrap_or(1).max(1) as f64;
    let bar = ColourBar { lo: 0.0, hi: max.ln_1p() / std::f64::consts::LN_10, label: "log10(1 + grains per bin)".into() };
    let half_mm = 0.5 * side * 1e3;
    let (x0, z0) = ((mx - 0.5 * side) * 1e3, (mz - 0.5 * side) * 1e3);
    let bin_mm = side * 1e3 / bins as f64;
    let draw = |f: &Frame| {
        let mut img = Raster::new(f.width, f.height, [255, 255, 255]);
        for py in 0..f.height {
            for px in 0..f.width {
                let x = f.x.0 + (px as f64 + 0.5) / f.width as f64 * (f.x.1 - f.x.0);
                let z = f.y.1 - (py as f64 + 0.5) / f.height as f64 * (f.y.1 - f.y.0);
                let (ix, iz) = (((x - x0) / bin_mm).floor(), ((z - z0) / bin_mm).floor());
                if ix >= 0.0 && iz >= 0.0 && (ix as u32) < bins && (iz as u32) < bins {
                    let c = count[(iz as u32 * bins + ix as u32) as usize];
                    if c > 0 {
                        img.put(px as i64, py as i64, colormap(bar.t((c as f64).ln_1p() / std::f64::consts::LN_10)));
                    }
                }
            }
        }
        img
    };
    panels(
        path,
        (800 + 130, 800),
        &format!("Grain number density in the x-z plane ({bins} x {bins} bins of {:.3} mm)", bin_mm),
        "x (mm)",
        "z (mm)",
        (mx * 1e3 - half_mm, mx * 1e3 + half_mm),
        (mz * 1e3 - half_mm, mz * 1e3 + half_mm),
        &[Panel { caption: "", draw: &draw }],
        &bar,
    )
}

pub fn read_history(path: &Path) -> Result<Vec<HistoryRow>> {
    let t = crate::io::read_table(path, &ENTRY_HISTORY)?;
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
            flow_solutions: sol[i],
            flow_rescalings: resc[i],
            view_factor_solutions: vfs[i],
            wall: super::coupled::WallTimes {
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

/// Draws the coupled stage's plots from the files of a run directory, while
/// the run goes on or after it was stopped: `entry_history.parquet` (as of the
/// last checkpoint) and the newest snapshot.
pub fn plots_only(cfg: &Config, run_dir: &Path) -> Result<usize> {
    // no lock: it runs beside a long run, and writes only pictures (atomically)
    let history = read_history(&run_dir.join(ENTRY_HISTORY.file))?;
    let mut snaps: Vec<PathBuf> = std::fs::read_dir(run_dir.join("snapshots"))
        .map(|d| d.filter_map(|e| e.ok().map(|e| e.path())).filter(|p| p.extension().is_some_and(|x| x == "parquet")).collect())
        .unwrap_or_default();
    snaps.sort();
    let last = match snaps.last() {
        Some(p) => {
            let t = crate::io::read_table(p, &SNAPSHOT)?;
            let pos = (0..t.rows).map(|i| [t.f64("x_m")[i], t.f64("y_m")[i], t.f64("z_m")[i]]).collect();
            Some((pos, t.f64("radius_m").to_vec(), t.f64("temperature_K").to_vec(), t.u32("fragment_id").to_vec()))
        }
        None => None,
    };
    let mut s = State::from_grains(cfg, &[], &[], &[], &[]);
    s.record.history = history;
    plots(run_dir, cfg, &s, last.as_ref())?;
    Ok(s.record.history.len())
}
