//! The coupled entry stage (Sect. 3.3) on small aggregates: bookkeeping of
//! mass and energy, the rigid-body/DEM switch, the domain and the hand-over,
//! the splitting of the heat balance, and checkpoint/resume through the CLI.

use dustball::config::{Config, Mechanics};
use dustball::entry::coupled::{self, centre_distances, creep_speed, deformation, fragments, Ending, Setup, State};
use std::path::{Path, PathBuf};

mod common;
use common::table;

fn small_config(mass_kg: f64, height_m: f64) -> Config {
    let mut cfg = Config::default();
    cfg.aggregate.mass_kg = mass_kg;
    cfg.aggregate.porosity_tolerance = 0.05;
    cfg.trajectory.initial_height_m = height_m;
    cfg.flow.molecules = 20_000;
    cfg.flow.batches = 8;
    cfg.radiation.rays_per_grain = 400;
    cfg.entry.min_height_m = height_m - 2e3;
    cfg.entry.snapshot_interval_s = 1e9;
    cfg
}

fn aggregate(cfg: &Config) -> (Vec<u32>, Vec<[f64; 3]>, Vec<f64>, Vec<f64>) {
    let a = dustball::aggregate::build::build(cfg, &|_, _| {}).unwrap();
    ((0..a.len() as u32).collect(), a.position, a.radius, a.mass)
}

fn run(cfg: &Config) -> State {
    let (id, x, r, m) = aggregate(cfg);
    let setup = Setup::new(cfg, r.iter().sum::<f64>() / r.len() as f64).unwrap();
    let mut s = State::from_grains(cfg, &id, &x, &r, &m);
    coupled::run(&setup, &mut s, &mut |_| Ok(()), &mut |_| {}, &mut |_, _| Ok(())).unwrap();
    s
}

#[test]
fn fragments_are_the_connected_components_largest_first() {
    // 0-1-2 chain, 3-4 pair, 5 alone
    let c = vec![(0, 1, 1e-9, 1e-5), (1, 2, 1e-9, 1e-5), (3, 4, 1e-9, 1e-5)];
    let (labels, sizes) = fragments(6, &c);
    assert_eq!(sizes, vec![3, 2, 1]);
    assert_eq!(labels, vec![0, 0, 0, 1, 1, 2]);
    let (labels, sizes) = fragments(3, &[(2, 0, 1e-9, 1e-5)]);
    assert_eq!(sizes, vec![2, 1]);
    assert_eq!(labels, vec![0, 1, 0]);
}

#[test]
fn rigid_motion_has_no_creep_and_no_deformation() {
    let cfg = small_config(5e-8, 125e3);
    let (_, x, r, m) = aggregate(&cfg);
    let mut g = dustball::dem::system::Grains::new(x.clone(), r.clone(), cfg.material.grain_density_kg_m3);
    let w = [3.0, -1.0, 2.0];
    let v0 = [0.1, 0.2, -0.3];
    for i in 0..g.len() {
        let p = g.position[i];
        let wr = [w[1] * p[2] - w[2] * p[1], w[2] * p[0] - w[0] * p[2], w[0] * p[1] - w[1] * p[0]];
        g.velocity[i] = [v0[0] + wr[0], v0[1] + wr[1], v0[2] + wr[2]];
        g.angular_velocity[i] = w;
    }
    assert!(creep_speed(&g) < 1e-12, "{}", creep_speed(&g));
    g.velocity[0][0] += 1.0;
    let expect = 1.0 / (g.len() as f64).sqrt();
    assert!(creep_speed(&g) > 0.5 * expect);
    // deformation: zero for a rotation plus translation, not for a stretch
    let d0 = centre_distances(&x, &m);
    let (s, c) = 0.3f64.sin_cos();
    let moved: Vec<[f64; 3]> = x.iter().map(|p| [c * p[0] - s * p[1] + 1.0, s * p[0] + c * p[1], p[2] - 2.0]).collect();
    assert!(deformation(&moved, &m, &d0) < 1e-15);
    let stretched: Vec<[f64; 3]> = x.iter().map(|p| [1.01 * p[0], p[1], p[2]]).collect();
    assert!(deformation(&stretched, &m, &d0) > 1e-7);
}

