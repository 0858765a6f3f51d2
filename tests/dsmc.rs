//! DSMC verifications: conservation in collisions, the equilibrium VHS
//! collision rate, translational and rotational relaxation at the theoretical
//! rates, and agreement with the free-molecular solver at a large Knudsen number.

use dustball::constants::BOLTZMANN;
use dustball::flow::dsmc::collision::{collide, ntc_cell, sigma_g_max_guess, Molecule, Vhs};
use dustball::flow::maxwell::{normal_pair, rotational_energy};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use std::f64::consts::PI;

fn gas(sp: &Vhs, n: usize, t_xyz: [f64; 3], t_rot: f64, seed: u64) -> Vec<Molecule> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    (0..n)
        .map(|_| {
            let (a, b) = normal_pair(&mut rng);
            let (c, _) = normal_pair(&mut rng);
            let s = |t: f64| (BOLTZMANN * t / sp.mass_kg).sqrt();
            Molecule {
                velocity: [s(t_xyz[0]) * a, s(t_xyz[1]) * b, s(t_xyz[2]) * c],
                rotational_energy_J: sp.mass_kg * rotational_energy(BOLTZMANN * t_rot / sp.mass_kg, &mut rng),
            }
        })
        .collect()
}

/// Translational temperatures per axis and the rotational one.
fn temperatures(sp: &Vhs, g: &[Molecule]) -> ([f64; 3], f64) {
    let n = g.len() as f64;
    let mut mean = [0.0; 3];
    for m in g {
        for k in 0..3 {
            mean[k] += m.velocity[k] / n;
        }
    }
    let mut t = [0.0; 3];
    let mut e_rot = 0.0;
    for m in g {
        for k in 0..3 {
            t[k] += sp.mass_kg * (m.velocity[k] - mean[k]).powi(2) / (n * BOLTZMANN);
        }
        e_rot += m.rotational_energy_J / n;
    }
    (t, e_rot / BOLTZMANN)
}

#[test]
fn collisions_conserve_momentum_and_energy_to_round_off() {
    let sp = Vhs::n2();
    let mut rng = ChaCha8Rng::seed_from_u64(1);
    let g = gas(&sp, 2000, [3000.0; 3], 800.0, 2);
    for k in 0..1000 {
        let (mut a, mut b) = (g[2 * k], g[2 * k + 1]);
        let p0: Vec<f64> = (0..3).map(|i| a.velocity[i] + b.velocity[i]).collect();
        let e = |a: &Molecule, b: &Molecule| {
            let sq = |v: [f64; 3]| v[0] * v[0] + v[1] * v[1] + v[2] * v[2];
            0.5 * sp.mass_kg * (sq(a.velocity) + sq(b.velocity)) + a.rotational_energy_J + b.rotational_energy_J
        };
        let e0 = e(&a, &b);
        collide(&sp, &mut a, &mut b, &mut rng);
        let scale = (0..3).map(|i| g[2 * k].velocity[i].abs() + g[2 * k + 1].velocity[i].abs()).fold(0.0, f64::max);
        for i in 0..3 {
            assert!((a.velocity[i] + b.velocity[i] - p0[i]).abs() < 1e-13 * scale);
        }
        assert!((e(&a, &b) - e0).abs() < 1e-13 * e0, "energy {} vs {e0}", e(&a, &b));
        assert!(a.rotational_energy_J >= 0.0 && b.rotational_energy_J >= 0.0);
    }
}

