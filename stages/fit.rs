//! Fits L (and optionally τ) to an observed light curve, re-running only the ablation.
use clap::Parser;
use dustball::cli::{exit_on_error, spinner, CommonArgs};

#[derive(Parser)]
#[command(name = "dustball-fit", about = "Fit the heat of ablation to an observed light curve (Sect. 5.2)")]
struct Args {
    #[command(flatten)]
    common: CommonArgs,
    /// Observed light curve, CSV with columns height_km,abs_mag.
    #[arg(long)]
    observed: std::path::PathBuf,
}

fn main() {
    let args = Args::parse();
    let cfg = exit_on_error(args.common.load());
    let pb = spinner("fitting");
    let progress = |e: &dustball::fit::Evaluation| {
        pb.set_message(format!("L = {:.4e} J/kg: objective {:.4} mag", e.heat_of_ablation_J_kg, e.objective_mag))
    };
    let summary = exit_on_error(dustball::stage::fit::run(&cfg, &args.common.run_dir, &args.observed, &progress));
    pb.finish_and_clear();
    println!("{}", serde_json::to_string_pretty(&summary).expect("json"));
}
