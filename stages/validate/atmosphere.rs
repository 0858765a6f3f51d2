//! `dustball-validate`: atmosphere.
#![allow(clippy::too_many_arguments)]

use dustball::cli::exit_on_error;
#[allow(unused_imports)]
use std::time::Instant;

/// The atmosphere table of `[atmosphere]` at heights from 60 to 400 km, as JSON.
pub fn atmosphere(cfg: &dustball::Config) {
    let t0 = Instant::now();
    let table = exit_on_error(dustball::atmosphere::AtmosphereTable::new(&cfg.atmosphere));
    let build_s = t0.elapsed().as_secs_f64();
    let rows: Vec<serde_json::Value> = (0..=68)
        .map(|k| {
            let h = 60e3 + 5e3 * k as f64;
            let s = table.state(h);
            serde_json::json!({"height_m": h, "density_kg_m3": s.density_kg_m3,
                "n2_number_density_m3": s.n2_number_density_m3, "temperature_K": s.temperature_K})
        })
        .collect();
    println!("{}", serde_json::json!({"table_build_s": build_s, "rows": rows}));
}
