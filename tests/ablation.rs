//! Stage 3 physics: one grain against an independent scipy Radau integration,
//! hard cases (no NaN, monotone mass, closed energy budgets), determinism.

use dustball::ablation::single::{height_at_mass_fraction, peak, run as run_single, start_at};
use dustball::ablation::{EndReason, Track};
use dustball::atmosphere::AtmosphereTable;
use dustball::config::Config;

fn run(cfg: &Config, air: &AtmosphereTable, start: &dustball::ablation::GrainStart, dt: f64) -> Track {
    run_single(cfg, air, start, dt).unwrap()
}

fn height_of_peak(t: &Track) -> f64 {
    peak(t).unwrap().0
}

fn check_invariants(t: &Track, what: &str) {
    for i in 0..t.len() {
        for v in [t.height_m[i], t.speed_m_s[i], t.mass_kg[i], t.temperature_K[i], t.luminosity_W[i], t.distance_m[i]] {
            assert!(v.is_finite(), "{what}: non-finite sample {i}");
        }
        assert!(t.mass_kg[i] >= 0.0 && t.temperature_K[i] > 0.0 && t.luminosity_W[i] >= 0.0, "{what}: sample {i}");
        if i > 0 {
            assert!(
                t.mass_kg[i] <= t.mass_kg[i - 1],
                "{what}: mass increased at sample {i}: {:e} -> {:e}, T {} -> {}",
                t.mass_kg[i - 1],
                t.mass_kg[i],
                t.temperature_K[i - 1],
                t.temperature_K[i]
            );
        }
    }
    // the budgets close to the integrator's tolerance: measured 20–70 × rtol,
    // shrinking in proportion to it (docs/benchmarks.md)
    let b = &t.budget;
    let rtol = Config::default().ablation.rtol;
    assert!(b.mechanical_residual() < 100.0 * rtol, "{what}: mechanical budget residual {}", b.mechanical_residual());
    assert!(b.thermal_residual() < 100.0 * rtol, "{what}: thermal budget residual {}", b.thermal_residual());
}

#[test]
fn one_60_um_grain_matches_scipy_radau() {
    let text = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/tests/reference/reference_grain.json")).unwrap();
    let reference: serde_json::Value = serde_json::from_str(&text).unwrap();
    let cfg = Config::default();
    let air = AtmosphereTable::new(&cfg.atmosphere).unwrap();
    for case in reference["cases"].as_array().unwrap() {
        let l = case["heat_of_ablation_J_kg"].as_f64().unwrap();
        let mut c = cfg.clone();
        c.ablation.heat_of_ablation_J_kg = Some(l);
        let start = start_at(&c, 120e3, c.trajectory.initial_speed_m_s, 30e-6, dustball::thermal::environment_temperature_K(&c));
        let t = run(&c, &air, &start, 2e-4);
        check_invariants(&t, &format!("L = {l}"));
        let h01 = height_at_mass_fraction(&t, 0.99).unwrap();
        let hpk = height_of_peak(&t);
        let r01 = case["height_1pct_mass_loss_m"].as_f64().unwrap();
        let rpk = case["height_peak_luminosity_m"].as_f64().unwrap();
        eprintln!("L = {l:e}: 1 % {h01:.1} vs {r01:.1}, peak {hpk:.1} vs {rpk:.1}, steps {}", t.steps);
        assert!((h01 - r01).abs() < 100.0, "L = {l}: 1 % mass loss at {h01} m, reference {r01} m");
        assert!((hpk - rpk).abs() < 100.0, "L = {l}: peak at {hpk} m, reference {rpk} m");
        match case["height_99pct_mass_loss_m"].as_f64() {
            Some(r99) => {
                let h99 = height_at_mass_fraction(&t, 0.01).unwrap();
                eprintln!("   99 % {h99:.1} vs {r99:.1}");
                assert!((h99 - r99).abs() < 100.0, "L = {l}: 99 % mass loss at {h99} m, reference {r99} m");
            }
            None => {
                // slowed down before losing 99 %: the same remnant
                assert!(height_at_mass_fraction(&t, 0.01).is_none());
                let fm = t.mass_kg.last().unwrap() / t.mass_kg[0];
                let rf = case["final_mass_fraction"].as_f64().unwrap();
                eprintln!("   remnant {fm:.5} vs {rf:.5}");
                assert!((fm / rf - 1.0).abs() < 0.01, "remnant mass fraction {fm} vs {rf}");
                assert_ne!(t.end, Some(EndReason::Ablated));
            }
        }
    }
}