/// A hot aggregate (ablating from the start) in rigid flight: the mass that
/// entered equals the mass handed over plus the mass ablated, to round-off;
/// the heat budget closes to the sweeps' tolerance; the intact aggregate
/// stays in the domain until the end.
#[test]
fn mass_and_energy_close_over_a_run_and_the_aggregate_stays_in_the_domain() {
    let mut cfg = small_config(5e-8, 125e3);
    cfg.thermal.initial_temperature_K = Some(1700.0);
    cfg.coupling.mechanics = Mechanics::Rigid;
    cfg.entry.min_height_m = 124.0e3;
    let s = run(&cfg);
    assert_eq!(s.ending, Some(Ending::MinimumHeight));
    let b = s.budget;
    assert!(b.mass_ablated_kg > 1e-4 * b.initial_mass_kg, "ablated {}", b.mass_ablated_kg);
    let mass_err = (b.initial_mass_kg - b.mass_handed_over_kg - b.mass_ablated_kg) / b.initial_mass_kg;
    assert!(mass_err.abs() < 1e-12, "{mass_err}");
    let heat_in = b.convective_J + b.radiative_J + b.ablation_J;
    let scale = b.convective_J.abs() + b.radiative_J.abs() + b.ablation_J.abs();
    let heat_err = (b.heat_carried_away_J - b.initial_heat_content_J - heat_in) / scale;
    assert!(heat_err.abs() < 1e-6, "heat balance {heat_err:e}");
    assert!(b.max_heat_residual < 1e-5, "per-grain residual {:e}", b.max_heat_residual);
    // every grain was handed over at the end, none before
    let t_end = s.time_s;
    assert!(s.record.separated.release_time_s.iter().all(|&t| t == t_end));
    assert!(s.record.history.iter().all(|r| r.grains_in_domain as usize == s.record.separated.len()));
    // the frame followed the decelerating aggregate: the history's speed fell
    let (v0, v1) = (s.record.history[0].speed_m_s, s.record.history.last().unwrap().speed_m_s);
    assert!(v1 < v0);
    // and the handed-over grains move with it (Earth-fixed speed within 1 mm/s of the frame's)
    for v in &s.record.separated.velocity_m_s {
        let sp = (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
        assert!((sp - v1).abs() < 1.0, "{sp} vs {v1}");
    }
}

/// At 400 km the loads are low: the probe's creep, grown over the rigid
/// interval, stays below the default 10 µm and the aggregate flies as a rigid
/// body. At 200 km the creep-speed test alone passes, but the growth test (the
/// default) refuses: the DEM would compress it (issue 18). At 95 km the
/// loads are far above the caps: the DEM runs.
#[test]
fn the_probe_chooses_the_rigid_body_at_low_loads_and_the_dem_at_high_loads() {
    let mut cfg = small_config(5e-8, 400e3);
    cfg.entry.min_height_m = 399.9e3;
    let s = run(&cfg);
    assert!(s.record.history.iter().all(|r| r.rigid), "rigid at 400 km: predicted {} m", s.mechanics.predicted_deformation_m);
    assert!(s.mechanics.predicted_deformation_m < 10e-6);
    let mut cfg = small_config(5e-8, 200e3);
    cfg.entry.max_dem_time_s = Some(1e-5);
    let s = run(&cfg);
    assert!(s.mechanics.creep_speed_m_s < cfg.coupling.rigid_creep_speed_m_s, "the creep speed alone passes");
    assert!(s.mechanics.predicted_deformation_m > 10e-6, "predicted {} m", s.mechanics.predicted_deformation_m);
    assert!(!s.record.history[0].rigid, "the growth test sends 200 km to the DEM");
    // with the growth test off (inf), 200 km flies rigid
    cfg.coupling.rigid_max_deformation_m = Some(f64::INFINITY);
    cfg.entry.min_height_m = 199.9e3;
    let s = run(&cfg);
    assert!(s.record.history.iter().all(|r| r.rigid), "rigid at 200 km without the growth test");
    let mut cfg = small_config(5e-8, 95e3);
    cfg.entry.max_dem_time_s = Some(2e-5);
    let s = run(&cfg);
    assert_eq!(s.ending, Some(Ending::DemBudget));
    assert!(
        !s.record.history[0].rigid,
        "DEM at 95 km (creep {} m/s, yielding {})",
        s.mechanics.creep_speed_m_s, s.mechanics.probe_yielding_fraction
    );
}

/// Issue 18's mechanism at 200 km: the DEM started from the rigid state
/// deforms the aggregate. Contacts whose load exceeds their cap yield, and the
/// rms creep speed relative to the rigid motion grows linearly in time — so
/// the 10 µs probe's end speed is small while the deformation builds up
/// (docs/validation.md, "Compression at 200 km"). No bond breaks.
#[test]
fn at_200_km_the_creep_grows_linearly_from_the_rigid_start() {
    let mut cfg = small_config(1.5e-7, 200e3); // the small scene's mass: ~400 grains
    cfg.coupling.mechanics = Mechanics::Dem;
    cfg.entry.max_dem_time_s = Some(2e-4);
    let s = run(&cfg);
    let t0 = s.record.history[0].time_s - 5e-6;
    let at = |t: f64| s.record.history.iter().min_by(|a, b| (a.time_s - t0 - t).abs().total_cmp(&(b.time_s - t0 - t).abs())).unwrap();
    let (c10, c100, c200) = (at(10e-6).creep_speed_m_s, at(100e-6).creep_speed_m_s, at(200e-6).creep_speed_m_s);
    eprintln!(
        "creep at 10, 100, 200 µs: {c10:e}, {c100:e}, {c200:e} m/s; yielding {} → {}",
        at(10e-6).yielding_contacts,
        at(200e-6).yielding_contacts
    );
    assert!(c10 < cfg.coupling.rigid_creep_speed_m_s, "the probe's 10 µs sees little: {c10}");
    assert!((1.6..2.4).contains(&(c200 / c100)), "linear growth: {c100} → {c200}");
    assert!(c200 > 5.0 * c10);
    assert!(at(200e-6).yielding_contacts > at(10e-6).yielding_contacts);
    assert_eq!(s.counts.bonds_broken, 0);
}

/// The probe's growth estimate (`coupling.rigid_max_deformation_m`, issue
/// 18): the probe starts from the rigid motion, so its creep at 10 µs gives the
/// rate at which the creep grows, and the DEM run from the same state grows at
/// that rate (within a factor of 2 at 200 µs). With a tolerance of 1 µm the
/// probe at 200 km refuses the rigid phase — it predicts far more over the
/// 0.1 s rigid interval — although its creep speed alone would pass.
#[test]
fn the_probe_extrapolates_the_creep_growth_and_refuses_a_rigid_phase_that_would_deform() {
    let mut cfg = small_config(1.5e-7, 200e3);
    cfg.coupling.rigid_max_deformation_m = Some(1e-6);
    cfg.entry.max_dem_time_s = Some(2e-4);
    let s = run(&cfg);
    let m = s.mechanics;
    let probe_s = cfg.coupling.rigid_probe_steps as f64 * cfg.coupling.rigid_probe_time_step_s;
    assert!(m.creep_speed_m_s < cfg.coupling.rigid_creep_speed_m_s, "the creep speed alone passes: {}", m.creep_speed_m_s);
    assert!(m.predicted_deformation_m > 1e-6, "predicted {} m", m.predicted_deformation_m);
    // the creep grows about linearly (p ≈ 1) at 200 km, where contacts are past their caps
    assert!((0.85..1.15).contains(&m.probe_growth_exponent), "growth exponent {}", m.probe_growth_exponent);
    let expected = dustball::entry::coupled::mechanics::predicted_deformation(
        m.creep_speed_m_s,
        m.probe_growth_exponent,
        probe_s,
        cfg.coupling.rigid_max_interval_s,
    );
    assert_eq!(m.predicted_deformation_m, expected);
    assert!(!s.record.history[0].rigid, "the DEM runs from the first step");
    assert_eq!(s.ending, Some(Ending::DemBudget));
    // the DEM starts from rest, so its creep is below the hand-back speed for
    // its first steps, but it grows: no hand-back, so no second probe (each
    // of the first steps ended in a boundary and a refused probe before)
    assert!(s.record.history[0].creep_speed_m_s < cfg.coupling.rigid_creep_speed_m_s);
    assert_eq!(s.counts.probes, 1, "the DEM handed back while its creep was growing");
    // the DEM's creep grows at the probe's rate
    let t0 = s.record.history[0].time_s - cfg.coupling.dem_steps_per_transient_step as f64 * cfg.dem.time_step_s;
    let last = s.record.history.last().unwrap();
    let rate_dem = last.creep_speed_m_s / (last.time_s - t0);
    let rate_probe = m.creep_speed_m_s / probe_s;
    eprintln!("creep growth: probe {rate_probe:e} m/s², DEM over {} s {rate_dem:e} m/s²", last.time_s - t0);
    assert!((0.5..2.0).contains(&(rate_dem / rate_probe)), "probe {rate_probe:e}, DEM {rate_dem:e} m/s²");
    // without the tolerance, the same state flies rigid (the finding)
    let mut old = cfg.clone();
    old.coupling.rigid_max_deformation_m = None;
    old.entry.min_height_m = 199.9e3;
    let s = run(&old);
    assert!(s.record.history.iter().all(|r| r.rigid));
}

/// A loose grain behind the aggregate, with more drag per mass, drifts
/// downstream out of the domain: it is handed over then, in the Earth-fixed
/// frame, and the count of grains in the domain never grows again.
#[test]
fn a_grain_leaving_the_domain_is_handed_over_once() {
    let mut cfg = small_config(5e-8, 110e3);
    cfg.coupling.mechanics = Mechanics::Dem;
    cfg.coupling.dem_steps_per_transient_step = 1000; // 10 µs
    cfg.flow.domain_size_m = 0.004;
    cfg.entry.max_dem_time_s = Some(4e-4);
    let (mut id, mut x, mut r, mut m) = aggregate(&cfg);
    // a small grain beside the aggregate, 50 µm inside the domain's rear face
    let front = x.iter().zip(&r).map(|(p, r)| -(p[0] - r)).fold(0.0, f64::max);
    let rear_face = cfg.flow.domain_size_m - cfg.flow.front_distance_m - front;
    let r_small = 10e-6;
    id.push(id.len() as u32);
    x.push([rear_face - 50e-6, 1.5e-3, 0.0]);
    r.push(r_small);
    m.push(cfg.material.grain_density_kg_m3 * 4.0 / 3.0 * std::f64::consts::PI * r_small.powi(3));
    let setup = Setup::new(&cfg, 30e-6).unwrap();
    let mut s = State::from_grains(&cfg, &id, &x, &r, &m);
    coupled::run(&setup, &mut s, &mut |_| Ok(()), &mut |_| {}, &mut |_, _| Ok(())).unwrap();
    let k = s.record.separated.grain_id.iter().position(|&g| g == *id.last().unwrap()).expect("handed over");
    let t_loose = s.record.separated.release_time_s[k];
    assert!(t_loose < s.time_s, "left before the end: {t_loose} < {}", s.time_s);
    let counts: Vec<u32> = s.record.history.iter().map(|h| h.grains_in_domain).collect();
    assert!(counts.windows(2).all(|w| w[1] <= w[0]));
    assert_eq!(counts[0] as usize, id.len());
    assert_eq!(*counts.last().unwrap() as usize, id.len() - 1);
    // Earth-fixed: the grain's speed is the meteoroid's, within its drift
    let v = s.record.separated.velocity_m_s[k];
    let sp = (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
    assert!((sp - cfg.trajectory.initial_speed_m_s).abs() < 50.0, "{sp}");
}

/// 0.2 s of rigid flight near 118 km (fast heating: a ~135 K rise) with one
/// flow solution throughout (no renewal condition can fire), the config
/// changed by `set`: the grain temperatures at the hand-over, by grain id,
/// and the flight time.
fn heated_rigid_flight(set: impl Fn(&mut Config)) -> (Vec<(u32, f64)>, f64) {
    let mut cfg = small_config(5e-8, 118e3);
    cfg.coupling.mechanics = Mechanics::Rigid;
    cfg.entry.min_height_m = 115.5e3;
    cfg.coupling.displacement_std_threshold_m = 1.0; // the same flow solutions for all
    cfg.coupling.density_change = 10.0;
    cfg.coupling.temperature_change = 10.0;
    cfg.coupling.rotation_angle_deg = 1e9;
    set(&mut cfg);
    let s = run(&cfg);
    let mut t: Vec<(u32, f64)> =
        s.record.separated.grain_id.iter().cloned().zip(s.record.separated.temperature_K.iter().cloned()).collect();
    t.sort_by_key(|p| p.0);
    (t, s.time_s)
}

/// The heat balance runs on its own step (`thermal.step_s`), apart from the
/// mechanics' 1 ms transient step: heat steps of 1, 5, 10 (the default) and
/// 20 ms over 0.2 s of rigid flight near 118 km (fast heating, ~0.1 s time
/// constant, a 135 K rise) give grain temperatures within 1 %, 2 % and 3 % of
/// the rise of the 1 ms result (docs/validation.md), converging at first order.
#[test]
fn the_heat_step_splitting_does_not_change_the_result() {
    let temps = |heat_dt: f64| heated_rigid_flight(|cfg| cfg.thermal.step_s = heat_dt);
    assert_eq!(Config::default().thermal.step_s, 10e-3);
    let (a, ta) = temps(1e-3);
    let (b, tb) = temps(5e-3);
    let (d, td) = temps(10e-3);
    let (c, tc) = temps(20e-3);
    assert!(ta == tb && tb == tc && tc == td, "same flight: {ta} {tb} {td} {tc}");
    let t0 = 278.4;
    let rise: f64 = a.iter().map(|p| p.1 - t0).sum::<f64>() / a.len() as f64;
    assert!(rise > 100.0, "heated by {rise} K");
    let diff = |x: &[(u32, f64)], y: &[(u32, f64)]| x.iter().zip(y).map(|(p, q)| (p.1 - q.1).abs()).fold(0.0, f64::max);
    let (dab, dad, dac) = (diff(&a, &b), diff(&a, &d), diff(&a, &c));
    eprintln!("heat step 5 ms: {dab:.3} K, 10 ms: {dad:.3} K, 20 ms: {dac:.3} K of a {rise:.1} K rise");
    assert!(dab < 0.01 * rise, "1 ms vs 5 ms: {dab} K of {rise} K");
    assert!(dad < 0.02 * rise, "1 ms vs 10 ms (the default): {dad} K of {rise} K");
    assert!(dac < 0.03 * rise, "1 ms vs 20 ms: {dac} K of {rise} K");
    // first order: errors against 1 ms grow as (dt − 1 ms): 4, 9 and 19 units
    for (err, units) in [(dad, 9.0), (dac, 19.0)] {
        let ratio = err / dab / (units / 4.0);
        assert!(ratio > 0.7 && ratio < 1.4, "error ratio {ratio} of first order");
    }
}

/// Flow solutions re-used by orientation (`coupling.flow_reuse_angle_deg`):
/// a rigid aggregate spun at 40 Hz about the flow axis (its axis of largest
/// inertia turned onto it: a steady spin) turns through the
/// rotation condition's 5° every 0.35 ms, yet the flow's direction in its
/// body axes stays nearly put, so after its first solution nearly every solve
/// is a re-use (the stored forces turned with the body). With the library off, each is a
/// new solution. The heat taken in and the final spin agree within the
/// noise of the solutions (20,000 molecules).
#[test]
fn a_body_spinning_about_the_flow_axis_reuses_its_solution() {
    let go = |angle_deg: f64| {
        let mut cfg = small_config(5e-8, 140e3);
        cfg.coupling.mechanics = Mechanics::Rigid;
        cfg.coupling.flow_reuse_angle_deg = angle_deg;
        cfg.coupling.transient_step_s = 1e-4;
        cfg.entry.min_height_m = 139.8e3;
        let (id, x, r, m) = aggregate(&cfg);
        let x = largest_inertia_along_x(&x, &m);
        let setup = Setup::new(&cfg, r.iter().sum::<f64>() / r.len() as f64).unwrap();
        let mut s = State::from_grains(&cfg, &id, &x, &r, &m);
        let w = [2.0 * std::f64::consts::PI * 40.0, 0.0, 0.0];
        let b = &mut s.grains.body;
        for i in 0..b.len() {
            let p = b.position[i];
            b.velocity[i] = [w[1] * p[2] - w[2] * p[1], w[2] * p[0] - w[0] * p[2], w[0] * p[1] - w[1] * p[0]];
            b.angular_velocity[i] = w;
        }
        coupled::run(&setup, &mut s, &mut |_| Ok(()), &mut |_| {}, &mut |_, _| Ok(())).unwrap();
        s
    };
    let (off, on) = (go(0.0), go(2.5));
    eprintln!(
        "off: {} solutions; on: {} solutions, {} re-uses; heat {:.4e} / {:.4e} J; spin {:.2} / {:.2} Hz",
        off.counts.flow_solutions,
        on.counts.flow_solutions,
        on.counts.flow_reuses,
        off.budget.convective_J,
        on.budget.convective_J,
        off.record.history.last().unwrap().rotation_frequency_Hz,
        on.record.history.last().unwrap().rotation_frequency_Hz
    );
    assert_eq!(off.counts.flow_reuses, 0);
    assert!(off.counts.flow_solutions > 30, "the rotation condition solves often: {}", off.counts.flow_solutions);
    // the aerodynamic torque tilts the spin a little: a few new solutions (5 of 39 measured)
    assert!(5 * on.counts.flow_solutions <= off.counts.flow_solutions, "{} solutions", on.counts.flow_solutions);
    assert!(on.counts.flow_reuses + on.counts.flow_solutions >= off.counts.flow_solutions - 2);
    let dq = on.budget.convective_J / off.budget.convective_J - 1.0;
    assert!(dq.abs() < 0.02, "heat in differs by {dq}");
    let f = |s: &State| s.record.history.last().unwrap().rotation_frequency_Hz;
    assert!((f(&on) / f(&off) - 1.0).abs() < 0.02, "spin {} against {}", f(&on), f(&off));
}

/// The points turned (about their centre of mass) so that their axis of
/// largest inertia is +x.
fn largest_inertia_along_x(x: &[[f64; 3]], m: &[f64]) -> Vec<[f64; 3]> {
    let mt: f64 = m.iter().sum();
    let c: [f64; 3] = [0, 1, 2].map(|k| x.iter().zip(m).map(|(p, mi)| mi * p[k]).sum::<f64>() / mt);
    let mut i = nalgebra::Matrix3::<f64>::zeros();
    for (p, mi) in x.iter().zip(m) {
        let d = nalgebra::Vector3::new(p[0] - c[0], p[1] - c[1], p[2] - c[2]);
        i += *mi * (nalgebra::Matrix3::identity() * d.norm_squared() - d * d.transpose());
    }
    let e = i.symmetric_eigen();
    let k = e.eigenvalues.imax();
    let a = e.eigenvectors.column(k).into_owned();
    let b = a.cross(&nalgebra::Vector3::new(0.0, 0.0, 1.0)).normalize();
    let c2 = a.cross(&b);
    // rows: the new axes' components, so that a -> x
    let rot = nalgebra::Matrix3::from_rows(&[a.transpose(), b.transpose(), c2.transpose()]);
    x.iter()
        .map(|p| {
            let q = rot * nalgebra::Vector3::new(p[0] - c[0], p[1] - c[1], p[2] - c[2]);
            [q[0] + c[0], q[1] + c[1], q[2] + c[2]]
        })
        .collect()
}

/// The view factors' rays per grain against the temperatures they give:
/// 0.2 s of rigid flight near 118 km (the heat test's stretch: a ~135 K
/// rise) with the same flow solution for all, view factors from 1e3, 1e4
/// and 1e5 rays per grain (docs/benchmarks.md, "The ray engine: view
/// factors"). The temperatures at 1e4 rays are within 0.2 % of the rise of
/// those at 1e5 (draconid96's scene takes 1e4: ten times cheaper view
/// factors, 2.4 times fewer non-zeros in each heat sweep).
#[test]
fn fewer_view_factor_rays_leave_the_temperatures() {
    let temps = |rays: u64| heated_rigid_flight(|cfg| cfg.radiation.rays_per_grain = rays).0;
    let (a, b, c) = (temps(1_000), temps(10_000), temps(100_000));
    let t0 = 278.4;
    let rise: f64 = c.iter().map(|p| p.1 - t0).sum::<f64>() / c.len() as f64;
    let max_diff = |x: &[(u32, f64)]| x.iter().zip(&c).map(|(p, q)| (p.1 - q.1).abs()).fold(0.0, f64::max);
    let rms_diff = |x: &[(u32, f64)]| (x.iter().zip(&c).map(|(p, q)| (p.1 - q.1).powi(2)).sum::<f64>() / c.len() as f64).sqrt();
    let (ma, mb, ra, rb) = (max_diff(&a), max_diff(&b), rms_diff(&a), rms_diff(&b));
    eprintln!("rise {rise:.1} K; against 1e5 rays: 1e3 rays max {ma:.3} K rms {ra:.3} K; 1e4 rays max {mb:.3} K rms {rb:.3} K");
    assert!(rise > 100.0, "heated by {rise} K");
    // measured: 1e3 rays 0.28 K max (0.087 K rms), 1e4 rays 0.16 K (0.032 K)
    assert!(mb < 2e-3 * rise, "1e4 rays: {mb} K of a {rise} K rise");
    assert!(rb < ra, "more rays, nearer: rms {rb} against {ra}");
}

/// The stage binary Cargo built for this test run (never a stale one from an
/// earlier build lying in target/).
fn bin(name: &str) -> PathBuf {
    PathBuf::from(match name {
        "dustball-aggregate" => env!("CARGO_BIN_EXE_dustball-aggregate"),
        "dustball-entry" => env!("CARGO_BIN_EXE_dustball-entry"),
        other => panic!("no stage {other}"),
    })
}

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("dustball-entry-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn stage(exe: &str, dir: &Path, extra: &[&str]) -> std::process::Command {
    let mut c = std::process::Command::new(bin(exe));
    c.arg("--config").arg(concat!(env!("CARGO_MANIFEST_DIR"), "/pipeline.toml")).arg("--run-dir").arg(dir);
    // the shared small run, with flow renewals at every step boundary
    for s in common::SMALL_DEM_RUN.iter().chain(&["coupling.displacement_std_threshold_m=0.3e-6", "coupling.density_change=2e-5"]) {
        c.arg("--set").arg(s);
    }
    c.args(extra);
    c
}

/// SIGKILL part way, `--resume`, and the outputs equal those of an
/// uninterrupted run (wall times aside), bit for bit. `extra` is appended to
/// the scene's settings (a later `--set` wins).
fn killed_run_resumes_to_the_same_result(name: &str, extra: &[&str]) -> PathBuf {
    let whole = tmp(&format!("{name}-whole"));
    let killed = tmp(&format!("{name}-killed"));
    for d in [&whole, &killed] {
        let st = stage("dustball-aggregate", d, &[]).output().unwrap();
        assert!(st.status.success(), "{}", String::from_utf8_lossy(&st.stderr));
    }
    let st = stage("dustball-entry", &whole, extra).output().unwrap();
    assert!(st.status.success(), "{}", String::from_utf8_lossy(&st.stderr));
    let ckpt = killed.join("entry_checkpoint.bin");
    let mut child = stage("dustball-entry", &killed, extra).stdout(std::process::Stdio::null()).spawn().unwrap();
    // wait for a few checkpoints, then kill
    let t0 = std::time::Instant::now();
    let mut seen = 0;
    let mut last = None;
    while seen < 3 && t0.elapsed().as_secs() < 120 {
        if let Ok(md) = std::fs::metadata(&ckpt) {
            let m = md.modified().ok();
            if m != last {
                seen += 1;
                last = m;
            }
        }
        std::thread::sleep(std::time::Duration::from_millis(20));
    }
    let _ = child.kill(); // SIGKILL
    let status = child.wait().unwrap();
    assert!(!status.success(), "{name}: the run ended before it was killed: make the scene longer");
    assert!(ckpt.exists());
    let mut resume: Vec<&str> = extra.to_vec();
    resume.push("--resume");
    let st = stage("dustball-entry", &killed, &resume).output().unwrap();
    assert!(st.status.success(), "{}", String::from_utf8_lossy(&st.stderr));
    let out = String::from_utf8_lossy(&st.stdout);
    assert!(out.contains("\"resumed\": true"), "{out}");
    assert_same_tables(&whole, &killed, name);
    killed
}

/// Every column of separated.parquet and entry_history.parquet equal bit for
/// bit (NaN = NaN), wall times aside.
fn assert_same_tables(a_dir: &Path, b_dir: &Path, what: &str) {
    for f in ["separated.parquet", "entry_history.parquet"] {
        let (a, b) = (table(&a_dir.join(f)), table(&b_dir.join(f)));
        assert_eq!(a.len(), b.len());
        for ((na, va), (nb, vb)) in a.iter().zip(&b) {
            assert_eq!(na, nb);
            assert_eq!(va.len(), vb.len(), "{what}: {f}: {na} rows");
            for (x, y) in va.iter().zip(vb) {
                assert!(x.to_bits() == y.to_bits() || (x.is_nan() && y.is_nan()), "{what}: {f}: {na}: {x} vs {y}");
            }
        }
    }
}

#[test]
fn a_killed_dem_run_resumes_to_the_same_result() {
    let killed = killed_run_resumes_to_the_same_result("dem", &[]);
    // resuming without a checkpoint is a clear input error
    let st = stage("dustball-entry", &killed, &["--resume"]).output().unwrap();
    assert_eq!(st.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&st.stderr).contains("entry_checkpoint.bin"));
}

/// A DEM phase without renewals still reaches a boundary, and so a
/// checkpoint, every `coupling.dem_boundary_interval_s` of flight (the flow
/// rescaled there, not solved), and a run killed between them resumes bit for
/// bit.
#[test]
fn a_dem_phase_without_renewals_reaches_its_boundaries_at_the_interval_and_resumes() {
    let quiet_flow = [
        "--set",
        "coupling.displacement_std_threshold_m=1",
        "--set",
        "coupling.density_change=1",
        "--set",
        "coupling.speed_change=1",
        "--set",
        "coupling.rotation_angle_deg=360",
        "--set",
        "coupling.temperature_change=10",
        "--set",
        "coupling.dem_boundary_interval_s=2e-5",
    ];
    let killed = killed_run_resumes_to_the_same_result("dem-interval", &quiet_flow);
    let h = table(&killed.join("entry_history.parquet"));
    let col = |name: &str| h.iter().find(|(n, _)| n == name).unwrap().1.clone();
    let (solutions, rescalings, time) = (col("flow_solutions"), col("flow_rescalings"), col("time_s"));
    assert_eq!(*solutions.last().unwrap(), 1.0, "no renewal should have solved the flow again");
    // 3e-4 s of DEM at one boundary per 2e-5 s
    assert!(
        *rescalings.last().unwrap() >= 12.0,
        "boundaries at the interval: {} rescalings in {} s",
        rescalings.last().unwrap(),
        time.last().unwrap()
    );
}

/// The default mechanics' path, the rigid body, resumes bit for bit too.
#[test]
fn a_killed_rigid_run_resumes_to_the_same_result() {
    killed_run_resumes_to_the_same_result(
        "rigid",
        &["--set", "coupling.mechanics=\"rigid\"", "--set", "entry.min_height_m=125e3", "--set", "entry.snapshot_interval_s=0.05"],
    );
}

/// docs/model.md: the same bits for any thread count. The coupled stage (DEM
/// mechanics, so the flow, the view factors, the DEM's parallel sweeps and
/// the heat all run) with 1 and with 3 threads.
#[test]
fn the_coupled_stage_gives_the_same_bits_for_any_thread_count() {
    let dirs: Vec<PathBuf> = ["1", "3"]
        .iter()
        .map(|threads| {
            let d = tmp(&format!("threads-{threads}"));
            for exe in ["dustball-aggregate", "dustball-entry"] {
                let st = stage(exe, &d, &[]).env("RAYON_NUM_THREADS", threads).output().unwrap();
                assert!(st.status.success(), "{}", String::from_utf8_lossy(&st.stderr));
            }
            d
        })
        .collect();
    assert_same_tables(&dirs[0], &dirs[1], "1 against 3 threads");
}

/// The growth test at both ends of the compression at 200 km (issue 18). The
/// `small` aggregate as built: the probe predicts far more than the default
/// 10 µm over the rigid interval, and the DEM runs. The same aggregate after
/// 30 ms of compression in the DEM (`tests/reference/compressed_200km_30ms_aggregate.parquet`,
/// written by `scripts/state_as_aggregate.py` from the 30 ms run of
/// docs/validation.md), started again from rest: more bonds share the load, the
/// creep grows as t^0.35 instead of t^0.88, and the rigid body is chosen.
#[test]
fn the_growth_test_refuses_the_loose_aggregate_and_accepts_the_compressed_one() {
    let reference = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/reference/compressed_200km_30ms_aggregate.parquet");
    for (name, compressed) in [("as-built", false), ("compressed", true)] {
        let d = tmp(&format!("growth-{name}"));
        let cli = |exe: &str, extra: &[&str]| {
            let mut c = std::process::Command::new(bin(exe));
            c.arg("--config").arg(concat!(env!("CARGO_MANIFEST_DIR"), "/pipeline.toml")).args(["--scene", "small", "--run-dir"]).arg(&d);
            for s in extra {
                c.arg("--set").arg(s);
            }
            let out = c.output().unwrap();
            assert!(out.status.success(), "{exe} ({name}): {}", String::from_utf8_lossy(&out.stderr));
            out.stdout
        };
        if compressed {
            std::fs::copy(&reference, d.join("aggregate.parquet")).unwrap();
        } else {
            cli("dustball-aggregate", &[]);
        }
        let out = cli(
            "dustball-entry",
            &[
                "coupling.rigid_max_deformation_m=10e-6", // the default (the small scene turns it off)
                "trajectory.initial_height_m=200e3",
                "entry.min_height_m=199.93e3",
                "entry.max_dem_time_s=1e-5",
            ],
        );
        let s: serde_json::Value = serde_json::from_slice(&out).unwrap();
        let c = &s["coupled"];
        let (predicted, p) = (c["last_probe_predicted_deformation_m"].as_f64().unwrap(), c["last_probe_growth_exponent"].as_f64().unwrap());
        eprintln!("{name}: predicted {predicted:e} m, growth exponent {p}, {} rigid of {} steps", c["rigid_steps"], c["transient_steps"]);
        if compressed {
            assert!(predicted < 5e-6 && p < 0.6, "{name}: {predicted} m, p {p}");
            assert_eq!(c["rigid_steps"], c["transient_steps"], "{name}: rigid throughout");
            assert_eq!(c["dem_time_s"].as_f64(), Some(0.0));
        } else {
            assert!(predicted > 1e-4 && p > 0.8, "{name}: {predicted} m, p {p}");
            assert_eq!(c["rigid_steps"].as_u64(), Some(0), "{name}: the DEM from the first step");
            assert_eq!(c["ending"], "dem-time-budget");
        }
    }
}

// ---- "partial-rigid": settled fragments as rigid bodies, lone grains ballistic (issue 19)

mod partial_rigid {
    use dustball::config::Config;
    use dustball::dem::contact::{effective_modulus, equilibrium_overlap};
    use dustball::dem::system::Grains;
    use dustball::entry::coupled::islands::IslandMotion;
    use dustball::entry::coupled::mechanics::{DemMotion, Mechanics, Population};
    use dustball::entry::coupled::Setup;

    const R: f64 = 30e-6;

    /// The default configuration without local stepping: a DEM with rigid
    /// clumps takes none (`Dem::local_available`), and these tests hold
    /// `"partial-rigid"` to the DEM's own results.
    fn setup() -> (Config, Setup) {
        let mut cfg = Config::default();
        cfg.dem.local_step_max_grains = 0;
        let s = Setup::new(&cfg, R).unwrap();
        (cfg, s)
    }

    fn delta_eq(cfg: &Config) -> f64 {
        let m = &cfg.material;
        equilibrium_overlap(m.surface_energy_J_m2, effective_modulus(m.youngs_modulus_Pa, m.poisson_ratio), R / 2.0)
    }

    /// A bonded pair along x at its equilibrium overlap, centred at `c`, in
    /// the rigid motion (`v`, `w`), then lone grains.
    fn scene(cfg: &Config, pairs: &[([f64; 3], [f64; 3], [f64; 3])], lone: &[([f64; 3], [f64; 3])]) -> Grains {
        let half = R - 0.5 * delta_eq(cfg);
        let mut x = vec![];
        let mut motion = vec![];
        for &(c, v, w) in pairs {
            for s in [-1.0, 1.0] {
                let r = [s * half, 0.0, 0.0];
                x.push([c[0] + r[0], c[1], c[2]]);
                let wr = [w[1] * r[2] - w[2] * r[1], w[2] * r[0] - w[0] * r[2], w[0] * r[1] - w[1] * r[0]];
                motion.push(([v[0] + wr[0], v[1] + wr[1], v[2] + wr[2]], w));
            }
        }
        for &(p, v) in lone {
            x.push(p);
            motion.push((v, [0.0; 3]));
        }
        let n = x.len();
        let mut g = Grains::new(x, vec![R; n], cfg.material.grain_density_kg_m3);
        for (i, (v, w)) in motion.into_iter().enumerate() {
            g.velocity[i] = v;
            g.angular_velocity[i] = w;
        }
        g
    }

    fn steps(cfg: &Config, m: &mut dyn Mechanics, g: &mut Grains, n: usize) -> Vec<Population> {
        let dt = cfg.coupling.dem_steps_per_transient_step as f64 * cfg.dem.time_step_s;
        (0..n)
            .map(|_| {
                m.step(g, vec![[0.0; 3]; g.len()], dt).unwrap();
                m.population()
            })
            .collect()
    }

    fn rel(a: [f64; 3], b: [f64; 3]) -> f64 {
        let d = ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)).sqrt();
        d / (b[0] * b[0] + b[1] * b[1] + b[2] * b[2]).sqrt()
    }

    /// An isolated system (no loads) of two spinning bonded pairs and a lone
    /// grain, far apart: the lone grain goes ballistic after one step, each
    /// pair becomes a rigid cluster once its creep stops growing, and the
    /// momentum and angular momentum (orbital + spin) of the whole system stay
    /// what they were to round-off, through the DEM steps and the sleeping.
    #[test]
    fn isolated_fragments_fall_asleep_and_conserve_momentum_and_angular_momentum() {
        let (cfg, s) = setup();
        let g0 = scene(
            &cfg,
            &[([0.0; 3], [0.02, 0.0, 0.0], [0.0, 0.0, 50.0]), ([0.0, 300e-6, 0.0], [-0.02, 0.01, 0.0], [10.0, 0.0, 3.0])],
            &[([0.0, -300e-6, 0.0], [0.0, -0.05, 0.01])],
        );
        let mut g = g0.clone();
        let (p0, l0, e0) = (g.momentum(), g.angular_momentum(), g.kinetic_energy());
        let mut m = IslandMotion::new(&s, &g);
        let pop = steps(&cfg, &mut m, &mut g, 40);
        assert_eq!(pop[0].ballistic_grains, 1, "{:?}", pop[0]);
        let last = *pop.last().unwrap();
        assert_eq!(last, Population { dem_grains: 0, rigid_clusters: 2, ballistic_grains: 1 }, "{pop:?}");
        let (p, l, e) = (g.momentum(), g.angular_momentum(), g.kinetic_energy());
        assert!(rel(p, p0) < 1e-13, "momentum {p:?} against {p0:?}");
        assert!(rel(l, l0) < 1e-12, "angular momentum {l:?} against {l0:?}");
        // sleeping drops only the settled pairs' residual creep
        assert!((e / e0 - 1.0).abs() < 1e-9, "kinetic energy {e} against {e0}");
        assert_eq!(m.contacts().len(), 2, "the pairs' bonds are kept while they sleep");
        // with coupling.partial_rigid_clusters = false only the lone grain leaves the DEM
        let mut s = s;
        s.cfg.coupling.partial_rigid_clusters = false;
        let mut g = g0.clone();
        let mut m = IslandMotion::new(&s, &g);
        let pop = steps(&cfg, &mut m, &mut g, 40);
        assert_eq!(*pop.last().unwrap(), Population { dem_grains: 4, rigid_clusters: 0, ballistic_grains: 1 }, "{pop:?}");
    }

    /// A bonded 3×3×3 lattice at rest with a grain coming at 1 m/s from
    /// within reach (so neither sleeps): the lattice's 27 grains, whose bonds
    /// hold, become a rigid clump inside the DEM after one transient step
    /// (`coupling.partial_rigid_min_clump_grains` = 20); the grain's approach
    /// dissolves it a step before the contact, and the impact is the DEM's.
    #[test]
    fn a_locked_lattice_becomes_a_clump_inside_the_dem_and_an_impact_dissolves_it() {
        let (cfg, s) = setup();
        let d = 2.0 * R - delta_eq(&cfg);
        let mut x = vec![];
        for a in 0..3 {
            for b in 0..3 {
                for c in 0..3 {
                    x.push([a as f64 * d, b as f64 * d, c as f64 * d]);
                }
            }
        }
        // 8 µm off the face x = 2d, in front of the face's centre grain
        x.push([2.0 * d + 2.0 * R + 8e-6, d, d]);
        let mut g0 = Grains::new(x, vec![R; 28], cfg.material.grain_density_kg_m3);
        g0.velocity[27] = [-1.0, 0.0, 0.0];
        let (mut a, mut b) = (g0.clone(), g0.clone());
        let mut islands = IslandMotion::new(&s, &a);
        let pop = steps(&cfg, &mut islands, &mut a, 6);
        let mut dem = DemMotion::new(&s, &b);
        steps(&cfg, &mut dem, &mut b, 6);
        assert_eq!(pop[0], Population { dem_grains: 1, rigid_clusters: 1, ballistic_grains: 0 }, "{pop:?}");
        assert_eq!(*pop.last().unwrap(), Population { dem_grains: 28, rigid_clusters: 0, ballistic_grains: 0 }, "{pop:?}");
        assert_eq!(islands.clumps_formed, 1);
        let (ca, cb) = (islands.dem_counters().unwrap().0, dem.dem_counters().unwrap().0);
        assert!(cb.subcritical_collisions + cb.supercritical_collisions == 1, "the grain hit the lattice: {cb:?}");
        assert_eq!(
            (ca.bonds, ca.bonds_formed, ca.bonds_broken, ca.supercritical_collisions),
            (cb.bonds, cb.bonds_formed, cb.bonds_broken, cb.supercritical_collisions)
        );
        for i in 0..28 {
            for k in 0..3 {
                assert!((a.position[i][k] - b.position[i][k]).abs() < 1e-12, "grain {i}: {:?} against {:?}", a.position[i], b.position[i]);
                assert!((a.velocity[i][k] - b.velocity[i][k]).abs() < 1e-7, "grain {i}: {:?} against {:?}", a.velocity[i], b.velocity[i]);
            }
        }
    }

    /// A sleeping cluster hit by a free grain at 1 m/s: the pair sleeps as a
    /// rigid cluster and the grain flies ballistic until it comes within
    /// reach; then both wake and the DEM resolves the impact (at 1 m/s it
    /// breaks the pair's bond, and the three grains fly on ballistic). The
    /// outcome equals that of the DEM throughout.
    #[test]
    fn a_sleeping_cluster_hit_at_1_m_s_wakes_and_the_impact_equals_the_dem() {
        let (cfg, s) = setup();
        let g0 = scene(&cfg, &[([0.0; 3], [0.0; 3], [0.0; 3])], &[([0.0, 2.0 * R + 40e-6, 0.0], [0.0, -1.0, 0.0])]);
        let (mut a, mut b) = (g0.clone(), g0.clone());
        let mut islands = IslandMotion::new(&s, &a);
        let pop = steps(&cfg, &mut islands, &mut a, 30);
        let mut dem = DemMotion::new(&s, &b);
        steps(&cfg, &mut dem, &mut b, 30);
        assert!(pop.contains(&Population { dem_grains: 0, rigid_clusters: 1, ballistic_grains: 1 }), "{pop:?}");
        let asleep = pop.iter().position(|p| p.rigid_clusters == 1).unwrap();
        assert!(pop[asleep..].iter().any(|p| p.dem_grains == 3), "the impact woke both: {pop:?}");
        let (ca, cb) = (islands.dem_counters().unwrap().0, dem.dem_counters().unwrap().0);
        assert_eq!(
            (ca.bonds, ca.bonds_formed, ca.bonds_broken, ca.supercritical_collisions),
            (cb.bonds, cb.bonds_formed, cb.bonds_broken, cb.supercritical_collisions)
        );
        assert!(cb.bonds_formed + cb.bonds_broken > 0, "the grain hit the pair: {cb:?}");
        for i in 0..3 {
            for k in 0..3 {
                assert!((a.position[i][k] - b.position[i][k]).abs() < 1e-12, "grain {i}: {:?} against {:?}", a.position[i], b.position[i]);
                assert!((a.velocity[i][k] - b.velocity[i][k]).abs() < 1e-7, "grain {i}: {:?} against {:?}", a.velocity[i], b.velocity[i]);
            }
        }
    }

    /// A pair under a steady load that pulls its grains apart (1e-9 N each,
    /// far below the adhesion) and a lone grain, with the mechanics made
    /// again every 3 steps, as at each boundary: the pair falls asleep and
    /// wakes over and over. Against the DEM throughout the grains stay
    /// within 1e-12 m, and the kinetic energy does not grow beyond the work
    /// of the loads.
    #[test]
    fn a_pair_that_sleeps_and_wakes_repeatedly_under_a_steady_load_does_not_drift() {
        let (cfg, s) = setup();
        let g0 = scene(&cfg, &[([0.0; 3], [0.0; 3], [0.0; 3])], &[([0.0, 300e-6, 0.0], [0.0, 0.01, 0.0])]);
        let loads = vec![[-1e-9, 2e-10, 0.0], [1e-9, 2e-10, 0.0], [0.0, 3e-10, 0.0]];
        let dt = cfg.coupling.dem_steps_per_transient_step as f64 * cfg.dem.time_step_s;
        let (mut a, mut b) = (g0.clone(), g0.clone());
        let mut dem = DemMotion::new(&s, &b);
        let mut slept = 0;
        let mut work = 0.0;
        for round in 0..8 {
            let mut m = IslandMotion::new(&s, &a);
            for _ in 0..3 {
                let x0 = a.position.clone();
                m.step(&mut a, loads.clone(), dt).unwrap();
                work += (0..3).map(|i| (0..3).map(|k| loads[i][k] * (a.position[i][k] - x0[i][k])).sum::<f64>()).sum::<f64>();
                dem.step(&mut b, loads.clone(), dt).unwrap();
                slept += (m.population().rigid_clusters == 1) as usize;
            }
            assert_eq!(m.contacts().len(), 1, "round {round}: the bond holds");
        }
        assert!(slept >= 8, "the pair slept in {slept} of 24 steps");
        for i in 0..3 {
            for k in 0..3 {
                assert!((a.position[i][k] - b.position[i][k]).abs() < 1e-12, "grain {i}: {:?} against {:?}", a.position[i], b.position[i]);
            }
        }
        let e = a.kinetic_energy() - g0.kinetic_energy();
        assert!(e <= work * (1.0 + 1e-6) + 1e-30, "kinetic energy gained {e:e} J, the loads did {work:e} J");
    }

    /// A step the impact cannot hold, after the grains woke: three lone
    /// grains fly ballistic until grains 1 and 2 come within reach of each
    /// other; the DEM of those two then stops at the impact and names them by
    /// their `grain_id` (101 and 102), not by their index in the awake
    /// subset (0 and 1).
    #[test]
    fn an_unresolved_impact_after_waking_names_the_grains_by_grain_id() {
        let (cfg, mut s) = setup();
        s.cfg.dem.time_step_s = 2e-7;
        s.cfg.coupling.dem_steps_per_transient_step = 10;
        let mut g =
            scene(&cfg, &[], &[([0.0, -500e-6, 0.0], [0.0; 3]), ([0.0; 3], [0.0; 3]), ([0.0, 2.0 * R + 60e-6, 0.0], [0.0, -1.0, 0.0])]);
        let mut m = IslandMotion::named(&s, &g, Some(&[100, 101, 102]));
        let dt = 10.0 * 2e-7;
        let err = (0..100).find_map(|_| m.step(&mut g, vec![[0.0; 3]; 3], dt).err()).expect("the impact is refused");
        let msg = err.to_string();
        assert!(msg.contains("grains 101 and 102 (grain_id)") && msg.contains("reduce dem.time_step_s"), "{msg}");
    }

    /// Two lone grains 20 µm apart at rest sleep (ballistic); then a load
    /// far beyond what the last step's reach allowed for throws one through
    /// the other within one transient step. The stage does not take the
    /// overlap for an old bond: it stops and names the grains.
    #[test]
    fn a_grain_that_reaches_a_sleeping_one_within_one_step_is_an_error() {
        let (cfg, s) = setup();
        let mut g = scene(&cfg, &[], &[([0.0; 3], [0.0; 3]), ([0.0, 2.0 * R + 20e-6, 0.0], [0.0; 3])]);
        let mut m = IslandMotion::named(&s, &g, Some(&[7, 8]));
        let dt = cfg.coupling.dem_steps_per_transient_step as f64 * cfg.dem.time_step_s;
        m.step(&mut g, vec![[0.0; 3]; 2], dt).unwrap();
        assert_eq!(m.population().ballistic_grains, 2);
        let err = m.step(&mut g, vec![[0.0; 3], [0.0, -1e-3, 0.0]], dt).unwrap_err().to_string();
        assert!(err.contains("grains 7 and 8 (grain_id) touch") && err.contains("coupling.dem_steps_per_transient_step"), "{err}");
    }

    /// While no grain sleeps (one piece whose creep grows, at 200 km), the
    /// partial-rigid run is the DEM's bit for bit. No clump either: a
    /// 21-grain set of this run meets the clumps' settling test by 0.1 % of
    /// its creep in the DEM's Morton order (and did not in the grain set's
    /// order), so clumps are kept out by their least size; they have tests
    /// of their own.
    #[test]
    fn partial_rigid_equals_the_dem_while_nothing_sleeps() {
        let mut cfg = super::small_config(1.5e-7, 200e3);
        cfg.coupling.mechanics = dustball::config::Mechanics::Dem;
        cfg.entry.max_dem_time_s = Some(5e-5);
        let d = super::run(&cfg);
        cfg.coupling.mechanics = dustball::config::Mechanics::PartialRigid;
        cfg.coupling.rigid_max_deformation_m = Some(1e-6);
        cfg.coupling.partial_rigid_min_clump_grains = 100_000;
        let p = super::run(&cfg);
        assert_eq!(d.record.history.len(), p.record.history.len());
        for (a, b) in d.record.history.iter().zip(&p.record.history) {
            assert_eq!((a.time_s, a.centre_m, a.creep_speed_m_s, a.bonds), (b.time_s, b.centre_m, b.creep_speed_m_s, b.bonds));
            assert_eq!((b.dem_grains, b.rigid_clusters, b.ballistic_grains), (a.grains_in_domain, 0, 0));
        }
        assert_eq!(d.grains.body, p.grains.body);
    }

    /// The coupled stage's DEM stores the grains in Morton order
    /// (`mechanics::dem_order`): a loose chain of 60 grains listed in a
    /// shuffled order, under loads that differ grain by grain, taken by
    /// `DemMotion` for four transient steps equals, to the bit, a bare `Dem`
    /// made from the grains in that order and given the same loads (the
    /// copies in and out and the contacts' indices lose nothing), and the
    /// contacts come back in the grain set's indices. A `Dem` of the grains
    /// in their listed order moves them the same to 1e-3 of their motion
    /// (the same physics, another order of the damper sweep).
    #[test]
    fn the_dem_phase_in_morton_order_is_a_bare_dem_on_the_sorted_grains_to_the_bit() {
        use dustball::dem::system::Dem;
        use dustball::entry::coupled::mechanics::{canonical_contacts, dem_order};
        let (cfg, s) = setup();
        let d = 2.0 * R - delta_eq(&cfg);
        // a bonded zig-zag chain, listed in a shuffled order
        let n = 60;
        let chain: Vec<[f64; 3]> = (0..n).map(|k| [k as f64 * d * 0.8, if k % 2 == 0 { 0.0 } else { d * 0.6 }, 0.0]).collect();
        let listed: Vec<usize> = (0..n).map(|k| (k * 37) % n).collect();
        let x: Vec<[f64; 3]> = listed.iter().map(|&k| chain[k]).collect();
        let mut g = Grains::new(x, vec![R; n], cfg.material.grain_density_kg_m3);
        let loads = |step: usize| -> Vec<[f64; 3]> {
            (0..n).map(|i| [-1e-8 * (1.0 + (i % 7) as f64), 3e-9 * ((i + step) % 3) as f64, 1e-9 * (i % 2) as f64]).collect()
        };
        let order = dem_order(&g, &(0..n).collect::<Vec<_>>());
        assert_ne!(order, (0..n).collect::<Vec<_>>(), "the test needs a reordering");
        let mut bare = Dem::new(s.law, g.permuted(&order), cfg.dem.time_step_s, s.sticking_speed_m_s);
        // and the DEM in the order the grains are listed in: the same physics, other rounding
        let mut listed_order = Dem::new(s.law, g.clone(), cfg.dem.time_step_s, s.sticking_speed_m_s);
        let g0 = g.clone();
        let mut motion = DemMotion::new(&s, &g);
        let dt = cfg.coupling.dem_steps_per_transient_step as f64 * cfg.dem.time_step_s;
        for step in 0..4 {
            let f = loads(step);
            bare.grains.external_force = order.iter().map(|&i| f[i]).collect();
            bare.run_quiet(cfg.coupling.dem_steps_per_transient_step).unwrap();
            listed_order.grains.external_force = f.clone();
            listed_order.run_quiet(cfg.coupling.dem_steps_per_transient_step).unwrap();
            motion.step(&mut g, f, dt).unwrap();
            for (k, &i) in order.iter().enumerate() {
                assert_eq!(g.position[i], bare.grains.position[k], "step {step}, grain {i}");
                assert_eq!(g.velocity[i], bare.grains.velocity[k], "step {step}, grain {i}");
                assert_eq!(g.angular_velocity[i], bare.grains.angular_velocity[k], "step {step}, grain {i}");
            }
            assert_eq!(motion.contacts(), &canonical_contacts(bare.contacts(), &order)[..]);
        }
        assert_eq!(motion.dem_counters().unwrap().0, bare.counters);
        let moved = (0..n).map(|i| (0..3).map(|k| (g.position[i][k] - g0.position[i][k]).abs()).fold(0.0, f64::max)).fold(0.0, f64::max);
        let apart = (0..n)
            .map(|i| (0..3).map(|k| (g.position[i][k] - listed_order.grains.position[i][k]).abs()).fold(0.0, f64::max))
            .fold(0.0, f64::max);
        // (1.5e-4 of it, measured: the order of the one damper sweep, whose
        // Gauss–Seidel bias depends on it, not round-off alone)
        assert!(moved > 1e-10 && apart < 1e-3 * moved, "the orders part by {apart:e} m of a {moved:e} m motion");
        assert_eq!(motion.dem_counters().unwrap().0.bonds, listed_order.counters.bonds);
        assert!(motion.contacts().len() >= n - 1, "the chain holds: {} contacts", motion.contacts().len());
        // every contact joins grains that touch, named in the grain set's indices
        for &(i, j, _, _) in motion.contacts() {
            let (a, b) = (g.position[i as usize], g.position[j as usize]);
            let dist = ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)).sqrt();
            assert!(i < j && dist < 2.0 * R, "contact ({i}, {j}) at {dist:e} m");
        }
    }
}

