//! Benchmarks: the speed of the stages and kernels on fixed inputs, each with the error it was measured at. `make bench` runs them; the figures go into docs/benchmarks.md.
use clap::{Parser, Subcommand};
use dustball::cli::{exit_on_error, CommonArgs};

mod ablation;
mod aggregate;
mod coupling;
mod dem;
mod fit;
mod flow;
mod kernels;

#[derive(Parser)]
#[command(name = "dustball-bench", about = "Benchmarks (speed against error)")]
struct Args {
    #[command(flatten)]
    common: CommonArgs,
    #[command(subcommand)]
    what: What,
}

#[derive(Subcommand)]
enum What {
    /// Micro-benchmarks of the hot kernels: the contact kernel, the DEM step
    /// (pair loop), the first-hit ray query, NTC collisions in a cell. Median
    /// and interquartile range per call over the samples. Last line: JSON.
    Kernels {
        #[arg(long, default_value_t = 15)]
        samples: usize,
    },
    /// The aggregate builder at about 2k, 8k, 35k and 140k grains (mass scaled from the config).
    Aggregate {
        /// Grain counts to aim at (approximate).
        #[arg(long, value_delimiter = ',', default_value = "2000,8000,35000,140000")]
        grains: Vec<usize>,
        /// Repetitions per size (the fastest is reported).
        #[arg(long, default_value_t = 1)]
        repeat: usize,
    },
    /// The ablation stage's integration of every grain of a separated.parquet (in --run-dir).
    Ablation {
        #[arg(long, default_value_t = 3)]
        repeat: usize,
    },
    /// Speed against error of the separated-grain integrator: one 60 µm grain
    /// against the scipy Radau reference (tests/reference/reference_grain.json).
    AblationAccuracy {
        #[arg(long, default_value = "tests/reference/reference_grain.json")]
        reference: std::path::PathBuf,
        #[arg(long, value_delimiter = ',', default_value = "1e-3,3e-4,1e-4,3e-5,1e-5,1e-6,1e-7")]
        rtol: Vec<f64>,
    },
    /// Times a fit of L on the separated.parquet in --run-dir against --observed.
    Fit {
        #[arg(long)]
        observed: std::path::PathBuf,
    },
    /// The many-grain DEM under a constant aerodynamic load (free-stream drag at
    /// the initial height on every grain): the loose draconid96 aggregate and a
    /// compacted one (close-packed ball, 12 contacts per inner grain).
    Dem {
        #[arg(long, default_value_t = 1000)]
        steps: u64,
        /// Runs per case; the fastest is reported (the machine's timings scatter by ±20%).
        #[arg(long, default_value_t = 3)]
        repeat: usize,
        /// The cases to run, by their JSON name (draconid96-build-order,
        /// draconid96, close-packed-ball); all of them by default.
        #[arg(long, value_delimiter = ',')]
        cases: Vec<String>,
        /// The thread counts to run each case with.
        #[arg(long, value_delimiter = ',', default_values_t = [1, 2])]
        threads: Vec<usize>,
    },
    /// The checks of the DEM time step against dt (docs/validation.md): the
    /// sticking speed of two 50 µm grains, restitution at 0.3, 1, 3 and 10 m/s,
    /// the final overlap against δ_eq, the elastic energy error, the creep
    /// speeds below the caps and the yield above them, each against its
    /// value at the smallest step. Last line: JSON.
    DemTimestep {
        #[arg(long, value_delimiter = ',', default_value = "1e-10,3e-10,1e-9,2e-9,3e-9,5e-9,7e-9,1e-8,2e-8,5e-8")]
        time_step_s: Vec<f64>,
    },
    /// Sticking speed, final overlap and energy error of two 50 µm grains against the time step.
    CollideTimestep {
        #[arg(long, value_delimiter = ',', default_value = "1e-10,3e-10,1e-9,3e-9,1e-8,3e-8")]
        time_step_s: Vec<f64>,
    },
    /// The flow solvers on the aggregate of the config (built here): total drag
    /// and heat against molecule count, errors, the shadowed-free-stream model's
    /// error, interactions per second per core at 1 and 2 threads.
    Flow {
        /// Height of the free stream (m).
        #[arg(long, default_value_t = 120e3)]
        height_m: f64,
        /// Molecule counts.
        #[arg(long, value_delimiter = ',', default_value = "125000,250000,500000,1000000,2000000,4000000")]
        molecules: Vec<u64>,
        /// Molecules of the reference solution.
        #[arg(long, default_value_t = 16_000_000)]
        reference: u64,
    },
    /// View factors on the aggregate of the config at several ray counts:
    /// time, and error against the largest count.
    ViewFactors {
        #[arg(long, value_delimiter = ',', default_value = "1000,10000")]
        rays: Vec<u64>,
    },
    /// A sphere (diameter D = 2 mm; by default N2 at 300 K and 8 km/s: M = 22.7,
    /// s = 19, T_w = 300 K) at several Knudsen numbers λ∞/D: DSMC against the collisionless solver,
    /// drag and heat coefficients, cost, and the DSMC rates (moves and
    /// collisions per second per core).
    DsmcSphere {
        #[arg(long, value_delimiter = ',', default_value = "100,30,10")]
        knudsen: Vec<f64>,
        /// Domain edge in sphere diameters: one value, or one per Knudsen number.
        #[arg(long, value_delimiter = ',', default_value = "20")]
        domain_diameters: Vec<f64>,
        #[arg(long, default_value_t = 200_000)]
        molecules: u64,
        #[arg(long, default_value_t = 40.0)]
        sample_flow_times: f64,
        /// Free-stream speed (m/s).
        #[arg(long, default_value_t = 8000.0)]
        speed_m_s: f64,
        /// Free-stream temperature (K).
        #[arg(long, default_value_t = 300.0)]
        gas_temperature_k: f64,
        /// Sphere surface temperature (K).
        #[arg(long, default_value_t = 300.0)]
        wall_temperature_k: f64,
    },
    /// The coupled stage's speed against error: the termination thresholds
    /// (displacement, density, speed, temperature, rotation angle, view-factor deformation)
    /// scaled by each factor, on the run directory's aggregate; the change of
    /// the DEM-onset and hand-over heights and of the light curve against the
    /// wall time, relative to the smallest factor.
    Coupling {
        #[arg(long, value_delimiter = ',', default_value = "0.5,1,2")]
        factors: Vec<f64>,
    },
}

