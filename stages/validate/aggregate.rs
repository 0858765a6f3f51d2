//! `dustball-validate`: porosity-definitions.
#![allow(clippy::too_many_arguments)]

use dustball::cli::exit_on_error;
#[allow(unused_imports)]
use std::time::Instant;

/// Why the sampling radius is calibrated: porosity of one build with r_s = r_Met
/// (Eq. 9), and the hull of the centres against the hull of the grains.
pub fn porosity_definitions(cfg: &dustball::Config) {
    use dustball::aggregate::mass::meteoroid_radius;
    use dustball::geometry::hull::{hull_volume, sphere_union_hull_volume};
    let a = &cfg.aggregate;
    let r_met = meteoroid_radius(a.mass_kg, cfg.material.grain_density_kg_m3, a.porosity);
    let agg = exit_on_error(dustball::aggregate::build_once(cfg, r_met, &|_| {}));
    let solid: f64 = agg.mass.iter().sum::<f64>() / cfg.material.grain_density_kg_m3;
    let v_centres = hull_volume(&agg.position).unwrap_or(0.0);
    let v_grains = sphere_union_hull_volume(&agg.position, &agg.radius, 100).unwrap_or(0.0);
    println!("r_Met (Eq. 9) = {r_met:.4e} m, {} grains", agg.len());
    println!("porosity with r_s = r_Met, hull of the grains: {:.4}", 1.0 - solid / v_grains);
    println!("porosity with r_s = r_Met, hull of the centres: {:.4}", 1.0 - solid / v_centres);
    println!("hull of centres / hull of grains: {:.4}", v_centres / v_grains);
}
