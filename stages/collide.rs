//! Two-grain collision with the contact law of `[dem]` and `[material]`: the
//! calibration tool of the dissipation constant A (Sect. 4.2.3).
use clap::Parser;
use dustball::cli::{exit_on_error, CommonArgs};
use dustball::dem::collide::{collide, sticking_speed, Collision};
use dustball::dem::contact::ringl_urbassek::ContactLaw;
use dustball::Error;

#[derive(Parser)]
#[command(name = "dustball-collide", about = "Collide two grains (Ringl & Urbassek contact law)")]
struct Args {
    #[command(flatten)]
    common: CommonArgs,
    /// Diameter of both grains (m).
    #[arg(long, conflicts_with = "diameters_m")]
    diameter_m: Option<f64>,
    /// Diameters of the two grains (m), comma-separated.
    #[arg(long, value_delimiter = ',')]
    diameters_m: Option<Vec<f64>>,
    /// Relative speed at first contact (m/s).
    #[arg(long, default_value_t = 0.1)]
    speed_m_s: f64,
    /// Impact parameter (m); 0 is head-on.
    #[arg(long, default_value_t = 0.0)]
    impact_parameter_m: f64,
    /// Longest time in contact before the pair counts as stuck (s).
    #[arg(long, default_value_t = 2e-5)]
    max_time_s: f64,
    /// Bisect the critical sticking speed instead of one collision.
    #[arg(long)]
    find_sticking_speed: bool,
}

fn main() {
    let args = Args::parse();
    let cfg = exit_on_error(args.common.load());
    let (d1, d2) = match (&args.diameter_m, &args.diameters_m) {
        (Some(d), None) => (*d, *d),
        (None, Some(v)) if v.len() == 2 => (v[0], v[1]),
        (None, Some(v)) => exit_on_error(Err(Error::Usage(format!("--diameters-m needs two values D1,D2, got {}", v.len())))),
        _ => exit_on_error(Err(Error::Usage("give --diameter-m D or --diameters-m D1,D2".into()))),
    };
    for (k, d) in [("--diameter-m", d1), ("--diameter-m", d2)] {
        if !(d.is_finite() && d > 0.0) {
            exit_on_error::<()>(Err(Error::Usage(format!("{k} {d}: must be a finite diameter > 0"))));
        }
    }
    if !(args.speed_m_s.is_finite() && args.speed_m_s > 0.0) {
        exit_on_error::<()>(Err(Error::Usage(format!("--speed-m-s {}: must be > 0", args.speed_m_s))));
    }
    let law = ContactLaw::new(&cfg);
    let c = Collision {
        radius_i_m: 0.5 * d1,
        radius_j_m: 0.5 * d2,
        density_kg_m3: cfg.material.grain_density_kg_m3,
        speed_m_s: args.speed_m_s,
        impact_parameter_m: args.impact_parameter_m,
        time_step_s: cfg.dem.time_step_s,
        max_time_s: args.max_time_s,
    };
    if args.find_sticking_speed {
        let v = exit_on_error(sticking_speed(&law, &c, 1e-4));
        println!(
            "{}",
            serde_json::json!({"sticking_speed_m_s": v, "diameters_m": [d1, d2], "dissipation_s": cfg.dem.dissipation_s,
                               "time_step_s": cfg.dem.time_step_s})
        );
    } else {
        let o = exit_on_error(collide(&law, &c));
        println!("{}", serde_json::to_string_pretty(&o).expect("json"));
    }
}
