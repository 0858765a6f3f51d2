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
}

fn main() {
    let args = Args::parse();
    let cfg = exit_on_error(args.common.load());
    match args.what {
        What::Aggregate { grains, repeat } => {
            let m_grain_mean = 4.1e-10; // about the mean of the draconid96 power law
            println!("| target grains | grains | builds | porosity | wall time (s) | time per grain per build (µs) |");
            println!("|---|---|---|---|---|---|");
            for n in grains {
                let mut c = cfg.clone();
                c.aggregate.mass_kg = n as f64 * m_grain_mean * c.aggregate.mass_kg / 1.35e-5 / (c.aggregate.mass_kg / 1.35e-5);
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
