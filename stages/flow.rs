//! The stationary flow solution (Sects. 3.1, 3.3) for `aggregate.parquet` in
//! `--run-dir` or for one sphere → grain_loads.parquet (+ view factors), JSON.
#![allow(non_snake_case)]
use clap::Parser;
use dustball::cli::{exit_on_error, spinner, CommonArgs};
use dustball::stage::flow::{run, Request};

#[derive(Parser)]
#[command(name = "dustball-flow", about = "Free-molecular flow (and view factors) over the aggregate or one sphere; flow along +x")]
struct Args {
    #[command(flatten)]
    common: CommonArgs,
    /// Height (m): free stream from the config's atmosphere, speed from --speed-m-s or trajectory.initial_speed_m_s.
    #[arg(long)]
    height_m: Option<f64>,
    /// Free-stream speed (m/s).
    #[arg(long)]
    speed_m_s: Option<f64>,
    /// Free-stream temperature (K), with --speed-m-s and --number-density-m3.
    #[arg(long = "temperature-K")]
    temperature_K: Option<f64>,
    /// Free-stream N2 number density (m^-3).
    #[arg(long)]
    number_density_m3: Option<f64>,
    /// Temperature of every grain (K). Default: thermal.initial_temperature_K.
    #[arg(long = "wall-temperature-K")]
    wall_temperature_K: Option<f64>,
    /// Simulated molecules (default flow.molecules).
    #[arg(long)]
    molecules: Option<u64>,
    /// A single sphere of this radius (m) instead of the aggregate.
    #[arg(long)]
    sphere_radius_m: Option<f64>,
    /// Also compute the view factors (radiation.rays_per_grain rays per grain).
    #[arg(long)]
    view_factors: bool,
    /// Rays per grain of the view factors (default radiation.rays_per_grain).
    #[arg(long)]
    rays_per_grain: Option<u64>,
}

fn main() {
    let a = Args::parse();
    let cfg = exit_on_error(a.common.load());
    let req = Request {
        height_m: a.height_m,
        speed_m_s: a.speed_m_s,
        temperature_K: a.temperature_K,
        number_density_m3: a.number_density_m3,
        wall_temperature_K: a.wall_temperature_K,
        molecules: a.molecules,
        sphere_radius_m: a.sphere_radius_m,
        view_factors: a.view_factors,
        rays_per_grain: a.rays_per_grain,
    };
    let pb = spinner("solving the flow");
    let out = exit_on_error(run(&cfg, &a.common.run_dir, &req));
    pb.finish_and_clear();
    println!("{}", serde_json::to_string_pretty(&out).expect("json"));
}
