//! `dustball-flow`: one stationary flow solution (and optionally the view
//! factors) for the aggregate of a run directory or for a single sphere, as
//! the coupling loop of Sect. 3.3 computes it, usable on its own.

use crate::config::Config;
use crate::error::{Error, Result};
use crate::flow::{projected_area, solve, sphere_area, FlowSolution, FreeStream};
use crate::geometry::grid::SphereGrid;
use crate::io::schema::{GRAIN_LOADS, VIEW_FACTORS, VIEW_FACTOR_GRAINS};
use crate::io::{write_named, ArtifactMeta, ColumnData};
use crate::radiation::{view_factors, ViewFactors};
use serde_json::json;
use std::f64::consts::PI;
use std::path::Path;

/// The config sections `dustball-flow` reads.
pub const SECTIONS: &[&str] = &["flow", "radiation", "atmosphere", "trajectory", "thermal", "material"];

/// What the command line asks for.
#[derive(Debug, Clone, Default)]
pub struct Request {
    pub height_m: Option<f64>,
    pub speed_m_s: Option<f64>,
    pub temperature_K: Option<f64>,
    pub number_density_m3: Option<f64>,
    pub wall_temperature_K: Option<f64>,
    pub molecules: Option<u64>,
    pub sphere_radius_m: Option<f64>,
    pub view_factors: bool,
    pub rays_per_grain: Option<u64>,
}

fn positive(flag: &str, v: Option<f64>) -> Result<()> {
    match v {
        Some(x) if !(x.is_finite() && x > 0.0) => Err(Error::Usage(format!("{flag} {x}: must be a finite number > 0"))),
        _ => Ok(()),
    }
}

/// The free stream of the request: the atmosphere at `--height-m` (speed from
/// `--speed-m-s` or `trajectory.initial_speed_m_s`), or the state given.
pub fn free_stream(cfg: &Config, req: &Request) -> Result<FreeStream> {
    for (f, v) in [
        ("--height-m", req.height_m),
        ("--speed-m-s", req.speed_m_s),
        ("--temperature-K", req.temperature_K),
        ("--number-density-m3", req.number_density_m3),
        ("--wall-temperature-K", req.wall_temperature_K),
        ("--sphere-radius-m", req.sphere_radius_m),
    ] {
        positive(f, v)?;
    }
    if let Some(h) = req.height_m {
        if req.temperature_K.is_some() || req.number_density_m3.is_some() {
            return Err(Error::Usage(
                "--height-m takes the temperature and density from the atmosphere: drop --temperature-K and --number-density-m3".into(),
            ));
        }
        let air = crate::atmosphere::nrlmsise00(&cfg.atmosphere, h)?;
        let u = req.speed_m_s.unwrap_or(cfg.trajectory.initial_speed_m_s);
        return Ok(FreeStream::from_air(&air, u));
    }
    match (req.speed_m_s, req.temperature_K, req.number_density_m3) {
        (Some(u), Some(t), Some(n)) => Ok(FreeStream::n2(u, n, t)),
        _ => Err(Error::Usage(
            "give --height-m H (atmosphere from the config), or all of --speed-m-s, --temperature-K and --number-density-m3".into(),
        )),
    }
}

