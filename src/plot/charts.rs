//! Labelled charts (plotters, drawn into memory, written atomically as PNG).
//! Axes are in the units meteor physicists read: km, s, magnitudes, m.

use super::raster::{colormap, Raster};
use crate::config::Config;
use crate::error::{Error, Result};
use crate::products::{Products, DARK_MAG};
use plotters::prelude::*;
use std::path::Path;
use std::sync::Once;

static FONT: Once = Once::new();

pub(crate) fn font() {
    FONT.call_once(|| {
        // DejaVu Sans (assets/DejaVuSans.LICENSE), embedded so no system font is needed
        let _ = plotters::style::register_font("sans-serif", FontStyle::Normal, include_bytes!("../../assets/DejaVuSans.ttf"));
    });
}

/// One line (or point set) of a chart.
pub struct Series {
    pub name: String,
    pub points: Vec<(f64, f64)>,
    pub color: RGBColor,
    pub dots: bool,
}

pub const PALETTE: [RGBColor; 6] = [
    RGBColor(31, 119, 180),
    RGBColor(214, 39, 40),
    RGBColor(44, 160, 44),
    RGBColor(148, 103, 189),
    RGBColor(255, 127, 14),
    RGBColor(0, 0, 0),
];

fn range(vals: impl Iterator<Item = f64>) -> (f64, f64) {
    let (mut a, mut b) = (f64::INFINITY, f64::NEG_INFINITY);
    for v in vals.filter(|v| v.is_finite()) {
        a = a.min(v);
        b = b.max(v);
    }
    if !a.is_finite() {
        return (0.0, 1.0);
    }
    if b - a < 1e-12 * a.abs().max(1.0) {
        return (a - 0.5, b + 0.5);
    }
    let pad = 0.03 * (b - a);
    (a - pad, b + pad)
}

pub(crate) fn plot_err(path: &Path, e: impl std::fmt::Display) -> Error {
    err(path, e)
}

fn err(path: &Path, e: impl std::fmt::Display) -> Error {
    Error::io(path, format!("plotting failed: {e}"))
}

/// A line chart; `invert_x` puts larger x on the left (magnitudes).
#[allow(clippy::too_many_arguments)]
pub fn line_chart(
    path: &Path,
    size: (u32, u32),
    title: &str,
    x_label: &str,
    y_label: &str,
    series: &[Series],
    invert_x: bool,
) -> Result<()> {
    font();
    let mut buf = vec![255u8; (size.0 * size.1 * 3) as usize];
    {
        let root = BitMapBackend::with_buffer(&mut buf, size).into_drawing_area();
        root.fill(&WHITE).map_err(|e| err(path, e))?;
        let (x0, x1) = range(series.iter().flat_map(|s| s.points.iter().map(|p| p.0)));
        let (y0, y1) = range(series.iter().flat_map(|s| s.points.iter().map(|p| p.1)));
        let xr = if invert_x { x1..x0 } else { x0..x1 };
        let mut chart = ChartBuilder::on(&root)
            .caption(title, ("sans-serif", 20))
            .margin(12)
            .x_label_area_size(45)
            .y_label_area_size(70)
            .build_cartesian_2d(xr, y0..y1)
            .map_err(|e| err(path, e))?;
        chart.configure_mesh().x_desc(x_label).y_desc(y_label).label_style(("sans-serif", 14)).draw().map_err(|e| err(path, e))?;
        for s in series {
            let c = s.color;
            if s.dots {
                chart
                    .draw_series(s.points.iter().map(|&p| Circle::new(p, 3, c.filled())))
                    .map_err(|e| err(path, e))?
                    .label(s.name.clone())
                    .legend(move |(x, y)| Circle::new((x + 10, y), 3, c.filled()));
            } else {
                chart
                    .draw_series(LineSeries::new(s.points.iter().cloned(), c.stroke_width(2)))
                    .map_err(|e| err(path, e))?
                    .label(s.name.clone())
                    .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], c.stroke_width(2)));
            }
        }
        if series.len() > 1 || series.iter().any(|s| !s.name.is_empty()) {
            chart
                .configure_series_labels()
                .background_style(WHITE.mix(0.8))
                .border_style(BLACK)
                .label_font(("sans-serif", 14))
                .draw()
                .map_err(|e| err(path, e))?;
        }
        root.present().map_err(|e| err(path, e))?;
    }
    Raster { width: size.0, height: size.1, data: buf }.write_png(path)
}

/// The five product plots.
pub fn products(run_dir: &Path, cfg: &Config, p: &Products) -> Result<()> {
    let size = (cfg.products.plot_width_px, cfg.products.plot_height_px);
    let lc = &p.lightcurve;
    // down to 8 mag fainter than the peak: the faint tails would flatten the curve
    let faint = lc.abs_mag.iter().cloned().fold(DARK_MAG, f64::min) + 8.0;
    let pts: Vec<(f64, f64)> =
        (0..lc.time_s.len()).filter(|&i| lc.abs_mag[i] < DARK_MAG.min(faint)).map(|i| (lc.abs_mag[i], lc.height_m[i] / 1e3)).collect();
    line_chart(
        &run_dir.join("lightcurve.png"),
        size,
        "Light curve",
        "absolute magnitude",
        "height (km)",
        &[Series { name: String::new(), points: pts, color: PALETTE[0], dots: false }],
        true,
    )?;
    let d = &p.deceleration;
    line_chart(
        &run_dir.join("deceleration.png"),
        size,
        &format!("Deceleration (reference {} km)", cfg.products.deceleration_reference_height_m / 1e3),
        "lag behind the undecelerated body (m)",
        "height (km)",
        &[Series {
            name: String::new(),
            points: d[2].iter().zip(&d[1]).map(|(l, h)| (*l, h / 1e3)).collect(),
            color: PALETTE[1],
            dots: false,
        }],
        false,
    )?;
    let mut trails = vec![];
    for (j, &h) in cfg.products.trail_heights_m.iter().enumerate() {
        let pts: Vec<(f64, f64)> = (0..p.trail[0].len()).filter(|&i| p.trail[0][i] == h).map(|i| (p.trail[3][i], p.trail[5][i])).collect();
        if !pts.is_empty() {
            trails.push(Series { name: format!("{:.1} km", h / 1e3), points: pts, color: PALETTE[j % 6], dots: false });
        }
    }
    line_chart(
        &run_dir.join("trail.png"),
        size,
        "Trail intensity",
        "distance behind the leading grain (m)",
        "relative intensity",
        &trails,
        false,
    )?;
    let w = &p.wake.0;
    line_chart(
        &run_dir.join("wake.png"),
        size,
        &format!("Wake length ({:.0} % of the light)", cfg.products.wake_light_fraction * 100.0),
        "wake length (m)",
        "height (km)",
        &[Series {
            name: String::new(),
            points: w[2].iter().zip(&w[1]).map(|(l, h)| (*l, h / 1e3)).collect(),
            color: PALETTE[2],
            dots: false,
        }],
        false,
    )?;
    thi_image(&run_dir.join("thi_scan.png"), size, p)
}

