//! Local (multirate) stepping (`dem.local_step_max_grains`, docs/model.md,
//! "The fast pairs' contacts in substeps"): a long step of `Dem::run_quiet`
//! with the pairs it cannot resolve, and every other pair of their grains,
//! integrated in explicit substeps.

use dustball::config::Config;
use dustball::dem::contact::ringl_urbassek::ContactLaw;
use dustball::dem::contact::{equilibrium_overlap, reduced_radius};
use dustball::dem::system::{Dem, Grains};
use dustball::geometry::vec3::norm;

mod common;
use common::small_aggregate;

const R: f64 = 25e-6;

fn law() -> ContactLaw {
    ContactLaw::new(&Config::default())
}

/// The default law without local stepping (`dem.local_step_max_grains = 0`,
/// the behaviour before 2026-12-25's twentieth session).
fn no_local() -> ContactLaw {
    ContactLaw { local_step_max_grains: 0, ..law() }
}

/// The default law with local stepping of at most `n` grains, in explicit
/// substeps (the paper's scheme at 1e-9 s: the default before 2026-12-25's
/// twenty-second session).
fn local(n: usize) -> ContactLaw {
    ContactLaw { local_step_max_grains: n, local_substep_friction: dustball::config::FrictionIntegration::Explicit, ..law() }
}

/// The paper's scheme: explicit friction at 1e-9 s (run with that step).
fn paper() -> ContactLaw {
    ContactLaw {
        friction_integration: dustball::config::FrictionIntegration::Explicit,
        quiet_step_factor: 1.0,
        creep_step_factor: 1.0,
        local_step_max_grains: 0,
        ..law()
    }
}

/// Two grains `gap` apart along x (the second `offset` off the line in y),
/// closing at `speed`.
fn pair(gap: f64, speed: f64, offset: f64) -> Grains {
    let mut g = Grains::new(vec![[0.0; 3], [2.0 * R + gap, offset, 0.0]], vec![R, R], 3000.0);
    g.velocity[0] = [0.5 * speed, 0.0, 0.0];
    g.velocity[1] = [-0.5 * speed, 0.0, 0.0];
    g
}

fn run(l: ContactLaw, g: Grains, dt: f64, flight_s: f64) -> Dem {
    let mut d = Dem::new(l, g, dt, 0.17);
    d.run_quiet((flight_s / dt).round() as u64).unwrap();
    d
}

/// The small aggregate at rest, and one more grain 1 µm from its surface
/// along +x, flying at it at `speed`.
fn hit_cluster(speed: f64) -> Grains {
    aimed(small_aggregate(1e-7, 3), speed)
}

/// `g` and one more grain 1 µm from its surface along +x, flying at it at `speed`.
fn aimed(g: Grains, speed: f64) -> Grains {
    let mut x = g.position.clone();
    let mut r = g.radius.clone();
    let c: Vec<f64> = (0..3).map(|k| x.iter().map(|p| p[k]).sum::<f64>() / x.len() as f64).collect();
    // the grain of the aggregate farthest along +x from the centre in a thin slab: aim at it
    let target =
        (0..x.len()).filter(|&i| (x[i][1] - c[1]).hypot(x[i][2] - c[2]) < 2.0 * R).max_by(|&a, &b| x[a][0].total_cmp(&x[b][0])).unwrap();
    x.push([x[target][0] + r[target] + R + 1e-6, x[target][1], x[target][2]]);
    r.push(R);
    let mut g = Grains::new(x, r, 3000.0);
    let n = g.len();
    g.velocity[n - 1] = [-speed, 0.0, 0.0];
    g
}

#[test]
fn the_default_takes_up_to_2000_grains_in_substeps() {
    assert_eq!(law().local_step_max_grains, 2000, "the default of dem.local_step_max_grains");
    assert_eq!(law().local_substep_friction, dustball::config::FrictionIntegration::Implicit, "the default of dem.local_substep_friction");
}

