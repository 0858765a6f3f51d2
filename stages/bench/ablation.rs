//! `dustball-bench`: ablation, ablation-accuracy.
#![allow(clippy::too_many_arguments)]

use dustball::cli::exit_on_error;
#[allow(unused_imports)]
use std::time::Instant;

pub fn ablation_accuracy(cfg: &dustball::Config, reference: &std::path::Path, rtols: &[f64]) {
    use dustball::ablation::single::{height_at_mass_fraction, peak, run, start_at};
    let text = std::fs::read_to_string(reference).unwrap_or_else(|e| {
        eprintln!("error: cannot read {}: {e}", reference.display());
        std::process::exit(2)
    });
    let refj: serde_json::Value = serde_json::from_str(&text).expect("reference JSON");
    let air = exit_on_error(dustball::atmosphere::AtmosphereTable::new(&cfg.atmosphere));
    println!("| L (J/kg) | rtol | steps | wall time per grain (µs) | error 1 % height (m) | error peak height (m) | error 99 % height (m) | error peak magnitude (mag) | mechanical budget residual | thermal budget residual |");
    println!("|---|---|---|---|---|---|---|---|---|---|");
    for case in refj["cases"].as_array().expect("cases") {
        let l = case["heat_of_ablation_J_kg"].as_f64().unwrap();
        for &rt in rtols {
            let mut c = cfg.clone();
            c.ablation.heat_of_ablation_J_kg = Some(l);
            c.ablation.rtol = rt;
            let start = start_at(&c, 120e3, c.trajectory.initial_speed_m_s, 30e-6, dustball::thermal::environment_temperature_K(&c));
            // timing at the stage's output interval, read-outs on a fine grid
            let n = 20;
            let t0 = Instant::now();
            let mut steps = 0;
            for _ in 0..n {
                steps = exit_on_error(run(&c, &air, &start, c.ablation.output_interval_s)).steps;
            }
            let per = t0.elapsed().as_secs_f64() / n as f64;
            let t = exit_on_error(run(&c, &air, &start, 2e-4));
            let e01 = height_at_mass_fraction(&t, 0.99).unwrap() - case["height_1pct_mass_loss_m"].as_f64().unwrap();
            let (hp, lp) = peak(&t).unwrap();
            let epk = hp - case["height_peak_luminosity_m"].as_f64().unwrap();
            let emag = -2.5 * (lp / case["peak_luminosity_W"].as_f64().unwrap()).log10();
            let e99 = match (height_at_mass_fraction(&t, 0.01), case["height_99pct_mass_loss_m"].as_f64()) {
                (Some(h), Some(r)) => format!("{:.2}", h - r),
                (None, None) => "– (remnant)".into(),
                _ => "MISSING".into(),
            };
            println!(
                "| {l:.3e} | {rt:e} | {steps} | {:.1} | {e01:.2} | {epk:.2} | {e99} | {emag:.4} | {:.1e} | {:.1e} |",
                per * 1e6,
                t.budget.mechanical_residual(),
                t.budget.thermal_residual()
            );
        }
    }
}

/// The ablation stage's integration of every grain of a separated.parquet (in --run-dir).
pub fn ablation(cfg: &dustball::Config, run_dir: &std::path::Path, repeat: usize) {
    let (sep, _) = exit_on_error(dustball::io::records::read_separated(&run_dir.join("separated.parquet")));
    let air = exit_on_error(dustball::atmosphere::AtmosphereTable::new(&cfg.atmosphere));
    let mut best = f64::INFINITY;
    let mut steps = 0u64;
    for _ in 0..repeat {
        let t0 = Instant::now();
        let tracks = exit_on_error(dustball::ablation::simulate(cfg, &sep, &air, &|| {}));
        best = best.min(t0.elapsed().as_secs_f64());
        steps = tracks.iter().map(|t| t.steps as u64).sum();
    }
    println!(
        "{} grains, rtol {:e}, {} threads: {:.3} s (best of {repeat}), {} steps, {:.2} µs per step",
        sep.len(),
        cfg.ablation.rtol,
        rayon::current_num_threads(),
        best,
        steps,
        best / steps as f64 * 1e6 * rayon::current_num_threads() as f64
    );
}
