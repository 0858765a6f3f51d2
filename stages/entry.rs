//! Stage 2: aggregate.parquet → separated.parquet, entry_history.parquet,
//! snapshots/ and plots (`[entry] mode = "coupled"`), or the instant break-up.
use clap::Parser;
use dustball::cli::{exit_on_error, CommonArgs};
use std::io::IsTerminal;

#[derive(Parser)]
#[command(name = "dustball-entry", about = "Entry stage: the coupled flow-DEM-heat simulation down to disintegration")]
struct Args {
    #[command(flatten)]
    common: CommonArgs,
    /// Continue from the run directory's checkpoint (entry_checkpoint.bin).
    #[arg(long)]
    resume: bool,
    /// Never show the progress bar (it is shown only on a terminal anyway).
    #[arg(long)]
    quiet: bool,
}

fn main() {
    let args = Args::parse();
    let cfg = exit_on_error(args.common.load());
    let opts = dustball::entry::RunOptions { resume: args.resume, progress: !args.quiet && std::io::stderr().is_terminal() };
    let summary = exit_on_error(dustball::entry::run_with(&cfg, &args.common.run_dir, opts));
    println!("{}", serde_json::to_string_pretty(&summary).expect("json"));
}
