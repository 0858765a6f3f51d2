//! `dustball-validate`: sticking.
#![allow(clippy::too_many_arguments)]

use dustball::cli::exit_on_error;
#[allow(unused_imports)]
use std::time::Instant;

/// Critical sticking speed of two equal grains against the dissipation
/// constant A, and the A that gives a target sticking speed.
/// Speed the calibrated A should give (Blum & Wurm 2000).
pub fn sticking(cfg: &dustball::Config, diameter_m: f64, dissipation_s: Vec<f64>, target_m_s: f64) {
    use dustball::dem::collide::{sticking_speed, Collision};
    use dustball::dem::contact::ringl_urbassek::ContactLaw;
    let base = Collision {
        radius_i_m: 0.5 * diameter_m,
        radius_j_m: 0.5 * diameter_m,
        density_kg_m3: cfg.material.grain_density_kg_m3,
        speed_m_s: 0.1,
        impact_parameter_m: 0.0,
        time_step_s: cfg.dem.time_step_s,
        max_time_s: 2e-5,
    };
    let vcrit = |a: f64| {
        let mut c = cfg.clone();
        c.dem.dissipation_s = a;
        exit_on_error(sticking_speed(&ContactLaw::new(&c), &base, 1e-5))
    };
    println!("| A (s) | sticking speed (m/s) |");
    println!("|---|---|");
    for a in dissipation_s {
        println!("| {a:e} | {:.5} |", vcrit(a));
    }
    // bisection in ln A for the target speed (the speed grows with A)
    let (mut lo, mut hi) = (1e-9f64.ln(), 1e-5f64.ln());
    for _ in 0..40 {
        let mid = 0.5 * (lo + hi);
        if vcrit(mid.exp()) < target_m_s {
            lo = mid
        } else {
            hi = mid
        }
    }
    let a = (0.5 * (lo + hi)).exp();
    println!(
        "A giving {target_m_s} m/s for {diameter_m} m grains at dt = {:e} s: {a:.4e} s (check: {:.5} m/s)",
        cfg.dem.time_step_s,
        vcrit(a)
    );
}