#[test]
fn a_two_grain_impact_in_substeps_matches_the_papers_step() {
    // head-on at 0.3, 1 and 3 m/s and off-centre at 1 and 3 m/s, over 20 µs:
    // the long step of 1e-7 s with the pair in substeps against the paper's
    // explicit scheme at 1e-9 s (and the default's fixed 1e-8 s beside it)
    for (speed, offset) in [(0.3, 0.0), (1.0, 0.0), (3.0, 0.0), (1.0, 20e-6), (3.0, 30e-6)] {
        let g = pair(1e-6, speed, offset);
        let reference = run(paper(), g.clone(), 1e-9, 2e-5);
        let fixed = run(ContactLaw { quiet_step_factor: 1.0, creep_step_factor: 1.0, ..law() }, g.clone(), 1e-8, 2e-5);
        let loc = run(local(10), g, 1e-8, 2e-5);
        let s = loc.local_stats();
        assert!(s.long_steps > 0 && s.max_grains == 2, "{speed} m/s: {s:?}");
        assert_eq!(loc.counters.steps, 200, "{speed} m/s: every step at 1e-7 s");
        let (v, vr, vf) = (loc.grains.velocity[0], reference.grains.velocity[0], fixed.grains.velocity[0]);
        let (w, wr) = (loc.grains.angular_velocity[0][2], reference.grains.angular_velocity[0][2]);
        let dv = norm([v[0] - vr[0], v[1] - vr[1], v[2] - vr[2]]) / norm(vr);
        let dvf = norm([vf[0] - vr[0], vf[1] - vr[1], vf[2] - vr[2]]) / norm(vr);
        println!(
            "{speed} m/s, offset {offset:e} m: v {v:?} against {vr:?} (paper) and {vf:?} (fixed 1e-8 s): {dv:.2e} ({dvf:.2e}); spin {w} against {wr}; {s:?}"
        );
        assert!(dv < 1e-3, "{speed} m/s: the grain's velocity {dv:.3e} from the paper's step's");
        if offset > 0.0 {
            assert!((w / wr - 1.0).abs() < 1e-5, "{speed} m/s: spin {w} against {wr}");
        }
        assert_eq!(loc.counters.bonds, reference.counters.bonds);
        assert_eq!(loc.counters.supercritical_collisions, reference.counters.supercritical_collisions);
    }
}

#[test]
fn a_cluster_hit_at_1_m_s_keeps_its_momenta_and_takes_a_third_of_the_steps() {
    let g = hit_cluster(1.0);
    let n = g.len();
    let (p0, l0) = (g.momentum(), g.angular_momentum());
    // the grain's momentum, and that times the aggregate's size (~0.3 mm)
    let scale_p = g.mass[n - 1] * 1.0;
    let scale_l = scale_p * 3e-4;
    let flight = 2e-5;
    let loc = run(local(n / 2), g.clone(), 1e-8, flight);
    let s = loc.local_stats();
    let (p1, l1) = (loc.grains.momentum(), loc.grains.angular_momentum());
    println!("{n} grains; local: {s:?}, {:?}, {} steps", loc.counters, loc.counters.steps);
    assert!(s.long_steps > 0, "the impact should be taken in substeps: {s:?}");
    assert!((s.max_grains as usize) < n / 2, "a local set of {} of {n} grains", s.max_grains);
    for k in 0..3 {
        assert!((p1[k] - p0[k]).abs() < 1e-12 * scale_p, "momentum {k}: {} -> {}", p0[k], p1[k]);
        assert!((l1[k] - l0[k]).abs() < 1e-9 * scale_l, "angular momentum {k}: {} -> {}", l0[k], l1[k]);
    }
    let reference = run(paper(), g.clone(), 1e-9, flight);
    let default = run(no_local(), g, 1e-8, flight);
    let drift = |d: &Dem| {
        let (p, l) = (d.grains.momentum(), d.grains.angular_momentum());
        (
            (0..3).map(|k| (p[k] - p0[k]).abs()).fold(0.0, f64::max) / scale_p,
            (0..3).map(|k| (l[k] - l0[k]).abs()).fold(0.0, f64::max) / scale_l,
        )
    };
    // (the implicit sweep's own: the default's drift, printed beside)
    println!(
        "momentum, angular momentum drift (of the scales): local {:?}, default {:?}, paper {:?}",
        drift(&loc),
        drift(&default),
        drift(&reference)
    );
    // at most a third of the default's steps (it takes 2.5e-8 s while the grain flies in)
    assert!(3 * loc.counters.steps <= default.counters.steps, "{} steps against {}", loc.counters.steps, default.counters.steps);
    // no energy from nowhere: the kinetic energy only falls (the aggregate was at rest)
    let ke0 = 0.5 * loc.grains.mass[n - 1] * 1.0;
    assert!(loc.grains.kinetic_energy() < ke0, "kinetic energy {} from {ke0}", loc.grains.kinetic_energy());
}

