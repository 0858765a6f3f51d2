//! The heat balance of the aggregate's grains (Eq. 10): conduction (Eqs.
//! 13–14), radiation (Eq. 11), convection and ablation (Eqs. 15–19), against
//! closed forms; energy conservation; stability of the stiff ablation.

use dustball::config::Config;
use dustball::flow::maxwell::uniform_direction;
use dustball::geometry::grid::SphereGrid;
use dustball::radiation::view_factors;
use dustball::thermal::network::{contact_conductance, step, Couplings, ThermalGrains, ThermalMaterial};
use rand::SeedableRng;
use std::f64::consts::PI;

fn material() -> ThermalMaterial {
    ThermalMaterial::from_config(&Config::default())
}

fn grains(n: usize, r: f64, t: f64, rho: f64) -> ThermalGrains {
    let m = rho * 4.0 / 3.0 * PI * r * r * r;
    ThermalGrains { temperature_K: vec![t; n], mass_kg: vec![m; n], radius_m: vec![r; n] }
}

#[test]
fn contact_conductance_is_eq_14() {
    let h = contact_conductance(2.0, 1e-9, 12.5e-6);
    assert!((h - 2.0 * 2.0 * (PI * 1e-9 * 12.5e-6f64).sqrt()).abs() < 1e-20);
    assert_eq!(contact_conductance(2.0, -1e-9, 12.5e-6), 0.0);
}

/// No radiation and no ablation: only conduction between two grains.
fn conduction_only() -> ThermalMaterial {
    let mut m = material();
    m.emissivity = 0.0;
    m.vapour = dustball::thermal::VapourLaw::new(0.0, 23.0, 2100.0, 3.5e6);
    m
}

#[test]
fn two_grains_in_contact_relax_exponentially_and_converge_at_first_order() {
    let mat = conduction_only();
    let r = 25e-6;
    let h = 4e-7;
    let g0 = grains(2, r, 300.0, mat.density_kg_m3);
    let c = mat.specific_heat_J_kg_K * g0.mass_kg[0];
    let rate = h * 2.0 / c; // dΔT/dt = −h (1/C1 + 1/C2) ΔT
    let t_end = 1.0 / rate;
    let run = |steps: usize| {
        let mut g = g0.clone();
        g.temperature_K = vec![400.0, 300.0];
        let contacts = [(0u32, 1u32, h)];
        let conv = [0.0, 0.0];
        let cpl = Couplings { convective_W: &conv, contacts: &contacts, view_factors: None };
        for _ in 0..steps {
            step(&mat, &mut g, &cpl, t_end / steps as f64, 1e-13, 200).unwrap();
        }
        // energy conserved to the iteration tolerance
        assert!((g.temperature_K[0] + g.temperature_K[1] - 700.0).abs() < 1e-8);
        g.temperature_K[0] - g.temperature_K[1]
    };
    let exact = 100.0 * (-1.0f64).exp();
    let e1 = (run(100) - exact).abs();
    let e2 = (run(200) - exact).abs();
    assert!(e1 < 0.01 * exact, "ΔT error {e1} at 100 steps");
    assert!((e1 / e2 - 2.0).abs() < 0.1, "first order: error ratio {}", e1 / e2);
    // a step far beyond the time constant is stable and monotone: no overshoot
    let big = {
        let mut g = g0.clone();
        g.temperature_K = vec![400.0, 300.0];
        let contacts = [(0u32, 1u32, h)];
        let conv = [0.0, 0.0];
        let cpl = Couplings { convective_W: &conv, contacts: &contacts, view_factors: None };
        step(&mat, &mut g, &cpl, 100.0 * t_end, 1e-13, 1000).unwrap();
        g.temperature_K
    };
    assert!(big[0] >= big[1] && big[0] < 351.0, "{big:?}");
}

#[test]
fn an_isolated_grain_cools_by_radiation_as_the_closed_form() {
    let mut mat = material();
    mat.vapour = dustball::thermal::VapourLaw::new(0.0, 23.0, 2100.0, 3.5e6);
    let te = mat.environment_temperature_K;
    let r = 25e-6;
    let g0 = grains(1, r, 1200.0, mat.density_kg_m3);
    let c = mat.specific_heat_J_kg_K * g0.mass_kg[0];
    let a = STEFAN * mat.emissivity * 4.0 * PI * r * r / c;
    // t(T) = [F(T) − F(T0)] / (4 a Te³), F(T) = ln((T − Te)/(T + Te)) − 2 atan(T/Te), for dT/dt = −a (T⁴ − Te⁴)
    let big_f = |t: f64| ((t - te) / (t + te)).ln() - 2.0 * (t / te).atan();
    let t_target = 600.0;
    let time = -(big_f(t_target) - big_f(1200.0)) / (4.0 * a * te.powi(3));
    let mut g = g0.clone();
    let conv = [0.0];
    let cpl = Couplings { convective_W: &conv, contacts: &[], view_factors: None };
    let steps = 4000;
    for _ in 0..steps {
        step(&mat, &mut g, &cpl, time / steps as f64, 1e-13, 50).unwrap();
    }
    assert!((g.temperature_K[0] - t_target).abs() < 0.5, "{} vs {t_target} after {time} s", g.temperature_K[0]);
}

const STEFAN: f64 = dustball::constants::STEFAN_BOLTZMANN;

