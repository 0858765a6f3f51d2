//! `dustball-bench`: aggregate.
#![allow(clippy::too_many_arguments)]

use dustball::cli::exit_on_error;
#[allow(unused_imports)]
use std::time::Instant;

/// The aggregate builder at about 2k, 8k, 35k and 140k grains (mass scaled from the config).
/// Grain counts to aim at (approximate).
/// Repetitions per size (the fastest is reported).
pub fn aggregate(cfg: &dustball::Config, grains: Vec<usize>, repeat: usize) {
    let a = &cfg.aggregate;
    // mean grain mass of Eq. 7: ∫ m·m^-s dm / ∫ m^-s dm
    let m_grain_mean = dustball::aggregate::mass::power_law_norm(a.grain_mass_min_kg, a.grain_mass_max_kg, a.power_law_index - 1.0)
        / dustball::aggregate::mass::power_law_norm(a.grain_mass_min_kg, a.grain_mass_max_kg, a.power_law_index);
    println!("| target grains | grains | builds | porosity | wall time (s) | time per grain per build (µs) |");
    println!("|---|---|---|---|---|---|");
    for n in grains {
        let mut c = cfg.clone();
        c.aggregate.mass_kg = n as f64 * m_grain_mean;
        let mut best = f64::INFINITY;
        let mut last = None;
        for _ in 0..repeat {
            let t0 = Instant::now();
            let agg = exit_on_error(dustball::aggregate::build(&c, &|_, _| {}));
            best = best.min(t0.elapsed().as_secs_f64());
            last = Some(agg);
        }
        let agg = last.expect("ran");
        println!(
            "| {n} | {} | {} | {:.4} | {:.3} | {:.2} |",
            agg.len(),
            agg.builds,
            agg.porosity,
            best,
            best / agg.len() as f64 / agg.builds as f64 * 1e6
        );
    }
}