/// Eight aggregates of ~265 grains (1e-7 kg, seeds 1–8) at rest, each with a
/// grain flying at its +x side at 1 m/s.
fn eight_aggregates_hit_at_1_m_s() -> Vec<(u64, Grains)> {
    (1..9u64)
        .map(|seed| {
            let mut c = Config::default();
            c.aggregate.mass_kg = 1e-7;
            c.aggregate.seed = seed;
            c.aggregate.porosity_tolerance = 0.02;
            let a = dustball::aggregate::build(&c, &|_, _| {}).unwrap();
            (seed, aimed(Grains::new(a.position, a.radius, 3000.0), 1.0))
        })
        .collect()
}

#[test]
fn impacts_at_1_m_s_on_eight_aggregates_break_the_bonds_of_the_papers_step() {
    // eight aggregates of ~265 grains at rest, each hit at 1 m/s on its +x side,
    // 20 µs: bonds broken and formed, supercritical collisions against the
    // paper's scheme at 1e-9 s (measured 2026-12-25: broken 166 against 175
    // in all, case by case -1.1 ± 2.2; without local stepping 174)
    let (mut sum_ref, mut sum_loc, mut sum_def) = (0i64, 0i64, 0i64);
    let mut cases = 0;
    for (seed, g) in eight_aggregates_hit_at_1_m_s() {
        let n = g.len();
        let reference = run(paper(), g.clone(), 1e-9, 2e-5);
        let loc = run(local(n / 2), g.clone(), 1e-8, 2e-5);
        let default = run(no_local(), g, 1e-8, 2e-5);
        let c = |d: &Dem| (d.counters.bonds_formed as i64, d.counters.bonds_broken as i64, d.counters.supercritical_collisions);
        println!(
            "aggregate {seed}, {n} grains: paper {:?}, local {:?} in {} steps (at most {} grains sub-stepped), default {:?} in {} steps",
            c(&reference),
            c(&loc),
            loc.counters.steps,
            loc.local_stats().max_grains,
            c(&default),
            default.counters.steps
        );
        assert_eq!(c(&loc).2, c(&reference).2, "aggregate {seed}: supercritical collisions");
        assert!((c(&loc).1 - c(&reference).1).abs() <= 6, "aggregate {seed}: bonds broken");
        assert!((c(&loc).0 - c(&reference).0).abs() <= 4, "aggregate {seed}: bonds formed");
        assert!(loc.local_stats().long_steps > 0 && (loc.local_stats().max_grains as usize) < n / 2);
        assert!(3 * loc.counters.steps <= 2 * default.counters.steps, "aggregate {seed}: steps");
        (sum_ref, sum_loc, sum_def) = (sum_ref + c(&reference).1, sum_loc + c(&loc).1, sum_def + c(&default).1);
        cases += 1;
    }
    println!("bonds broken in all: paper {sum_ref}, local {sum_loc}, default {sum_def}");
    assert_eq!(cases, 8);
    assert!((sum_loc - sum_ref).abs() as f64 <= 0.08 * sum_ref as f64, "bonds broken in all: {sum_loc} against {sum_ref}");
}