/// The hard cases of stage 3: each must end cleanly, without NaN, with a
/// monotone mass and closed energy budgets.
#[test]
fn hard_cases_end_cleanly() {
    let base = Config::default();
    let air = AtmosphereTable::new(&base.atmosphere).unwrap();
    let t_env = dustball::thermal::environment_temperature_K(&base);
    let v0 = base.trajectory.initial_speed_m_s;
    struct Case {
        name: &'static str,
        height: f64,
        speed: f64,
        radius: f64,
        temp: f64,
        l: f64,
        expect: &'static [EndReason],
    }
    let cases = [
        Case { name: "70 km/s", height: 120e3, speed: 70e3, radius: 30e-6, temp: t_env, l: 3.5e6, expect: &[EndReason::Ablated] },
        Case { name: "1 µm grain", height: 120e3, speed: v0, radius: 0.5e-6, temp: t_env, l: 3.5e6, expect: &[EndReason::Ablated] },
        Case { name: "1 mm grain", height: 120e3, speed: v0, radius: 0.5e-3, temp: t_env, l: 3.5e6, expect: &[EndReason::Ablated] },
        Case { name: "L = 1e6", height: 120e3, speed: v0, radius: 30e-6, temp: t_env, l: 1e6, expect: &[EndReason::Ablated] },
        Case {
            name: "L = 5e7",
            height: 120e3,
            speed: v0,
            radius: 30e-6,
            temp: t_env,
            l: 5e7,
            expect: &[EndReason::Faded, EndReason::Decelerated, EndReason::Ablated],
        },
        Case { name: "start at 300 km", height: 300e3, speed: v0, radius: 30e-6, temp: t_env, l: 3.5e6, expect: &[EndReason::Ablated] },
        Case { name: "hot start near T_B", height: 120e3, speed: v0, radius: 30e-6, temp: 2050.0, l: 3.5e6, expect: &[EndReason::Ablated] },
        Case {
            name: "never ablates (1.5 km/s)",
            height: 120e3,
            speed: 1.5e3,
            radius: 30e-6,
            temp: t_env,
            l: 3.5e6,
            expect: &[EndReason::MaxTime, EndReason::MinHeight],
        },
    ];
    for c in &cases {
        let mut cfg = base.clone();
        cfg.ablation.heat_of_ablation_J_kg = Some(c.l);
        if c.name.starts_with("never") {
            cfg.ablation.min_speed_m_s = 0.0; // follow it down, do not stop it as decelerated
        }
        if c.height > cfg.trajectory.initial_height_m {
            cfg.trajectory.initial_height_m = c.height;
        }
        let start = start_at(&cfg, c.height, c.speed, c.radius, c.temp);
        let t = run(&cfg, &air, &start, cfg.ablation.output_interval_s);
        eprintln!(
            "{}: end {:?} at {:.1} km, {} steps ({} rejected), final mass fraction {:.2e}, residuals {:.1e} / {:.1e}",
            c.name,
            t.end,
            t.height_m.last().unwrap() / 1e3,
            t.steps,
            t.rejected,
            t.mass_kg.last().unwrap() / t.mass_kg[0],
            t.budget.mechanical_residual(),
            t.budget.thermal_residual()
        );
        assert!(c.expect.contains(&t.end.unwrap()), "{}: ended {:?}", c.name, t.end);
        check_invariants(&t, c.name);
        if c.name.starts_with("never") {
            assert!(t.mass_kg.last().unwrap() / t.mass_kg[0] > 0.9999, "{}: it ablated", c.name);
            assert!(t.temperature_K.iter().cloned().fold(0.0, f64::max) < 1500.0);
        }
        if c.name.starts_with("hot") {
            // starts ablating at once: 1 % lost within the first 0.05 s
            assert!(t.mass_kg[5] < 0.99 * t.mass_kg[0]);
        }
    }
}

