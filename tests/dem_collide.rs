//! Two-grain collisions with the contact law (Sect. 4.2.3): elastic limits,
//! relaxation to the equilibrium overlap, the sticking speed and its
//! calibration, hard cases and the stability limit of the time step.

use dustball::config::Config;
use dustball::dem::collide::{collide, sticking_speed, Collision};
use dustball::dem::contact::ringl_urbassek::ContactLaw;
use dustball::Error;

fn pair(speed: f64, dt: f64) -> Collision {
    Collision {
        radius_i_m: 25e-6,
        radius_j_m: 25e-6,
        density_kg_m3: 3000.0,
        speed_m_s: speed,
        impact_parameter_m: 0.0,
        time_step_s: dt,
        max_time_s: 2e-5,
    }
}

fn elastic() -> ContactLaw {
    let mut l = ContactLaw::new(&Config::default());
    l.surface_energy = 0.0;
    l.dissipation = 0.0;
    l
}

/// ∫₀¹ dx / √(1 − x^{5/2}) by Simpson's rule after x = 1 − u² (no singularity).
fn hertz_integral() -> f64 {
    let n = 20000;
    let f = |u: f64| {
        let x: f64 = 1.0 - u * u;
        if u == 0.0 {
            2.0 / (2.5f64).sqrt()
        } else {
            2.0 * u / (1.0 - x.powf(2.5)).sqrt()
        }
    };
    let h = 1.0 / n as f64;
    let mut s = f(0.0) + f(1.0);
    for k in 1..n {
        s += f(k as f64 * h) * if k % 2 == 1 { 4.0 } else { 2.0 };
    }
    s * h / 3.0
}

#[test]
fn elastic_collision_conserves_energy_and_lasts_the_hertz_time() {
    let cfg = Config::default();
    let law = elastic();
    for (speed, dt) in [(0.1, 1e-10), (1.0, 1e-10), (10.0, 1e-11)] {
        let c = pair(speed, dt);
        let o = collide(&law, &c).unwrap();
        assert!(!o.stuck);
        assert!((o.restitution - 1.0).abs() < 1e-4, "v = {speed}: e = {}", o.restitution);
        // Hertz: F = (4/3) E* √R δ^{3/2}, E* = E/(2(1−ν²)); t_c = 2 I δ_max / v
        let m = 3000.0 * 4.0 / 3.0 * std::f64::consts::PI * 25e-6f64.powi(3);
        let m_red = 0.5 * m;
        let r_red: f64 = 12.5e-6;
        let e_star = cfg.material.youngs_modulus_Pa / (2.0 * (1.0 - cfg.material.poisson_ratio.powi(2)));
        let d_max = (15.0 * m_red * speed * speed / (16.0 * e_star * r_red.sqrt())).powf(0.4);
        let t_c = 2.0 * hertz_integral() * d_max / speed;
        assert!((o.contact_duration_s / t_c - 1.0).abs() < 0.01, "v = {speed}: {} vs {t_c}", o.contact_duration_s);
        assert!((o.max_overlap_m / d_max - 1.0).abs() < 0.01);
    }
    assert!((hertz_integral() - 1.4716).abs() < 1e-3);
}

#[test]
fn a_stuck_pair_relaxes_to_the_equilibrium_overlap() {
    let law = ContactLaw::new(&Config::default());
    let o = collide(&law, &pair(0.05, 1e-9)).unwrap();
    assert!(o.stuck);
    assert!((o.final_overlap_m / o.equilibrium_overlap_m - 1.0).abs() < 1e-6, "{o:?}");
    assert!(o.kinetic_energy_ratio < 1e-12);
}

/// The sticking speed against an independent reference: the two-grain ODE
/// of Eq. 25 integrated by scipy (tests/reference/sticking_speed.json, from
/// tests/reference/sticking_speed.py). At dt → 0 the DEM must reach it; at the
/// default step it must be within the 1 % of docs/validation.md.
#[test]
fn default_a_sticks_two_50_um_grains_at_the_ode_speed() {
    let text = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/tests/reference/sticking_speed.json")).unwrap();
    let reference: serde_json::Value = serde_json::from_str(&text).unwrap();
    let cfg = Config::default();
    assert_eq!(cfg.dem.time_step_s, 1e-8);
    let cases = reference["cases"].as_array().unwrap();
    assert_eq!(cases.len(), 2);
    for case in cases {
        let a = case["dissipation_s"].as_f64().unwrap();
        let exact = case["sticking_speed_m_s"].as_f64().unwrap();
        let mut c = cfg.clone();
        c.dem.dissipation_s = a;
        let law = ContactLaw::new(&c);
        let fine = sticking_speed(&law, &pair(0.1, 1e-10), 1e-5).unwrap();
        let default = sticking_speed(&law, &pair(0.1, cfg.dem.time_step_s), 1e-5).unwrap();
        eprintln!(
            "A = {a:e}: ODE {exact:.6}, dt 1e-10 {fine:.6} ({:+.4} %), default {default:.6} ({:+.3} %)",
            100.0 * (fine / exact - 1.0),
            100.0 * (default / exact - 1.0)
        );
        assert!((fine / exact - 1.0).abs() < 1e-4, "A = {a}: {fine} at dt = 1e-10 s against the ODE's {exact}");
        assert!((default / exact - 1.0).abs() < 0.01, "A = {a}: {default} at the default step against the ODE's {exact}");
    }
    // the default A meets the paper's 0.17 m/s within 1 %
    assert!((cases[0]["sticking_speed_m_s"].as_f64().unwrap() / 0.17 - 1.0).abs() < 0.01);
    // and the sticking speed grows with A
    let mut last = 0.0;
    for a in [1e-10, 1e-9, 1e-8, 1e-7, 3e-7] {
        let mut c = cfg.clone();
        c.dem.dissipation_s = a;
        let v = sticking_speed(&ContactLaw::new(&c), &pair(0.1, 1e-9), 1e-3).unwrap();
        assert!(v > last, "A = {a}: {v}");
        last = v;
    }
    // without dissipation DMT adhesion is conservative: nothing sticks
    let mut none = cfg.clone();
    none.dem.dissipation_s = 0.0;
    assert_eq!(sticking_speed(&ContactLaw::new(&none), &pair(0.1, 1e-9), 1e-3).unwrap(), 0.0);
}