#[test]
fn with_nothing_fast_or_too_many_grains_fast_the_local_stepping_changes_no_bit() {
    // a bonded pair at its equilibrium overlap, sliding slowly: no pair fails the test
    let l = law();
    let mut creep = pair(-equilibrium_overlap(l.surface_energy, l.effective_modulus, reduced_radius(R, R)), 0.0, 0.0);
    creep.velocity[1] = [0.0, 1e-4, 0.0];
    let (a, b) = (run(local(10), creep.clone(), 1e-8, 2e-5), run(no_local(), creep, 1e-8, 2e-5));
    assert_eq!(a.local_stats().long_steps, 0);
    assert_eq!((a.grains.position.clone(), a.grains.velocity.clone()), (b.grains.position.clone(), b.grains.velocity.clone()));
    // an impact on a cluster with room for one grain only: the old ladder
    let g = hit_cluster(1.0);
    let (a, b) = (run(local(1), g.clone(), 1e-8, 5e-6), run(no_local(), g, 1e-8, 5e-6));
    assert_eq!(a.local_stats().long_steps, 0);
    assert_eq!(a.counters.steps, b.counters.steps);
    assert_eq!((a.grains.position.clone(), a.grains.velocity.clone()), (b.grains.position.clone(), b.grains.velocity.clone()));
}

/// `g` over 1,000 base steps with at most half its grains in substeps, on the
/// threads and on one: the two runs, asserted equal to the bit.
fn parallel_and_serial(g: Grains) -> (Dem, Dem) {
    parallel_and_serial_with(local, g)
}

/// [`parallel_and_serial`] with the law `l(max grains)`.
fn parallel_and_serial_with(l: fn(usize) -> ContactLaw, g: Grains) -> (Dem, Dem) {
    let n = g.len();
    let mut par = Dem::new(l(n / 2), g.clone(), 1e-8, 0.17);
    let mut ser = Dem::new(l(n / 2), g, 1e-8, 0.17);
    ser.set_parallel(false);
    par.run_quiet(1000).unwrap();
    ser.run_quiet(1000).unwrap();
    assert_eq!(par.grains.position, ser.grains.position);
    assert_eq!(par.grains.velocity, ser.grains.velocity);
    assert_eq!(par.grains.angular_velocity, ser.grains.angular_velocity);
    assert_eq!(par.counters, ser.counters);
    (par, ser)
}

#[test]
fn the_local_stepping_gives_the_same_bits_on_one_thread_and_two() {
    let (par, _) = parallel_and_serial(hit_cluster(1.0));
    assert!(par.local_stats().long_steps > 0);
}

#[test]
fn a_fast_grain_that_enters_the_lists_mid_window_is_still_resolved() {
    // 8.8 µm apart at 3 m/s, beyond the lists' reach: the long step that meets
    // the impact fails, is taken again from the copy, and the impact is
    // resolved (in substeps, or down the ladder), the bounce that of 1e-8 s
    let g = pair(8.8e-6, 3.0, 0.0);
    let loc = run(ContactLaw { step_choice_window_s: 1e-6, ..local(10) }, g.clone(), 1e-8, 1e-5);
    let fixed = run(ContactLaw { quiet_step_factor: 1.0, creep_step_factor: 1.0, ..law() }, g, 1e-8, 1e-5);
    println!("{:?}, {} retries, {:?}", loc.local_stats(), loc.counters.long_step_retries, loc.last_retry);
    assert_eq!(loc.counters.supercritical_collisions, 1);
    let (a, b) = (loc.grains.velocity[0][0], fixed.grains.velocity[0][0]);
    assert!((a - b).abs() < 0.03 * b.abs() + 1e-4, "{a} against {b} m/s");
}

