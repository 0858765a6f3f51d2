//! `dustball-bench`: flow, view-factors, dsmc-sphere.
#![allow(clippy::too_many_arguments)]

use dustball::cli::exit_on_error;
#[allow(unused_imports)]
use std::time::Instant;

pub fn flow_bench(cfg: &dustball::Config, height_m: f64, counts: &[u64], reference: u64) {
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

pub fn view_factor_bench(cfg: &dustball::Config, rays: &[u64]) {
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

pub fn dsmc_sphere_bench(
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

/// A sphere (diameter D = 2 mm; by default N2 at 300 K and 8 km/s: M = 22.7,
/// s = 19, T_w = 300 K) at several Knudsen numbers λ∞/D: DSMC against the collisionless solver,
/// drag and heat coefficients, cost, and the DSMC rates (moves and
/// collisions per second per core).
/// Domain edge in sphere diameters: one value, or one per Knudsen number.
/// Free-stream speed (m/s).
/// Free-stream temperature (K).
/// Sphere surface temperature (K).
pub fn dsmc_sphere(
    cfg: &dustball::Config,
    knudsen: Vec<f64>,
    domain_diameters: Vec<f64>,
    molecules: u64,
    sample_flow_times: f64,
    speed_m_s: f64,
    gas_temperature_k: f64,
    wall_temperature_k: f64,
) {
    if domain_diameters.len() != 1 && domain_diameters.len() != knudsen.len() {
        eprintln!(
            "error: --domain-diameters takes one value or one per --knudsen value ({} given for {})",
            domain_diameters.len(),
            knudsen.len()
        );
        std::process::exit(2);
    }
    for (key, v) in [("--speed-m-s", speed_m_s), ("--gas-temperature-k", gas_temperature_k), ("--wall-temperature-k", wall_temperature_k)] {
        if !(v.is_finite() && v > 0.0) {
            eprintln!("error: {key} = {v}: must be a positive number");
            std::process::exit(2);
        }
    }
    dsmc_sphere_bench(cfg, &knudsen, &domain_diameters, molecules, sample_flow_times, (gas_temperature_k, speed_m_s, wall_temperature_k))
}
