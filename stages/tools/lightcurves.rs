//! `dustball-tools`: lightcurves.
#![allow(clippy::too_many_arguments)]

use dustball::cli::exit_on_error;
#[allow(unused_imports)]
use std::time::Instant;

/// Several runs' light curves on one plot, with onset and peak heights.
/// Run folders holding lightcurve.parquet.
/// Labels, one per run.
pub fn lightcurves(runs: Vec<std::path::PathBuf>, labels: Vec<String>, out: std::path::PathBuf) {
    use dustball::plot::charts::{line_chart, Series, PALETTE};
    let mut series = vec![];
    println!("| run | onset (+10 mag) height (km) | onset (+7 mag) height (km) | peak height (km) | peak magnitude |");
    println!("|---|---|---|---|---|");
    for (i, dir) in runs.iter().enumerate() {
        let t = exit_on_error(dustball::io::read_table(&dir.join("lightcurve.parquet"), &dustball::io::schema::LIGHTCURVE));
        let (h, m) = (t.f64("height_m"), t.f64("abs_mag"));
        let onset = |lim: f64| (0..h.len()).find(|&k| m[k] <= lim).map(|k| format!("{:.2}", h[k] / 1e3)).unwrap_or("–".into());
        let k = (0..h.len()).min_by(|&a, &b| m[a].total_cmp(&m[b])).unwrap();
        let label = labels.get(i).cloned().unwrap_or_else(|| dir.display().to_string());
        println!("| {label} | {} | {} | {:.2} | {:.2} |", onset(10.0), onset(7.0), h[k] / 1e3, m[k]);
        let pts = (0..h.len()).filter(|&k| m[k] < 12.0).map(|k| (m[k], h[k] / 1e3)).collect();
        series.push(Series { name: label, points: pts, color: PALETTE[i % 6], dots: false });
    }
    exit_on_error(line_chart(&out, (900, 600), "Light curves", "absolute magnitude", "height (km)", &series, true));
}
