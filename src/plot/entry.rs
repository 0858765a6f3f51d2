//! The coupled stage's pictures (stage 2): against height from
//! `entry_history.parquet`, and maps of a snapshot (Figs. 3c and 6).

use crate::config::Config;
use crate::error::Result;
use crate::io::records::{HistoryRow, Snapshot};
use crate::plot::charts::{line_chart, Series, PALETTE};
use crate::plot::raster::{colormap, Raster};
use std::path::Path;

/// The coupled stage's pictures: rotation, porosity, bonds and temperatures
/// against height from the history, and the temperature cut and the grain
/// number density of the last snapshot.
pub fn coupled(run_dir: &Path, cfg: &Config, history: &[HistoryRow], last: Option<&Snapshot>) -> Result<()> {
    let size = (cfg.products.plot_width_px, cfg.products.plot_height_px);
    let km = |r: &HistoryRow| r.height_m / 1e3;
    let series = |name: &str, g: &dyn Fn(&HistoryRow) -> f64, k: usize| Series {
        name: name.into(),
        points: history.iter().map(|r| (km(r), g(r))).collect(),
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
    if let Some(s) = last {
        let (pos, rad, temp) = (&s.position, &s.radius_m, &s.temperature_K);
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

/// One state of an aggregate for [`before_after`]: grain centres (m, in the
/// aggregate's frame, flow along +x), radii (m) and a caption.
pub struct AggregateView<'a> {
    pub centres: &'a [[f64; 3]],
    pub radii: &'a [f64],
    pub caption: &'a str,
}

/// Two states of an aggregate side by side, like the paper's Fig. 3a/3b:
/// projected on the x–z plane (flow from left to right) about each state's
/// centroid, on the same axes (mm) and the same colour scale of y − y_c (mm).
/// With x to the right and z up the viewer looks along +y (a right-handed
/// view), so the grains of smaller y are nearer and drawn over the others.
pub fn before_after(path: &Path, title: &str, states: &[AggregateView], size: u32) -> Result<()> {
    use crate::plot::maps::{panels, spheres, ColourBar, Frame, Panel};
    let centroid = |c: &[[f64; 3]]| [0, 1, 2].map(|k| c.iter().map(|p| p[k]).sum::<f64>() / c.len().max(1) as f64);
    let centred: Vec<Vec<[f64; 3]>> = states
        .iter()
        .map(|s| {
            let c = centroid(s.centres);
            s.centres.iter().map(|p| [0, 1, 2].map(|k| (p[k] - c[k]) * 1e3)).collect()
        })
        .collect();
    let mut extent: f64 = 1e-9;
    let mut depth: f64 = 1e-9;
    for (s, c) in states.iter().zip(&centred) {
        for (p, r) in c.iter().zip(s.radii) {
            extent = extent.max(p[0].abs().max(p[2].abs()) + r * 1e3);
            depth = depth.max(p[1].abs());
        }
    }
    let extent = 1.05 * extent;
    let bar = ColourBar { lo: -depth, hi: depth, label: "y - y_c (mm), the viewer at -y".into() };
    let draws: Vec<Box<dyn Fn(&Frame) -> crate::plot::raster::Raster + '_>> = states
        .iter()
        .zip(&centred)
        .map(|(s, c)| {
            let bar = bar.clone();
            Box::new(move |f: &Frame| {
                let mut order: Vec<usize> = (0..c.len()).collect();
                // far (large y) first, near (small y) last: drawn on top
                order.sort_by(|&a, &b| c[b][1].total_cmp(&c[a][1]));
                spheres(f, order.into_iter().map(|i| (c[i][0], c[i][2], s.radii[i] * 1e3, bar.t(c[i][1]))))
            }) as Box<dyn Fn(&Frame) -> crate::plot::raster::Raster + '_>
        })
        .collect();
    let ps: Vec<Panel> = states.iter().zip(&draws).map(|(s, d)| Panel { caption: s.caption, draw: d.as_ref() }).collect();
    panels(
        path,
        (size * states.len() as u32 + 130, size),
        title,
        "x (mm), flow +x",
        "z (mm)",
        (-extent, extent),
        (-extent, extent),
        &ps,
        &bar,
    )
}