/// A gas at rest in one cell: the NTC scheme collides at the equilibrium rate
/// ½ n ν V of the VHS model (Bird 4.64) within 2 %.
#[test]
fn the_collision_rate_of_a_gas_at_rest_is_the_vhs_theory() {
    let sp = Vhs::n2();
    for &t in &[300.0, 1500.0] {
        let n_sim = 20_000;
        let n_real = 1e20;
        let volume = 1e-6;
        let weight = n_real * volume / n_sim as f64;
        let mut g = gas(&sp, n_sim, [t; 3], t, 3);
        let nu = sp.collision_frequency(n_real, t);
        let dt = 0.02 / nu;
        let mut sgmax = sigma_g_max_guess(&sp, t);
        let mut rem = 0.0;
        let mut rng = ChaCha8Rng::seed_from_u64(4);
        // settle (σg)_max, then count
        for _ in 0..20 {
            ntc_cell(&sp, &mut g, volume, weight, dt, &mut sgmax, &mut rem, &mut rng);
        }
        let steps = 200;
        let mut collisions = 0;
        for _ in 0..steps {
            collisions += ntc_cell(&sp, &mut g, volume, weight, dt, &mut sgmax, &mut rem, &mut rng).collisions;
        }
        // simulated collisions expected: ½ N ν dt per step (N(N−1) pairs: ν (N−1)/N)
        let expected = 0.5 * n_sim as f64 * nu * (n_sim - 1) as f64 / n_sim as f64 * dt * steps as f64;
        let ratio = collisions as f64 / expected;
        assert!((ratio - 1.0).abs() < 0.02, "T = {t} K: {collisions} collisions, expected {expected:.0} (ratio {ratio:.4})");
    }
}

/// A translational anisotropy (T_x ≠ T_y = T_z, rotation frozen) decays at
/// the rate p/μ of the VHS viscosity (exact for Maxwell molecules, within a
/// few per cent for VHS N2): within 5 %.
#[test]
fn a_translational_anisotropy_relaxes_at_the_viscous_rate() {
    let mut sp = Vhs::n2();
    sp.rotational_collision_number = f64::INFINITY;
    let t0 = 500.0;
    let n_sim = 100_000;
    let n_real = 1e21;
    let volume = 1e-6;
    let weight = n_real * volume / n_sim as f64;
    let mut g = gas(&sp, n_sim, [1.2 * t0, 0.9 * t0, 0.9 * t0], t0, 5);
    let rate = n_real * BOLTZMANN * t0 / sp.viscosity(t0);
    let dt = 0.02 / rate;
    let mut sgmax = sigma_g_max_guess(&sp, t0);
    let mut rem = 0.0;
    let mut rng = ChaCha8Rng::seed_from_u64(6);
    let (t_start, _) = temperatures(&sp, &g);
    let d0 = t_start[0] - 0.5 * (t_start[1] + t_start[2]);
    let steps = 50; // one relaxation time
    for _ in 0..steps {
        ntc_cell(&sp, &mut g, volume, weight, dt, &mut sgmax, &mut rem, &mut rng);
    }
    let (t_end, _) = temperatures(&sp, &g);
    let d1 = t_end[0] - 0.5 * (t_end[1] + t_end[2]);
    let measured = -(d1 / d0).ln() / (steps as f64 * dt);
    assert!((measured / rate - 1.0).abs() < 0.05, "measured {measured:.4e} /s, p/μ = {rate:.4e} /s");
}