fn main() {
    let args = Args::parse();
    let cfg = exit_on_error(args.common.load());
    match args.what {
        What::Kernels { samples } => kernels::kernels(&cfg, samples),
        What::Aggregate { grains, repeat } => aggregate::aggregate(&cfg, grains, repeat),
        What::Ablation { repeat } => ablation::ablation(&cfg, &args.common.run_dir, repeat),
        What::AblationAccuracy { reference, rtol } => ablation::ablation_accuracy(&cfg, &reference, &rtol),
        What::Fit { observed } => fit::fit(&cfg, &args.common.run_dir, observed),
        What::Dem { steps, repeat, cases, threads } => dem::dem_bench(&cfg, steps, repeat, &cases, &threads),
        What::DemTimestep { time_step_s } => dem::dem_timestep_bench(&cfg, &time_step_s),
        What::CollideTimestep { time_step_s } => dem::collide_timestep(&cfg, time_step_s),
        What::Flow { height_m, molecules, reference } => flow::flow_bench(&cfg, height_m, &molecules, reference),
        What::ViewFactors { rays } => flow::view_factor_bench(&cfg, &rays),
        What::DsmcSphere { knudsen, domain_diameters, molecules, sample_flow_times, speed_m_s, gas_temperature_k, wall_temperature_k } => {
            flow::dsmc_sphere(
                &cfg,
                knudsen,
                domain_diameters,
                molecules,
                sample_flow_times,
                speed_m_s,
                gas_temperature_k,
                wall_temperature_k,
            )
        }
        What::Coupling { factors } => coupling::coupling_bench(&cfg, &args.common.run_dir, &factors),
    }
}