#[test]
fn several_impacts_apart_are_sub_stepped_in_parallel_to_the_bits_of_one_thread() {
    // four aggregates 1 mm apart, each hit at 1 m/s: four sets of grains in
    // substeps, integrated each on its own (in parallel on two threads)
    let one = hit_cluster(1.0);
    let (mut x, mut r) = (Vec::new(), Vec::new());
    let mut v = Vec::new();
    for k in 0..4 {
        for i in 0..one.len() {
            x.push([one.position[i][0], one.position[i][1] + 1e-3 * k as f64, one.position[i][2]]);
            r.push(one.radius[i]);
            v.push(one.velocity[i]);
        }
    }
    let mut g = Grains::new(x, r, 3000.0);
    g.velocity = v;
    let n = g.len();
    let (par, ser) = parallel_and_serial(g);
    let s = par.local_stats();
    println!("{s:?}");
    assert!(s.parallel_long_steps > 0 && s.components >= 4 * s.parallel_long_steps, "{s:?}");
    assert_eq!(ser.local_stats().parallel_long_steps, 0);
    // and each impact as the one alone, but for the substep (the fastest pair
    // of all sets sets it) and the sets chosen (the test sees every grain)
    let alone = run(local(n / 2), hit_cluster(1.0), 1e-8, 1e-5);
    let m = alone.grains.len();
    let mut worst = 0.0f64;
    for k in 0..4 {
        for i in 0..m {
            let (a, b) = (par.grains.position[k * m + i], alone.grains.position[i]);
            worst = worst.max((a[0] - b[0]).abs().max((a[1] - 1e-3 * k as f64 - b[1]).abs()).max((a[2] - b[2]).abs()));
        }
    }
    println!("farthest grain from the impact alone: {worst:e} m");
    assert!(worst < 1e-9, "{worst:e} m");
}

/// The default law with local stepping of at most `n` grains: implicit
/// dampers in the substeps (`dem.local_substep_friction = "implicit"`, the
/// default substep `dem.local_implicit_substep_s`).
fn implicit_local(n: usize) -> ContactLaw {
    ContactLaw { local_step_max_grains: n, ..law() }
}

#[test]
fn implicit_substeps_take_two_grain_impacts_near_the_papers_step_in_fewer_substeps() {
    // as the explicit substeps' test above, and 5 cm/s (sticks) and 0.1 m/s off
    // centre: the bonds and supercritical collisions of the paper's scheme; the
    // rebound within the normal dissipation's first-order error at the substep
    // (measured 2026-12-25 at 5e-9 s: 3.0 %, 1.7 %, 1.0 % at 0.3, 1, 3 m/s head-on,
    // the overdamped rebound's ~2 % of the implicit scheme of 2026-12-15 at 5e-9 s)
    let l = implicit_local(10);
    assert_eq!(l.local_implicit_substep_s, 5e-9, "the default of dem.local_implicit_substep_s");
    for (speed, offset) in [(0.3, 0.0), (1.0, 0.0), (3.0, 0.0), (1.0, 20e-6), (3.0, 30e-6), (0.05, 0.0), (0.1, 10e-6)] {
        let g = pair(1e-6, speed, offset);
        let reference = run(paper(), g.clone(), 1e-9, 2e-5);
        let explicit = run(local(10), g.clone(), 1e-8, 2e-5);
        let im = run(l, g, 1e-8, 2e-5);
        let (v, vr) = (im.grains.velocity[0], reference.grains.velocity[0]);
        let dv = norm([v[0] - vr[0], v[1] - vr[1], v[2] - vr[2]]) / norm(vr).max(1e-300);
        let (w, wr) = (im.grains.angular_velocity[0][2], reference.grains.angular_velocity[0][2]);
        let (s, se) = (im.local_stats(), explicit.local_stats());
        println!(
            "{speed} m/s, offset {offset:e} m: velocity {dv:.2e} from the paper's, spin {w} against {wr}; substeps {} against {}",
            s.substeps, se.substeps
        );
        assert!(s.long_steps > 0 && s.max_grains == 2, "{speed} m/s: {s:?}");
        assert_eq!(im.counters.steps, 200, "{speed} m/s: every step at 1e-7 s");
        assert!(dv < 0.04, "{speed} m/s: the grain's velocity {dv:.3e} from the paper's step's");
        if wr != 0.0 {
            assert!((w / wr - 1.0).abs() < 2e-5, "{speed} m/s: spin {w} against {wr}");
        }
        assert_eq!(im.counters.bonds, reference.counters.bonds, "{speed} m/s");
        assert_eq!(im.counters.supercritical_collisions, reference.counters.supercritical_collisions, "{speed} m/s");
        assert!(2 * s.substeps <= se.substeps, "{speed} m/s: {} substeps against {}", s.substeps, se.substeps);
    }
}

