//! Stage 1: build the grain aggregate → aggregate.parquet, aggregate.png.
use clap::Parser;
use dustball::aggregate::mass::{estimated_grains, mean_grain_mass, BUILD_BYTES_PER_GRAIN, BUILD_SECONDS_PER_GRAIN};
use dustball::cli::{exit_on_error, CommonArgs};

#[derive(Parser)]
#[command(name = "dustball-aggregate", about = "Build the dustball aggregate (Sect. 2.3)")]
struct Args {
    #[command(flatten)]
    common: CommonArgs,
}

fn main() {
    let args = Args::parse();
    let cfg = exit_on_error(args.common.load());
    // the size is known before anything is allocated (the config check refuses
    // more than aggregate.max_grains); say it, with the memory and an ETA
    let n = estimated_grains(&cfg.aggregate);
    eprintln!(
        "dustball-aggregate: about {:.0} grains (m_Met {} kg / mean grain mass {} kg), about {:.0} MB, \
         about {:.0} s per build on 2 cores",
        n,
        dustball::config::num(cfg.aggregate.mass_kg),
        dustball::config::num(mean_grain_mass(&cfg.aggregate)),
        n * BUILD_BYTES_PER_GRAIN / 1e6,
        (n * BUILD_SECONDS_PER_GRAIN).max(0.1)
    );
    let pb = indicatif::ProgressBar::new(n.ceil() as u64);
    pb.set_style(
        indicatif::ProgressStyle::with_template("{elapsed_precise} [{bar:30}] {pos}/{len} grains, ETA {eta} {msg}").expect("template"),
    );
    let progress = |build: u32, k: usize| {
        pb.set_message(format!("(build {build})"));
        pb.set_position(k as u64);
    };
    let summary = exit_on_error(dustball::stage::aggregate::run(&cfg, &args.common.run_dir, &progress));
    pb.finish_and_clear();
    println!("{}", serde_json::to_string_pretty(&summary).expect("json"));
}
