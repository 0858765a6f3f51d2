//! Benchmarks of stages and kernels on fixed inputs. `make bench` runs them;
//! the figures go into docs/benchmarks.md.
use clap::{Parser, Subcommand};
use dustball::cli::{exit_on_error, CommonArgs};
use std::time::Instant;

#[derive(Parser)]
#[command(name = "dustball-bench", about = "Benchmarks")]
struct Args {
    #[command(flatten)]
    common: CommonArgs,
    #[command(subcommand)]
    what: What,
}

#[derive(Subcommand)]
enum What {
    /// The aggregate builder at about 2k, 8k, 35k and 140k grains (mass scaled from the config).
    Aggregate {
        /// Grain counts to aim at (approximate).
        #[arg(long, value_delimiter = ',', default_value = "2000,8000,35000,140000")]
        grains: Vec<usize>,
        /// Repetitions per size (the fastest is reported).
        #[arg(long, default_value_t = 1)]
        repeat: usize,
    },
    /// Why the sampling radius is calibrated: porosity of one build with r_s = r_Met
    /// (Eq. 9), and the hull of the centres against the hull of the grains.
    PorosityDefinitions,
    /// Speed against error of the separated-grain integrator: one 60 µm grain
    /// against the scipy Radau reference (tests/reference/reference_grain.json).
    AblationAccuracy {
        #[arg(long, default_value = "tests/reference/reference_grain.json")]
        reference: std::path::PathBuf,
        #[arg(long, value_delimiter = ',', default_value = "1e-3,3e-4,1e-4,3e-5,1e-5,1e-6,1e-7")]
        rtol: Vec<f64>,
    },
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
    /// Times a fit of L on the separated.parquet in --run-dir against --observed.
    Fit {
        #[arg(long)]
        observed: std::path::PathBuf,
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
    /// Sticking speed, final overlap and energy error of two 50 µm grains against the time step.
    CollideTimestep {
        #[arg(long, value_delimiter = ',', default_value = "1e-10,3e-10,1e-9,3e-9,1e-8,3e-8")]
        time_step_s: Vec<f64>,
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
    /// The many-grain DEM under a constant aerodynamic load (free-stream drag at
    /// the initial height on every grain): the loose draconid96 aggregate and a
    /// compacted one (close-packed ball, 12 contacts per inner grain).
    Dem {
        #[arg(long, default_value_t = 1000)]
        steps: u64,
        /// Runs per case; the fastest is reported (the machine's timings scatter by ±20%).
        #[arg(long, default_value_t = 3)]
        repeat: usize,
    },
    /// The atmosphere table of `[atmosphere]` at heights from 60 to 400 km, as JSON.
    Atmosphere,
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
    /// The ray engine's validation tables (docs/validation.md): one sphere against
    /// the closed forms, the error against N, two spheres in line, and a view
    /// factor with an analytic value.
    FlowValidation,
    /// View factors on the aggregate of the config at several ray counts:
    /// time, and error against the largest count.
    ViewFactors {
        #[arg(long, value_delimiter = ',', default_value = "1000,10000")]
        rays: Vec<u64>,
    },
    /// The ablation stage's integration of every grain of a separated.parquet (in --run-dir).
    Ablation {
        #[arg(long, default_value_t = 3)]
        repeat: usize,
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
}

fn main() {
    let args = Args::parse();
    let cfg = exit_on_error(args.common.load());
    match args.what {
        What::AblationAccuracy { reference, rtol } => ablation_accuracy(&cfg, &reference, &rtol),
        What::Lightcurves { runs, labels, out } => {
            use dustball::plot::charts::{line_chart, Series, PALETTE};
            let mut series = vec![];
            println!("| run | onset (+10 mag) height (km) | onset (+7 mag) height (km) | peak height (km) | peak magnitude |");
            println!("|---|---|---|---|---|");
            for (i, dir) in runs.iter().enumerate() {
                let t = exit_on_error(dustball::io::read_table(&dir.join("lightcurve.parquet"), &dustball::io::schema::LIGHTCURVE));
                let (h, m) = (t.f64("height_m"), t.f64("abs_mag"));
                let onset = |lim: f64| (0..h.len()).find(|&k| m[k] <= lim).map(|k| format!("{:.2}", h[k] / 1e3)).unwrap_or("–".into());
                let k = (0..h.len()).min_by(|&a, &b| m[a].total_cmp(&m[b])).unwrap();
                let label = labels.get(i).cloned().unwrap_or_else(|| dir.display().to_string());
                println!("| {label} | {} | {} | {:.2} | {:.2} |", onset(10.0), onset(7.0), h[k] / 1e3, m[k]);
                let pts = (0..h.len()).filter(|&k| m[k] < 12.0).map(|k| (m[k], h[k] / 1e3)).collect();
                series.push(Series { name: label, points: pts, color: PALETTE[i % 6], dots: false });
            }
            exit_on_error(line_chart(&out, (900, 600), "Light curves", "absolute magnitude", "height (km)", &series, true));
        }
        What::Sticking { diameter_m, dissipation_s, target_m_s } => {
            use dustball::dem::collide::{sticking_speed, Collision};
            use dustball::dem::contact::ringl_urbassek::ContactLaw;
            let base = Collision {
                radius_i_m: 0.5 * diameter_m,
                radius_j_m: 0.5 * diameter_m,
                density_kg_m3: cfg.material.grain_density_kg_m3,
                speed_m_s: 0.1,
                impact_parameter_m: 0.0,
                time_step_s: cfg.dem.time_step_s,
                max_time_s: 2e-5,
            };
            let vcrit = |a: f64| {
                let mut c = cfg.clone();
                c.dem.dissipation_s = a;
                exit_on_error(sticking_speed(&ContactLaw::new(&c), &base, 1e-5))
            };
            println!("| A (s) | sticking speed (m/s) |");
            println!("|---|---|");
            for a in dissipation_s {
                println!("| {a:e} | {:.5} |", vcrit(a));
            }
            // bisection in ln A for the target speed (the speed grows with A)
            let (mut lo, mut hi) = (1e-9f64.ln(), 1e-5f64.ln());
            for _ in 0..40 {
                let mid = 0.5 * (lo + hi);
                if vcrit(mid.exp()) < target_m_s {
                    lo = mid
                } else {
                    hi = mid
                }
            }
            let a = (0.5 * (lo + hi)).exp();
            println!(
                "A giving {target_m_s} m/s for {diameter_m} m grains at dt = {:e} s: {a:.4e} s (check: {:.5} m/s)",
                cfg.dem.time_step_s,
                vcrit(a)
            );
        }
        What::CollideTimestep { time_step_s } => {
            use dustball::dem::collide::{collide, sticking_speed, Collision};
            use dustball::dem::contact::ringl_urbassek::ContactLaw;
            println!("| dt (s) | sticking speed (m/s) | final overlap / δ_eq − 1 (at 0.1 m/s) | elastic energy error (γ = A = 0, 1 m/s) | wall time of one sticking collision (ms) |");
            println!("|---|---|---|---|---|");
            for dt in time_step_s {
                let base = Collision {
                    radius_i_m: 25e-6,
                    radius_j_m: 25e-6,
                    density_kg_m3: cfg.material.grain_density_kg_m3,
                    speed_m_s: 0.1,
                    impact_parameter_m: 0.0,
                    time_step_s: dt,
                    max_time_s: 2e-5,
                };
                let law = ContactLaw::new(&cfg);
                let vc = sticking_speed(&law, &base, 1e-5).map(|v| format!("{v:.5}")).unwrap_or_else(|e| format!("unstable ({e})"));
                let t0 = Instant::now();
                let o = collide(&law, &base);
                let ms = t0.elapsed().as_secs_f64() * 1e3;
                let ov =
                    o.map(|o| format!("{:.2e}", o.final_overlap_m / o.equilibrium_overlap_m - 1.0)).unwrap_or_else(|_| "unstable".into());
                let mut elastic = law;
                elastic.surface_energy = 0.0;
                elastic.dissipation = 0.0;
                let e = collide(&elastic, &Collision { speed_m_s: 1.0, ..base })
                    .map(|o| format!("{:.2e}", o.kinetic_energy_ratio - 1.0))
                    .unwrap_or_else(|_| "unstable".into());
                println!("| {dt:e} | {vc} | {ov} | {e} | {ms:.3} |");
            }
        }
        What::Dem { steps, repeat } => dem_bench(&cfg, steps, repeat),
        What::DemTimestep { time_step_s } => dem_timestep_bench(&cfg, &time_step_s),
        What::Coupling { factors } => coupling_bench(&cfg, &args.common.run_dir, &factors),
        What::DsmcSphere { knudsen, domain_diameters, molecules, sample_flow_times, speed_m_s, gas_temperature_k, wall_temperature_k } => {
            if domain_diameters.len() != 1 && domain_diameters.len() != knudsen.len() {
                eprintln!(
                    "error: --domain-diameters takes one value or one per --knudsen value ({} given for {})",
                    domain_diameters.len(),
                    knudsen.len()
                );
                std::process::exit(2);
            }
            for (key, v) in
                [("--speed-m-s", speed_m_s), ("--gas-temperature-k", gas_temperature_k), ("--wall-temperature-k", wall_temperature_k)]
            {
                if !(v.is_finite() && v > 0.0) {
                    eprintln!("error: {key} = {v}: must be a positive number");
                    std::process::exit(2);
                }
            }
            dsmc_sphere_bench(
                &cfg,
                &knudsen,
                &domain_diameters,
                molecules,
                sample_flow_times,
                (gas_temperature_k, speed_m_s, wall_temperature_k),
            )
        }
        What::Flow { height_m, molecules, reference } => flow_bench(&cfg, height_m, &molecules, reference),
        What::ViewFactors { rays } => view_factor_bench(&cfg, &rays),
        What::FlowValidation => flow_validation(),
        What::Atmosphere => {
            let t0 = Instant::now();
            let table = exit_on_error(dustball::atmosphere::AtmosphereTable::new(&cfg.atmosphere));
            let build_s = t0.elapsed().as_secs_f64();
            let rows: Vec<serde_json::Value> = (0..=68)
                .map(|k| {
                    let h = 60e3 + 5e3 * k as f64;
                    let s = table.state(h);
                    serde_json::json!({"height_m": h, "density_kg_m3": s.density_kg_m3,
                        "n2_number_density_m3": s.n2_number_density_m3, "temperature_K": s.temperature_K})
                })
                .collect();
            println!("{}", serde_json::json!({"table_build_s": build_s, "rows": rows}));
        }
        What::SyntheticObservation { heat_of_ablation_j_kg, noise_mag, limit_mag, every, seed, out } => {
            let (sep, _) = exit_on_error(dustball::entry::read_separated(&args.common.run_dir.join("separated.parquet")));
            let obs =
                exit_on_error(dustball::fit::synthetic_observation(&cfg, &sep, heat_of_ablation_j_kg, noise_mag, limit_mag, every, seed));
            let note = format!(
                "SYNTHETIC light curve made by dustball-bench synthetic-observation: L = {heat_of_ablation_j_kg:e} J/kg,\n\
                 tau = {}, Gaussian noise {noise_mag} mag (seed {seed}), points brighter than {limit_mag} mag.\n\
                 Not an observation of a real meteor.",
                cfg.ablation.luminous_efficiency
            );
            exit_on_error(dustball::fit::write_observation(&out, &obs, &note));
            println!("{} points written to {}", obs.height_m.len(), out.display());
        }
        What::Fit { observed } => {
            let t0 = Instant::now();
            let s = exit_on_error(dustball::stage::fit::run(&cfg, &args.common.run_dir, &observed, &|_| {}));
            println!(
                "{} evaluations in {:.2} s ({:.2} s each): L = {:.4e} J/kg, tau = {:.5}, RMS {:.4} mag",
                s.evaluations,
                t0.elapsed().as_secs_f64(),
                t0.elapsed().as_secs_f64() / s.evaluations as f64,
                s.heat_of_ablation_J_kg,
                s.luminous_efficiency,
                s.rms_mag
            );
        }
        What::Ablation { repeat } => {
            let (sep, _) = exit_on_error(dustball::entry::read_separated(&args.common.run_dir.join("separated.parquet")));
            let air = exit_on_error(dustball::atmosphere::AtmosphereTable::new(&cfg.atmosphere));
            let mut best = f64::INFINITY;
            let mut steps = 0u64;
            for _ in 0..repeat {
                let t0 = Instant::now();
                let tracks = exit_on_error(dustball::ablation::simulate(&cfg, &sep, &air, &|| {}));
                best = best.min(t0.elapsed().as_secs_f64());
                steps = tracks.iter().map(|t| t.steps as u64).sum();
            }
            println!(
                "{} grains, rtol {:e}, {} threads: {:.3} s (best of {repeat}), {} steps, {:.2} µs per step",
                sep.len(),
                cfg.ablation.rtol,
                rayon::current_num_threads(),
                best,
                steps,
                best / steps as f64 * 1e6 * rayon::current_num_threads() as f64
            );
        }
        What::PorosityDefinitions => {
            use dustball::aggregate::mass::meteoroid_radius;
            use dustball::geometry::hull::{hull_volume, sphere_union_hull_volume};
            let a = &cfg.aggregate;
            let r_met = meteoroid_radius(a.mass_kg, cfg.material.grain_density_kg_m3, a.porosity);
            let agg = exit_on_error(dustball::aggregate::build_once(&cfg, r_met, &|_| {}));
            let solid: f64 = agg.mass.iter().sum::<f64>() / cfg.material.grain_density_kg_m3;
            let v_centres = hull_volume(&agg.position).unwrap_or(0.0);
            let v_grains = sphere_union_hull_volume(&agg.position, &agg.radius, 100).unwrap_or(0.0);
            println!("r_Met (Eq. 9) = {r_met:.4e} m, {} grains", agg.len());
            println!("porosity with r_s = r_Met, hull of the grains: {:.4}", 1.0 - solid / v_grains);
            println!("porosity with r_s = r_Met, hull of the centres: {:.4}", 1.0 - solid / v_centres);
            println!("hull of centres / hull of grains: {:.4}", v_centres / v_grains);
        }
        What::Aggregate { grains, repeat } => {
            let a = &cfg.aggregate;
            // mean grain mass of Eq. 7: ∫ m·m^-s dm / ∫ m^-s dm
            let m_grain_mean = dustball::aggregate::mass::power_law_norm(a.grain_mass_min_kg, a.grain_mass_max_kg, a.power_law_index - 1.0)
                / dustball::aggregate::mass::power_law_norm(a.grain_mass_min_kg, a.grain_mass_max_kg, a.power_law_index);
            println!("| target grains | grains | builds | porosity | wall time (s) | time per grain per build (µs) |");
            println!("|---|---|---|---|---|---|");
            for n in grains {
                let mut c = cfg.clone();
                c.aggregate.mass_kg = n as f64 * m_grain_mean;
                let mut best = f64::INFINITY;
                let mut last = None;
                for _ in 0..repeat {
                    let t0 = Instant::now();
                    let agg = exit_on_error(dustball::aggregate::build(&c, &|_, _| {}));
                    best = best.min(t0.elapsed().as_secs_f64());
                    last = Some(agg);
                }
                let agg = last.expect("ran");
                println!(
                    "| {n} | {} | {} | {:.4} | {:.3} | {:.2} |",
                    agg.len(),
                    agg.builds,
                    agg.porosity,
                    best,
                    best / agg.len() as f64 / agg.builds as f64 * 1e6
                );
            }
        }
    }
}

fn ablation_accuracy(cfg: &dustball::Config, reference: &std::path::Path, rtols: &[f64]) {
    use dustball::ablation::single::{height_at_mass_fraction, peak, run, start_at};
    let text = std::fs::read_to_string(reference).unwrap_or_else(|e| {
        eprintln!("error: cannot read {}: {e}", reference.display());
        std::process::exit(2)
    });
    let refj: serde_json::Value = serde_json::from_str(&text).expect("reference JSON");
    let air = exit_on_error(dustball::atmosphere::AtmosphereTable::new(&cfg.atmosphere));
    println!("| L (J/kg) | rtol | steps | wall time per grain (µs) | error 1 % height (m) | error peak height (m) | error 99 % height (m) | error peak magnitude (mag) | mechanical budget residual | thermal budget residual |");
    println!("|---|---|---|---|---|---|---|---|---|---|");
    for case in refj["cases"].as_array().expect("cases") {
        let l = case["heat_of_ablation_J_kg"].as_f64().unwrap();
        for &rt in rtols {
            let mut c = cfg.clone();
            c.ablation.heat_of_ablation_J_kg = Some(l);
            c.ablation.rtol = rt;
            let start = start_at(&c, 120e3, c.trajectory.initial_speed_m_s, 30e-6, dustball::thermal::environment_temperature_K(&c));
            // timing at the stage's output interval, read-outs on a fine grid
            let n = 20;
            let t0 = Instant::now();
            let mut steps = 0;
            for _ in 0..n {
                steps = exit_on_error(run(&c, &air, &start, c.ablation.output_interval_s)).steps;
            }
            let per = t0.elapsed().as_secs_f64() / n as f64;
            let t = exit_on_error(run(&c, &air, &start, 2e-4));
            let e01 = height_at_mass_fraction(&t, 0.99).unwrap() - case["height_1pct_mass_loss_m"].as_f64().unwrap();
            let (hp, lp) = peak(&t).unwrap();
            let epk = hp - case["height_peak_luminosity_m"].as_f64().unwrap();
            let emag = -2.5 * (lp / case["peak_luminosity_W"].as_f64().unwrap()).log10();
            let e99 = match (height_at_mass_fraction(&t, 0.01), case["height_99pct_mass_loss_m"].as_f64()) {
                (Some(h), Some(r)) => format!("{:.2}", h - r),
                (None, None) => "– (remnant)".into(),
                _ => "MISSING".into(),
            };
            println!(
                "| {l:.3e} | {rt:e} | {steps} | {:.1} | {e01:.2} | {epk:.2} | {e99} | {emag:.4} | {:.1e} | {:.1e} |",
                per * 1e6,
                t.budget.mechanical_residual(),
                t.budget.thermal_residual()
            );
        }
    }
}

fn dem_timestep_bench(cfg: &dustball::Config, steps: &[f64]) {
    use dustball::dem::checks::{creep, restitution, sticking, Friction};
    use dustball::dem::collide::{collide, Collision};
    use dustball::dem::contact::ringl_urbassek::ContactLaw;
    let law = ContactLaw::new(cfg);
    let rho = cfg.material.grain_density_kg_m3;
    let speeds = [0.3, 1.0, 3.0, 10.0];
    let creeps = [
        ("sliding creep", Friction::Sliding, 0.9),
        ("twisting creep", Friction::Twisting, 0.9),
        ("rolling creep", Friction::Rolling, 0.9),
        ("sliding yield", Friction::Sliding, 1.1),
        ("twisting yield", Friction::Twisting, 1.1),
        ("rolling yield", Friction::Rolling, 1.1),
    ];
    let fmt = |r: &dustball::Result<f64>| match r {
        Ok(v) => format!("{v:.6}"),
        Err(_) => "unstable".into(),
    };
    let mut rows = vec![];
    for &dt in steps {
        let t0 = Instant::now();
        let mut row = serde_json::Map::new();
        row.insert("time_step_s".into(), dt.into());
        let v = sticking(&law, rho, dt);
        row.insert("sticking_speed_m_s".into(), v.as_ref().ok().copied().into());
        let mut cells = vec![fmt(&v)];
        for s in speeds {
            let e = restitution(&law, rho, s, dt);
            row.insert(format!("restitution_{s}_m_s"), e.as_ref().ok().copied().into());
            cells.push(fmt(&e));
        }
        let base = Collision { speed_m_s: 0.1, ..dustball::dem::checks::head_on(50e-6, rho, 0.1, dt) };
        let ov = collide(&law, &base).map(|o| o.final_overlap_m / o.equilibrium_overlap_m - 1.0);
        row.insert("final_overlap_error".into(), ov.as_ref().ok().copied().into());
        cells.push(ov.map(|x| format!("{x:.1e}")).unwrap_or_else(|_| "unstable".into()));
        let mut elastic = law;
        elastic.surface_energy = 0.0;
        elastic.dissipation = 0.0;
        for s in [1.0, 10.0] {
            let e = collide(&elastic, &Collision { speed_m_s: s, ..base }).map(|o| o.kinetic_energy_ratio - 1.0);
            row.insert(format!("elastic_energy_error_{s}_m_s"), e.as_ref().ok().copied().into());
            cells.push(e.map(|x| format!("{x:.1e}")).unwrap_or_else(|_| "unstable".into()));
        }
        for (name, which, fraction) in creeps {
            // 4 µs: many relaxation times of every damper, and of the rolling grain's
            // translation; a yielding slide over 0.4 µs, before it has moved the bond
            let span = if fraction > 1.0 && which == Friction::Sliding { 4e-7 } else { 4e-6 };
            let c = creep(&law, rho, 25e-6, which, fraction, dt, span).map(|(m, e)| m / e - 1.0);
            row.insert(name.replace(' ', "_"), c.as_ref().ok().copied().into());
            cells.push(c.map(|x| format!("{x:+.1e}")).unwrap_or_else(|_| "unstable".into()));
        }
        row.insert("wall_s".into(), t0.elapsed().as_secs_f64().into());
        println!("| {dt:e} | {} |", cells.join(" | "));
        rows.push(serde_json::Value::Object(row));
    }
    println!("{}", serde_json::json!({ "friction_integration": format!("{:?}", cfg.dem.friction_integration), "rows": rows }));
}

fn dem_bench(cfg: &dustball::Config, steps: u64, repeat: usize) {
    use dustball::dem::contact::ringl_urbassek::ContactLaw;
    use dustball::dem::contact::{equilibrium_overlap, reduced_radius};
    use dustball::dem::system::{Dem, Grains};
    let law = ContactLaw::new(cfg);
    let air = exit_on_error(dustball::atmosphere::AtmosphereTable::new(&cfg.atmosphere));
    let rho_a = air.density(cfg.trajectory.initial_height_m);
    let v0 = cfg.trajectory.initial_speed_m_s;
    let load = |g: &mut Grains| {
        for i in 0..g.len() {
            let f = cfg.flow.drag_coefficient * std::f64::consts::PI * g.radius[i] * g.radius[i] * rho_a * v0 * v0;
            g.external_force[i] = [f, 0.0, 0.0];
        }
    };
    let t0 = Instant::now();
    let agg = exit_on_error(dustball::aggregate::build(cfg, &|_, _| {}));
    eprintln!("loose aggregate built in {:.2} s", t0.elapsed().as_secs_f64());
    let mut loose = Grains::new(agg.position, agg.radius, cfg.material.grain_density_kg_m3);
    load(&mut loose);
    let r_max = loose.radius.iter().cloned().fold(0.0, f64::max);
    let random_order = loose.clone();
    let loose = loose.permuted(&dustball::dem::system::spatial_order(&loose.position, 2.0 * r_max));
    // a close-packed (fcc) ball of equal grains at the equilibrium distance
    let r = 30e-6;
    let a = 2.0 * r - equilibrium_overlap(law.surface_energy, law.effective_modulus, reduced_radius(r, r));
    let cube = a * std::f64::consts::SQRT_2; // fcc cube edge for nearest-neighbour distance a
    let n_target = loose.len();
    let ball_r = cube * (n_target as f64 / (4.0 * 4.0 / 3.0 * std::f64::consts::PI)).cbrt();
    let mut pos = vec![];
    let m = (ball_r / cube).ceil() as i64 + 1;
    for ix in -m..=m {
        for iy in -m..=m {
            for iz in -m..=m {
                for b in [[0.0, 0.0, 0.0], [0.5, 0.5, 0.0], [0.5, 0.0, 0.5], [0.0, 0.5, 0.5]] {
                    let p = [(ix as f64 + b[0]) * cube, (iy as f64 + b[1]) * cube, (iz as f64 + b[2]) * cube];
                    if (p[0] * p[0] + p[1] * p[1] + p[2] * p[2]).sqrt() < ball_r {
                        pos.push(p);
                    }
                }
            }
        }
    }
    let n = pos.len();
    let mut dense = Grains::new(pos, vec![r; n], cfg.material.grain_density_kg_m3);
    load(&mut dense);
    let dt = cfg.dem.time_step_s;
    println!(
        "| aggregate | grains | contacts per grain | threads | steps | wall time (s) | grain-steps per second | per core | flight per wall second (µs/s) at dt = {dt:e} s, {:?} friction |",
        cfg.dem.friction_integration
    );
    println!("|---|---|---|---|---|---|---|---|---|");
    let mut cases = vec![];
    for (name, key, g) in [
        ("draconid96 (loose, porosity 0.90), build order", "draconid96-build-order", &random_order),
        ("draconid96 (loose, porosity 0.90), Morton order", "draconid96", &loose),
        ("close-packed ball", "close-packed-ball", &dense),
    ] {
        let mut base = 0.0;
        for threads in [1, 2] {
            let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().expect("pool");
            let mut wall = f64::INFINITY;
            let mut contacts_per_grain = 0.0;
            for _ in 0..repeat.max(1) {
                let mut dem = Dem::new(law, g.clone(), cfg.dem.time_step_s, 0.17);
                contacts_per_grain = 2.0 * dem.counters.bonds as f64 / g.len() as f64;
                let t0 = Instant::now();
                exit_on_error(pool.install(|| dem.run(steps)));
                let w = t0.elapsed().as_secs_f64();
                eprintln!(
                    "{name}, {threads} threads: {w:.3} s; {} neighbour pairs, {} contacts; timers {}",
                    dem.pair_count(),
                    dem.counters.bonds,
                    serde_json::to_string(&dem.timers).expect("json")
                );
                wall = wall.min(w);
            }
            let rate = g.len() as f64 * steps as f64 / wall;
            if threads == 1 {
                base = rate;
            }
            let flight = dt * steps as f64 / wall;
            println!(
                "| {name} | {} | {contacts_per_grain:.2} | {threads} | {steps} | {wall:.3} | {rate:.3e} | {:.3e} (speed-up {:.2}) | {:.3} |",
                g.len(),
                rate / threads as f64,
                rate / base,
                flight * 1e6
            );
            cases.push(serde_json::json!({
                "name": key, "grains": g.len(), "contacts_per_grain": contacts_per_grain, "threads": threads,
                "time_step_s": dt, "friction_integration": format!("{:?}", cfg.dem.friction_integration),
                "steps": steps, "wall_s": wall, "grain_steps_per_s": rate, "flight_s_per_wall_s": flight,
            }));
        }
    }
    println!("{}", serde_json::json!({ "cases": cases }));
}

fn flow_bench(cfg: &dustball::Config, height_m: f64, counts: &[u64], reference: u64) {
    use dustball::flow::{free_molecular::FreeMolecular, projected_area, shadowed::ShadowedFreeStream, FreeStream};
    use dustball::geometry::grid::SphereGrid;
    let agg = exit_on_error(dustball::aggregate::build(cfg, &|_, _| {}));
    let t0 = Instant::now();
    let grid = SphereGrid::new(&agg.position, &agg.radius);
    let grid_s = t0.elapsed().as_secs_f64();
    let n = agg.len();
    let air = exit_on_error(dustball::atmosphere::nrlmsise00(&cfg.atmosphere, height_m));
    let fs = FreeStream::from_air(&air, cfg.trajectory.initial_speed_m_s);
    let walls = vec![dustball::thermal::initial_temperature_K(cfg); n];
    let area = projected_area(&grid, 1024);
    println!(
        "aggregate: {n} grains, grid {:?} built in {:.1} ms; free stream at {:.0} km: s = {:.1}, rho = {:.3e} kg/m3; projected area {:.4e} m2",
        grid.dims(),
        grid_s * 1e3,
        height_m / 1e3,
        fs.speed_ratio(),
        fs.density(),
        area
    );
    let fm = |m: u64| FreeMolecular { molecules: m, ..FreeMolecular::from_config(&cfg.flow) };
    let t0 = Instant::now();
    let refsol = exit_on_error(fm(reference).solve(&grid, &walls, &fs));
    let ref_s = t0.elapsed().as_secs_f64();
    let e = fs.energy_flux();
    let q = fs.dynamic_pressure();
    let lambda: Vec<f64> = (0..n).map(|i| refsol.heat_W[i] / (e * std::f64::consts::PI * agg.radius[i] * agg.radius[i])).collect();
    let exposed: Vec<usize> = (0..n).filter(|&i| lambda[i] >= 0.5).collect();
    println!(
        "reference: {reference} molecules in {ref_s:.1} s: C_D = {:.4} ± {:.4}, C_H = {:.4} ± {:.4}; {} exposed grains (heat >= 0.5 of a free grain's)",
        refsol.total_force_N[0] / (q * area),
        refsol.total_force_err_N[0] / (q * area),
        refsol.total_heat_W / (e * area),
        refsol.total_heat_err_W / (e * area),
        exposed.len()
    );
    println!();
    println!("| molecules | wall time (s) | drag rel. error (1σ) | drag vs reference | heat rel. error (1σ) | median exposed-grain heat error (1σ) | exposed grains within 10% (1σ) | interactions per molecule |");
    println!("|---|---|---|---|---|---|---|---|");
    let mut t_drag = vec![];
    let mut t_grain = vec![];
    for &m in counts {
        let t0 = Instant::now();
        let sol = exit_on_error(fm(m).solve(&grid, &walls, &fs));
        let wall = t0.elapsed().as_secs_f64();
        let d_rel = sol.total_force_err_N[0] / sol.total_force_N[0];
        let h_rel = sol.total_heat_err_W / sol.total_heat_W;
        let mut g: Vec<f64> = exposed.iter().map(|&i| sol.heat_err_W[i] / refsol.heat_W[i]).collect();
        g.sort_by(f64::total_cmp);
        let within = g.iter().filter(|&&x| x <= 0.1).count() as f64 / g.len().max(1) as f64;
        let median = g.get(g.len() / 2).copied().unwrap_or(f64::NAN);
        // time to 1% drag error and to 10% on the median exposed grain, by σ ∝ N^-1/2
        t_drag.push(wall * (d_rel / 0.01).powi(2));
        t_grain.push(wall * (median / 0.1).powi(2));
        println!(
            "| {m} | {wall:.2} | {:.3}% | {:+.3}% | {:.3}% | {:.1}% | {:.1}% | {:.2} |",
            100.0 * d_rel,
            100.0 * (sol.total_force_N[0] / refsol.total_force_N[0] - 1.0),
            100.0 * h_rel,
            100.0 * median,
            100.0 * within,
            sol.interactions as f64 / sol.molecules as f64
        );
    }
    let med = |mut v: Vec<f64>| {
        v.sort_by(f64::total_cmp);
        v[v.len() / 2]
    };
    println!();
    println!(
        "time to a 1% total-drag error: {:.3} s; to a 10% heat error on the median exposed grain: {:.2} s (from the runs above, σ ∝ N^-1/2)",
        med(t_drag),
        med(t_grain)
    );
    // the cheap model
    let sh = ShadowedFreeStream::from_config(&cfg.flow);
    let t0 = Instant::now();
    let ssol = sh.solve(&grid, &fs);
    let s_wall = t0.elapsed().as_secs_f64();
    let mut errs: Vec<f64> = exposed.iter().map(|&i| (ssol.heat_W[i] / refsol.heat_W[i] - 1.0).abs()).collect();
    errs.sort_by(f64::total_cmp);
    let fx_err: Vec<f64> = {
        let mut v: Vec<f64> = exposed.iter().map(|&i| (ssol.force_N[i][0] / refsol.force_N[i][0] - 1.0).abs()).collect();
        v.sort_by(f64::total_cmp);
        v
    };
    println!();
    println!(
        "shadowed-free-stream ({} rays per grain, Γ = {}, Λ = {}): {s_wall:.3} s; total drag {:+.2}%, total heat {:+.2}% against the reference; \
         exposed grains: median |heat error| {:.1}%, 90th percentile {:.1}%; median |drag error| {:.1}%",
        sh.rays_per_grain,
        sh.drag_coefficient,
        sh.heat_transfer_coefficient,
        100.0 * (ssol.total_force_N[0] / refsol.total_force_N[0] - 1.0),
        100.0 * (ssol.total_heat_W / refsol.total_heat_W - 1.0),
        100.0 * errs[errs.len() / 2],
        100.0 * errs[errs.len() * 9 / 10],
        100.0 * fx_err[fx_err.len() / 2]
    );
    let hidden: Vec<usize> = (0..n).filter(|&i| ssol.heat_W[i] == 0.0).collect();
    let fm_hidden_heat: f64 = hidden.iter().map(|&i| refsol.heat_W[i]).sum();
    let fm_hidden_drag: f64 = hidden.iter().map(|&i| refsol.force_N[i][0]).sum();
    println!(
        "grains fully shadowed in the cheap model: {} of {n}; they take {:.2}% of the free-molecular heat and {:.2}% of its drag",
        hidden.len(),
        100.0 * fm_hidden_heat / refsol.total_heat_W,
        100.0 * fm_hidden_drag / refsol.total_force_N[0]
    );
    // interactions per second per core
    println!();
    println!("| threads | molecules | wall time (s) | interactions | interactions per second | per core |");
    println!("|---|---|---|---|---|---|");
    for threads in [1, 2] {
        let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().expect("pool");
        let t0 = Instant::now();
        let sol = exit_on_error(pool.install(|| fm(2_000_000).solve(&grid, &walls, &fs)));
        let wall = t0.elapsed().as_secs_f64();
        let rate = sol.interactions as f64 / wall;
        println!("| {threads} | {} | {wall:.2} | {} | {rate:.3e} | {:.3e} |", sol.molecules, sol.interactions, rate / threads as f64);
    }
}

fn view_factor_bench(cfg: &dustball::Config, rays: &[u64]) {
    use dustball::geometry::grid::SphereGrid;
    use dustball::radiation::{radiative_heat, view_factors};
    let agg = exit_on_error(dustball::aggregate::build(cfg, &|_, _| {}));
    let grid = SphereGrid::new(&agg.position, &agg.radius);
    let n = agg.len();
    let area: Vec<f64> = agg.radius.iter().map(|r| 4.0 * std::f64::consts::PI * r * r).collect();
    // a test temperature field: 1500 K at the front (x min) to 300 K at the back
    let (xmin, xmax) = agg.position.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), p| (a.min(p[0]), b.max(p[0])));
    let temps: Vec<f64> = agg.position.iter().map(|p| 1500.0 - 1200.0 * (p[0] - xmin) / (xmax - xmin)).collect();
    let t_env = dustball::thermal::environment_temperature_K(cfg);
    let eps = cfg.material.emissivity;
    let mut runs = vec![];
    for &r in rays {
        let t0 = Instant::now();
        let vf = view_factors(&grid, r, cfg.radiation.seed);
        let wall = t0.elapsed().as_secs_f64();
        let q = radiative_heat(&vf, &area, &temps, eps, t_env);
        eprintln!("{r} rays per grain: {wall:.1} s");
        runs.push((r, wall, vf, q));
    }
    let (_, _, best_vf, best_q) = runs.last().expect("at least one ray count");
    println!(
        "{n} grains; errors against the {} rays-per-grain run; Eq. 11 for a 1500 K (front) to 300 K (back) field",
        best_vf.rays_per_grain
    );
    println!();
    println!("| rays per grain | wall time (s) | rays per second per core | non-zeros per grain | mean escape fraction | median rel. error of F > 0.01 (binomial 1σ) | median \\|Δq_rad\\| / emission |");
    println!("|---|---|---|---|---|---|---|");
    let threads = rayon::current_num_threads();
    for (r, wall, vf, q) in &runs {
        let mut rel: Vec<f64> = vf.value.iter().filter(|&&f| f > 0.01).map(|&f| vf.error(f) / f).collect();
        rel.sort_by(f64::total_cmp);
        let mut dq: Vec<f64> = (0..n)
            .map(|i| {
                let emission = dustball::constants::STEFAN_BOLTZMANN * eps * area[i] * temps[i].powi(4);
                (q[i] - best_q[i]).abs() / emission
            })
            .collect();
        dq.sort_by(f64::total_cmp);
        let mean_escape = vf.escape.iter().sum::<f64>() / n as f64;
        let dq_s = if std::ptr::eq(vf, best_vf) { "(reference)".to_string() } else { format!("{:.2}%", 100.0 * dq[n / 2]) };
        println!(
            "| {r} | {wall:.1} | {:.3e} | {:.0} | {mean_escape:.4} | {:.1}% | {dq_s} |",
            (*r as f64 * n as f64) / wall / threads as f64,
            vf.nonzeros() as f64 / n as f64,
            100.0 * rel.get(rel.len() / 2).copied().unwrap_or(f64::NAN),
        );
    }
}

fn flow_validation() {
    use dustball::flow::analytic::sphere_loads;
    use dustball::flow::{free_molecular::FreeMolecular, FreeStream};
    use dustball::geometry::grid::SphereGrid;
    let fm = |m: u64, seed: u64| FreeMolecular { molecules: m, batches: 32, seed, max_reflections: 10_000 };
    let r = 25e-6;
    let one = SphereGrid::new(&[[0.0; 3]], &[r]);
    println!("One sphere, r = 25 µm, N2, T∞ = 500 K, 4e6 molecules (32 batches), against the closed forms:");
    println!();
    println!("| s | T_w (K) | C_D exact | C_D Monte Carlo (1σ) | deviation | C_H exact | C_H Monte Carlo (1σ) | deviation |");
    println!("|---|---|---|---|---|---|---|---|");
    for s in [1.0, 5.0, 30.0] {
        for tw in [300.0, 1500.0] {
            let fs = FreeStream::with_speed_ratio(s, 1e19, 500.0);
            let sol = exit_on_error(fm(4_000_000, 21).solve(&one, &[tw], &fs));
            let (d, q) = sphere_loads(&fs, r, tw);
            let (kd, kq) = (fs.dynamic_pressure() * std::f64::consts::PI * r * r, fs.energy_flux() * std::f64::consts::PI * r * r);
            println!(
                "| {s} | {tw} | {:.5} | {:.5} ± {:.5} | {:+.3}% | {:.5} | {:.5} ± {:.5} | {:+.3}% |",
                d / kd,
                sol.total_force_N[0] / kd,
                sol.total_force_err_N[0] / kd,
                100.0 * (sol.total_force_N[0] / d - 1.0),
                q / kq,
                sol.total_heat_W / kq,
                sol.total_heat_err_W / kq,
                100.0 * (sol.total_heat_W / q - 1.0)
            );
        }
    }
    println!();
    println!("Statistical error against N (s = 5, T_w = 300 K):");
    println!();
    println!("| molecules | drag rel. error (1σ) | × √N | heat rel. error (1σ) | × √N |");
    println!("|---|---|---|---|---|");
    let fs = FreeStream::with_speed_ratio(5.0, 1e19, 500.0);
    for m in [31_250u64, 125_000, 500_000, 2_000_000, 8_000_000] {
        let sol = exit_on_error(fm(m, 4).solve(&one, &[300.0], &fs));
        let (ed, eq) = (sol.total_force_err_N[0] / sol.total_force_N[0], sol.total_heat_err_W / sol.total_heat_W);
        let rt = (sol.molecules as f64).sqrt();
        println!("| {} | {:.4}% | {:.3} | {:.4}% | {:.3} |", sol.molecules, 100.0 * ed, ed * rt, 100.0 * eq, eq * rt);
    }
    println!();
    println!("Two equal spheres (r = 25 µm) in line along the flow, T∞ = 200 K, T_w = 300 K, 2e6 molecules: drag of each over the isolated sphere's:");
    println!();
    println!("| gap (diameters) | s = 5: front | s = 5: rear | s = 30: front | s = 30: rear |");
    println!("|---|---|---|---|---|");
    for gap in [0.0, 1.0, 2.0, 3.0, 5.0, 7.0, 10.0] {
        let dx = 2.0 * r * (1.0 + gap);
        let grid = SphereGrid::new(&[[0.0; 3], [dx, 0.0, 0.0]], &[r, r]);
        let mut cells = vec![];
        for s in [5.0, 30.0] {
            let fs = FreeStream::with_speed_ratio(s, 1e19, 200.0);
            let (iso, _) = sphere_loads(&fs, r, 300.0);
            let sol = exit_on_error(fm(2_000_000, 6).solve(&grid, &[300.0, 300.0], &fs));
            cells.push(format!(
                "{:.4} ± {:.4} | {:.4} ± {:.4}",
                sol.force_N[0][0] / iso,
                sol.force_err_N[0][0] / iso,
                sol.force_N[1][0] / iso,
                sol.force_err_N[1][0] / iso
            ));
        }
        println!("| {gap} | {} | {} |", cells[0], cells[1]);
    }
    println!();
    println!(
        "View factor from a small sphere (r = 1e-3 R) to a sphere of radius R at centre distance d, 1e6 rays: exact (1 − √(1 − (R/d)²))/2:"
    );
    println!();
    println!("| R/d | exact | Monte Carlo (1σ) | deviation / σ |");
    println!("|---|---|---|---|");
    for d in [1.2, 2.0, 5.0] {
        let grid = SphereGrid::new(&[[0.0; 3], [d, 0.0, 0.0]], &[1e-3, 1.0]);
        let vf = dustball::radiation::view_factors(&grid, 1_000_000, 4);
        let f = vf.get(0, 1);
        let exact = 0.5 * (1.0 - (1.0 - 1.0 / (d * d)).sqrt());
        println!("| {:.3} | {exact:.5} | {f:.5} ± {:.5} | {:+.2} |", 1.0 / d, vf.error(exact), (f - exact) / vf.error(exact));
    }
}

fn coupling_bench(cfg: &dustball::Config, run_dir: &std::path::Path, factors: &[f64]) {
    use dustball::entry::coupled::{self, Setup, State};
    let agg = exit_on_error(dustball::aggregate::read_aggregate(&run_dir.join("aggregate.parquet")));
    let air = exit_on_error(dustball::atmosphere::AtmosphereTable::new(&cfg.atmosphere));
    let r_mean = agg.radius.iter().sum::<f64>() / agg.radius.len() as f64;
    let mut rows = vec![];
    for &f in factors {
        let mut c = cfg.clone();
        let k = &mut c.coupling;
        k.displacement_std_threshold_m *= f;
        k.density_change *= f;
        k.speed_change *= f;
        k.temperature_change *= f;
        k.view_factor_deformation_m *= f;
        k.rotation_angle_deg *= f;
        let setup = exit_on_error(Setup::new(&c, r_mean));
        let mut s = State::start(&c, &agg);
        let t = Instant::now();
        exit_on_error(coupled::run(&setup, &mut s, &mut |_| Ok(()), &mut |_| {}, &mut |_, _| Ok(())));
        let wall = t.elapsed().as_secs_f64();
        let onset = s.record.history.iter().find(|r| !r.rigid).map(|r| r.height_m).unwrap_or(f64::NAN);
        let end = s.record.history.last().map(|r| r.height_m).unwrap_or(f64::NAN);
        let tracks = exit_on_error(dustball::ablation::simulate(&c, &s.record.separated, &air, &|| {}));
        let lc = dustball::products::lightcurve(&c, &tracks);
        rows.push((
            f,
            wall,
            s.counts.flow_solutions,
            s.counts.rescalings,
            onset,
            end,
            lc,
            s.record.history.last().map(|r| r.rotation_frequency_Hz).unwrap_or(0.0),
        ));
    }
    println!("| factor | wall (s) | flow solutions | rescalings | DEM onset height (km) | hand-over height (km) | rotation at hand-over (Hz) | peak (mag) at (km) | max abs. mag. difference from factor {} |", factors[0]);
    println!("|---|---|---|---|---|---|---|---|---|");
    let reference = rows[0].6.clone();
    for (f, wall, sol, resc, onset, end, lc, rot) in &rows {
        let (ph, pm) = lc.peak().unwrap_or((f64::NAN, f64::NAN));
        // compare magnitudes at the reference's heights where both are brighter than +8
        let mut dmax: f64 = 0.0;
        for (i, &h) in reference.height_m.iter().enumerate() {
            if reference.abs_mag[i] < 8.0 {
                if let Some(m) = lc.magnitude_at_height(h) {
                    dmax = dmax.max((m - reference.abs_mag[i]).abs());
                }
            }
        }
        println!(
            "| {f} | {wall:.1} | {sol} | {resc} | {:.3} | {:.3} | {rot:.2} | {pm:.2} at {:.2} | {dmax:.3} |",
            onset / 1e3,
            end / 1e3,
            ph / 1e3
        );
    }
}

fn dsmc_sphere_bench(
    cfg: &dustball::Config,
    knudsen: &[f64],
    domain_diameters: &[f64],
    molecules: u64,
    sample_flow_times: f64,
    (t_inf, u, t_w): (f64, f64, f64),
) {
    use dustball::flow::dsmc::{collision::Vhs, Dsmc};
    use dustball::flow::free_molecular::FreeMolecular;
    use dustball::flow::FreeStream;
    use dustball::geometry::grid::SphereGrid;
    let r = 1e-3;
    let grid = SphereGrid::new(&[[0.0; 3]], &[r]);
    let sp = Vhs::n2();
    let threads = rayon::current_num_threads() as f64;
    use dustball::flow::analytic::sphere_drag_coefficient_loth2008;
    let gamma = 1.4;
    let mach = u / (gamma * dustball::constants::BOLTZMANN * t_inf / sp.mass_kg).sqrt();
    let s_ratio = u / (2.0 * dustball::constants::BOLTZMANN * t_inf / sp.mass_kg).sqrt();
    println!("Sphere D = {:.0} mm in N2: U = {u} m/s, T∞ = {t_inf} K, T_w = {t_w} K: M = {mach:.2}, s = {s_ratio:.2}", 2e3 * r);
    println!();
    println!("| Kn | domain (D) | Re∞ | C_D DSMC | C_D free-molecular | ΔC_D / C_D | C_D Loth (2008) | DSMC / Loth − 1 | C_H DSMC | C_H free-mol. | ΔC_H / C_H | DSMC wall (s) | FM wall (s) | steady | steps × dt | molecules / free stream | moves / s / core | collisions / s / core |");
    println!("|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|");
    for (i, &kn) in knudsen.iter().enumerate() {
        let domain_diameters = domain_diameters[i.min(domain_diameters.len() - 1)];
        let lambda = kn * 2.0 * r;
        let n_inf = sp.mean_free_path(1.0, t_inf) / lambda; // λ ∝ 1/n
        let fs = FreeStream::n2(u, n_inf, t_inf);
        let mut c = cfg.flow.clone();
        c.domain_size_m = domain_diameters * 2.0 * r;
        c.front_distance_m = 0.25 * c.domain_size_m;
        c.dsmc.molecules_in_domain = molecules;
        c.dsmc.sample_flow_times = sample_flow_times;
        c.batches = 16;
        let (d, st) = exit_on_error(Dsmc::from_config(&c).solve(&grid, &[t_w], &fs));
        let fm =
            exit_on_error(FreeMolecular { molecules: 4_000_000, batches: 16, seed: 9, max_reflections: 100 }.solve(&grid, &[t_w], &fs));
        let q = fs.dynamic_pressure() * std::f64::consts::PI * r * r;
        let e = fs.energy_flux() * std::f64::consts::PI * r * r;
        let (cd, cdf) = (d.total_force_N[0] / q, fm.total_force_N[0] / q);
        let (ecd, ecdf) = (d.total_force_err_N[0] / q, fm.total_force_err_N[0] / q);
        let (ch, chf) = (d.total_heat_W / e, fm.total_heat_W / e);
        let (ech, echf) = (d.total_heat_err_W / e, fm.total_heat_err_W / e);
        let dd = cd / cdf - 1.0;
        let edd = (ecd * ecd + ecdf * ecdf).sqrt() / cdf;
        // the published model at the same Mach and Reynolds numbers (VHS viscosity)
        let re = fs.density() * u * 2.0 * r / sp.viscosity(t_inf);
        let cd_loth = sphere_drag_coefficient_loth2008(mach, re, t_w / t_inf, gamma);
        let free_stream_molecules = (c.domain_size_m.powi(3) - 4.0 / 3.0 * std::f64::consts::PI * r.powi(3)) * n_inf / st.weight;
        println!(
            "| {kn} | {domain_diameters} | {re:.3} | {cd:.4} ± {ecd:.4} | {cdf:.4} ± {ecdf:.4} | {:+.2} ± {:.2} % | {cd_loth:.4} | {:+.1} % | {ch:.4} ± {ech:.4} | {chf:.4} ± {echf:.4} | {:+.2} % | {:.1} | {:.2} | {} ({:.3}) | {} × {:.2e} s | {:.2} | {:.2e} | {:.2e} |",
            100.0 * dd,
            100.0 * edd,
            100.0 * (cd / cd_loth - 1.0),
            100.0 * (ch / chf - 1.0),
            st.wall_time_s,
            fm.wall_time_s,
            st.steady,
            st.transient_settling,
            st.steps,
            st.time_step_s,
            st.mean_molecules / free_stream_molecules,
            st.molecule_moves as f64 / st.wall_time_s / threads,
            st.collisions as f64 / st.wall_time_s / threads
        );
        let _ = echf;
    }
}
