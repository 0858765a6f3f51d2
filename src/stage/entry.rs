//! Stage 2, `dustball-entry`: from `aggregate.parquet` to
//! `separated.parquet` — the coupled flow–DEM–heat simulation
//! (`entry.mode = "coupled"`, with its history, snapshots, checkpoint and
//! pictures) or the cheap instant break-up.

use crate::aggregate::{read_aggregate, Grains};
use crate::config::{Config, EntryMode};
use crate::entry::checkpoint::{checkpoint_path, read_checkpoint, view_factor_path, write_checkpoint};
use crate::entry::coupled::{self, Setup, State};
use crate::entry::{instant_breakup, OUTPUTS, SECTIONS, STAGE};
use crate::error::{Error, Result};
use crate::io::records::{read_history, read_snapshot, write_history, write_separated, write_snapshot, Snapshot, SnapshotView};
use crate::io::schema::{AGGREGATE, ENTRY_HISTORY, SEPARATED};
use crate::io::{file_hash, ArtifactMeta};
use std::path::{Path, PathBuf};
use std::time::Instant;

#[derive(Debug, Clone, serde::Serialize)]
pub struct Summary {
    pub mode: String,
    pub grains: usize,
    pub release_time_s: f64,
    pub file: String,
    /// The coupled stage's account of its run (absent for the instant break-up).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub coupled: Option<CoupledSummary>,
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
        let ckpt = checkpoint_path(run_dir);
        let s = read_checkpoint(&ckpt)?;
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
            let c = run_coupled(cfg, run_dir, &grains, &meta, resumed, opts)?;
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
    /// Solves answered by a stored solution at a nearby orientation.
    pub flow_reuses: u64,
    pub view_factor_solutions: u64,
    pub rigid_probes: u64,
    /// Long DEM transient steps taken again at a shorter step (`Dem::run_quiet`).
    pub dem_step_retries: u64,
    /// DEM steps of the DEM phase (the probes' not counted).
    pub dem_steps: u64,
    /// The most grains a long DEM step took in substeps (the history's
    /// largest `dem_local_grains`; `dem.local_step_max_grains`).
    pub dem_local_grains_max: u64,
    /// Creep speed the last rigid-body probe measured (m/s).
    pub last_probe_creep_speed_m_s: f64,
    pub last_probe_yielding_fraction: f64,
    /// The rms deformation the last probe predicts over `coupling.rigid_max_interval_s` (m).
    pub last_probe_predicted_deformation_m: f64,
    pub last_probe_growth_exponent: f64,
    pub bonds_broken: u64,
    /// Of the grain-steps of the DEM phase, the share the DEM integrated (the
    /// rest flew in rigid clusters or ballistic: `"partial-rigid"`); 1 with
    /// `"dem"` or `"auto"`, null in the JSON without a DEM phase.
    pub dem_grain_fraction: f64,
    pub snapshots: u32,
    pub initial_mass_kg: f64,
    pub mass_handed_over_kg: f64,
    pub mass_ablated_kg: f64,
    /// (initial − handed over − ablated) / initial.
    pub mass_balance_error: f64,
    /// Heat budget of the aggregate: (content now − initial − net heat in) / (total heat in).
    pub heat_balance_error: f64,
    pub max_grain_heat_residual: f64,
    /// Heat the grains took in from the gas and by radiation (net), over the run (J).
    pub convective_heat_J: f64,
    pub radiative_heat_J: f64,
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

/// Runs the coupled stage in `run_dir` and writes its files.
/// `resumed`: the checkpoint's state, read and checked by the caller
/// (`check_resumable`), to continue from; `None` starts afresh.
pub fn run_coupled(
    cfg: &Config,
    run_dir: &Path,
    agg: &Grains,
    meta: &ArtifactMeta,
    resumed: Option<State>,
    opts: RunOptions,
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
    let mut final_snapshot: Option<Snapshot> = None;
    {
        let hist = run_dir.join(ENTRY_HISTORY.file);
        let mut vf_written = if opts.resume { state.radiation.version } else { u64::MAX };
        let mut on_boundary = |s: &State| -> Result<()> {
            let interrupted = INTERRUPTED.load(std::sync::atomic::Ordering::SeqCst);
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
            let g = &s.grains;
            let view = SnapshotView {
                grain_id: &g.id,
                time_s: s.time_s,
                height_m: s.record.history.last().map(|r| r.height_m).unwrap_or(f64::NAN),
                position: &g.body.position,
                velocity: &g.body.velocity,
                angular_velocity: &g.body.angular_velocity,
                temperature_K: &g.temperature,
                mass_kg: &g.body.mass,
                radius_m: &g.radius,
                fragment_id: labels,
            };
            write_snapshot(&snap_dir.join(format!("snapshot_{:06}.parquet", s.record.snapshots)), &view, meta)?;
            final_snapshot = Some(Snapshot {
                position: g.position().to_vec(),
                radius_m: g.radius.clone(),
                temperature_K: g.temperature.clone(),
                fragment_id: labels.to_vec(),
            });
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
    crate::plot::entry::coupled(run_dir, cfg, &state.record.history, final_snapshot.as_ref())?;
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
        flow_reuses: s.counts.flow_reuses,
        view_factor_solutions: s.counts.view_factor_solutions,
        rigid_probes: s.counts.probes,
        dem_step_retries: s.counts.dem_step_retries,
        dem_steps: s.counts.dem_steps,
        dem_local_grains_max: s.record.history.iter().map(|r| r.dem_local_grains as u64).max().unwrap_or(0),
        last_probe_creep_speed_m_s: s.mechanics.creep_speed_m_s,
        last_probe_yielding_fraction: s.mechanics.probe_yielding_fraction,
        last_probe_predicted_deformation_m: s.mechanics.predicted_deformation_m,
        last_probe_growth_exponent: s.mechanics.probe_growth_exponent,
        bonds_broken: s.counts.bonds_broken,
        dem_grain_fraction: {
            let dem = s.record.history.iter().filter(|r| !r.rigid);
            let (integrated, all) = dem.fold((0u64, 0u64), |(a, b), r| (a + r.dem_grains as u64, b + r.grains_in_domain as u64));
            if all > 0 {
                integrated as f64 / all as f64
            } else {
                f64::NAN
            }
        },
        snapshots: s.record.snapshots,
        initial_mass_kg: b.initial_mass_kg,
        mass_handed_over_kg: b.mass_handed_over_kg,
        mass_ablated_kg: b.mass_ablated_kg,
        mass_balance_error: (b.initial_mass_kg - b.mass_handed_over_kg - b.mass_ablated_kg) / b.initial_mass_kg,
        heat_balance_error: heat_err,
        max_grain_heat_residual: b.max_heat_residual,
        convective_heat_J: b.convective_J,
        radiative_heat_J: b.radiative_J,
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
        Some(p) => Some(read_snapshot(p)?),
        None => None,
    };
    crate::plot::entry::coupled(run_dir, cfg, &history, last.as_ref())?;
    Ok(history.len())
}
