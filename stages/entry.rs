//! Stage 2: aggregate.parquet → separated.parquet (so far `[entry] mode = "instant-breakup"`).
use clap::Parser;
use dustball::cli::{exit_on_error, CommonArgs};

#[derive(Parser)]
#[command(name = "dustball-entry", about = "Entry stage: hand the grains over to the ablation stage")]
struct Args {
    #[command(flatten)]
    common: CommonArgs,
}

fn main() {
    let args = Args::parse();
    let cfg = exit_on_error(args.common.load());
    let summary = exit_on_error(dustball::entry::run(&cfg, &args.common.run_dir));
    println!("{}", serde_json::to_string_pretty(&summary).expect("json"));
}