/// Solves, writes `grain_loads.parquet` (and the view-factor tables), and
/// returns the summary printed as JSON.
pub fn run(cfg: &Config, run_dir: &Path, req: &Request) -> Result<serde_json::Value> {
    let fs = free_stream(cfg, req)?;
    if req.molecules == Some(0) {
        return Err(Error::Usage("--molecules 0: must be >= 1".into()));
    }
    let mut flow_cfg = cfg.flow.clone();
    if let Some(m) = req.molecules {
        flow_cfg.molecules = m.max(flow_cfg.batches as u64);
    }
    let (ids, centres, radii, input) = match req.sphere_radius_m {
        Some(r) => (vec![0u32], vec![[0.0; 3]], vec![r], None),
        None => {
            let path = run_dir.join("aggregate.parquet");
            let g = crate::aggregate::read_aggregate(&path)?;
            if g.id.is_empty() {
                return Err(Error::input(&path, "the aggregate has no grains"));
            }
            (g.id, g.position, g.radius, Some(path))
        }
    };
    let wall = req.wall_temperature_K.unwrap_or_else(|| crate::thermal::initial_temperature_K(cfg));
    let walls = vec![wall; ids.len()];
    let grid = SphereGrid::new(&centres, &radii);
    // "auto" picks by the Knudsen number; DSMC also reports its own statistics
    let choice = crate::flow::choose_solver(&flow_cfg, &grid, &fs);
    let requested = flow_cfg.solver;
    if requested == crate::config::FlowSolver::Auto {
        flow_cfg.solver = choice.solver;
    }
    let (sol, dsmc_stats) = if flow_cfg.solver == crate::config::FlowSolver::Dsmc {
        let (s, st) = crate::flow::dsmc::Dsmc::from_config(&flow_cfg).solve(&grid, &walls, &fs)?;
        (s, Some(st))
    } else {
        (solve(&flow_cfg, &grid, &walls, &fs)?, None)
    };
    let area = match req.sphere_radius_m {
        Some(r) => sphere_area(r),
        None => projected_area(&grid, 1024),
    };
    let mut meta = ArtifactMeta::new("dustball-flow", cfg, SECTIONS, Some(flow_cfg.seed));
    if let Some(p) = &input {
        meta.inputs.insert("aggregate.parquet".into(), crate::io::file_hash(p)?);
    }
    meta.extra.insert("solver".into(), flow_cfg.solver.name().into());
    meta.extra.insert("speed_m_s".into(), fs.speed_m_s.to_string());
    meta.extra.insert("number_density_m3".into(), fs.number_density_m3.to_string());
    meta.extra.insert("temperature_K".into(), fs.temperature_K.to_string());
    write_grain_loads(&run_dir.join(GRAIN_LOADS.file), &ids, &sol, &walls, &meta)?;
    if input.is_some() {
        crate::plot::flow::write_heat_cut(&run_dir.join("grain_heat.png"), &centres, &radii, &sol, 800)?;
    }

    let q = fs.dynamic_pressure() * area;
    let e = fs.energy_flux() * area;
    let mut out = json!({
        "solver": flow_cfg.solver.name(),
        "grains": ids.len(),
        "free_stream": {
            "speed_m_s": fs.speed_m_s,
            "number_density_m3": fs.number_density_m3,
            "temperature_K": fs.temperature_K,
            "density_kg_m3": fs.density(),
            "speed_ratio": fs.speed_ratio(),
            "molecular_mass_kg": fs.molecular_mass_kg,
        },
        "wall_temperature_K": wall,
        "molecules": sol.molecules,
        "interactions": sol.interactions,
        "trapped": sol.trapped,
        "force_N": sol.total_force_N,
        "force_err_N": sol.total_force_err_N,
        "heat_W": sol.total_heat_W,
        "heat_err_W": sol.total_heat_err_W,
        "reference_area_m2": area,
        "drag_coefficient": sol.total_force_N[0] / q,
        "drag_coefficient_err": sol.total_force_err_N[0] / q,
        "heat_transfer_coefficient": sol.total_heat_W / e,
        "heat_transfer_coefficient_err": sol.total_heat_err_W / e,
        "wall_time_s": sol.wall_time_s,
        "grain_loads": run_dir.join(GRAIN_LOADS.file),
        "requested_solver": requested.name(),
        "knudsen_number": choice.knudsen_number,
        "estimated_collision_error": choice.estimated_collision_error,
    });
    if let Some(st) = dsmc_stats {
        out["dsmc"] = serde_json::to_value(st).expect("json");
    }
    if req.sphere_radius_m.is_some() {
        let (d, h) = crate::flow::analytic::sphere_coefficients(&fs, wall);
        out["closed_form"] = json!({"drag_coefficient": d, "heat_transfer_coefficient": h});
    }
    if req.view_factors {
        let rays = req.rays_per_grain.unwrap_or(cfg.radiation.rays_per_grain).max(1);
        let vf = view_factors(&grid, rays, cfg.radiation.seed);
        let mut vmeta = ArtifactMeta::new("dustball-flow", cfg, SECTIONS, Some(cfg.radiation.seed));
        vmeta.inputs = meta.inputs.clone();
        write_view_factors(run_dir, &ids, &radii, &vf, &vmeta)?;
        let mean_escape = vf.escape.iter().sum::<f64>() / vf.len() as f64;
        out["view_factors"] = json!({
            "rays_per_grain": rays,
            "nonzeros": vf.nonzeros(),
            "mean_escape_fraction": mean_escape,
            "wall_time_s": vf.wall_time_s,
            "file": run_dir.join(VIEW_FACTORS.file),
        });
    }
    Ok(out)
}

