//! Stage 1: build the grain aggregate → aggregate.parquet, aggregate.png.
use clap::Parser;
use dustball::cli::{exit_on_error, spinner, CommonArgs};

#[derive(Parser)]
#[command(name = "dustball-aggregate", about = "Build the dustball aggregate (Sect. 2.3)")]
struct Args {
    #[command(flatten)]
    common: CommonArgs,
}

fn main() {
    let args = Args::parse();
    let cfg = exit_on_error(args.common.load());
    let pb = spinner("building the aggregate");
    let progress = |build: u32, n: usize| pb.set_message(format!("build {build}: {n} grains"));
    let summary = exit_on_error(dustball::aggregate::run(&cfg, &args.common.run_dir, &progress));
    pb.finish_and_clear();
    println!("{}", serde_json::to_string_pretty(&summary).expect("json"));
}