/// Time–height intensity scan as an image: time to the right, height up,
/// colour = log10 intensity over 4 decades.
fn thi_image(path: &Path, size: (u32, u32), p: &Products) -> Result<()> {
    font();
    let (t, h, v) = (&p.thi[0], &p.thi[1], &p.thi[2]);
    let mut buf = vec![255u8; (size.0 * size.1 * 3) as usize];
    {
        let root = BitMapBackend::with_buffer(&mut buf, size).into_drawing_area();
        root.fill(&WHITE).map_err(|e| err(path, e))?;
        let (main, bar_area) = root.split_horizontally(size.0.saturating_sub(130));
        let (t0, t1) = range(t.iter().cloned());
        let (h0, h1) = range(h.iter().map(|x| x / 1e3));
        let mut chart = ChartBuilder::on(&main)
            .caption("Time-height intensity scan (log10 W, 4 decades)", ("sans-serif", 20))
            .margin(12)
            .x_label_area_size(45)
            .y_label_area_size(70)
            .build_cartesian_2d(t0..t1, h0..h1)
            .map_err(|e| err(path, e))?;
        chart.configure_mesh().x_desc("time (s)").y_desc("height (km)").label_style(("sans-serif", 14)).draw().map_err(|e| err(path, e))?;
        let vmax = v.iter().cloned().fold(0.0, f64::max);
        let times: Vec<f64> = {
            let mut x = t.clone();
            x.dedup();
            x
        };
        let dt = if times.len() > 1 { times[1] - times[0] } else { 0.01 };
        let dh = {
            let mut hs: Vec<f64> = h.iter().map(|x| x / 1e3).collect();
            hs.sort_by(f64::total_cmp);
            hs.dedup();
            if hs.len() > 1 {
                hs[1] - hs[0]
            } else {
                0.1
            }
        };
        if vmax > 0.0 {
            chart
                .draw_series((0..t.len()).filter(|&i| v[i] > 0.0).map(|i| {
                    let x = ((v[i] / vmax).log10() + 4.0) / 4.0;
                    let c = colormap(x);
                    let hk = h[i] / 1e3;
                    Rectangle::new(
                        [(t[i] - dt / 2.0, hk - dh / 2.0), (t[i] + dt / 2.0, hk + dh / 2.0)],
                        RGBColor(c[0], c[1], c[2]).filled(),
                    )
                }))
                .map_err(|e| err(path, e))?;
        }
        let top = if vmax > 0.0 { vmax.log10() } else { 0.0 };
        let bar = super::maps::ColourBar { lo: top - 4.0, hi: top, label: "log10 intensity (W)".into() };
        super::maps::draw_colour_bar(&bar_area, &bar, path)?;
        let top = if vmax > 0.0 { vmax.log10() } else { 0.0 };
        let bar = super::maps::ColourBar { lo: top - 4.0, hi: top, label: "log10 intensity (W)".into() };
        super::maps::draw_colour_bar(&bar_area, &bar, path)?;
        root.present().map_err(|e| err(path, e))?;
    }
    Raster { width: size.0, height: size.1, data: buf }.write_png(path)
}

/// The fit's picture: the observed points and the fitted light curve (height
/// against absolute magnitude), with L, τ and the RMS in the title.
pub fn fit(
    path: &Path,
    cfg: &Config,
    lc: &crate::products::LightCurve,
    obs: &crate::fit::Observation,
    b: &crate::fit::Evaluation,
) -> Result<()> {
    let model: Vec<(f64, f64)> = (0..lc.time_s.len())
        .filter(|&i| lc.abs_mag[i] < crate::products::DARK_MAG)
        .map(|i| (lc.abs_mag[i], lc.height_m[i] / 1e3))
        .collect();
    let observed_pts: Vec<(f64, f64)> = obs.abs_mag.iter().zip(&obs.height_m).map(|(m, h)| (*m, h / 1e3)).collect();
    line_chart(
        path,
        (cfg.products.plot_width_px, cfg.products.plot_height_px),
        &format!("Fit: L = {:.3e} J/kg, tau = {:.4}, RMS = {:.3} mag", b.heat_of_ablation_J_kg, b.luminous_efficiency, b.rms_mag),
        "absolute magnitude",
        "height (km)",
        &[
            Series { name: "observed".into(), points: observed_pts, color: PALETTE[5], dots: true },
            Series { name: "fitted".into(), points: model, color: PALETTE[1], dots: false },
        ],
        true,
    )
}