#[test]
fn energy_budget_residual_shrinks_with_the_tolerance() {
    let air = AtmosphereTable::new(&Config::default().atmosphere).unwrap();
    let mut last = f64::INFINITY;
    for rtol in [1e-4, 1e-5, 1e-6] {
        let mut cfg = Config::default();
        cfg.ablation.rtol = rtol;
        let start = start_at(&cfg, 120e3, cfg.trajectory.initial_speed_m_s, 30e-6, dustball::thermal::environment_temperature_K(&cfg));
        let t = run(&cfg, &air, &start, 0.01);
        let r = t.budget.mechanical_residual().max(t.budget.thermal_residual());
        assert!(r < 100.0 * rtol && r < 0.5 * last, "rtol {rtol}: residual {r}");
        last = r;
    }
}

#[test]
fn explicit_fixed_steps_of_a_few_ms_diverge_where_ros2_does_not() {
    // the stiffness the integrator exists for: forward Euler on Eq. 34 for a 5 µm
    // grain at 105 km with a 3 ms step blows up; ROS2 (adaptive) is fine
    use dustball::ablation::grain::{rhs, Env, GrainModel, N, T};
    use dustball::trajectory::Earth;
    let cfg = Config::default();
    let air = AtmosphereTable::new(&cfg.atmosphere).unwrap();
    let model = GrainModel::new(&cfg);
    let earth = Earth::new(&cfg.trajectory);
    let env = Env { model: &model, air: &air, earth: &earth };
    let s = start_at(&cfg, 105e3, cfg.trajectory.initial_speed_m_s, 5e-6, 1500.0);
    let mut y = [0.0; N];
    y[..3].copy_from_slice(&s.position_m);
    y[3..6].copy_from_slice(&s.velocity_m_s);
    y[6] = s.radius_m;
    y[T] = s.temperature_K;
    let mut f = [0.0; N];
    let mut blew_up = false;
    for _ in 0..50 {
        rhs(&env, &y, &mut f);
        for i in 0..N {
            y[i] += 3e-3 * f[i];
        }
        if !y[T].is_finite() || y[T] < 0.0 || y[T] > 1e5 || y[6] <= 0.0 {
            blew_up = true;
            break;
        }
    }
    assert!(blew_up, "forward Euler at 3 ms was expected to diverge (T = {})", y[T]);
    let t = run(&cfg, &air, &s, 1e-3);
    check_invariants(&t, "ROS2 on the same start");
}

#[test]
fn results_do_not_depend_on_the_thread_count() {
    use dustball::entry::Separated;
    let cfg = Config::default();
    let air = AtmosphereTable::new(&cfg.atmosphere).unwrap();
    let mut sep = Separated::default();
    for i in 0..64u32 {
        let s = start_at(&cfg, 120e3, cfg.trajectory.initial_speed_m_s, 25e-6 + 1e-7 * i as f64, 280.0);
        sep.grain_id.push(i);
        sep.release_time_s.push(s.time_s);
        sep.position_m.push(s.position_m);
        sep.velocity_m_s.push(s.velocity_m_s);
        sep.mass_kg.push(4.0 / 3.0 * std::f64::consts::PI * 3000.0 * s.radius_m.powi(3));
        sep.radius_m.push(s.radius_m);
        sep.temperature_K.push(280.0);
    }
    let one = rayon::ThreadPoolBuilder::new().num_threads(1).build().unwrap();
    let two = rayon::ThreadPoolBuilder::new().num_threads(2).build().unwrap();
    let a = one.install(|| dustball::ablation::simulate(&cfg, &sep, &air, &|| {}).unwrap());
    let b = two.install(|| dustball::ablation::simulate(&cfg, &sep, &air, &|| {}).unwrap());
    assert_eq!(a, b);
    let la = dustball::products::compute(&cfg, &a);
    let lb = dustball::products::compute(&cfg, &b);
    assert_eq!(la, lb);
}
