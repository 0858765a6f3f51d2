//! The DEM time step with implicit friction (docs/validation.md, "The DEM time
//! step"): at the default step every two-grain check holds its tolerance
//! against the same check at 1e-10 s; the friction checks hold at any step;
//! the default step is stable on the hard cases, and a step past the limit is
//! detected and named.

use dustball::config::{Config, FrictionIntegration, NormalDissipation};
use dustball::dem::checks::{creep, restitution, sticking, Friction};
use dustball::dem::collide::{collide, Collision};
use dustball::dem::contact::ringl_urbassek::ContactLaw;
use dustball::dem::contact::{equilibrium_overlap, reduced_radius};
use dustball::dem::system::{Dem, Grains};
use dustball::geometry::spheres::{components, contacts};

const RHO: f64 = 3000.0;
const R: f64 = 25e-6;
const REFERENCE_DT: f64 = 1e-10;

fn law() -> ContactLaw {
    ContactLaw::new(&Config::default())
}

fn default_dt() -> f64 {
    Config::default().dem.time_step_s
}

#[test]
fn the_defaults_are_implicit_friction_and_path_dissipation_at_1e_8_s() {
    let c = Config::default();
    assert_eq!((c.dem.time_step_s, c.dem.friction_integration), (1e-8, FrictionIntegration::Implicit));
    assert_eq!(c.dem.normal_dissipation, NormalDissipation::Path);
}

#[test]
fn the_sticking_speed_at_the_default_step_is_within_1_percent() {
    let l = law();
    let reference = sticking(&l, RHO, REFERENCE_DT).unwrap();
    let v = sticking(&l, RHO, default_dt()).unwrap();
    assert!((v / reference - 1.0).abs() < 0.01, "{v} vs {reference} at dt → 0");
}

#[test]
fn restitution_at_the_default_step_is_within_6_percent_from_0_3_to_10_m_s() {
    let l = law();
    for speed in [0.3, 1.0, 3.0, 10.0] {
        let e0 = restitution(&l, RHO, speed, REFERENCE_DT).unwrap();
        let e = restitution(&l, RHO, speed, default_dt()).unwrap();
        assert!((e / e0 - 1.0).abs() < 0.06, "{speed} m/s: e = {e} vs {e0}");
    }
}

#[test]
fn creep_below_the_caps_is_f_over_eta_within_1_percent_at_any_step() {
    let l = law();
    for dt in [REFERENCE_DT, default_dt(), 2e-8, 5e-8] {
        for which in [Friction::Sliding, Friction::Twisting, Friction::Rolling] {
            let (measured, expected) = creep(&l, RHO, R, which, 0.9, dt, 4e-6).unwrap();
            assert!((measured / expected - 1.0).abs() < 0.01, "{which:?} at {dt:e} s: {measured} vs {expected}");
        }
    }
}

#[test]
fn above_the_caps_the_contacts_yield_at_the_load_less_the_cap() {
    let l = law();
    for dt in [default_dt(), 2e-8] {
        for (which, span) in [(Friction::Sliding, 4e-7), (Friction::Twisting, 4e-6), (Friction::Rolling, 4e-6)] {
            let (measured, expected) = creep(&l, RHO, R, which, 1.1, dt, span).unwrap();
            assert!((measured / expected - 1.0).abs() < 0.01, "{which:?} at {dt:e} s: {measured} vs {expected}");
        }
    }
}

#[test]
fn the_explicit_friction_is_unstable_where_the_implicit_is_not() {
    // a sliding creep under 0.9 of the cap at 2e-8 s: explicit friction with a rate
    // η K ≈ 5e8 s⁻¹ cannot hold it; the implicit one creeps at F/η
    let explicit = ContactLaw { friction_integration: FrictionIntegration::Explicit, ..law() };
    let e = creep(&explicit, RHO, R, Friction::Sliding, 0.9, 2e-8, 4e-6);
    let wrong = match e {
        Err(_) => true,
        Ok((m, x)) => (m / x - 1.0).abs() >= 0.01 || (m / x).is_nan(),
    };
    assert!(wrong, "explicit friction should not hold at 2e-8 s: {e:?}");
    assert!(creep(&law(), RHO, R, Friction::Sliding, 0.9, 2e-8, 4e-6).is_ok());
}

#[test]
fn hard_cases_at_the_default_step() {
    let l = law();
    let dt = default_dt();
    let base = Collision {
        radius_i_m: R,
        radius_j_m: R,
        density_kg_m3: RHO,
        speed_m_s: 10.0,
        impact_parameter_m: 0.0,
        time_step_s: dt,
        max_time_s: 2e-5,
    };
    // 10 m/s head-on
    let o = collide(&l, &base).unwrap();
    assert!(!o.stuck && o.restitution > 0.0 && o.restitution < 1.0 && o.kinetic_energy_ratio < 1.0, "{o:?}");
    // grazing at 1 m/s: friction spins the grains, no energy is made
    let g = collide(&l, &Collision { impact_parameter_m: 0.999 * 2.0 * R, speed_m_s: 1.0, ..base }).unwrap();
    assert!(g.kinetic_energy_ratio.is_finite() && g.kinetic_energy_ratio <= 1.0 + 1e-9, "{g:?}");
    // an oblique 3 m/s impact: sliding at its cap during the contact
    let ob = collide(&l, &Collision { impact_parameter_m: 0.5 * 2.0 * R, speed_m_s: 3.0, ..base }).unwrap();
    assert!(ob.kinetic_energy_ratio < 1.0, "{ob:?}");
    // 20 grains piled into one cluster at twice the equilibrium overlap
    let eq = equilibrium_overlap(l.surface_energy, l.effective_modulus, reduced_radius(R, R));
    let a = 2.0 * R - 2.0 * eq;
    let pos: Vec<[f64; 3]> = (0..27).map(|k| [(k % 3) as f64 * a, ((k / 3) % 3) as f64 * a, (k / 9) as f64 * a]).take(20).collect();
    let mut dem = Dem::new(l, Grains::new(pos, vec![R; 20], RHO), dt, 0.17);
    dem.run((1e-3 / dt) as u64).unwrap();
    let c = contacts(&dem.grains.position, &dem.grains.radius);
    assert!(components(20, &c).iter().all(|&x| x == 0), "the pile fell apart");
    let worst = c.iter().map(|x| (x.2 / eq - 1.0).abs()).fold(0.0, f64::max);
    assert!(worst < 0.05, "overlaps not relaxed: worst {worst}");
}

