//! Stage 3: separated.parquet → tracks.parquet and the meteor products.
use clap::Parser;
use dustball::cli::{exit_on_error, CommonArgs};

#[derive(Parser)]
#[command(name = "dustball-ablate", about = "Ablation of the separated grains and the meteor products (Sect. 5)")]
struct Args {
    #[command(flatten)]
    common: CommonArgs,
}

fn main() {
    let args = Args::parse();
    let cfg = exit_on_error(args.common.load());
    let pb = indicatif::ProgressBar::new(0);
    pb.set_style(indicatif::ProgressStyle::with_template("{bar:40} {pos}/{len} grains  {elapsed_precise} (eta {eta})").expect("template"));
    let tick = || pb.inc(1);
    let total = |n: usize| pb.set_length(n as u64);
    let summary = exit_on_error(dustball::stage::ablate::run(&cfg, &args.common.run_dir, &tick, &total));
    pb.finish_and_clear();
    println!("{}", serde_json::to_string_pretty(&summary).expect("json"));
}
