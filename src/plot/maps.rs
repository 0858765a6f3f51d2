//! Colour maps with axes and a labelled colour bar: pictures of grains
//! (temperature cut, heat flux) and binned maps (number density). Every
//! colour picture has axes in physical units (a length scale) and a colour
//! bar with numbers and a unit (`docs/artifacts.md`).

use super::charts::{font, plot_err};
use super::raster::{colormap, Raster};
use crate::error::Result;
use plotters::coord::Shift;
use plotters::prelude::*;
use std::path::Path;

/// Pixel size and data ranges of one panel's plotting area.
#[derive(Debug, Clone, Copy)]
pub struct Frame {
    pub width: u32,
    pub height: u32,
    pub x: (f64, f64),
    pub y: (f64, f64),
}

impl Frame {
    /// Pixel coordinates (origin top left) of a data point.
    pub fn px(&self, x: f64, y: f64) -> (f64, f64) {
        ((x - self.x.0) / (self.x.1 - self.x.0) * self.width as f64, (self.y.1 - y) / (self.y.1 - self.y.0) * self.height as f64)
    }
    /// Pixels per data unit along x.
    pub fn scale(&self) -> f64 {
        self.width as f64 / (self.x.1 - self.x.0)
    }
}

/// A colour bar: the colour map from `lo` (t = 0) to `hi` (t = 1), with its label (and unit).
#[derive(Debug, Clone)]
pub struct ColourBar {
    pub lo: f64,
    pub hi: f64,
    pub label: String,
}

impl ColourBar {
    /// Position of a value on the bar, clamped to [0, 1].
    pub fn t(&self, v: f64) -> f64 {
        if self.hi > self.lo {
            ((v - self.lo) / (self.hi - self.lo)).clamp(0.0, 1.0)
        } else {
            0.5
        }
    }
}

/// One panel: its caption and how to draw it into a frame.
pub struct Panel<'a> {
    pub caption: &'a str,
    pub draw: &'a dyn Fn(&Frame) -> Raster,
}

const BAR_WIDTH: u32 = 130;

/// Draws a colour bar into `area`.
pub fn draw_colour_bar(area: &DrawingArea<BitMapBackend<'_>, Shift>, bar: &ColourBar, path: &Path) -> Result<()> {
    let (lo, hi) = if bar.hi > bar.lo { (bar.lo, bar.hi) } else { (bar.lo - 0.5, bar.lo + 0.5) };
    let mut chart = ChartBuilder::on(area)
        .margin_top(40)
        .margin_bottom(55)
        .margin_right(8)
        .y_label_area_size(0)
        .right_y_label_area_size(75)
        .build_cartesian_2d(0.0..1.0, lo..hi)
        .map_err(|e| plot_err(path, e))?
        .set_secondary_coord(0.0..1.0, lo..hi);
    chart.configure_mesh().disable_mesh().disable_x_axis().disable_y_axis().draw().map_err(|e| plot_err(path, e))?;
    chart
        .configure_secondary_axes()
        .y_desc(bar.label.as_str())
        .label_style(("sans-serif", 13))
        .axis_desc_style(("sans-serif", 14))
        .draw()
        .map_err(|e| plot_err(path, e))?;
    let steps = 200;
    chart
        .draw_series((0..steps).map(|k| {
            let a = lo + (hi - lo) * k as f64 / steps as f64;
            let b = lo + (hi - lo) * (k + 1) as f64 / steps as f64;
            let c = colormap((k as f64 + 0.5) / steps as f64);
            Rectangle::new([(0.0, a), (1.0, b)], RGBColor(c[0], c[1], c[2]).filled())
        }))
        .map_err(|e| plot_err(path, e))?;
    chart.draw_series(std::iter::once(Rectangle::new([(0.0, lo), (1.0, hi)], BLACK.stroke_width(1)))).map_err(|e| plot_err(path, e))?;
    Ok(())
}

/// Panels side by side over the same data ranges (`x`, `y`, widened to equal
/// scales on both axes), each with axes, and one colour bar on the right.
#[allow(clippy::too_many_arguments)]
pub fn panels(
    path: &Path,
    size: (u32, u32),
    title: &str,
    x_label: &str,
    y_label: &str,
    x: (f64, f64),
    y: (f64, f64),
    panels: &[Panel],
    bar: &ColourBar,
) -> Result<()> {
    font();
    let mut buf = vec![255u8; (size.0 * size.1 * 3) as usize];
    {
        let root = BitMapBackend::with_buffer(&mut buf, size).into_drawing_area();
        root.fill(&WHITE).map_err(|e| plot_err(path, e))?;
        let root = root.titled(title, ("sans-serif", 20)).map_err(|e| plot_err(path, e))?;
        let (main, bar_area) = root.split_horizontally(size.0.saturating_sub(BAR_WIDTH));
        let areas = main.split_evenly((1, panels.len().max(1)));
        for (area, panel) in areas.iter().zip(panels) {
            let build = |xr: (f64, f64), yr: (f64, f64)| {
                ChartBuilder::on(area)
                    .caption(panel.caption, ("sans-serif", 16))
                    .margin(10)
                    .x_label_area_size(45)
                    .y_label_area_size(65)
                    .build_cartesian_2d(xr.0..xr.1, yr.0..yr.1)
            };
            // equal scales: widen the shorter range to the plotting area's shape
            let (w, h) = build(x, y).map_err(|e| plot_err(path, e))?.plotting_area().dim_in_pixel();
            let (sx, sy) = ((x.1 - x.0) / w as f64, (y.1 - y.0) / h as f64);
            let s = sx.max(sy);
            let (cx, cy) = (0.5 * (x.0 + x.1), 0.5 * (y.0 + y.1));
            let xr = (cx - 0.5 * s * w as f64, cx + 0.5 * s * w as f64);
            let yr = (cy - 0.5 * s * h as f64, cy + 0.5 * s * h as f64);
            area.fill(&WHITE).map_err(|e| plot_err(path, e))?;
            let mut chart = build(xr, yr).map_err(|e| plot_err(path, e))?;
            chart
                .configure_mesh()
                .disable_mesh()
                .x_desc(x_label)
                .y_desc(y_label)
                .label_style(("sans-serif", 13))
                .draw()
                .map_err(|e| plot_err(path, e))?;
            let frame = Frame { width: w, height: h, x: xr, y: yr };
            let img = (panel.draw)(&frame);
            if let Some(el) = BitMapElement::with_owned_buffer((xr.0, yr.1), (w, h), img.data) {
                chart.draw_series(std::iter::once(el)).map_err(|e| plot_err(path, e))?;
            }
        }
        draw_colour_bar(&bar_area, bar, path)?;
        root.present().map_err(|e| plot_err(path, e))?;
    }
    Raster { width: size.0, height: size.1, data: buf }.write_png(path)
}

/// Spheres (x, y centre in data units, radius) drawn into a frame, coloured
/// by `t` in [0, 1], later ones over earlier ones.
pub fn spheres(frame: &Frame, items: impl Iterator<Item = (f64, f64, f64, f64)>) -> Raster {
    let mut img = Raster::new(frame.width, frame.height, [255, 255, 255]);
    for (x, y, r, t) in items {
        let (px, py) = frame.px(x, y);
        img.sphere(px, py, (r * frame.scale()).max(0.7), colormap(t));
    }
    img
}