#[test]
fn a_cluster_with_contacts_and_view_factors_conserves_energy() {
    let mat = material();
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(4);
    let r = 25e-6;
    let mut centres = vec![[0.0; 3]];
    while centres.len() < 40 {
        let k = centres.len() / 2;
        let d = uniform_direction(&mut rng);
        let p = [centres[k][0] + 1.999 * r * d[0], centres[k][1] + 1.999 * r * d[1], centres[k][2] + 1.999 * r * d[2]];
        if centres.iter().all(|c| ((c[0] - p[0]).powi(2) + (c[1] - p[1]).powi(2) + (c[2] - p[2]).powi(2)).sqrt() > 1.99 * r) {
            centres.push(p);
        }
    }
    let radii = vec![r; centres.len()];
    let grid = SphereGrid::new(&centres, &radii);
    let vf = view_factors(&grid, 4000, 1);
    let contacts: Vec<(u32, u32, f64)> = dustball::geometry::spheres::contacts(&centres, &radii)
        .into_iter()
        .map(|(i, j, ov)| (i, j, contact_conductance(2.0, ov, r / 2.0)))
        .collect();
    assert!(!contacts.is_empty());
    let mut g = grains(centres.len(), r, 300.0, mat.density_kg_m3);
    for (i, t) in g.temperature_K.iter_mut().enumerate() {
        *t = 300.0 + 20.0 * i as f64;
    }
    let conv: Vec<f64> = (0..centres.len()).map(|i| if i % 3 == 0 { 2e-5 } else { 0.0 }).collect();
    let cpl = Couplings { convective_W: &conv, contacts: &contacts, view_factors: Some(&vf) };
    for _ in 0..20 {
        let (t0, m0) = (g.temperature_K.clone(), g.mass_kg.clone());
        let b = step(&mat, &mut g, &cpl, 1e-2, 1e-12, 500).unwrap();
        // Eq. 10 with the heat capacity of the step's start
        let de: f64 = (0..t0.len()).map(|i| mat.specific_heat_J_kg_K * m0[i] * (g.temperature_K[i] - t0[i])).sum();
        let sources = b.convective_J + b.radiative_J + b.ablation_J;
        assert!((de - sources).abs() < 1e-6 * sources.abs().max(1e-12), "ΔE {de} vs sources {sources}");
    }
}

#[test]
fn stiff_ablation_near_full_mass_loss_stays_finite_and_bounded() {
    let mat = material();
    let r = 5e-6;
    let mut g = grains(1, r, 300.0, mat.density_kg_m3);
    // a huge convective input (30 km/s at 90 km, Eq. 31) on a small grain, big steps
    let q = 1.0 * PI * r * r * 3.4e-6 * 2.7e13 / 2.0;
    let conv = [q];
    let cpl = Couplings { convective_W: &conv, contacts: &[], view_factors: None };
    let m0 = g.mass_kg[0];
    let mut t_prev = 0.0;
    for k in 0..200 {
        let b = step(&mat, &mut g, &cpl, 1e-3, 1e-12, 50).unwrap();
        let t = g.temperature_K[0];
        assert!(t.is_finite() && t > 0.0 && t < 4000.0, "step {k}: T = {t}");
        assert!(g.mass_kg[0] >= 0.0 && b.mass_lost_kg >= 0.0);
        if g.mass_kg[0] > 0.0 {
            assert!(t >= t_prev - 1e-9, "temperature should rise monotonically while heated: {t_prev} -> {t}");
        }
        t_prev = t;
    }
    assert!(g.mass_kg[0] < 0.5 * m0, "the grain should ablate: {} of {m0}", g.mass_kg[0]);
}

/// A single grain in a uniform hypersonic flow (130 km, the free-molecular
/// heat of a sphere at its own wall temperature) heats up to the radiative
/// equilibrium q(T) = σεA (T⁴ − T_env⁴), found here by bisection.
#[test]
fn an_isolated_grain_in_a_uniform_flow_reaches_radiative_equilibrium() {
    use dustball::flow::analytic::sphere_loads;
    use dustball::flow::FreeStream;
    let mut mat = material();
    mat.vapour = dustball::thermal::VapourLaw::new(0.0, 23.0, 2100.0, 3.5e6);
    let cfg = Config::default();
    let air = dustball::atmosphere::nrlmsise00(&cfg.atmosphere, 130e3).unwrap();
    let fs = FreeStream::from_air(&air, 23730.0);
    let r = 30e-6;
    let te = mat.environment_temperature_K;
    let area = 4.0 * PI * r * r;
    let balance = |t: f64| sphere_loads(&fs, r, t).1 - STEFAN * mat.emissivity * area * (t.powi(4) - te.powi(4));
    let (mut lo, mut hi) = (te, 5000.0);
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if balance(mid) > 0.0 {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    let t_eq = 0.5 * (lo + hi);
    assert!(t_eq > 500.0, "the flow heats the grain: {t_eq} K");
    let mut g = grains(1, r, te, mat.density_kg_m3);
    for _ in 0..400 {
        let q = [sphere_loads(&fs, r, g.temperature_K[0]).1];
        let cpl = Couplings { convective_W: &q, contacts: &[], view_factors: None };
        step(&mat, &mut g, &cpl, 0.05, 1e-13, 50).unwrap();
    }
    assert!((g.temperature_K[0] - t_eq).abs() < 1e-6 * t_eq, "{} vs {t_eq}", g.temperature_K[0]);
}