/// Rotation started cold relaxes towards the translational temperature at
/// the rate of the Larsen–Borgnakke exchange.
///
/// The expected rate is written out here, not taken from the code: Landau–
/// Teller relaxation d(T_tr − T_rot)/dt = −(5/3)(T_tr − T_rot)/τ, with
/// 1/τ = (ν/Z) × ζ_t/(ζ_t + 1): ν is Bird's VHS collision frequency (Eq.
/// 4.64, N2 of Table A1), a molecule is offered the exchange with probability
/// 1/Z per collision, and an LB sample with two rotational degrees of freedom
/// gives it, on average, the fraction 1/(ζ_t + 1) of the pair's ζ_t kT + E_rot
/// (the Borgnakke–Larsen distribution for ζ_r = 2: a Beta(1, ζ_t) fraction of
/// the pair energy), i.e. it moves ζ_t/(ζ_t + 1) of the way to
/// kT. That last factor is derived for this procedure (it is not a published
/// constant): the configured Z = 5 is a probability per collision, and the
/// continuum rotational collision number it stands for is Z(1 + 1/ζ_t) = 7.8
/// (docs/model.md).
#[test]
fn rotation_relaxes_at_the_larsen_borgnakke_rate() {
    let sp = Vhs::n2();
    let t0 = 1000.0;
    let n_sim = 100_000;
    let n_real = 1e21;
    let volume = 1e-6;
    let weight = n_real * volume / n_sim as f64;
    // T_tr 1000 K, T_rot 800 K: equilibrium at (3·1000 + 2·800)/5 = 920 K
    let mut g = gas(&sp, n_sim, [t0; 3], 0.8 * t0, 7);
    let t_eq = (3.0 * t0 + 2.0 * 0.8 * t0) / 5.0;
    let rate = sp.rotational_relaxation_rate(n_real, t_eq);
    let (d_ref, t_ref, w, z) = (4.17e-10, 273.0, 0.74, 5.0);
    let nu = 4.0 * d_ref * d_ref * n_real * (PI * BOLTZMANN * t_ref / sp.mass_kg).sqrt() * (t_eq / t_ref).powf(1.0 - w);
    let zeta_t = 2.5 - w;
    let written_out = 5.0 / 3.0 * nu / z * zeta_t / (zeta_t + 1.0);
    assert!((rate / written_out - 1.0).abs() < 1e-12, "{rate} vs {written_out}");
    let dt = 0.02 / rate;
    let mut sgmax = sigma_g_max_guess(&sp, t0);
    let mut rem = 0.0;
    let mut rng = ChaCha8Rng::seed_from_u64(8);
    let diff = |g: &[Molecule]| {
        let (t, r) = temperatures(&sp, g);
        (t[0] + t[1] + t[2]) / 3.0 - r
    };
    let d0 = diff(&g);
    let energy = |g: &[Molecule]| {
        let (t, r) = temperatures(&sp, g);
        1.5 * (t[0] + t[1] + t[2]) / 3.0 + r
    };
    let e0 = energy(&g);
    let steps = 50;
    for _ in 0..steps {
        ntc_cell(&sp, &mut g, volume, weight, dt, &mut sgmax, &mut rem, &mut rng);
    }
    let d1 = diff(&g);
    let measured = -(d1 / d0).ln() / (steps as f64 * dt);
    assert!((measured / rate - 1.0).abs() < 0.05, "measured {measured:.4e} /s, LB theory {rate:.4e} /s");
    // and the total energy is unchanged (momentum too: the thermal energy is exact)
    assert!((energy(&g) / e0 - 1.0).abs() < 1e-9, "{} vs {e0}", energy(&g));
}

#[test]
fn vhs_n2_has_the_right_viscosity_and_mean_free_path() {
    let sp = Vhs::n2();
    // Bird's VHS N2 reproduces μ(273 K) = 1.656e-5 Pa s
    assert!((sp.viscosity(273.0) / 1.656e-5 - 1.0).abs() < 0.01, "{}", sp.viscosity(273.0));
    // Bird (1994) Table A1 for N2: d_ref = 4.17e-10 m at T_ref = 273 K, ω = 0.74
    assert_eq!((sp.reference_diameter_m, sp.reference_temperature_K, sp.viscosity_index), (4.17e-10, 273.0, 0.74));
    let (d, t_ref, w, m) = (4.17e-10, 273.0, 0.74, sp.mass_kg);
    for (n, t) in [(2.6867805e25, 273.0), (1.2e19, 195.0), (5e17, 900.0)] {
        let lam = sp.mean_free_path(n, t);
        // Bird Eq. 4.65: λ = (T/T_ref)^(ω−1/2) / (√2 π d_ref² n)
        let bird_465 = (t / t_ref).powf(w - 0.5) / (2f64.sqrt() * PI * d * d * n);
        assert!((lam / bird_465 - 1.0).abs() < 1e-12, "n {n}, T {t}: {lam} vs Bird 4.65 {bird_465}");
        // Bird Eq. 4.52, from the viscosity: λ = 2(7−2ω)(5−2ω) μ / (15 n (2π m k T)^½)
        let bird_452 = 2.0 * (7.0 - 2.0 * w) * (5.0 - 2.0 * w) * sp.viscosity(t) / (15.0 * n * (2.0 * PI * m * BOLTZMANN * t).sqrt());
        assert!((lam / bird_452 - 1.0).abs() < 1e-12, "n {n}, T {t}: {lam} vs Bird 4.52 {bird_452}");
    }
    // (at n = 1.2e19 m⁻³, T = 195 K, near 100 km, this is 9.95 cm; the paper
    // quotes 14 cm at 100 km for its own atmosphere)
}

