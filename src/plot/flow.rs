//! The per-grain heat flux on the aggregate: a side view (left) and a cut
//! through the middle (right, grains with |y − ȳ| < 2 mean radii), flow from
//! left to right (+x), z up. Colour: the grain's heat-transfer coefficient
//! q_i / (½ρU³ π r_i²) on a fixed scale from 0 (dark) to 1.2 (bright), the
//! labelled colour bar on the right, axes in mm from the centre; a fully exposed grain in hypersonic flow is near 1.

use crate::error::Result;
use crate::flow::FlowSolution;
use std::f64::consts::PI;
use std::path::Path;

/// Upper end of the colour scale.
pub const HEAT_SCALE_MAX: f64 = 1.2;

pub fn write_heat_cut(path: &Path, centres: &[[f64; 3]], radii: &[f64], sol: &FlowSolution, size: u32) -> Result<()> {
    use super::maps::{panels, spheres, ColourBar, Frame, Panel};
    let n = centres.len();
    let e = sol.free_stream.energy_flux();
    let coeff: Vec<f64> = (0..n).map(|i| sol.heat_W[i] / (e * PI * radii[i] * radii[i])).collect();
    let mean = |k: usize| if n == 0 { 0.0 } else { centres.iter().map(|c| c[k]).sum::<f64>() / n as f64 };
    let (cx, cy, cz) = (mean(0), mean(1), mean(2));
    let extent_mm = centres.iter().zip(radii).map(|(p, r)| (p[0] - cx).abs().max((p[2] - cz).abs()) + r).fold(1e-9, f64::max) * 1e3 * 1.05;
    let r_mean = if n == 0 { 0.0 } else { radii.iter().sum::<f64>() / n as f64 };
    // back to front along y, so that the nearer grains are drawn over the farther ones
    let mut order: Vec<usize> = (0..n).collect();
    order.sort_by(|&a, &b| centres[b][1].total_cmp(&centres[a][1]));
    let bar = ColourBar { lo: 0.0, hi: HEAT_SCALE_MAX, label: "q / (rho U^3 pi r^2 / 2)  (-)".into() };
    let item = |i: usize| ((centres[i][0] - cx) * 1e3, (centres[i][2] - cz) * 1e3, radii[i] * 1e3, bar.t(coeff[i]));
    let side = |f: &Frame| spheres(f, order.iter().map(|&i| item(i)));
    let cut = |f: &Frame| spheres(f, order.iter().filter(|&&i| (centres[i][1] - cy).abs() <= 2.0 * r_mean).map(|&i| item(i)));
    panels(
        path,
        (2 * size + 130, size),
        "Grain heat-transfer coefficient (flow +x)",
        "x (mm)",
        "z (mm)",
        (-extent_mm, extent_mm),
        (-extent_mm, extent_mm),
        &[Panel { caption: "side view", draw: &side }, Panel { caption: "cut |y - y_c| < 2 mean radii", draw: &cut }],
        &bar,
    )
}