#[test]
fn a_step_past_the_limit_is_detected_and_named() {
    let l = law();
    // 10 m/s at 1.2e-8 s: resolved in 3.25 steps, fewer than MIN_COLLISION_STEPS_PATH
    let c = Collision {
        radius_i_m: R,
        radius_j_m: R,
        density_kg_m3: RHO,
        speed_m_s: 10.0,
        impact_parameter_m: 0.0,
        time_step_s: 1.2e-8,
        max_time_s: 2e-5,
    };
    let e = collide(&l, &c).unwrap_err();
    assert_eq!(e.exit_code(), 3);
    assert!(e.to_string().contains("time step 0.000000012 s") && e.to_string().contains("grains 0 and 1"), "{e}");
    // the same in the many-grain DEM: the step and the grains are named
    let mut g = Grains::new(vec![[0.0; 3], [2.0 * R + 1e-9, 0.0, 0.0]], vec![R, R], RHO);
    g.velocity[0] = [10.0, 0.0, 0.0];
    let mut dem = Dem::new(l, g, 1.2e-8, 0.17);
    let e = dem.run(100).unwrap_err();
    assert_eq!(e.exit_code(), 3);
    let msg = e.to_string();
    assert!(msg.contains("time step 0.000000012 s") && msg.contains("grains 0 and 1") && msg.contains("dem.time_step_s"), "{msg}");
    // and at the default step the same impact runs
    let mut g = Grains::new(vec![[0.0; 3], [2.0 * R + 1e-9, 0.0, 0.0]], vec![R, R], RHO);
    g.velocity[0] = [10.0, 0.0, 0.0];
    Dem::new(l, g, default_dt(), 0.17).run(200).unwrap();
}

#[test]
fn hard_cases_at_the_quiet_step() {
    // what the quiet step (dem.quiet_step_factor × the default step) is taken for: a
    // grazing contact below a third of what the step resolves (1 m/s at 1.25e-8 s,
    // the default before 2026-12-25; 3 cm/s at the default 2.5e-8 s) and a pile
    // relaxing from twice the equilibrium overlap, taking the quiet step
    assert_eq!(law().quiet_step_factor * default_dt(), 2.5e-8, "the default quiet step");
    for (factor, speed) in [(1.25, 1.0), (2.5, 0.03)] {
        let l = ContactLaw { quiet_step_factor: factor, ..law() };
        let quiet_dt = factor * default_dt();
        let mut pair = Grains::new(vec![[0.0; 3], [2.0 * R + 1e-6, 0.0, 0.0]], vec![R, R], RHO);
        pair.velocity[0] = [speed, 0.0, 0.0];
        assert!(Dem::new(l, pair, default_dt(), 0.17).quiet(quiet_dt), "{speed} m/s is quiet at {quiet_dt:e} s");
        let grazing = Collision {
            radius_i_m: R,
            radius_j_m: R,
            density_kg_m3: RHO,
            speed_m_s: speed,
            impact_parameter_m: 0.999 * 2.0 * R,
            time_step_s: quiet_dt,
            max_time_s: 2e-5 / speed.min(1.0),
        };
        let g = collide(&l, &grazing).unwrap();
        assert!(g.kinetic_energy_ratio.is_finite() && g.kinetic_energy_ratio <= 1.0 + 1e-9, "{quiet_dt:e} s: {g:?}");
        let eq = equilibrium_overlap(l.surface_energy, l.effective_modulus, reduced_radius(R, R));
        let a = 2.0 * R - 2.0 * eq;
        let pos: Vec<[f64; 3]> = (0..27).map(|k| [(k % 3) as f64 * a, ((k / 3) % 3) as f64 * a, (k / 9) as f64 * a]).take(20).collect();
        let mut dem = Dem::new(l, Grains::new(pos, vec![R; 20], RHO), default_dt(), 0.17);
        // 1 ms in transient steps of 500 default steps, as the coupled stage takes them
        let taken: u64 = (0..200).map(|_| dem.run_quiet(500).unwrap()).sum();
        assert!(taken < 200 * 500, "{quiet_dt:e} s: the pile never took the quiet step ({taken} steps)");
        assert!((dem.time_s / 1e-3 - 1.0).abs() < 1e-9, "{} s", dem.time_s);
        let c = contacts(&dem.grains.position, &dem.grains.radius);
        assert!(components(20, &c).iter().all(|&x| x == 0), "{quiet_dt:e} s: the pile fell apart");
        let worst = c.iter().map(|x| (x.2 / eq - 1.0).abs()).fold(0.0, f64::max);
        assert!(worst < 0.05, "{quiet_dt:e} s: overlaps not relaxed: worst {worst}");
    }
}
