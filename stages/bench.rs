//! Benchmarks of stages and kernels on fixed inputs. `make bench` runs them;
//! the figures go into docs/benchmarks.md.
use clap::{Parser, Subcommand};
use dustball::cli::{exit_on_error, CommonArgs};
use std::time::Instant;

#[derive(Parser)]
#[command(name = "dustball-bench", about = "Benchmarks")]
struct Args {
    #[command(flatten)]
    common: CommonArgs,
    #[command(subcommand)]
    what: What,
}

#[derive(Subcommand)]
enum What {
    /// The aggregate builder at about 2k, 8k, 35k and 140k grains (mass scaled from the config).
    Aggregate {
        /// Grain counts to aim at (approximate).
        #[arg(long, value_delimiter = ',', default_value = "2000,8000,35000,140000")]
        grains: Vec<usize>,
        /// Repetitions per size (the fastest is reported).
        #[arg(long, default_value_t = 1)]
        repeat: usize,
    },
    /// Why the sampling radius is calibrated: porosity of one build with r_s = r_Met
    /// (Eq. 9), and the hull of the centres against the hull of the grains.
    PorosityDefinitions,
}

fn main() {
    let args = Args::parse();
    let cfg = exit_on_error(args.common.load());
    match args.what {
        What::PorosityDefinitions => {
            use dustball::aggregate::mass::meteoroid_radius;
            use dustball::geometry::hull::{hull_volume, sphere_union_hull_volume};
            let a = &cfg.aggregate;
            let r_met = meteoroid_radius(a.mass_kg, cfg.material.grain_density_kg_m3, a.porosity);
            let agg = exit_on_error(dustball::aggregate::build_once(&cfg, r_met, &|_| {}));
            let solid: f64 = agg.mass.iter().sum::<f64>() / cfg.material.grain_density_kg_m3;
            let v_centres = hull_volume(&agg.position).unwrap_or(0.0);
            let v_grains = sphere_union_hull_volume(&agg.position, &agg.radius, 100).unwrap_or(0.0);
            println!("r_Met (Eq. 9) = {r_met:.4e} m, {} grains", agg.len());
            println!("porosity with r_s = r_Met, hull of the grains: {:.4}", 1.0 - solid / v_grains);
            println!("porosity with r_s = r_Met, hull of the centres: {:.4}", 1.0 - solid / v_centres);
            println!("hull of centres / hull of grains: {:.4}", v_centres / v_grains);
        }
        What::Aggregate { grains, repeat } => {
            let a = &cfg.aggregate;
            // mean grain mass of Eq. 7: ∫ m·m^-s dm / ∫ m^-s dm
            let m_grain_mean = dustball::aggregate::mass::power_law_norm(a.grain_mass_min_kg, a.grain_mass_max_kg, a.power_law_index - 1.0)
                / dustball::aggregate::mass::power_law_norm(a.grain_mass_min_kg, a.grain_mass_max_kg, a.power_law_index);
            println!("| target grains | grains | builds | porosity | wall time (s) | time per grain per build (µs) |");
            println!("|---|---|---|---|---|---|");
            for n in grains {
                let mut c = cfg.clone();
                c.aggregate.mass_kg = n as f64 * m_grain_mean;
                let mut best = f64::INFINITY;
                let mut last = None;
                for _ in 0..repeat {
                    let t0 = Instant::now();
                    let agg = exit_on_error(dustball::aggregate::build(&c, &|_, _| {}));
                    best = best.min(t0.elapsed().as_secs_f64());
                    last = Some(agg);
                }
                let agg = last.expect("ran");
                println!(
                    "| {n} | {} | {} | {:.4} | {:.3} | {:.2} |",
                    agg.len(),
                    agg.builds,
                    agg.porosity,
                    best,
                    best / agg.len() as f64 / agg.builds as f64 * 1e6
                );
            }
        }
    }
}
