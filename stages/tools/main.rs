//! Tools around the pipeline: synthetic observations for the fit, and several runs' light curves on one picture.
use clap::{Parser, Subcommand};
use dustball::cli::{exit_on_error, CommonArgs};

mod compression;
mod lightcurves;
mod observation;

#[derive(Parser)]
#[command(name = "dustball-tools", about = "Tools")]
struct Args {
    #[command(flatten)]
    common: CommonArgs,
    #[command(subcommand)]
    what: What,
}

#[derive(Subcommand)]
enum What {
    /// Writes a synthetic observed light curve (height_km,abs_mag) from the
    /// separated.parquet in --run-dir, for a known L, with Gaussian noise.
    SyntheticObservation {
        #[arg(long)]
        heat_of_ablation_j_kg: f64,
        #[arg(long, default_value_t = 0.1)]
        noise_mag: f64,
        #[arg(long, default_value_t = 7.0)]
        limit_mag: f64,
        #[arg(long, default_value_t = 2)]
        every: usize,
        #[arg(long, default_value_t = 11)]
        seed: u64,
        #[arg(long)]
        out: std::path::PathBuf,
    },
    /// Several runs' light curves on one plot, with onset and peak heights.
    Lightcurves {
        /// Run folders holding lightcurve.parquet.
        #[arg(long, value_delimiter = ',')]
        runs: Vec<std::path::PathBuf>,
        /// Labels, one per run.
        #[arg(long, value_delimiter = ',')]
        labels: Vec<String>,
        #[arg(long)]
        out: std::path::PathBuf,
    },
    /// An aggregate before and after a deformation (the paper's Fig. 3a/3b):
    /// aggregate.parquet and a run's separated.parquet, the second mapped onto
    /// the first by its best rigid motion; prints porosities and the rms
    /// non-rigid displacement as JSON.
    CompressionFigure {
        #[arg(long)]
        before: std::path::PathBuf,
        #[arg(long)]
        after: std::path::PathBuf,
        #[arg(long, default_value = "before")]
        caption_before: String,
        #[arg(long, default_value = "after")]
        caption_after: String,
        #[arg(long)]
        out: std::path::PathBuf,
    },
}

fn main() {
    let args = Args::parse();
    let cfg = exit_on_error(args.common.load());
    match args.what {
        What::SyntheticObservation { heat_of_ablation_j_kg, noise_mag, limit_mag, every, seed, out } => {
            observation::synthetic_observation(&cfg, &args.common.run_dir, heat_of_ablation_j_kg, noise_mag, limit_mag, every, seed, out)
        }
        What::Lightcurves { runs, labels, out } => lightcurves::lightcurves(runs, labels, out),
        What::CompressionFigure { before, after, caption_before, caption_after, out } => {
            compression::compression_figure(&before, &after, &caption_before, &caption_after, out)
        }
    }
}