#[test]
fn hard_cases_10_m_s_grazing_and_unequal_grains() {
    let law = ContactLaw::new(&Config::default());
    // 10 m/s head-on: bounces, loses energy, no instability
    let o = collide(&law, &pair(10.0, 1e-10)).unwrap();
    assert!(!o.stuck && o.restitution > 0.0 && o.restitution < 1.0 && o.kinetic_energy_ratio < 1.0, "{o:?}");
    // grazing: impact parameter 99.9 % of the radii sum; friction spins the grains
    let g = collide(&law, &Collision { impact_parameter_m: 0.999 * 50e-6, ..pair(1.0, 1e-10) }).unwrap();
    assert!(g.kinetic_energy_ratio.is_finite() && g.kinetic_energy_ratio <= 1.0 + 1e-9, "{g:?}");
    // tiny on large: 1 µm on 1 mm
    let t = collide(&law, &Collision { radius_i_m: 0.5e-6, radius_j_m: 0.5e-3, ..pair(1.0, 1e-11) }).unwrap();
    assert!(t.kinetic_energy_ratio.is_finite() && t.kinetic_energy_ratio <= 1.0 + 1e-9, "{t:?}");
}

#[test]
fn the_stability_limit_of_the_time_step_is_found_and_beyond_it_detected() {
    // a 10 m/s elastic head-on collision of 50 µm grains: the largest stable step
    // of the ladder, and the next one, which must be reported as unstable
    let law = elastic();
    let ladder = [1e-10, 2e-10, 5e-10, 1e-9, 2e-9, 5e-9, 7e-9, 1e-8, 2e-8, 5e-8];
    let mut largest_stable = None;
    for (k, &dt) in ladder.iter().enumerate() {
        match collide(&law, &pair(10.0, dt)) {
            Ok(o) => {
                assert!(o.kinetic_energy_ratio <= 1.0 + 1e-3);
                largest_stable = Some(k);
            }
            Err(e) => {
                assert!(matches!(e, Error::Numerical(_)), "{e}");
                assert!(e.to_string().contains("time step") && e.to_string().contains("grains 0 and 1"), "{e}");
                assert_eq!(e.exit_code(), 3);
                break;
            }
        }
    }
    let k = largest_stable.expect("the smallest step is stable");
    assert!(k + 1 < ladder.len(), "no unstable step found on the ladder");
    eprintln!("largest stable step {:e} s, unstable at {:e} s", ladder[k], ladder[k + 1]);
    // docs/validation.md: the elastic impact (no dissipation: velocity Verlet on
    // the Hertz force alone) holds its energy to 1e-3 up to 7e-9 s and is
    // reported from 1e-8 s on (an energy gain; beyond, fewer than 3.5 steps to
    // the deepest overlap). With the law's dissipation the same impact is
    // resolved at the default 1e-8 s (tests/dem_timestep.rs).
    assert_eq!((ladder[k], ladder[k + 1]), (7e-9, 1e-8));
    // and every larger step is reported too, none silently accepted
    for &dt in &ladder[k + 1..] {
        assert!(collide(&law, &pair(10.0, dt)).is_err(), "dt = {dt:e} accepted");
    }
}

/// A step that jumps through the whole collision (1 ms at 0.1 m/s: the grains
/// move 100 µm in one step) is refused before the run, naming the key and the
/// largest step this impact allows; it used to report "restitution 1.0".
#[test]
fn a_step_longer_than_the_collision_is_refused() {
    let law = ContactLaw::new(&Config::default());
    let e = collide(&law, &pair(0.1, 1e-3)).unwrap_err();
    assert_eq!(e.exit_code(), 2, "{e}");
    let msg = e.to_string();
    assert!(msg.contains("dem.time_step_s") && msg.contains("must be at most") && msg.contains("at 0.1 m/s"), "{msg}");
    assert!(sticking_speed(&law, &pair(0.1, 1e-3), 1e-3).is_err());
}