#[test]
fn implicit_substeps_keep_a_hit_clusters_momenta_and_give_the_same_bits_on_one_thread_and_two() {
    let g = hit_cluster(1.0);
    let n = g.len();
    let (p0, l0) = (g.momentum(), g.angular_momentum());
    let scale_p = g.mass[n - 1] * 1.0;
    let scale_l = scale_p * 3e-4;
    let im = run(implicit_local(n / 2), g.clone(), 1e-8, 2e-5);
    let s = im.local_stats();
    assert!(s.long_steps > 0 && (s.max_grains as usize) < n / 2, "{s:?}");
    let (p1, l1) = (im.grains.momentum(), im.grains.angular_momentum());
    for k in 0..3 {
        assert!((p1[k] - p0[k]).abs() < 1e-12 * scale_p, "momentum {k}: {} -> {}", p0[k], p1[k]);
        assert!((l1[k] - l0[k]).abs() < 1e-9 * scale_l, "angular momentum {k}: {} -> {}", l0[k], l1[k]);
    }
    let ke0 = 0.5 * im.grains.mass[n - 1] * 1.0;
    assert!(im.grains.kinetic_energy() < ke0, "kinetic energy {} from {ke0}", im.grains.kinetic_energy());
    let (par, _) = parallel_and_serial_with(implicit_local, g);
    assert!(par.local_stats().long_steps > 0);
}

#[test]
fn implicit_substeps_on_eight_aggregates_hit_at_1_m_s_break_the_bonds_of_the_papers_step() {
    // the explicit substeps' test above with implicit dampers in the substeps
    // (measured 2026-12-25: 164 bonds broken in all against the paper's 175 and
    // the explicit substeps' 166, seed by seed -1 to -5 or equal; 4.6 times
    // fewer substeps)
    let (mut sum_ref, mut sum_im, mut sum_ex) = (0i64, 0i64, 0i64);
    for (seed, g) in eight_aggregates_hit_at_1_m_s() {
        let n = g.len();
        let reference = run(paper(), g.clone(), 1e-9, 2e-5);
        let explicit = run(local(n / 2), g.clone(), 1e-8, 2e-5);
        let im = run(implicit_local(n / 2), g, 1e-8, 2e-5);
        let c = |d: &Dem| (d.counters.bonds_formed as i64, d.counters.bonds_broken as i64, d.counters.supercritical_collisions);
        println!(
            "aggregate {seed}, {n} grains: paper {:?}, implicit substeps {:?} ({} substeps), explicit substeps {:?} ({})",
            c(&reference),
            c(&im),
            im.local_stats().substeps,
            c(&explicit),
            explicit.local_stats().substeps
        );
        assert_eq!(c(&im).2, c(&reference).2, "aggregate {seed}: supercritical collisions");
        assert!((c(&im).1 - c(&reference).1).abs() <= 6, "aggregate {seed}: bonds broken");
        assert!((c(&im).0 - c(&reference).0).abs() <= 4, "aggregate {seed}: bonds formed");
        assert!(3 * im.local_stats().substeps <= explicit.local_stats().substeps, "aggregate {seed}: substeps");
        (sum_ref, sum_im, sum_ex) = (sum_ref + c(&reference).1, sum_im + c(&im).1, sum_ex + c(&explicit).1);
    }
    println!("bonds broken in all: paper {sum_ref}, implicit substeps {sum_im}, explicit substeps {sum_ex}");
    assert!((sum_im - sum_ref).abs() as f64 <= 0.08 * sum_ref as f64, "bonds broken in all: {sum_im} against {sum_ref}");
}
