//! Validations: the tables of docs/validation.md that are not benchmarks (the ray engine against closed forms, the porosity definitions, the sticking-speed calibration, the atmosphere table).
use clap::{Parser, Subcommand};
use dustball::cli::{exit_on_error, CommonArgs};

mod aggregate;
mod atmosphere;
mod contact;
mod flow;

#[derive(Parser)]
#[command(name = "dustball-validate", about = "Validation tables")]
struct Args {
    #[command(flatten)]
    common: CommonArgs,
    #[command(subcommand)]
    what: What,
}

#[derive(Subcommand)]
enum What {
    /// The ray engine's validation tables (docs/validation.md): one sphere against
    /// the closed forms, the error against N, two spheres in line, and a view
    /// factor with an analytic value.
    FlowValidation,
    /// Why the sampling radius is calibrated: porosity of one build with r_s = r_Met
    /// (Eq. 9), and the hull of the centres against the hull of the grains.
    PorosityDefinitions,
    /// Critical sticking speed of two equal grains against the dissipation
    /// constant A, and the A that gives a target sticking speed.
    Sticking {
        #[arg(long, default_value_t = 50e-6)]
        diameter_m: f64,
        #[arg(long, value_delimiter = ',', default_value = "1e-10,3e-10,1e-9,3e-9,1e-8,3e-8,1e-7,3e-7")]
        dissipation_s: Vec<f64>,
        /// Speed the calibrated A should give (Blum & Wurm 2000).
        #[arg(long, default_value_t = 0.17)]
        target_m_s: f64,
    },
    /// The atmosphere table of `[atmosphere]` at heights from 60 to 400 km, as JSON.
    Atmosphere,
}

fn main() {
    let args = Args::parse();
    let cfg = exit_on_error(args.common.load());
    match args.what {
        What::FlowValidation => flow::flow_validation(),
        What::PorosityDefinitions => aggregate::porosity_definitions(&cfg),
        What::Sticking { diameter_m, dissipation_s, target_m_s } => contact::sticking(&cfg, diameter_m, dissipation_s, target_m_s),
        What::Atmosphere => atmosphere::atmosphere(&cfg),
    }
}
