//! Fitting the heat of ablation L (and optionally τ) to an observed light curve
//! (Sect. 5.2), re-running only the ablation stage.
//!
//! The objective is the RMS magnitude difference over the observed heights the
//! modelled light curve covers; observed points it does not cover count with a
//! fixed penalty (`MISSING_PENALTY_MAG`), so a model that shifts the light curve
//! away from the observations is not rewarded for overlapping them less. With
//! `fit.fit_luminous_efficiency`, τ is fitted in closed form for each L: it
//! only shifts the magnitudes, by −2.5 log10(τ'/τ), and the best shift is the
//! mean difference. L is searched by golden sections in ln L, after a bracket
//! is grown from the first guess.

use crate::ablation::simulate;
use crate::atmosphere::AtmosphereTable;
use crate::config::Config;
use crate::error::{Error, Result};
use crate::io::records::Separated;
use crate::products::{lightcurve, LightCurve};
use std::path::Path;

/// Magnitude difference charged for an observed point the model does not cover.
pub const MISSING_PENALTY_MAG: f64 = 3.0;

/// Highest observed height accepted (m): above any meteor (the pipeline starts at 200 km).
pub const MAX_OBSERVED_HEIGHT_M: f64 = 1000e3;

/// An observed light curve: heights (m) and absolute magnitudes.
#[derive(Debug, Clone, PartialEq)]
pub struct Observation {
    pub height_m: Vec<f64>,
    pub abs_mag: Vec<f64>,
}

/// Reads `height_km,abs_mag` CSV (a header line, `#` comments and blank lines allowed).
pub fn read_observation(path: &Path) -> Result<Observation> {
    let text = std::fs::read_to_string(path).map_err(|e| Error::input(path, format!("cannot read: {e}")))?;
    // a UTF-8 byte-order mark (spreadsheet exports) is not part of the header
    let text = text.strip_prefix('\u{feff}').unwrap_or(&text);
    let mut obs = Observation { height_m: vec![], abs_mag: vec![] };
    let mut header_seen = false;
    for (n, line) in text.lines().enumerate() {
        let line = line.trim();
        if line.is_empty() || line.starts_with('#') {
            continue;
        }
        let cells: Vec<&str> = line.split(',').map(|c| c.trim()).collect();
        if !header_seen {
            header_seen = true;
            if cells != ["height_km", "abs_mag"] {
                return Err(Error::input(path, format!("line {}: the header must be `height_km,abs_mag`, found `{line}`", n + 1)));
            }
            continue;
        }
        let parse = |s: &str, what: &str| -> Result<f64> {
            s.parse::<f64>()
                .ok()
                .filter(|v| v.is_finite())
                .ok_or_else(|| Error::input(path, format!("line {}: {what} `{s}` is not a finite number", n + 1)))
        };
        if cells.len() != 2 {
            return Err(Error::input(path, format!("line {}: expected 2 columns, found {}", n + 1, cells.len())));
        }
        obs.height_m.push(parse(cells[0], "height_km")? * 1e3);
        obs.abs_mag.push(parse(cells[1], "abs_mag")?);
    }
    if obs.height_m.len() < 3 {
        return Err(Error::input(path, "needs at least 3 observed points"));
    }
    // meteors shine between ~60 and ~200 km; a height column in metres (or the
    // columns swapped) shows as heights far outside any atmosphere
    let (lo, hi) = obs.height_m.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &h| (a.min(h), b.max(h)));
    if lo < 0.0 || hi > MAX_OBSERVED_HEIGHT_M {
        // read as metres, the values would be plausible heights
        let metres = lo >= 0.0 && hi / 1e3 <= MAX_OBSERVED_HEIGHT_M;
        let hint = if metres { " (the heights look like metres: the column is height_km)" } else { "" };
        return Err(Error::input(
            path,
            format!(
                "height_km runs from {} to {} km; observed heights must lie within 0–{} km{hint}",
                crate::config::num(lo / 1e3),
                crate::config::num(hi / 1e3),
                crate::config::num(MAX_OBSERVED_HEIGHT_M / 1e3)
            ),
        ));
    }
    Ok(obs)
}

