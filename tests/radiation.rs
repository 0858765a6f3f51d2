//! View factors (Sect. 2.4.2) and the radiative heat flux of Eq. 11.

use dustball::constants::STEFAN_BOLTZMANN;
use dustball::geometry::grid::SphereGrid;
use dustball::radiation::{radiative_heat, view_factors};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::f64::consts::PI;

fn cluster(n: usize, seed: u64) -> (Vec<[f64; 3]>, Vec<f64>) {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut c = vec![[0.0; 3]];
    let mut r = vec![1e-5];
    while c.len() < n {
        let k = rng.random_range(0..c.len());
        let ri = 1e-5 * (0.5 + rng.random::<f64>());
        let d = dustball::flow::maxwell::uniform_direction(&mut rng);
        let dist = (r[k] + ri) * (1.0 - 1e-4);
        c.push([c[k][0] + dist * d[0], c[k][1] + dist * d[1], c[k][2] + dist * d[2]]);
        r.push(ri);
    }
    (c, r)
}

#[test]
fn small_sphere_sees_a_large_one_as_its_solid_angle() {
    // a (nearly differential) sphere at distance d from a sphere of radius R:
    // F = (1 − √(1 − (R/d)²)) / 2
    for (big, d) in [(1.0, 2.0), (1.0, 1.2), (1.0, 5.0)] {
        let grid = SphereGrid::new(&[[0.0; 3], [d, 0.0, 0.0]], &[1e-3, big]);
        let vf = view_factors(&grid, 1_000_000, 4);
        let f = vf.get(0, 1);
        let exact = 0.5 * (1.0 - (1.0 - (big / d) * (big / d)).sqrt());
        let sd = vf.error(exact);
        assert!((f - exact).abs() < 4.0 * sd, "R/d = {}: F {f} vs {exact} (σ {sd})", big / d);
        assert!((vf.escape[0] + f - 1.0).abs() < 1e-12);
    }
}

#[test]
fn isolated_sphere_sees_only_the_environment() {
    let grid = SphereGrid::new(&[[0.0; 3]], &[1e-5]);
    let vf = view_factors(&grid, 1000, 1);
    assert_eq!(vf.escape[0], 1.0);
    assert_eq!(vf.nonzeros(), 0);
}

#[test]
fn reciprocity_and_closure_within_the_statistical_error() {
    let (c, r) = cluster(80, 2);
    let grid = SphereGrid::new(&c, &r);
    let rays = 200_000;
    let vf = view_factors(&grid, rays, 7);
    let area: Vec<f64> = r.iter().map(|x| 4.0 * PI * x * x).collect();
    let (mut pairs, mut outside3, mut one_way) = (0, 0, 0);
    let (mut worst, mut worst_one_way): (f64, f64) = (0.0, 0.0);
    for i in 0..c.len() {
        // closure: the row and the escape fraction add to one
        let sum: f64 = vf.row(i).map(|(_, f)| f).sum();
        assert!((sum + vf.escape[i] + vf.buried[i] - 1.0).abs() < 1e-12, "closure of row {i}");
        for (j, fij) in vf.row(i) {
            let j = j as usize;
            let fji = vf.get(j, i as u32);
            // each pair once: from the lower index, or from the higher one when
            // the lower one's row lacks it (a pair seen in one direction only)
            if j < i && fji > 0.0 {
                continue;
            }
            let (a, b) = (area[i] * fij, area[j] * fji);
            // the error of an absent entry is that of the count reciprocity expects
            let err_ji = if fji > 0.0 { vf.error(fji) } else { vf.error((a / area[j]).min(1.0)) };
            let sd = (area[i] * area[i] * vf.error(fij).powi(2) + area[j] * area[j] * err_ji.powi(2)).sqrt();
            let z = (a - b).abs() / sd.max(1e-300);
            pairs += 1;
            if fji == 0.0 {
                one_way += 1;
                worst_one_way = worst_one_way.max(z);
            }
            if z > 3.0 {
                outside3 += 1;
            }
            if fij > 1e-3 {
                worst = worst.max(z);
            }
        }
    }
    assert!(pairs > 100, "{pairs} pairs");
    // Gaussian tails: 0.27% beyond 3σ; allow a few
    assert!((outside3 as f64) < 0.02 * pairs as f64 + 2.0, "{outside3} of {pairs} pairs beyond 3σ");
    assert!(worst < 5.0, "worst reciprocity deviation {worst} σ");
    // a pair seen in one direction only is a deviation like any other: the
    // reciprocal count it implies must be small enough to be missed by chance
    assert!(worst_one_way < 4.0, "{one_way} one-way pairs, worst {worst_one_way} σ");
    eprintln!("{pairs} pairs, {one_way} one way (worst {worst_one_way:.2} σ), {outside3} beyond 3σ, worst {worst:.2} σ");
}

#[test]
fn same_view_factors_for_any_thread_count() {
    let (c, r) = cluster(50, 3);
    let grid = SphereGrid::new(&c, &r);
    let run = |t| rayon::ThreadPoolBuilder::new().num_threads(t).build().unwrap().install(|| view_factors(&grid, 5000, 9));
    let (a, b) = (run(1), run(4));
    assert_eq!(a.to, b.to);
    assert_eq!(a.value, b.value);
    assert_eq!(a.escape, b.escape);
}

#[test]
fn eq11_conserves_energy_between_grains_and_vanishes_in_equilibrium() {
    let (c, r) = cluster(60, 5);
    let grid = SphereGrid::new(&c, &r);
    let vf = view_factors(&grid, 50_000, 2);
    let area: Vec<f64> = r.iter().map(|x| 4.0 * PI * x * x).collect();
    let eps = 0.9;
    let t_env = 280.0;
    // arbitrary temperatures: the grains' sum is the exchange with the
    // environment through the escaping fraction of each grain's view
    let mut rng = ChaCha8Rng::seed_from_u64(1);
    let temps: Vec<f64> = (0..c.len()).map(|_| 300.0 + 1500.0 * rng.random::<f64>()).collect();
    let q = radiative_heat(&vf, &area, &temps, eps, t_env);
    let total: f64 = q.iter().sum();
    let env: f64 = (0..c.len()).map(|i| STEFAN_BOLTZMANN * eps * area[i] * vf.escape[i] * (t_env.powi(4) - temps[i].powi(4))).sum();
    assert!((total - env).abs() < 1e-12 * env.abs(), "{total} vs {env}");
    // everything at T_env: no net flux, up to the view factors' statistical error
    let q = radiative_heat(&vf, &area, &vec![t_env; c.len()], eps, t_env);
    for i in 0..c.len() {
        let scale = STEFAN_BOLTZMANN * eps * area[i] * t_env.powi(4);
        assert!(q[i].abs() < 0.02 * scale, "grain {i}: {} of its emission", q[i] / scale);
    }
    // one hot grain heats exactly those that see it, by A_i F_ij σ ε T_i⁴
    let mut temps = vec![1e-3; c.len()];
    temps[0] = 1000.0;
    let q = radiative_heat(&vf, &area, &temps, eps, 1e-3);
    for (j, f) in vf.row(0) {
        let expect = STEFAN_BOLTZMANN * eps * area[0] * f * 1e12;
        assert!((q[j as usize] - expect).abs() < 1e-9 * expect);
    }
}
