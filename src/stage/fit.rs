//! `dustball-fit`: fits the heat of ablation L (and optionally τ) to an
//! observed light curve, re-running only the ablation in memory; writes
//! `fit.parquet` and `fit.png`.

use crate::config::Config;
use crate::error::{Error, Result};
use crate::fit::{fit, read_observation, Evaluation, OUTPUTS, SECTIONS, STAGE};
use crate::io::records::read_separated;
use std::path::Path;

#[derive(Debug, Clone, serde::Serialize)]
pub struct Summary {
    pub heat_of_ablation_J_kg: f64,
    pub luminous_efficiency: f64,
    pub rms_mag: f64,
    pub objective_mag: f64,
    pub overlap_points: u32,
    pub observed_points: usize,
    pub evaluations: usize,
    pub wall_time_s: f64,
}

/// Fits L (and τ) to `observed`, writes `fit.parquet` and `fit.png` in `run_dir`.
pub fn run(cfg: &Config, run_dir: &Path, observed: &Path, progress: &dyn Fn(&Evaluation)) -> Result<Summary> {
    use crate::io::schema::{FIT, SEPARATED};
    use crate::io::{file_hash, ArtifactMeta, ColumnData};
    let t0 = std::time::Instant::now();
    let lock = crate::io::RunDirLock::acquire(run_dir, STAGE)?;
    let obs = read_observation(observed)?;
    let input = run_dir.join(SEPARATED.file);
    let (sep, _) = read_separated(&input)?;
    let result = fit(cfg, &sep, &obs, progress)?;
    // a "best" L that overlaps too few observed points is no fit: refuse it,
    // with nothing written
    let best = &result.evaluations[result.best];
    if best.overlap_points < cfg.fit.min_overlap_points {
        let lc = &result.best_lightcurve;
        let lit: Vec<f64> = (0..lc.time_s.len()).filter(|&i| lc.luminosity_W[i] > 0.0).map(|i| lc.height_m[i]).collect();
        let (mlo, mhi) = lit.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &h| (a.min(h), b.max(h)));
        let (olo, ohi) = obs.height_m.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &h| (a.min(h), b.max(h)));
        return Err(Error::input(
            observed,
            format!(
                "only {} of {} observed points lie within the modelled light curve at the best L = {:.4e} J/kg \
                 (fit.min_overlap_points = {}): the model shines from {:.1} to {:.1} km, the observation runs from {:.1} to {:.1} km; \
                 check the heights' units and the columns' order",
                best.overlap_points,
                obs.height_m.len(),
                best.heat_of_ablation_J_kg,
                cfg.fit.min_overlap_points,
                mhi / 1e3,
                mlo / 1e3,
                ohi / 1e3,
                olo / 1e3
            ),
        ));
    }
    let mut meta = ArtifactMeta::new(STAGE, cfg, SECTIONS, None);
    meta.inputs.insert(SEPARATED.file.into(), file_hash(&input)?);
    let obs_name = observed.file_name().and_then(|n| n.to_str()).unwrap_or("observed").to_string();
    meta.inputs.insert(obs_name, file_hash(observed)?);
    let e = &result.evaluations;
    let set = lock.begin_outputs(STAGE, OUTPUTS)?;
    crate::io::write_named(
        &run_dir.join(FIT.file),
        &FIT,
        vec![
            ("evaluation", ColumnData::U32((0..e.len() as u32).collect())),
            ("heat_of_ablation_J_kg", ColumnData::F64(e.iter().map(|x| x.heat_of_ablation_J_kg).collect())),
            ("luminous_efficiency", ColumnData::F64(e.iter().map(|x| x.luminous_efficiency).collect())),
            // an evaluation without overlap has no RMS: write the objective there
            ("rms_mag", ColumnData::F64(e.iter().map(|x| if x.rms_mag.is_finite() { x.rms_mag } else { x.objective_mag }).collect())),
            ("overlap_points", ColumnData::U32(e.iter().map(|x| x.overlap_points).collect())),
            ("best", ColumnData::Bool((0..e.len()).map(|i| i == result.best).collect())),
        ],
        &meta,
    )?;
    let b = e[result.best];
    let lc = &result.best_lightcurve;
    crate::plot::charts::fit(&run_dir.join("fit.png"), cfg, lc, &obs, &b)?;
    set.complete()?;
    Ok(Summary {
        heat_of_ablation_J_kg: b.heat_of_ablation_J_kg,
        luminous_efficiency: b.luminous_efficiency,
        rms_mag: b.rms_mag,
        objective_mag: b.objective_mag,
        overlap_points: b.overlap_points,
        observed_points: obs.height_m.len(),
        evaluations: e.len(),
        wall_time_s: t0.elapsed().as_secs_f64(),
    })
}