/// One evaluation of the objective.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct Evaluation {
    pub heat_of_ablation_J_kg: f64,
    pub luminous_efficiency: f64,
    /// RMS over the overlapping heights (mag).
    pub rms_mag: f64,
    /// The objective that is minimised (mag).
    pub objective_mag: f64,
    pub overlap_points: u32,
}

/// Compares a modelled light curve with the observation; returns the overlap RMS,
/// the objective, the number of overlapping points and the magnitude offset
/// (model brighter by −offset) that a fitted τ would remove.
pub fn compare(model: &LightCurve, obs: &Observation, fit_offset: bool) -> (f64, f64, u32, f64) {
    let mut diffs = vec![];
    for (h, m) in obs.height_m.iter().zip(&obs.abs_mag) {
        if let Some(mm) = model.magnitude_at_height(*h) {
            diffs.push(m - mm);
        }
    }
    let n = diffs.len();
    let missing = obs.height_m.len() - n;
    let offset = if fit_offset && n > 0 { diffs.iter().sum::<f64>() / n as f64 } else { 0.0 };
    let ss: f64 = diffs.iter().map(|d| (d - offset).powi(2)).sum();
    let rms = if n > 0 { (ss / n as f64).sqrt() } else { f64::INFINITY };
    let objective = ((ss + missing as f64 * MISSING_PENALTY_MAG.powi(2)) / obs.height_m.len() as f64).sqrt();
    (rms, objective, n as u32, offset)
}

/// Runs the ablation for one L (and the configured τ) and evaluates it.
pub fn evaluate(cfg: &Config, sep: &Separated, air: &AtmosphereTable, obs: &Observation, l: f64) -> Result<(Evaluation, LightCurve)> {
    let mut c = cfg.clone();
    c.ablation.heat_of_ablation_J_kg = Some(l);
    let tracks = simulate(&c, sep, air, &|| {})?;
    let mut lc = lightcurve(&c, &tracks);
    let (rms, objective, overlap, offset) = compare(&lc, obs, cfg.fit.fit_luminous_efficiency);
    let tau = c.ablation.luminous_efficiency * 10f64.powf(-offset / 2.5);
    if offset != 0.0 {
        for m in lc.abs_mag.iter_mut().filter(|m| **m < crate::products::DARK_MAG) {
            *m += offset;
        }
        for l in lc.luminosity_W.iter_mut() {
            *l *= tau / c.ablation.luminous_efficiency;
        }
    }
    Ok((
        Evaluation { heat_of_ablation_J_kg: l, luminous_efficiency: tau, rms_mag: rms, objective_mag: objective, overlap_points: overlap },
        lc,
    ))
}

/// The result of a fit: every evaluation, the best one and its light curve.
pub struct FitResult {
    pub evaluations: Vec<Evaluation>,
    pub best: usize,
    pub best_lightcurve: LightCurve,
}