/// Writes `grain_loads.parquet`.
pub fn write_grain_loads(path: &Path, ids: &[u32], sol: &FlowSolution, wall_K: &[f64], meta: &ArtifactMeta) -> Result<()> {
    let col = |k: usize| ColumnData::F64(sol.force_N.iter().map(|f| f[k]).collect());
    let err = |k: usize| ColumnData::F64(sol.force_err_N.iter().map(|f| f[k]).collect());
    let cols = vec![
        ("grain_id", ColumnData::U32(ids.to_vec())),
        ("fx_N", col(0)),
        ("fy_N", col(1)),
        ("fz_N", col(2)),
        ("heat_W", ColumnData::F64(sol.heat_W.clone())),
        ("hits", ColumnData::I64(sol.hits.iter().map(|&h| h as i64).collect())),
        ("fx_err_N", err(0)),
        ("fy_err_N", err(1)),
        ("fz_err_N", err(2)),
        ("heat_err_W", ColumnData::F64(sol.heat_err_W.clone())),
        ("wall_temperature_K", ColumnData::F64(wall_K.to_vec())),
    ];
    write_named(path, &GRAIN_LOADS, cols, meta)
}

/// Writes `view_factors.parquet` and `view_factor_grains.parquet`.
pub fn write_view_factors(run_dir: &Path, ids: &[u32], radii: &[f64], vf: &ViewFactors, meta: &ArtifactMeta) -> Result<()> {
    let mut from = Vec::with_capacity(vf.nonzeros());
    let mut to = Vec::with_capacity(vf.nonzeros());
    let mut value = Vec::with_capacity(vf.nonzeros());
    let mut err = Vec::with_capacity(vf.nonzeros());
    for i in 0..vf.len() {
        for (j, f) in vf.row(i) {
            from.push(ids[i]);
            to.push(ids[j as usize]);
            value.push(f);
            err.push(vf.error(f));
        }
    }
    write_named(
        &run_dir.join(VIEW_FACTORS.file),
        &VIEW_FACTORS,
        vec![
            ("from_grain_id", ColumnData::U32(from)),
            ("to_grain_id", ColumnData::U32(to)),
            ("view_factor", ColumnData::F64(value)),
            ("view_factor_err", ColumnData::F64(err)),
        ],
        meta,
    )?;
    write_named(
        &run_dir.join(VIEW_FACTOR_GRAINS.file),
        &VIEW_FACTOR_GRAINS,
        vec![
            ("grain_id", ColumnData::U32(ids.to_vec())),
            ("area_m2", ColumnData::F64(radii.iter().map(|r| 4.0 * PI * r * r).collect())),
            ("escape_fraction", ColumnData::F64(vf.escape.clone())),
            ("buried_fraction", ColumnData::F64(vf.buried.clone())),
        ],
        meta,
    )
}
