//! `dustball-bench`: dem, dem-timestep, collide-timestep.
#![allow(clippy::too_many_arguments)]

use dustball::cli::exit_on_error;
#[allow(unused_imports)]
use std::time::Instant;

pub fn dem_bench(cfg: &dustball::Config, steps: u64, repeat: usize, only: &[String], thread_counts: &[usize]) {
    use dustball::dem::contact::ringl_urbassek::ContactLaw;
    use dustball::dem::contact::{equilibrium_overlap, reduced_radius};
    use dustball::dem::system::{Dem, Grains};
    // the cases' JSON names (`--cases`), in the order they run
    const KEYS: [&str; 3] = ["draconid96-build-order", "draconid96", "close-packed-ball"];
    for c in only {
        if !KEYS.contains(&c.as_str()) {
            eprintln!("error: --cases {c}: not a case (allowed: {})", KEYS.join(", "));
            std::process::exit(2);
        }
    }
    if let Some(t) = thread_counts.iter().find(|&&t| t == 0) {
        eprintln!("error: --threads {t}: must be at least 1");
        std::process::exit(2);
    }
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
    // the scene's aggregate (draconid96 by default: the keys keep that name)
    let scene = format!("the scene's aggregate (loose, porosity {:.2})", cfg.aggregate.porosity);
    for (name, key, g) in [
        (format!("{scene}, build order"), KEYS[0], &random_order),
        (format!("{scene}, Morton order"), KEYS[1], &loose),
        ("close-packed ball".to_string(), KEYS[2], &dense),
    ] {
        if !only.is_empty() && !only.iter().any(|c| c == key) {
            continue;
        }
        let mut base = 0.0;
        for &threads in thread_counts {
            let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().expect("pool");
            let mut wall = f64::INFINITY;
            let mut rebuild_best = f64::INFINITY;
            let mut contacts_per_grain = 0.0;
            let mut taken = steps;
            for _ in 0..repeat.max(1) {
                let t_new = Instant::now();
                let mut dem = Dem::new(law, g.clone(), cfg.dem.time_step_s, 0.17);
                let built_s = t_new.elapsed().as_secs_f64();
                contacts_per_grain = 2.0 * dem.counters.bonds as f64 / g.len() as f64;
                let t0 = Instant::now();
                // the coupled stage's steps: longer where nothing is fast (dem.quiet_step_factor)
                taken = exit_on_error(pool.install(|| dem.run_quiet(steps)));
                let w = t0.elapsed().as_secs_f64();
                // what a copy of the DEM costs (`Dem::run_quiet` takes one before each long step)
                let t_copy = Instant::now();
                let copy = std::hint::black_box(pool.install(|| dem.clone()));
                let copy_s = t_copy.elapsed().as_secs_f64();
                drop(copy);
                // what a rebuild of the neighbour lists costs (the fastest of 5)
                let mut rebuild_s = f64::INFINITY;
                for _ in 0..5 {
                    let t = Instant::now();
                    pool.install(|| dem.rebuild_lists());
                    rebuild_s = rebuild_s.min(t.elapsed().as_secs_f64());
                }
                eprintln!(
                    "{name}, {threads} threads: {w:.3} s; {} neighbour pairs, {} contacts; built in {built_s:.3} s; a copy of the DEM {copy_s:.4} s; a rebuild of the lists {rebuild_s:.4} s; step {:e} s; timers {}",
                    dem.pair_count(),
                    dem.counters.bonds,
                    dem.last_step_s,
                    serde_json::to_string(&dem.timers).expect("json")
                );
                wall = wall.min(w);
                rebuild_best = rebuild_best.min(rebuild_s);
            }
            // grain-steps of the steps taken; the flight is that of `steps` steps of dt
            let rate = g.len() as f64 * taken as f64 / wall;
            if threads == 1 {
                base = rate;
            }
            let flight = dt * steps as f64 / wall;
            println!(
                "| {name} | {} | {contacts_per_grain:.2} | {threads} | {steps} | {wall:.3} | {rate:.3e} | {:.3e} (speed-up {}) | {:.3} |",
                g.len(),
                rate / threads as f64,
                if base > 0.0 { format!("{:.2}", rate / base) } else { "n/a: no 1-thread run".to_string() },
                flight * 1e6
            );
            cases.push(serde_json::json!({
                "name": key, "grains": g.len(), "contacts_per_grain": contacts_per_grain, "threads": threads,
                "time_step_s": dt * steps as f64 / taken as f64, "base_time_step_s": dt, "steps_taken": taken, "friction_integration": format!("{:?}", cfg.dem.friction_integration),
                "steps": steps, "wall_s": wall, "rebuild_s": rebuild_best, "grain_steps_per_s": rate, "flight_s_per_wall_s": flight,
            }));
        }
    }
    println!("{}", serde_json::json!({ "cases": cases }));
}

pub fn dem_timestep_bench(cfg: &dustball::Config, steps: &[f64]) {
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

/// Sticking speed, final overlap and energy error of two 50 µm grains against the time step.
pub fn collide_timestep(cfg: &dustball::Config, time_step_s: Vec<f64>) {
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
        let law = ContactLaw::new(cfg);
        let vc = sticking_speed(&law, &base, 1e-5).map(|v| format!("{v:.5}")).unwrap_or_else(|e| format!("unstable ({e})"));
        let t0 = Instant::now();
        let o = collide(&law, &base);
        let ms = t0.elapsed().as_secs_f64() * 1e3;
        let ov = o.map(|o| format!("{:.2e}", o.final_overlap_m / o.equilibrium_overlap_m - 1.0)).unwrap_or_else(|_| "unstable".into());
        let mut elastic = law;
        elastic.surface_energy = 0.0;
        elastic.dissipation = 0.0;
        let e = collide(&elastic, &Collision { speed_m_s: 1.0, ..base })
            .map(|o| format!("{:.2e}", o.kinetic_energy_ratio - 1.0))
            .unwrap_or_else(|_| "unstable".into());
        println!("| {dt:e} | {vc} | {ov} | {e} | {ms:.3} |");
    }
}