/// At Kn = λ∞/D ≈ 1000 the gas hardly collides: DSMC and the collisionless
/// solver give the same drag and heat on a sphere within their statistical
/// errors (3σ of the difference).
#[test]
fn dsmc_agrees_with_the_free_molecular_solver_at_a_large_knudsen_number() {
    use dustball::flow::dsmc::Dsmc;
    use dustball::flow::free_molecular::FreeMolecular;
    use dustball::flow::FreeStream;
    use dustball::geometry::grid::SphereGrid;
    let r = 1e-3;
    let grid = SphereGrid::new(&[[0.0; 3]], &[r]);
    let sp = Vhs::n2();
    let t_inf = 300.0;
    // λ = 1000 D
    let n = sp.collision_frequency(1.0, t_inf);
    let c_mean = (8.0 * BOLTZMANN * t_inf / (std::f64::consts::PI * sp.mass_kg)).sqrt();
    let n_inf = c_mean / (n * 1000.0 * 2.0 * r);
    let fs = FreeStream::n2(8000.0, n_inf, t_inf);
    let wall = [500.0];
    let mut cfg = dustball::config::Config::default().flow;
    cfg.domain_size_m = 8e-3;
    cfg.front_distance_m = 2e-3;
    cfg.dsmc.molecules_in_domain = 100_000;
    cfg.dsmc.sample_flow_times = 40.0;
    cfg.batches = 16;
    let (d, stats) = Dsmc::from_config(&cfg).solve(&grid, &wall, &fs).unwrap();
    eprintln!("{stats:?}");
    assert!(stats.steady, "settled to {}", stats.transient_settling);
    // the λ rule alone would give 2 cells per axis; the body-size rule
    // (flow.dsmc.cells_per_body_size = 2 per 2 mm across 8 mm) gives 8
    assert_eq!(stats.cells, 8usize.pow(3), "cells resolve the body");
    assert!(stats.collisions < stats.molecule_moves / 500, "{} collisions in {} moves", stats.collisions, stats.molecule_moves);
    let fm = FreeMolecular { molecules: 2_000_000, batches: 16, seed: 9, max_reflections: 100 }.solve(&grid, &wall, &fs).unwrap();
    let z = |a: f64, ea: f64, b: f64, eb: f64| (a - b).abs() / (ea * ea + eb * eb).sqrt();
    let zd = z(d.total_force_N[0], d.total_force_err_N[0], fm.total_force_N[0], fm.total_force_err_N[0]);
    let zq = z(d.total_heat_W, d.total_heat_err_W, fm.total_heat_W, fm.total_heat_err_W);
    assert!(zd < 3.0, "drag {} ± {} vs {} ± {}", d.total_force_N[0], d.total_force_err_N[0], fm.total_force_N[0], fm.total_force_err_N[0]);
    assert!(zq < 3.0, "heat {} ± {} vs {} ± {}", d.total_heat_W, d.total_heat_err_W, fm.total_heat_W, fm.total_heat_err_W);
    // and the DSMC error is small enough for the test to mean something
    assert!(d.total_force_err_N[0] < 0.02 * d.total_force_N[0]);
}

