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
    /// Only draw the coupled stage's plots from the run directory's
    /// entry_history.parquet and newest snapshot (e.g. of a long run still going).
    #[arg(long)]
    plots_only: bool,
}

fn main() {
    let args = Args::parse();
    let cfg = exit_on_error(args.common.load());
    if args.plots_only {
        let rows = exit_on_error(dustball::stage::entry::plots_only(&cfg, &args.common.run_dir));
        println!("{}", serde_json::json!({ "plots_from_history_rows": rows }));
        return;
    }
    // Ctrl-C: checkpoint at the next step boundary and stop; a second Ctrl-C stops at once
    let _ = ctrlc::set_handler(|| {
        use std::sync::atomic::Ordering;
        if dustball::stage::entry::INTERRUPTED.swap(true, Ordering::SeqCst) {
            std::process::exit(130);
        }
        eprintln!("\ndustball-entry: Ctrl-C: writing a checkpoint at the next step (Ctrl-C again to stop at once)");
    });
    let opts = dustball::stage::entry::RunOptions { resume: args.resume, progress: !args.quiet && std::io::stderr().is_terminal() };
    let summary = exit_on_error(dustball::stage::entry::run_with(&cfg, &args.common.run_dir, opts));
    println!("{}", serde_json::to_string_pretty(&summary).expect("json"));
}
