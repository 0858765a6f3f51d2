//! Picture of the aggregate like Fig. 3a: side view, flow from left to right
//! (+x), z up, grains coloured by depth (y; near grains bright).

use super::raster::{colormap, Raster};
use crate::aggregate::Aggregate;
use crate::error::Result;
use std::path::Path;

pub fn write_png(path: &Path, agg: &Aggregate, size: u32) -> Result<()> {
    let mut img = Raster::new(size, size, [255, 255, 255]);
    let extent = agg.position.iter().zip(&agg.radius).map(|(p, r)| p[0].abs().max(p[2].abs()) + r).fold(1e-12, f64::max);
    let scale = 0.45 * size as f64 / extent;
    let (ymin, ymax) = agg.position.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), p| (a.min(p[1]), b.max(p[1])));
    let mut order: Vec<usize> = (0..agg.len()).collect();
    // painter's algorithm: far (large y) first, viewer at y = −∞
    order.sort_by(|&a, &b| agg.position[b][1].total_cmp(&agg.position[a][1]));
    for i in order {
        let p = agg.position[i];
        let t = if ymax > ymin { (ymax - p[1]) / (ymax - ymin) } else { 1.0 };
        let cx = 0.5 * size as f64 + p[0] * scale;
        let cy = 0.5 * size as f64 - p[2] * scale;
        img.sphere(cx, cy, agg.radius[i] * scale, colormap(t));
    }
    img.write_png(path)
}