/// `flow.solver = "auto"`: DSMC below the threshold Knudsen number, the
/// collisionless solver above it, with the estimated error 0.25/Kn.
#[test]
fn auto_chooses_by_the_knudsen_number_of_the_meteoroid() {
    use dustball::config::FlowSolver;
    use dustball::flow::{choose_solver, FreeStream, COLLISION_DRAG_COEFFICIENT};
    use dustball::geometry::grid::SphereGrid;
    let sp = Vhs::n2();
    let cfg = dustball::config::Config::default().flow;
    assert_eq!(cfg.auto_knudsen_threshold, 10.0);
    // two touching spheres: largest extent 4 mm
    let grid = SphereGrid::new(&[[0.0; 3], [2e-3, 0.0, 0.0]], &[1e-3, 1e-3]);
    for kn in [3.0, 9.0, 11.0, 300.0] {
        let n = sp.mean_free_path(1.0, 200.0) / (kn * 4e-3);
        let fs = FreeStream::n2(20e3, n, 200.0);
        let c = choose_solver(&cfg, &grid, &fs);
        assert!((c.knudsen_number / kn - 1.0).abs() < 1e-6, "{} vs {kn}", c.knudsen_number);
        assert_eq!(c.solver, if kn < 10.0 { FlowSolver::Dsmc } else { FlowSolver::FreeMolecular }, "Kn {kn}");
        assert!((c.estimated_collision_error * kn / COLLISION_DRAG_COEFFICIENT - 1.0).abs() < 1e-6);
    }
}

/// The coefficient of the "auto" error estimate against its source: the
/// DSMC−free-molecular drag differences measured on a sphere and tabulated in
/// docs/validation.md (M = 4, 6 and 22.7; `dustball-bench dsmc-sphere`).
/// Over 1 ≤ Kn ≤ 10, where "auto" switches, Kn × |ΔC_D/C_D| must stay below
/// the coefficient at every measured point, and the coefficient must not be
/// a loose bound (at most 1.5 times the largest measured value).
#[test]
fn the_auto_error_coefficient_bounds_the_measured_collision_effect() {
    use dustball::flow::COLLISION_DRAG_COEFFICIENT;
    let doc = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/docs/validation.md")).unwrap();
    let mut measured = Vec::new();
    let mut column = None;
    for line in doc.lines() {
        if line.starts_with("| Kn |") {
            column = line.split('|').position(|c| c.contains("ΔC_D vs free-molecular"));
            continue;
        }
        if !line.starts_with('|') {
            column = None;
            continue;
        }
        let (Some(k), cells) = (column, line.split('|').collect::<Vec<_>>()) else { continue };
        let Ok(kn) = cells[1].trim().parse::<f64>() else { continue };
        // "−6.0 ± 0.4 %": the central value, with the typographic minus
        let v = cells[k].split('±').next().unwrap().trim().replace('−', "-").replace('+', "");
        let dcd: f64 = v.parse::<f64>().unwrap() / 100.0;
        if (1.0..=10.0).contains(&kn) {
            measured.push((kn, dcd));
        }
    }
    assert!(measured.len() >= 9, "the three DSMC sphere tables: {measured:?}");
    let largest = measured.iter().map(|(kn, d)| kn * d.abs()).fold(0.0, f64::max);
    for (kn, d) in &measured {
        assert!(kn * d.abs() <= COLLISION_DRAG_COEFFICIENT, "Kn {kn}: Kn·|ΔC_D/C_D| = {}", kn * d.abs());
    }
    assert!(COLLISION_DRAG_COEFFICIENT <= 1.5 * largest, "coefficient {COLLISION_DRAG_COEFFICIENT} against largest {largest}");
}

