//! The per-grain heat flux on the aggregate: a side view (left) and a cut
//! through the middle (right, grains with |y − ȳ| < 2 mean radii), flow from
//! left to right (+x), z up. Colour: the grain's heat-transfer coefficient
//! q_i / (½ρU³ π r_i²) on a fixed scale from 0 (dark) to 1.2 (bright), the
//! bar along the bottom; a fully exposed grain in hypersonic flow is near 1.

use super::raster::{colormap, Raster};
use crate::error::Result;
use crate::flow::FlowSolution;
use std::f64::consts::PI;
use std::path::Path;

/// Upper end of the colour scale.
pub const HEAT_SCALE_MAX: f64 = 1.2;

pub fn write_heat_cut(path: &Path, centres: &[[f64; 3]], radii: &[f64], sol: &FlowSolution, size: u32) -> Result<()> {
    let n = centres.len();
    let e = sol.free_stream.energy_flux();
    let coeff: Vec<f64> = (0..n).map(|i| sol.heat_W[i] / (e * PI * radii[i] * radii[i])).collect();
    let mean = |k: usize| centres.iter().map(|c| c[k]).sum::<f64>() / n as f64;
    let (cx, cy, cz) = (mean(0), mean(1), mean(2));
    let extent = centres.iter().zip(radii).map(|(p, r)| (p[0] - cx).abs().max((p[2] - cz).abs()) + r).fold(1e-12, f64::max);
    let bar = 40;
    let mut img = Raster::new(2 * size, size + bar, [255, 255, 255]);
    let scale = 0.45 * size as f64 / extent;
    let r_mean = radii.iter().sum::<f64>() / n as f64;
    let mut order: Vec<usize> = (0..n).collect();
    order.sort_by(|&a, &b| centres[b][1].total_cmp(&centres[a][1]));
    for (panel, cut) in [(0u32, false), (1u32, true)] {
        for &i in &order {
            let p = centres[i];
            if cut && (p[1] - cy).abs() > 2.0 * r_mean {
                continue;
            }
            let x = (panel * size) as f64 + 0.5 * size as f64 + (p[0] - cx) * scale;
            let y = 0.5 * size as f64 - (p[2] - cz) * scale;
            img.sphere(x, y, (radii[i] * scale).max(0.7), colormap(coeff[i] / HEAT_SCALE_MAX));
        }
    }
    for x in 0..2 * size {
        let c = colormap(x as f64 / (2 * size - 1) as f64);
        for y in size + 10..size + bar - 8 {
            img.put(x as i64, y as i64, c);
        }
    }
    img.write_png(path)
}