#[test]
fn the_dem_trace_gives_the_dems_timers_per_transient_step_and_changes_no_output() {
    // `DUSTBALL_DEM_TRACE=1`: one `dem-trace` JSON line per transient step of
    // the DEM phase on stderr, its counts cumulative within a mechanics (they
    // restart at a boundary); the outputs as without it, to the bit
    let (plain, traced) = (tmp("trace-plain"), tmp("trace-on"));
    for d in [&plain, &traced] {
        let st = stage("dustball-aggregate", d, &[]).output().unwrap();
        assert!(st.status.success(), "{}", String::from_utf8_lossy(&st.stderr));
    }
    let a = stage("dustball-entry", &plain, &["--set", "entry.max_dem_time_s=5e-5"]).output().unwrap();
    let b = stage("dustball-entry", &traced, &["--set", "entry.max_dem_time_s=5e-5"]).env("DUSTBALL_DEM_TRACE", "1").output().unwrap();
    assert!(a.status.success() && b.status.success(), "{}", String::from_utf8_lossy(&b.stderr));
    assert!(!String::from_utf8_lossy(&a.stderr).contains("dem-trace"));
    let err = String::from_utf8_lossy(&b.stderr).to_string();
    let lines: Vec<serde_json::Value> =
        err.lines().filter_map(|l| l.strip_prefix("dem-trace ")).map(|l| serde_json::from_str(l).expect("a JSON line")).collect();
    // 5e-5 s of DEM in transient steps of 5 µs
    assert_eq!(lines.len(), 10, "{err}");
    let steps: Vec<u64> = lines.iter().map(|l| l["steps"].as_u64().unwrap()).collect();
    assert!(steps.windows(2).all(|w| w[1] > w[0] || w[1] < w[0] / 2), "steps {steps:?}");
    for l in &lines {
        for k in ["friction_s", "pairs_s", "drift_s", "rebuild_s"] {
            assert!(l["timers"][k].as_f64().unwrap() >= 0.0, "{k}: {l}");
        }
        assert!(l["pairs"].as_u64().unwrap() > 0 && l["local"]["wall_s"].as_f64().unwrap() >= 0.0, "{l}");
    }
    assert!(lines.last().unwrap()["timers"]["friction_s"].as_f64().unwrap() > 0.0);
    for f in ["entry_history.parquet", "separated.parquet"] {
        let (x, y) = (common::table(&plain.join(f)), common::table(&traced.join(f)));
        for ((n, u), (m, v)) in x.iter().zip(&y) {
            assert_eq!(n, m);
            if !n.starts_with("wall_") {
                assert!(u.iter().zip(v).all(|(p, q)| p.to_bits() == q.to_bits()), "{f}: {n}");
            }
        }
    }
    // the summary script reads them (one window of 5 transient steps)
    std::fs::write(traced.join("stderr.log"), &err).unwrap();
    let py = std::process::Command::new("python3")
        .arg(concat!(env!("CARGO_MANIFEST_DIR"), "/scripts/dem_trace_summary.py"))
        .arg(traced.join("stderr.log"))
        .arg("5")
        .output()
        .unwrap();
    assert!(py.status.success(), "{}", String::from_utf8_lossy(&py.stderr));
    let table = String::from_utf8_lossy(&py.stdout);
    assert_eq!(table.lines().filter(|l| l.starts_with("| 0-4 ") || l.starts_with("| 5-9 ")).count(), 2, "{table}");
}