/// Sub-cells: as fine as the local mean free path asks, as coarse as the
/// molecules in the cell need (`flow.dsmc.min_molecules_per_subcell`).
#[test]
fn subcells_follow_the_mean_free_path_and_the_molecule_count() {
    use dustball::flow::dsmc::subcells_per_axis;
    // λ = h/10, 3 per λ: 30 asked, 8 at most; 1e6 molecules allow 50 per axis
    assert_eq!(subcells_per_axis(1.0, 0.1, 1e6, 3.0, 8, 8.0), 8);
    // the same cell with 100 molecules: 12.5 per sub-cell at 2³, 3.7 at 3³
    assert_eq!(subcells_per_axis(1.0, 0.1, 100.0, 3.0, 8, 8.0), 2);
    // a sparse cell is not split at all, however short λ
    assert_eq!(subcells_per_axis(1.0, 0.01, 3.0, 3.0, 8, 8.0), 1);
    // a cell already finer than λ/3 is not split either
    assert_eq!(subcells_per_axis(1.0, 10.0, 1e6, 3.0, 8, 8.0), 1);
    // λ = h: 3 per axis, 27 sub-cells of 37 molecules
    assert_eq!(subcells_per_axis(1.0, 1.0, 1000.0, 3.0, 8, 8.0), 3);
}

/// A sphere at Kn = 0.1 against experiment: Ashkenas (1961, "Wind tunnel
/// measurements of sphere drag at supersonic speeds and low Reynolds numbers",
/// J. Fluid Mech. 10, 550) measured C_D = 1.73 at Re∞ = 50 and M = 3.8–4.3
/// (supply at 300 K). Here M = 4 in N2 (T∞ = 71.4 K, U = 689 m/s), Re∞ = 50
/// with the VHS viscosity (Kn = 0.098), the sphere at the supply temperature.
/// Sub-cells holding a molecule or two (repeated collisions of one pair) gave
/// 2.455 ± 0.014, 42 % high; with at least 8 molecules per sub-cell 1.706 ±
/// 0.012 (1e5 molecules, docs/validation.md); with 0.083 D cells in a 4 D
/// domain 1.608 ± 0.005 (−7.1 %). Fewer molecules here, for time.
#[test]
fn a_sphere_at_knudsen_0_1_has_the_measured_drag() {
    use dustball::flow::dsmc::Dsmc;
    use dustball::flow::FreeStream;
    use dustball::geometry::grid::SphereGrid;
    let r = 1e-3;
    let grid = SphereGrid::new(&[[0.0; 3]], &[r]);
    let sp = Vhs::n2();
    let t_inf = 300.0 / (1.0 + 0.2 * 16.0);
    let u = 4.0 * (1.4 * BOLTZMANN * t_inf / sp.mass_kg).sqrt();
    // Re∞ = ρ U D / μ(T∞) = 50
    let n_inf = 50.0 * sp.viscosity(t_inf) / (sp.mass_kg * u * 2.0 * r);
    let fs = FreeStream::n2(u, n_inf, t_inf);
    let kn = sp.mean_free_path(n_inf, t_inf) / (2.0 * r);
    assert!((kn - 0.0976).abs() < 0.002, "Kn = {kn}");
    let mut cfg = dustball::config::Config::default().flow;
    cfg.domain_size_m = 12e-3;
    cfg.front_distance_m = 3e-3;
    cfg.dsmc.molecules_in_domain = 40_000;
    cfg.dsmc.sample_flow_times = 4.0;
    cfg.batches = 16;
    let (d, stats) = Dsmc::from_config(&cfg).solve(&grid, &[300.0], &fs).unwrap();
    eprintln!("{stats:?}");
    assert!(stats.steady, "settled to {}", stats.transient_settling);
    let q = 0.5 * fs.density() * u * u * std::f64::consts::PI * r * r;
    let (cd, err) = (d.total_force_N[0] / q, d.total_force_err_N[0] / q);
    eprintln!("C_D = {cd} ± {err}");
    assert!(err < 0.03 * cd, "C_D = {cd} ± {err}: too noisy to mean anything");
    assert!((cd / 1.73 - 1.0).abs() < 0.08, "C_D = {cd} ± {err}, measured 1.73");
}

