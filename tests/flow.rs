//! The ray engine's flow side: ray–sphere kernel, grid query, Maxwellian
//! samplers, closed forms, the free-molecular solver against Schaaf & Chambré,
//! shielding, the shadowed-free-stream model, rescaling and determinism.

use dustball::config::{Flow, FlowSolver};
use dustball::flow::analytic::{half_moments, sphere_coefficients, sphere_drag_coefficient_closed_form, sphere_loads};
use dustball::flow::free_molecular::FreeMolecular;
use dustball::flow::maxwell::{diffuse_velocity, inflow_normal_speed};
use dustball::flow::shadowed::{unshadowed_fraction, ShadowedFreeStream};
use dustball::flow::{projected_area, solve, FreeStream};
use dustball::geometry::grid::{ray_sphere_entry, SphereGrid, NO_SPHERE};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::f64::consts::PI;

fn unit(v: [f64; 3]) -> [f64; 3] {
    let l = (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
    [v[0] / l, v[1] / l, v[2] / l]
}

#[test]
fn ray_sphere_kernel_cases() {
    let c = [0.0, 0.0, 0.0];
    // head-on from outside
    assert_eq!(ray_sphere_entry([-3.0, 0.0, 0.0], [1.0, 0.0, 0.0], c, 1.0), Some(2.0));
    // pointing away, and a clear miss
    assert_eq!(ray_sphere_entry([-3.0, 0.0, 0.0], [-1.0, 0.0, 0.0], c, 1.0), None);
    assert_eq!(ray_sphere_entry([-3.0, 1.5, 0.0], [1.0, 0.0, 0.0], c, 1.0), None);
    // tangent: a miss (measure zero), a hair inside: a hit at the tangent point
    assert_eq!(ray_sphere_entry([-3.0, 1.0, 0.0], [1.0, 0.0, 0.0], c, 1.0), None);
    let t = ray_sphere_entry([-3.0, 1.0 - 1e-12, 0.0], [1.0, 0.0, 0.0], c, 1.0).unwrap();
    assert!((t - 3.0).abs() < 1e-5, "grazing entry {t}");
    // origin inside: heading in -> hit at 0; heading out -> ignored
    assert_eq!(ray_sphere_entry([0.5, 0.0, 0.0], [-1.0, 0.0, 0.0], c, 1.0), Some(0.0));
    assert_eq!(ray_sphere_entry([0.5, 0.0, 0.0], [1.0, 0.0, 0.0], c, 1.0), None);
    // origin a round-off outside the surface: entry distance tiny and accurate
    // (no cancellation): 1e-13 outside, straight in
    let t = ray_sphere_entry([1.0 + 1e-13, 0.0, 0.0], [-1.0, 0.0, 0.0], c, 1.0).unwrap();
    assert!((t - 1e-13).abs() < 2e-16, "near-surface entry {t:e}");
}

/// Random overlapping cluster: chains of spheres touching with overlap.
fn cluster(n: usize, seed: u64) -> (Vec<[f64; 3]>, Vec<f64>) {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut c = vec![[0.0; 3]];
    let mut r = vec![1.0];
    while c.len() < n {
        let k = rng.random_range(0..c.len());
        let ri = 0.5 + rng.random::<f64>();
        let d = dustball::flow::maxwell::uniform_direction(&mut rng);
        let dist = (r[k] + ri) * (1.0 - 1e-3);
        c.push([c[k][0] + dist * d[0], c[k][1] + dist * d[1], c[k][2] + dist * d[2]]);
        r.push(ri);
    }
    (c, r)
}

#[test]
fn grid_query_matches_brute_force_including_surface_starts_and_cell_boundaries() {
    let (c, r) = cluster(400, 7);
    let grid = SphereGrid::new(&c, &r);
    let (lo, hi) = grid.bounds();
    let mut rng = ChaCha8Rng::seed_from_u64(11);
    let mut checked = 0;
    let mut compare = |o: [f64; 3], d: [f64; 3], skip: u32| {
        let a = grid.first_hit(o, d, skip);
        let b = grid.first_hit_brute_force(o, d, skip);
        match (a, b) {
            (None, None) => {}
            (Some(x), Some(y)) => {
                assert!(x.sphere == y.sphere || (x.t - y.t).abs() < 1e-12, "grid {x:?} vs brute force {y:?} from {o:?} along {d:?}");
            }
            _ => panic!("grid {a:?} vs brute force {b:?} from {o:?} along {d:?}"),
        }
        checked += 1;
    };
    // from outside the box towards random points
    for _ in 0..5000 {
        let dir = dustball::flow::maxwell::uniform_direction(&mut rng);
        let target = [
            lo[0] + rng.random::<f64>() * (hi[0] - lo[0]),
            lo[1] + rng.random::<f64>() * (hi[1] - lo[1]),
            lo[2] + rng.random::<f64>() * (hi[2] - lo[2]),
        ];
        let o = [target[0] - 100.0 * dir[0], target[1] - 100.0 * dir[1], target[2] - 100.0 * dir[2]];
        compare(o, dir, NO_SPHERE);
    }
    // from sphere surfaces (re-emission), many starting inside a neighbour's cap
    for _ in 0..5000 {
        let s = rng.random_range(0..c.len());
        let n = dustball::flow::maxwell::uniform_direction(&mut rng);
        let o = [c[s][0] + r[s] * n[0], c[s][1] + r[s] * n[1], c[s][2] + r[s] * n[2]];
        let d = dustball::flow::maxwell::cosine_direction(n, &mut rng);
        compare(o, d, s as u32);
    }
    // axis-aligned rays exactly on cell faces and edges
    let h = grid.cell_size();
    let dims = grid.dims();
    for iy in 0..dims[1] {
        for iz in 0..dims[2] {
            let o = [lo[0] - 1.0, lo[1] + iy as f64 * h, lo[2] + iz as f64 * h];
            compare(o, [1.0, 0.0, 0.0], NO_SPHERE);
            let o = [lo[0] + iy as f64 * h, hi[1] + 1.0, lo[2] + iz as f64 * h];
            compare(o, [0.0, -1.0, 0.0], NO_SPHERE);
        }
    }
    assert!(checked > 10000);
}

#[test]
fn inflow_sampler_has_the_flux_moments() {
    // density ∝ z e^{-(z-s)^2} on z > 0: <z> = I2/I1, <z^2> = I3/I1
    for s in [-1.5, -0.3, 0.0, 0.7, 5.0, 30.0] {
        let mut rng = ChaCha8Rng::seed_from_u64(5);
        let n = 400_000;
        let (mut m1, mut m2) = (0.0, 0.0);
        for _ in 0..n {
            let z = inflow_normal_speed(s, &mut rng);
            assert!(z > 0.0);
            m1 += z;
            m2 += z * z;
        }
        let [_, i1, i2, i3] = half_moments(s);
        let (e1, e2) = (i2 / i1, i3 / i1);
        let sd = (e2 - e1 * e1).sqrt() / (n as f64).sqrt();
        assert!((m1 / n as f64 - e1).abs() < 5.0 * sd, "s = {s}: <z> {} vs {e1}", m1 / n as f64);
        assert!((m2 / n as f64 - e2).abs() / e2 < 5e-3, "s = {s}: <z^2> {} vs {e2}", m2 / n as f64);
    }
}

#[test]
fn diffuse_reemission_carries_2kt_and_the_wall_pressure() {
    let mut rng = ChaCha8Rng::seed_from_u64(9);
    let sigma: f64 = 2.0; // sqrt(kT/m)
    let nrm = unit([0.3, -0.4, 0.8]);
    let n = 400_000;
    let (mut e, mut vn) = (0.0, 0.0);
    for _ in 0..n {
        let v = diffuse_velocity(nrm, sigma, &mut rng);
        let p = v[0] * nrm[0] + v[1] * nrm[1] + v[2] * nrm[2];
        assert!(p > 0.0);
        vn += p;
        e += 0.5 * (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
    }
    // <½v²> = 2kT/m = 2σ², <v_n> = √(π/2) σ
    assert!((e / n as f64 / (2.0 * sigma * sigma) - 1.0).abs() < 5e-3);
    assert!((vn / n as f64 / ((PI / 2.0).sqrt() * sigma) - 1.0).abs() < 3e-3);
}

#[test]
fn element_quadrature_reproduces_birds_closed_form_drag() {
    for s in [0.3, 1.0, 5.0, 30.0] {
        for tw in [100.0, 300.0, 1500.0] {
            let fs = FreeStream::with_speed_ratio(s, 1e20, 200.0);
            let (cd, _) = sphere_coefficients(&fs, tw);
            let closed = sphere_drag_coefficient_closed_form(s, tw / 200.0);
            assert!((cd - closed).abs() < 1e-10 * closed, "s {s} Tw {tw}: {cd} vs {closed}");
        }
    }
    // hypersonic cold-wall limits: C_D → 2, C_H → 1
    let fs = FreeStream::with_speed_ratio(1e4, 1e20, 200.0);
    let (cd, ch) = sphere_coefficients(&fs, 1e-3);
    assert!((cd - 2.0).abs() < 1e-3 && (ch - 1.0).abs() < 1e-3, "{cd} {ch}");
}

fn fm(molecules: u64, seed: u64) -> FreeMolecular {
    FreeMolecular { molecules, batches: 32, seed, max_reflections: 10_000 }
}

#[test]
fn single_sphere_matches_schaaf_chambre_within_half_a_percent() {
    let r = 25e-6;
    let grid = SphereGrid::new(&[[0.0; 3]], &[r]);
    // T∞ = 500 K: no (s, T_w) pair is near the recovery temperature, where the
    // net heat is a small difference of large fluxes (at T∞ = 200 K, s = 1 and
    // T_w = 300 K it is 7% of the gross flux); docs/validation.md
    for s in [1.0, 5.0, 30.0] {
        for tw in [300.0, 1500.0] {
            let fs = FreeStream::with_speed_ratio(s, 1e19, 500.0);
            let molecules = if s < 2.0 { 2_000_000 } else { 600_000 };
            let sol = fm(molecules, 3).solve(&grid, &[tw], &fs).unwrap();
            let (d_exact, q_exact) = sphere_loads(&fs, r, tw);
            let d = sol.total_force_N[0];
            let q = sol.total_heat_W;
            let (de, qe) = (sol.total_force_err_N[0], sol.total_heat_err_W);
            eprintln!(
                "s {s:>4} Tw {tw:>6}: drag {:+.4}% (σ {:.4}%), heat {:+.4}% (σ {:.4}%)",
                100.0 * (d / d_exact - 1.0),
                100.0 * de / d_exact,
                100.0 * (q / q_exact - 1.0),
                100.0 * qe / q_exact.abs()
            );
            assert!((d / d_exact - 1.0).abs() < 5e-3, "s {s} Tw {tw}: drag {d} vs {d_exact}");
            assert!((q / q_exact - 1.0).abs() < 5e-3, "s {s} Tw {tw}: heat {q} vs {q_exact}");
            // the error estimate is honest: the deviation is within 4 σ
            assert!((d - d_exact).abs() < 4.0 * de && (q - q_exact).abs() < 4.0 * qe);
            // sideways forces vanish within their errors
            assert!(sol.total_force_N[1].abs() < 5.0 * sol.total_force_err_N[1]);
            assert_eq!(sol.trapped, 0);
        }
    }
}

/// The reported error falls as N^-1/2: the rms of the reported 1σ over 32
/// seeds at 5e4 and at 8e5 molecules (16 times more) differ by the factor 4
/// within 10 %, i.e. a slope of −0.5 ± 0.035. (One run's batch-means error
/// scatters by ~13 %, so single runs could not test the slope this closely;
/// that the errors also match the scatter between seeds is tests/flow_errors.rs.)
#[test]
fn statistical_error_falls_as_one_over_root_n() {
    let grid = SphereGrid::new(&[[0.0; 3]], &[1e-5]);
    let fs = FreeStream::with_speed_ratio(5.0, 1e19, 200.0);
    let rms_err = |molecules: u64| {
        let (mut d, mut q) = (0.0, 0.0);
        for seed in 0..32 {
            let e = fm(molecules, 100 + seed).solve(&grid, &[300.0], &fs).unwrap();
            d += e.total_force_err_N[0].powi(2);
            q += e.total_heat_err_W.powi(2);
        }
        ((d / 32.0).sqrt(), (q / 32.0).sqrt())
    };
    let (d1, q1) = rms_err(50_000);
    let (d2, q2) = rms_err(800_000);
    let (ratio, ratio_q) = (d1 / d2, q1 / q2);
    eprintln!("error ratio 5e4 / 8e5 molecules: drag {ratio:.3}, heat {ratio_q:.3} (N^-1/2: 4)");
    assert!((ratio / 4.0 - 1.0).abs() < 0.1, "drag error ratio {ratio}");
    assert!((ratio_q / 4.0 - 1.0).abs() < 0.1, "heat error ratio {ratio_q}");
}

#[test]
fn same_result_for_any_thread_count() {
    let (c, r) = cluster(60, 3);
    let c: Vec<[f64; 3]> = c.iter().map(|p| [p[0] * 1e-5, p[1] * 1e-5, p[2] * 1e-5]).collect();
    let r: Vec<f64> = r.iter().map(|x| x * 1e-5).collect();
    let grid = SphereGrid::new(&c, &r);
    let tw = vec![400.0; c.len()];
    let fs = FreeStream::with_speed_ratio(20.0, 1e19, 200.0);
    let run = |threads| {
        rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap().install(|| fm(40_000, 8).solve(&grid, &tw, &fs).unwrap())
    };
    let (a, b) = (run(1), run(3));
    assert_eq!(a.force_N, b.force_N);
    assert_eq!(a.heat_W, b.heat_W);
    assert_eq!(a.hits, b.hits);
    assert_eq!(a.force_err_N, b.force_err_N);
}

#[test]
fn loads_rescale_exactly_with_density_and_with_speed_at_fixed_speed_ratio() {
    let (c, r) = cluster(30, 4);
    let c: Vec<[f64; 3]> = c.iter().map(|p| [p[0] * 2e-5, p[1] * 2e-5, p[2] * 2e-5]).collect();
    let r: Vec<f64> = r.iter().map(|x| x * 2e-5).collect();
    let grid = SphereGrid::new(&c, &r);
    let base = FreeStream::with_speed_ratio(10.0, 1e19, 250.0);
    let tw0 = vec![300.0; c.len()];
    let a = fm(20_000, 5).solve(&grid, &tw0, &base).unwrap();
    // density x 3.7
    let dense = FreeStream { number_density_m3: 3.7e19, ..base };
    let fresh = fm(20_000, 5).solve(&grid, &tw0, &dense).unwrap();
    let scaled = a.rescaled(&dense);
    for g in 0..c.len() {
        for k in 0..3 {
            assert!((scaled.force_N[g][k] - fresh.force_N[g][k]).abs() <= 1e-12 * fresh.force_N[g][0].abs().max(1e-30));
        }
        assert!((scaled.heat_W[g] - fresh.heat_W[g]).abs() <= 1e-12 * fresh.heat_W[g].abs().max(1e-30));
    }
    // speed x 1.3 with T∞ and T_w x 1.69 (same speed ratio and temperature ratio)
    let k = 1.3f64;
    let fast = FreeStream::with_speed_ratio(10.0, 1e19, 250.0 * k * k);
    let tw1 = vec![300.0 * k * k; c.len()];
    let fresh = fm(20_000, 5).solve(&grid, &tw1, &fast).unwrap();
    let scaled = a.rescaled(&fast);
    for g in 0..c.len() {
        let f = fresh.force_N[g][0].abs().max(1e-30);
        assert!((scaled.force_N[g][0] - fresh.force_N[g][0]).abs() <= 1e-9 * f, "grain {g}");
        let q = fresh.heat_W[g].abs().max(1e-30);
        assert!((scaled.heat_W[g] - fresh.heat_W[g]).abs() <= 1e-9 * q, "grain {g}");
    }
}

/// Two spheres in line: the rear one's drag over the isolated sphere's, at
/// the gaps of the table in docs/validation.md ("Two equal spheres", 2e6
/// molecules, `dustball-validate flow-validation`). Those values are this
/// solver's own earlier measurement, so this is a regression check of the
/// documented figures (another seed and molecule count, within 4σ of both
/// errors), plus the physics that needs no table: the front sphere is
/// unaffected within 0.5 %, the shield decays with the gap, and at s = 30 it
/// still stops most of the drag 10 diameters behind.
#[test]
fn rear_sphere_is_shielded_and_the_shield_decays_with_the_gap() {
    let r = 25e-6;
    // (speed ratio, gap in diameters, documented rear / isolated, its 1σ)
    let documented = [
        (30.0, 0.0, 0.0368, 0.0001),
        (30.0, 1.0, 0.0739, 0.0003),
        (30.0, 2.0, 0.1108, 0.0003),
        (30.0, 5.0, 0.2212, 0.0004),
        (30.0, 10.0, 0.3972, 0.0005),
        (5.0, 0.0, 0.2038, 0.0003),
        (5.0, 10.0, 0.9467, 0.0013),
    ];
    let mut last = (0.0, 0.0);
    for (s, gap_d, doc, doc_err) in documented {
        let fs = FreeStream::with_speed_ratio(s, 1e19, 200.0);
        let (isolated, _) = sphere_loads(&fs, r, 300.0);
        let dx = 2.0 * r + gap_d * 2.0 * r;
        let grid = SphereGrid::new(&[[0.0; 3], [dx, 0.0, 0.0]], &[r, r]);
        let sol = fm(600_000, 2).solve(&grid, &[300.0, 300.0], &fs).unwrap();
        let front = sol.force_N[0][0] / isolated;
        let back = sol.force_N[1][0] / isolated;
        let back_err = sol.force_err_N[1][0] / isolated;
        eprintln!("s {s}, gap {gap_d} D: front {front:.4}, rear {back:.4} ± {back_err:.4} (documented {doc} ± {doc_err})");
        assert!((front - 1.0).abs() < 0.005, "s {s}, gap {gap_d}: front sphere drag {front}");
        let sd = back_err.hypot(doc_err);
        assert!((back - doc).abs() < 4.0 * sd, "s {s}, gap {gap_d}: rear {back} against the documented {doc} ({:.1}σ)", (back - doc) / sd);
        if last.0 == s {
            assert!(back > last.1, "s {s}: the shield should decay with the gap");
        }
        last = (s, back);
    }
}

#[test]
fn shadowed_free_stream_applies_eqs_30_31_to_the_exposed_fraction() {
    let r = 1e-5;
    // one sphere: fully exposed
    let grid = SphereGrid::new(&[[0.0; 3]], &[r]);
    let fs = FreeStream::n2(30e3, 1e18, 200.0);
    let cfg = Flow { solver: FlowSolver::ShadowedFreeStream, ..Flow::default() };
    let sol = solve(&cfg, &grid, &[300.0], &fs).unwrap();
    let s = PI * r * r;
    let rho = fs.density();
    assert!((sol.force_N[0][0] / (s * rho * 9e8) - 1.0).abs() < 1e-12);
    assert!((sol.heat_W[0] / (s * rho * 27e12 / 2.0) - 1.0).abs() < 1e-12);
    // in line: the rear one is fully shadowed; offset by one radius: partly
    let grid = SphereGrid::new(&[[0.0; 3], [5.0 * r, 0.0, 0.0], [10.0 * r, 0.0, r]], &[r, r, r]);
    let f = unshadowed_fraction(&grid, 4096);
    assert_eq!(f[0].0, 1.0);
    assert!(f[1].0 < 1e-3, "in-line rear sphere {}", f[1].0);
    // exposed part of a disc offset by one radius behind an equal disc: lens
    // area of two unit circles at distance 1 is 2π/3 − √3/2, so the fraction
    // exposed is 1 − (2π/3 − √3/2)/π (the middle sphere shadows nothing there)
    let lens = 2.0 * PI / 3.0 - 3f64.sqrt() / 2.0;
    let exact = 1.0 - lens / PI;
    assert!((f[2].0 - exact).abs() < 5e-3, "offset sphere {} vs {exact}", f[2].0);
    let _ = ShadowedFreeStream::from_config(&cfg);
}

#[test]
fn projected_area_of_spheres() {
    let r = 1e-4;
    let grid = SphereGrid::new(&[[0.0; 3]], &[r]);
    let a = projected_area(&grid, 1024);
    assert!((a / (PI * r * r) - 1.0).abs() < 1e-3, "{a}");
}

#[test]
fn loth_2008_sphere_drag_has_its_limits_and_the_nexus() {
    use dustball::flow::analytic::sphere_drag_coefficient_loth2008 as loth;
    let gamma = 1.4;
    // free-molecular limit: Re → 0 is Bird's closed form, up to the weight
    // 1/(1 + M⁴) of the Cunningham branch (1e-3 at M = 5)
    for (m, tr) in [(22.7, 1.0), (10.0, 0.5), (5.0, 2.0)] {
        let s = m * (0.5f64 * gamma).sqrt();
        let fm = sphere_drag_coefficient_closed_form(s, tr);
        let cd = loth(m, 1e-10, tr, gamma);
        assert!((cd / fm - 1.0).abs() < 2.0 / m.powi(4), "M {m}: {cd} vs free-molecular {fm}");
    }
    // the nexus: both branches meet near C_D = 1.63 at Re = 45 at hypersonic Mach
    for m in [8.0, 22.7] {
        let below = loth(m, 45.0, 1.0, gamma);
        let above = loth(m, 45.0 * (1.0 + 1e-9), 1.0, gamma);
        assert!((below - 1.63).abs() < 1e-3, "M {m}: rarefied branch {below}");
        assert!((above - 1.63).abs() < 0.02, "M {m}: compression branch {above}");
    }
    // hypersonic continuum: 0.42 C_M → 0.86, and C_D falls monotonically with Re
    assert!((loth(22.7, 1e12, 1.0, gamma) - 0.42 * 2.044).abs() < 1e-3);
    let mut last = f64::INFINITY;
    for k in 0..60 {
        let re = 10f64.powf(-2.0 + 0.1 * k as f64);
        let cd = loth(22.7, re, 1.0, gamma);
        assert!(cd < last + 1e-12, "Re {re}: {cd} after {last}");
        last = cd;
    }
}