/// Minimises the objective over ln L (bracket from the first guess, then golden sections).
pub fn fit(cfg: &Config, sep: &Separated, obs: &Observation, progress: &dyn Fn(&Evaluation)) -> Result<FitResult> {
    let air = AtmosphereTable::new(&cfg.atmosphere)?;
    let f = &cfg.fit;
    let guess = f
        .initial_heat_of_ablation_J_kg
        .or(cfg.ablation.heat_of_ablation_J_kg)
        .unwrap_or(cfg.material.heat_of_ablation_J_kg)
        .clamp(f.heat_of_ablation_min_J_kg, f.heat_of_ablation_max_J_kg);
    let (lo, hi) = (f.heat_of_ablation_min_J_kg.ln(), f.heat_of_ablation_max_J_kg.ln());
    let mut evals: Vec<Evaluation> = vec![];
    let mut curves: Vec<LightCurve> = vec![];
    let mut eval = |x: f64, evals: &mut Vec<Evaluation>| -> Result<f64> {
        let (e, lc) = evaluate(cfg, sep, &air, obs, x.exp())?;
        progress(&e);
        evals.push(e);
        curves.push(lc);
        Ok(e.objective_mag)
    };
    // bracket: a < b < c with f(b) <= f(a), f(c)
    let step0 = 2f64.ln();
    let mut b = guess.ln();
    let mut fb = eval(b, &mut evals)?;
    let mut c = (b + step0).min(hi);
    let mut fc = eval(c, &mut evals)?;
    let mut a;
    let mut fa;
    if fc < fb {
        // downhill towards larger L
        a = b;
        fa = fb;
        b = c;
        fb = fc;
        let mut step = 2.0 * step0;
        loop {
            c = (b + step).min(hi);
            fc = eval(c, &mut evals)?;
            if fc >= fb || c >= hi || evals.len() as u32 >= f.max_evaluations {
                break;
            }
            a = b;
            fa = fb;
            b = c;
            fb = fc;
            step *= 2.0;
        }
    } else {
        let mut step = step0;
        loop {
            a = (b - step).max(lo);
            fa = eval(a, &mut evals)?;
            if fa >= fb || a <= lo || evals.len() as u32 >= f.max_evaluations {
                break;
            }
            c = b;
            fc = fb;
            b = a;
            fb = fa;
            step *= 2.0;
        }
    }
    let _ = (fa, fc);
    // golden sections on [a, c] around b
    let g = (5f64.sqrt() - 1.0) / 2.0;
    let (mut x1, mut x2) = (c - g * (c - a), a + g * (c - a));
    let mut f1 = eval(x1, &mut evals)?;
    let mut f2 = eval(x2, &mut evals)?;
    while (c - a) > f.relative_tolerance && (evals.len() as u32) < f.max_evaluations {
        if f1 < f2 {
            c = x2;
            x2 = x1;
            f2 = f1;
            x1 = c - g * (c - a);
            f1 = eval(x1, &mut evals)?;
        } else {
            a = x1;
            x1 = x2;
            f1 = f2;
            x2 = a + g * (c - a);
            f2 = eval(x2, &mut evals)?;
        }
    }
    let best = (0..evals.len()).min_by(|&i, &j| evals[i].objective_mag.total_cmp(&evals[j].objective_mag)).expect("evaluated");
    let best_lightcurve = curves[best].clone();
    Ok(FitResult { evaluations: evals, best, best_lightcurve })
}

pub const STAGE: &str = "dustball-fit";
/// The files the fit owns in a run directory (replaced as one set).
pub const OUTPUTS: &[&str] = &["fit.parquet", "fit.png"];
/// Sections the fit reads: those of the ablation stage plus `[fit]`.
pub const SECTIONS: &[&str] = &["material", "atmosphere", "trajectory", "flow", "radiation", "ablation", "products", "fit"];

/// A synthetic observation: the modelled light curve for heat of ablation `l`
/// (and the configured τ), its points brighter than `limit_mag`, every `every`-th
/// output time, with Gaussian noise of `noise_mag` (seeded).
pub fn synthetic_observation(
    cfg: &Config,
    sep: &Separated,
    l: f64,
    noise_mag: f64,
    limit_mag: f64,
    every: usize,
    seed: u64,
) -> Result<Observation> {
    use rand::{RngExt, SeedableRng};
    let air = AtmosphereTable::new(&cfg.atmosphere)?;
    let mut c = cfg.clone();
    c.ablation.heat_of_ablation_J_kg = Some(l);
    let lc = lightcurve(&c, &simulate(&c, sep, &air, &|| {})?);
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    let mut obs = Observation { height_m: vec![], abs_mag: vec![] };
    for i in (0..lc.time_s.len()).step_by(every.max(1)) {
        if lc.abs_mag[i] < limit_mag {
            let u1: f64 = 1.0 - rng.random::<f64>();
            let u2: f64 = rng.random::<f64>();
            let z = (-2.0 * u1.ln()).sqrt() * (2.0 * std::f64::consts::PI * u2).cos();
            obs.height_m.push(lc.height_m[i]);
            obs.abs_mag.push(lc.abs_mag[i] + noise_mag * z);
        }
    }
    Ok(obs)
}

/// Writes an observation in the `height_km,abs_mag` format (atomically).
pub fn write_observation(path: &Path, obs: &Observation, comment: &str) -> Result<()> {
    let mut text = String::new();
    for line in comment.lines() {
        text.push_str(&format!("# {line}\n"));
    }
    text.push_str("height_km,abs_mag\n");
    for (h, m) in obs.height_m.iter().zip(&obs.abs_mag) {
        text.push_str(&format!("{:.4},{:.4}\n", h / 1e3, m));
    }
    crate::io::write_atomic(path, |f| {
        use std::io::Write;
        f.write_all(text.as_bytes()).map_err(|e| Error::io(path, e))
    })
}