/// docs/model.md: DSMC gives the same bits for any thread count (cells are
/// collided in parallel, each with its own random stream). A sphere at Kn = 1,
/// where collisions matter, with 1 and with 3 threads.
#[test]
fn dsmc_gives_the_same_bits_for_any_thread_count() {
    use dustball::flow::dsmc::Dsmc;
    use dustball::flow::FreeStream;
    use dustball::geometry::grid::SphereGrid;
    let r = 1e-3;
    let grid = SphereGrid::new(&[[0.0; 3], [2.2e-3, 0.0, 0.0]], &[r, 0.5 * r]);
    let sp = Vhs::n2();
    let fs = FreeStream::n2(8000.0, sp.mean_free_path(1.0, 300.0) / (2.0 * r), 300.0);
    let mut cfg = dustball::config::Config::default().flow;
    cfg.domain_size_m = 8e-3;
    cfg.front_distance_m = 2e-3;
    cfg.dsmc.molecules_in_domain = 20_000;
    cfg.dsmc.sample_flow_times = 4.0;
    cfg.dsmc.transient_flow_times = 1.0;
    cfg.batches = 8;
    let run = |threads| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap()
            .install(|| Dsmc::from_config(&cfg).solve(&grid, &[500.0, 800.0], &fs).unwrap())
    };
    let ((a, sa), (b, sb)) = (run(1), run(3));
    assert!(sa.collisions > 0, "{sa:?}");
    assert_eq!((sa.steps, sa.collisions, sa.candidates, sa.molecule_moves), (sb.steps, sb.collisions, sb.candidates, sb.molecule_moves));
    assert_eq!(a.force_N, b.force_N);
    assert_eq!(a.heat_W, b.heat_W);
    assert_eq!(a.force_err_N, b.force_err_N);
    assert_eq!(a.hits, b.hits);
}

/// The "auto" model is a composite: it returns, to the bit, what the solver
/// its Knudsen number chooses returns (no config copied, no recursion).
#[test]
fn the_auto_model_returns_the_chosen_solvers_loads() {
    use dustball::config::FlowSolver;
    use dustball::flow::{model, solve, FreeStream};
    use dustball::geometry::grid::SphereGrid;
    let sp = Vhs::n2();
    let mut cfg = dustball::config::Config::default().flow;
    cfg.molecules = 20_000;
    cfg.dsmc.molecules_in_domain = 2_000;
    cfg.dsmc.max_cells_per_axis = 8;
    cfg.dsmc.sample_flow_times = 1.0;
    cfg.dsmc.transient_flow_times = 0.5;
    let grid = SphereGrid::new(&[[0.0; 3], [2e-3, 0.0, 0.0]], &[1e-3, 1e-3]);
    let walls = [300.0, 300.0];
    for (kn, expected) in [(300.0, FlowSolver::FreeMolecular), (3.0, FlowSolver::Dsmc)] {
        let fs = FreeStream::n2(20e3, sp.mean_free_path(1.0, 200.0) / (kn * 4e-3), 200.0);
        let auto = solve(&dustball::config::Flow { solver: FlowSolver::Auto, ..cfg.clone() }, &grid, &walls, &fs).unwrap();
        let direct = model(&dustball::config::Flow { solver: expected, ..cfg.clone() }).solve(&grid, &walls, &fs).unwrap();
        assert_eq!(auto.solver, expected, "Kn {kn}");
        assert_eq!(auto.force_N, direct.force_N, "Kn {kn}");
        assert_eq!(auto.heat_W, direct.heat_W, "Kn {kn}");
        assert!(auto.force_N[0][0] > 0.0);
    }
    assert_eq!(model(&dustball::config::Flow { solver: FlowSolver::Auto, ..cfg }).name(), "auto");
}
