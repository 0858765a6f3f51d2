//! The many-grain DEM: conservation laws, thread-count independence, the yield
//! behaviour of sliding, twisting and rolling at their caps, clusters and
//! chains, and the detection of an unstable time step.

use dustball::config::Config;
use dustball::dem::contact::ringl_urbassek::ContactLaw;
use dustball::dem::contact::{equilibrium_overlap, reduced_radius};
use dustball::dem::system::{Dem, Grains};
use dustball::geometry::spheres::{components, contacts};
use dustball::geometry::vec3::norm;
use rand::{RngExt, SeedableRng};

mod common;
use common::small_aggregate;

const R: f64 = 25e-6;

/// The default law without local stepping (`dem.local_step_max_grains = 0`):
/// these tests state the global ladder's steps; tests/dem_local.rs has the
/// local stepping's.
fn law() -> ContactLaw {
    ContactLaw { local_step_max_grains: 0, ..ContactLaw::new(&Config::default()) }
}

fn eq_distance(ri: f64, rj: f64) -> f64 {
    let l = law();
    ri + rj - equilibrium_overlap(l.surface_energy, l.effective_modulus, reduced_radius(ri, rj))
}

/// The default law with `n` damper sweeps per step (`dem.damper_sweeps`).
fn with_sweeps(n: u32) -> ContactLaw {
    ContactLaw { damper_sweeps: n, ..cold() }
}

/// The default law with the damper sweep warm-started (`dem.damper_warm_start`,
/// the default since 2026-12-25) and cold.
fn warm() -> ContactLaw {
    ContactLaw { damper_warm_start: true, ..law() }
}
fn cold() -> ContactLaw {
    ContactLaw { damper_warm_start: false, ..law() }
}

/// The quiet step 1.25e-8 s (the default before 2026-12-25, with the cold
/// sweep), the creep step 5e-8 s (the default before 2026-12-25's eighteenth
/// session) and the quiet test of every approaching pair (`dem.quiet_gap_test`
/// off, the default before 2026-12-25's seventeenth session), at which the
/// tests of the quiet and creep steps' choices state their speeds and step
/// counts, with one choice of step per call (`dem.step_choice_window_s = 0`,
/// the default before the nineteenth session).
fn law_125() -> ContactLaw {
    ContactLaw { quiet_step_factor: 1.25, creep_step_factor: 5.0, quiet_gap_test: false, step_choice_window_s: 0.0, ..law() }
}

#[test]
fn isolated_cluster_conserves_momentum_and_angular_momentum() {
    for l in [cold(), with_sweeps(2), warm()] {
        isolated_cluster_conserves_momentum_and_angular_momentum_with(l);
    }
}

/// The small aggregate with random velocities (±2.5 cm/s) and spins (±1e3
/// rad/s): bonds break and form within a few thousand steps of 1e-9 s.
fn violent_cluster() -> Grains {
    let mut g = small_aggregate(1e-7, 3);
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(1);
    for i in 0..g.len() {
        for k in 0..3 {
            g.velocity[i][k] = 0.05 * (rng.random::<f64>() - 0.5);
            g.angular_velocity[i][k] = 2e3 * (rng.random::<f64>() - 0.5);
        }
    }
    g
}

fn isolated_cluster_conserves_momentum_and_angular_momentum_with(law: ContactLaw) {
    let g = violent_cluster();
    let (p0, l0) = (g.momentum(), g.angular_momentum());
    let scale_p: f64 = (0..g.len()).map(|i| g.mass[i] * 0.05).sum();
    let scale_l: f64 = scale_p * 1e-3;
    let mut dem = Dem::new(law, g, 1e-9, 0.17);
    dem.run(3000).unwrap();
    let (p1, l1) = (dem.grains.momentum(), dem.grains.angular_momentum());
    for k in 0..3 {
        assert!((p1[k] - p0[k]).abs() < 1e-12 * scale_p, "momentum {k}: {} -> {}", p0[k], p1[k]);
        assert!((l1[k] - l0[k]).abs() < 1e-9 * scale_l, "angular momentum {k}: {} -> {}", l0[k], l1[k]);
    }
    assert!(dem.counters.bonds_formed + dem.counters.bonds_broken > 0, "nothing happened: {:?}", dem.counters);
}

#[test]
fn the_parallel_force_loop_gives_the_serial_result() {
    for l in [cold(), with_sweeps(2), warm()] {
        the_parallel_force_loop_gives_the_serial_result_with(l);
    }
}

fn the_parallel_force_loop_gives_the_serial_result_with(law: ContactLaw) {
    let mut g = small_aggregate(1.35e-6, 1); // ~3600 grains, > 1024 pairs per chunk
    for f in g.external_force.iter_mut() {
        *f = [3e-7, 1e-8, 0.0];
    }
    let mut a = Dem::new(law, g.clone(), 1e-9, 0.17);
    let mut b = Dem::new(law, g, 1e-9, 0.17);
    a.set_parallel(false);
    let pool = rayon::ThreadPoolBuilder::new().num_threads(2).build().unwrap();
    a.run(300).unwrap();
    pool.install(|| b.run(300)).unwrap();
    assert_eq!(a.grains, b.grains);
    assert_eq!(a.counters, b.counters);
}

#[test]
fn the_dem_step_in_lanes_gives_the_one_pair_at_a_time_result_to_the_bit() {
    // a loaded aggregate that breaks bonds and makes new ones (collisions: pairs
    // that begin and end touching inside a step, the normal dissipation of the
    // path), at one and two damper sweeps (the reverse pass, the impulses
    // taken back), in Morton order (the lane groups of the blocks) and in the
    // builder's order (most pairs in the colour classes)
    for (sweeps, l) in [(1, cold()), (2, with_sweeps(2)), (0, warm())] {
        for morton in [true, false] {
            // (~3600 grains: more than one block of the sweep, so that pairs between blocks
            // go in colour classes)
            let mut g = small_aggregate(1.35e-6, 5);
            if morton {
                let order = dustball::dem::system::spatial_order(&g.position, 4.0 * R);
                g = g.permuted(&order);
            }
            for (i, f) in g.external_force.iter_mut().enumerate() {
                *f = [2e-6 * (1.0 + (i % 7) as f64), 3e-7 * (i % 3) as f64, 0.0];
            }
            // (sweeps 0: one, warm-started)
            let mut a = Dem::new(l, g.clone(), 1e-8, 0.17);
            let mut b = Dem::new(l, g, 1e-8, 0.17);
            b.set_lanes(false);
            a.run(600).unwrap();
            b.run(600).unwrap();
            assert!(a.counters.bonds_broken > 10 && a.counters.bonds_formed > 0, "too quiet a test: {:?}", a.counters);
            assert_eq!(a.counters, b.counters, "{sweeps} sweeps, Morton order {morton}");
            for (k, (x, y)) in a.grains.velocity.iter().zip(&b.grains.velocity).enumerate() {
                assert_eq!(x.map(f64::to_bits), y.map(f64::to_bits), "grain {k}, {sweeps} sweeps, Morton order {morton}");
            }
            assert_eq!(a.grains, b.grains, "{sweeps} sweeps, Morton order {morton}");
        }
    }
}

#[test]
fn the_kick_inside_the_sweeps_blocks_gives_the_separate_pass_result_to_the_bit() {
    // the first half kick of each block's grains by the task that sweeps the block,
    // just before its pairs, against a pass of its own over every grain: the same
    // operations on each grain, so the same bits, at one and two damper sweeps, on
    // one and two threads, through breaking and new bonds, and in runs that end on
    // a checked step and not (the joined second half kick)
    let pool = rayon::ThreadPoolBuilder::new().num_threads(2).build().unwrap();
    // (sweeps 0: one, warm-started)
    for (sweeps, l) in [(1, cold()), (2, with_sweeps(2)), (0, warm())] {
        // (~3600 grains: four blocks of the sweep, pairs between them)
        let mut g = small_aggregate(1.35e-6, 5);
        let order = dustball::dem::system::spatial_order(&g.position, 4.0 * R);
        g = g.permuted(&order);
        for (i, f) in g.external_force.iter_mut().enumerate() {
            *f = [2e-6 * (1.0 + (i % 7) as f64), 3e-7 * (i % 3) as f64, 0.0];
            g.external_torque[i] = [0.0, 1e-12 * (i % 5) as f64, 0.0];
        }
        let mut a = Dem::new(l, g.clone(), 1e-8, 0.17);
        let mut b = Dem::new(l, g.clone(), 1e-8, 0.17);
        let mut c = Dem::new(l, g, 1e-8, 0.17);
        b.set_kick_in_sweep(false);
        c.set_parallel(false);
        for n in [1, 9, 590] {
            pool.install(|| a.run(n)).unwrap();
            pool.install(|| b.run(n)).unwrap();
            c.run(n).unwrap();
            for (x, name) in [(&b, "a pass of its own"), (&c, "serial")] {
                assert_eq!(a.counters, x.counters, "{sweeps} sweeps, after a run of {n}, against {name}");
                for (k, (p, q)) in a.grains.velocity.iter().zip(&x.grains.velocity).enumerate() {
                    assert_eq!(p.map(f64::to_bits), q.map(f64::to_bits), "grain {k}, {sweeps} sweeps, run of {n}, against {name}");
                }
                assert_eq!(a.grains, x.grains, "{sweeps} sweeps, after a run of {n}, against {name}");
                assert_eq!(a.external_work_J.to_bits(), x.external_work_J.to_bits());
            }
        }
        assert!(a.counters.bonds_broken > 10 && a.counters.bonds_formed > 0, "too quiet a test: {:?}", a.counters);
    }
}

#[test]
fn a_run_that_joins_the_half_kicks_gives_the_step_by_step_result_to_the_bit() {
    // `Dem::run` gives a step's second half kick in the next step's first pass over
    // the grains; one `step` at a time gives it at the step's end: the same
    // operations, so the same bits, through breaking and new bonds, at one and two
    // damper sweeps, and over runs of 1, 9 (ending on a checked step), 10 and 580 steps
    for sweeps in [1, 2] {
        let mut g = small_aggregate(1.35e-6, 5);
        let order = dustball::dem::system::spatial_order(&g.position, 4.0 * R);
        g = g.permuted(&order);
        for (i, f) in g.external_force.iter_mut().enumerate() {
            *f = [2e-6 * (1.0 + (i % 7) as f64), 3e-7 * (i % 3) as f64, 0.0];
        }
        let mut a = Dem::new(with_sweeps(sweeps), g.clone(), 1e-8, 0.17);
        let mut b = Dem::new(with_sweeps(sweeps), g, 1e-8, 0.17);
        for n in [1, 9, 10, 580] {
            a.run(n).unwrap();
            for _ in 0..n {
                b.step().unwrap();
            }
            assert_eq!(a.counters, b.counters, "{sweeps} sweeps, after a run of {n}");
            for (k, (x, y)) in a.grains.velocity.iter().zip(&b.grains.velocity).enumerate() {
                assert_eq!(x.map(f64::to_bits), y.map(f64::to_bits), "grain {k}, {sweeps} sweeps, after a run of {n}");
            }
            assert_eq!(a.grains, b.grains, "{sweeps} sweeps, after a run of {n}");
            assert_eq!((a.time_s.to_bits(), a.external_work_J.to_bits()), (b.time_s.to_bits(), b.external_work_J.to_bits()));
        }
        assert!(a.counters.bonds_broken > 10 && a.counters.bonds_formed > 0, "too quiet a test: {:?}", a.counters);
    }
}

#[test]
fn storing_the_grains_in_morton_order_changes_only_the_rounding() {
    // explicit friction: every force is a function of the state, so the order of
    // the grains changes only the summation order
    let explicit = ContactLaw { friction_integration: dustball::config::FrictionIntegration::Explicit, ..law() };
    morton_order_changes_positions_by_at_most(explicit, 1e-9);
    // implicit friction sweeps the pairs in an order that follows the storage
    // order (Gauss–Seidel): another order is another splitting, which moves the
    // grains by a relative 4e-5 of their displacement over 500 steps (measured)
    morton_order_changes_positions_by_at_most(law(), 1e-3);
}

fn morton_order_changes_positions_by_at_most(law: ContactLaw, tolerance: f64) {
    let mut g = small_aggregate(1.35e-6, 2);
    for f in g.external_force.iter_mut() {
        *f = [3e-7, 1e-8, 0.0];
    }
    let r_max = g.radius.iter().cloned().fold(0.0, f64::max);
    let order = dustball::dem::system::spatial_order(&g.position, 2.0 * r_max);
    let mut sorted = order.clone();
    sorted.sort_unstable();
    assert_eq!(sorted, (0..g.len()).collect::<Vec<_>>(), "not a permutation");
    let mut a = Dem::new(law, g.clone(), 1e-9, 0.17);
    let mut b = Dem::new(law, g.permuted(&order), 1e-9, 0.17);
    a.run(500).unwrap();
    b.run(500).unwrap();
    assert_eq!(a.counters, b.counters);
    let moved: f64 =
        (0..g.len()).map(|i| (0..3).map(|k| (a.grains.position[i][k] - g.position[i][k]).abs()).fold(0.0, f64::max)).fold(0.0, f64::max);
    assert!(moved > 0.0);
    for (k, &i) in order.iter().enumerate() {
        for d in 0..3 {
            let diff = (a.grains.position[i][d] - b.grains.position[k][d]).abs();
            assert!(diff <= tolerance * moved + 1e-18, "grain {i}: {diff:e} of a displacement {moved:e}");
        }
    }
}

#[test]
fn the_sweep_block_size_changes_only_the_splitting() {
    // blocks of 1,024 grains (the default) or 2,048 are two orders of the
    // Gauss–Seidel sweep, so two splittings of one step: a breaking aggregate of
    // ~3,600 grains in Morton order (4 or 2 blocks) keeps its bond events within
    // 10 %, and its grains within 1 % of their largest displacement (measured:
    // 0.28 % after 600 steps; a break-up amplifies any difference, as it does
    // the 4e-5 of another storage order in the steady load of the test above);
    // cold and warm-started
    let mut g = small_aggregate(1.35e-6, 5);
    let order = dustball::dem::system::spatial_order(&g.position, 4.0 * R);
    g = g.permuted(&order);
    for (i, f) in g.external_force.iter_mut().enumerate() {
        *f = [2e-6 * (1.0 + (i % 7) as f64), 3e-7 * (i % 3) as f64, 0.0];
    }
    for l in [cold(), warm()] {
        let start = g.position.clone();
        let mut a = Dem::new(l, g.clone(), 1e-8, 0.17);
        let mut b = Dem::new(l, g.clone(), 1e-8, 0.17);
        a.set_sweep_block_grains(1024);
        b.set_sweep_block_grains(2048);
        a.run(600).unwrap();
        b.run(600).unwrap();
        assert!(a.counters.bonds_broken > 10, "too quiet a test: {:?}", a.counters);
        let (ca, cb) = (a.counters.bonds_broken as f64, b.counters.bonds_broken as f64);
        assert!((ca - cb).abs() <= 0.1 * ca.max(cb), "bonds broken {ca} against {cb}");
        let moved =
            start.iter().zip(&a.grains.position).map(|(s, x)| (0..3).map(|k| (x[k] - s[k]).abs()).fold(0.0, f64::max)).fold(0.0, f64::max);
        assert!(moved > 0.0);
        let worst = a
            .grains
            .position
            .iter()
            .zip(&b.grains.position)
            .map(|(x, y)| (0..3).map(|k| (x[k] - y[k]).abs()).fold(0.0, f64::max))
            .fold(0.0, f64::max);
        let rms = (a
            .grains
            .position
            .iter()
            .zip(&b.grains.position)
            .map(|(x, y)| (0..3).map(|k| (x[k] - y[k]).powi(2)).sum::<f64>())
            .sum::<f64>()
            / a.grains.len() as f64)
            .sqrt();
        eprintln!(
        "warm {}: block 1024 against 2048: bonds broken {ca} / {cb}, largest position difference {:.2e} of the largest displacement, rms {:.2e}",
        l.damper_warm_start,
        worst / moved, rms / moved
    );
        assert!(worst > 0.0, "no difference at all: the block size did not reach the sweep");
        if l.damper_warm_start {
            // (warm-started, measured: 780 against 781 bonds broken, and that one bond
            // sends grains on other paths: the largest difference 4.7e-2, the rms 9.5e-4;
            // under a steady load it depends less on the order than the cold sweep:
            // more_damper_sweeps_make_the_step_less_dependent_on_the_pair_order)
            assert!(rms <= 1e-2 * moved && worst <= 0.1 * moved, "warm: {worst:e} (rms {rms:e}) of a displacement {moved:e}");
        } else {
            assert!(worst <= 1e-2 * moved, "{worst:e} of a displacement {moved:e}");
        }
    }
}

#[test]
fn a_second_damper_sweep_leaves_an_isolated_pair_as_one_sweep_does() {
    // one pair: its own backward-Euler solve is the coupled one, so the reverse
    // pass (take back, solve again) is a fixed point: the steady creep stays F/η
    an_isolated_pair_moves_alike(with_sweeps(1), with_sweeps(2));
}

#[test]
fn a_warm_started_sweep_leaves_an_isolated_pair_as_a_cold_one_does() {
    // one pair: its backward-Euler solve is exact from any start, so taking the
    // last step's impulses back and solving again gives the cold result (the
    // steady creep F/η) to rounding
    an_isolated_pair_moves_alike(cold(), warm());
}

/// A bonded pair loaded below its sliding and rolling caps, 1000 steps of
/// 1e-8 s under the laws `la` and `lb`: velocities and spins within 1e-9, the
/// same counters.
fn an_isolated_pair_moves_alike(la: ContactLaw, lb: ContactLaw) {
    let l = law();
    let rr = reduced_radius(R, R);
    let eq = equilibrium_overlap(l.surface_energy, l.effective_modulus, rr);
    let mut g = bonded_pair();
    g.external_force[0] = [0.0, 0.5 * l.sliding_cap(rr, eq), 0.0];
    g.external_torque[0] = [0.0, 0.0, 0.3 * l.rolling_cap(rr)];
    let mut a = Dem::new(la, g.clone(), 1e-8, 0.17);
    let mut b = Dem::new(lb, g, 1e-8, 0.17);
    a.run(1000).unwrap();
    b.run(1000).unwrap();
    let scale_v = norm(a.grains.velocity[0]);
    let scale_w = norm(a.grains.angular_velocity[0]);
    assert!(scale_v > 0.0 && scale_w > 0.0);
    for k in 0..3 {
        let (dv, dw) =
            (b.grains.velocity[0][k] - a.grains.velocity[0][k], b.grains.angular_velocity[0][k] - a.grains.angular_velocity[0][k]);
        assert!(dv.abs() < 1e-9 * scale_v, "velocity {k}: {dv:e} of {scale_v:e}");
        assert!(dw.abs() < 1e-9 * scale_w, "angular velocity {k}: {dw:e} of {scale_w:e}");
    }
    assert_eq!(a.counters, b.counters);
}

#[test]
fn symmetric_damper_sweeps_approach_the_coupled_backward_euler_step() {
    // A loaded cluster at the default step: one forward sweep solves each pair
    // against the impulses of the pairs before it only (its result depends on
    // the order); repeated sweeps converge to the coupled backward-Euler step,
    // which does not. Measured after 20 steps: two sweeps 0.63 and six 0.056 of
    // one sweep's distance to eight (docs/validation.md).
    let mut g = small_aggregate(1e-7, 3);
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(5);
    for f in g.external_force.iter_mut() {
        *f = [0, 1, 2].map(|_| 2e-7 * (rng.random::<f64>() - 0.5));
    }
    let after = |n: u32| {
        let mut dem = Dem::new(with_sweeps(n), g.clone(), 1e-8, 0.17);
        dem.run(20).unwrap();
        dem.grains
    };
    let (one, two, six, eight) = (after(1), after(2), after(6), after(8));
    let dist = |a: &Grains, b: &Grains| -> f64 {
        (0..a.len()).map(|i| (0..3).map(|k| (a.velocity[i][k] - b.velocity[i][k]).powi(2)).sum::<f64>()).sum::<f64>().sqrt()
    };
    let (e1, e2, e6) = (dist(&one, &eight), dist(&two, &eight), dist(&six, &eight));
    println!("velocity distance to 8 sweeps: 1 sweep {e1:e}, 2 sweeps {e2:e}, 6 sweeps {e6:e}");
    assert!(e1 > 0.0);
    assert!(e6 < 0.2 * e1, "the sweeps do not converge: {e6:e} against {e1:e}");
    assert!(e2 < 0.75 * e1, "two sweeps {e2:e}, one {e1:e}");
}

#[test]
fn a_warm_started_sweep_is_nearer_the_coupled_backward_euler_step_than_a_cold_one() {
    // A cluster under a steady load: one cold sweep solves each pair against the
    // pairs before it only; started from the last step's impulses, one sweep
    // leaves the error of their change over a step. Reference: eight warm-started
    // sweeps (nearer the coupled step than eight cold ones). After 200 steps at
    // 1e-8 s and at 2.5e-8 s (docs/validation.md for the figures).
    let mut g = small_aggregate(1e-7, 3);
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(5);
    for f in g.external_force.iter_mut() {
        *f = [0, 1, 2].map(|_| 2e-7 * (rng.random::<f64>() - 0.5));
    }
    for dt in [1e-8, 2.5e-8] {
        let after = |l: ContactLaw| {
            let mut dem = Dem::new(l, g.clone(), dt, 0.17);
            dem.run(200).unwrap();
            dem.grains
        };
        let reference = after(ContactLaw { damper_sweeps: 8, ..warm() });
        let (cold, hot, two) = (after(cold()), after(warm()), after(with_sweeps(2)));
        let dist = |a: &Grains| -> f64 {
            (0..a.len()).map(|i| (0..3).map(|k| (a.velocity[i][k] - reference.velocity[i][k]).powi(2)).sum::<f64>()).sum::<f64>().sqrt()
        };
        let (ec, ew, e2) = (dist(&cold), dist(&hot), dist(&two));
        println!("{dt:e} s: velocity distance to 8 warm sweeps after 200 steps: one cold sweep {ec:e}, two cold {e2:e}, one warm {ew:e}");
        assert!(ec > 0.0);
        assert!(ew < 0.5 * ec, "{dt:e} s: warm {ew:e} against cold {ec:e}");
    }
}

#[test]
fn the_warm_start_sums_stay_those_of_the_stored_impulses_through_breaking_and_new_bonds() {
    // the per-grain sums the first kick adds are kept by the sweep as it stores
    // each pair's impulses and by the rebuild as pairs leave the lists: a
    // violent cluster (bonds broken and formed, the lists rebuilt), checked
    // every 100 steps
    let g = violent_cluster();
    let mut dem = Dem::new(warm(), g, 1e-9, 0.17);
    // (a thin skin: the lists are rebuilt every few hundred steps)
    dem.skin_m = 2e-7;
    for _ in 0..30 {
        dem.run(100).unwrap();
        let r = dem.warm_start_residual();
        assert!(r < 1e-9, "residual {r:e} after {:?}", dem.counters);
    }
    assert!(dem.counters.bonds_formed > 0 && dem.counters.bonds_broken > 0 && dem.counters.neighbour_rebuilds > 1, "{:?}", dem.counters);
}

/// Grain 0 bonded to a fixed grain 1 along x; locks chosen per test.
fn bonded_pair() -> Grains {
    let mut g = Grains::new(vec![[0.0; 3], [eq_distance(R, R), 0.0, 0.0]], vec![R, R], 3000.0);
    g.inv_mass[1] = 0.0;
    g.inv_inertia[1] = 0.0;
    g
}

#[test]
fn sliding_creeps_below_its_cap_and_yields_above() {
    let l = law();
    let rr = reduced_radius(R, R);
    let eq = equilibrium_overlap(l.surface_energy, l.effective_modulus, rr);
    let cap = l.sliding_cap(rr, eq);
    for (factor, yields) in [(0.9, false), (1.1, true)] {
        let mut g = bonded_pair();
        g.inv_inertia[0] = 0.0; // pure sliding
        g.external_force[0] = [0.0, factor * cap, 0.0];
        let mut dem = Dem::new(l, g, 1e-10, 0.17);
        dem.run(2000).unwrap();
        let v1 = dem.grains.velocity[0][1];
        dem.run(2000).unwrap();
        let v2 = dem.grains.velocity[0][1];
        let m = dem.grains.mass[0];
        if yields {
            // accelerates at (F − cap)/m
            let a = (v2 - v1) / 2e-7;
            assert!((a / ((factor - 1.0) * cap / m) - 1.0).abs() < 0.05, "acceleration {a}");
        } else {
            // the viscous friction of Eq. 26 balances the load: a steady creep F/η
            assert!((v2 - v1).abs() < 1e-6 * v2.abs(), "not steady: {v1} {v2}");
            assert!((v2 / (factor * cap / l.tangential_damping) - 1.0).abs() < 1e-3, "creep {v2}");
        }
        assert_eq!(dem.counters.bonds, 1, "the bond held");
    }
}

#[test]
fn twisting_creeps_below_its_cap_and_yields_above() {
    let l = law();
    let rr = reduced_radius(R, R);
    let eq = equilibrium_overlap(l.surface_energy, l.effective_modulus, rr);
    let cap = l.twisting_cap(rr, eq);
    let eta = l.rotational_damping(rr);
    for (factor, yields) in [(0.9, false), (1.1, true)] {
        let mut g = bonded_pair();
        g.inv_mass[0] = 0.0; // twist in place about the bond axis
        g.external_torque[0] = [factor * cap, 0.0, 0.0];
        let mut dem = Dem::new(l, g, 1e-10, 0.17);
        dem.run(6000).unwrap();
        let w1 = dem.grains.angular_velocity[0][0];
        dem.run(3000).unwrap();
        let w2 = dem.grains.angular_velocity[0][0];
        let inertia = 1.0 / dem.grains.inv_inertia[0];
        if yields {
            let alpha = (w2 - w1) / 3e-7;
            assert!((alpha / ((factor - 1.0) * cap / inertia) - 1.0).abs() < 0.05, "angular acceleration {alpha}");
        } else {
            assert!((w2 - w1).abs() < 1e-6 * w2.abs(), "not steady: {w1} {w2}, expected {}", factor * cap / eta);
            assert!((w2 / (factor * cap / eta) - 1.0).abs() < 1e-3, "creep {w2}");
        }
    }
}

#[test]
fn rolling_creeps_below_its_cap_and_yields_above() {
    // grain 0 free to roll over the fixed grain 1 under a moment about z
    let l = law();
    let rr = reduced_radius(R, R);
    let cap = l.rolling_cap(rr);
    let mut rates = vec![];
    for factor in [0.9, 1.1] {
        let mut g = bonded_pair();
        g.external_torque[0] = [0.0, 0.0, factor * cap];
        let mut dem = Dem::new(l, g, 1e-10, 0.17);
        dem.run(4000).unwrap();
        let w1 = dem.grains.angular_velocity[0][2];
        dem.run(4000).unwrap();
        let w2 = dem.grains.angular_velocity[0][2];
        rates.push((w1, w2));
        assert_eq!(dem.counters.bonds, 1, "the bond held");
    }
    // below the cap: the creep ω = M/η_roll of Eq. 29's viscous branch (the
    // rolling grain's translation, held by the sliding friction, settles slowly)
    let eta = l.rotational_damping(rr);
    let (b1, b2) = rates[0];
    let creep = 0.9 * cap / eta;
    eprintln!("rolling: below {b1} {b2} (creep {creep}), above {:?}", rates[1]);
    assert!((b2 / creep - 1.0).abs() < 0.03 && (b2 - b1).abs() < 0.05 * b2, "below the cap: {b1} {b2} vs creep {creep}");
    // above the cap the rolling moment saturates: the grain rolls over the fixed one
    // with angular acceleration (M − cap)/(I + m R²) = (M − cap)/(1.4 m R²)
    let (a1, a2) = rates[1];
    let m = 3000.0 * 4.0 / 3.0 * std::f64::consts::PI * R.powi(3);
    let expect = 0.1 * cap / (1.4 * m * R * R);
    let alpha = (a2 - a1) / 4e-7;
    assert!((alpha / expect - 1.0).abs() < 0.1, "above the cap: angular acceleration {alpha} vs {expect}");
}

#[test]
fn twenty_grains_piled_into_one_compressed_cluster_relax_without_blowing_up() {
    // 20 sites of a cubic lattice, spaced so that every contact is compressed to
    // twice its equilibrium overlap: many stiff simultaneous contacts
    let l = law();
    let eq = equilibrium_overlap(l.surface_energy, l.effective_modulus, reduced_radius(R, R));
    let a = 2.0 * R - 2.0 * eq;
    let mut pos = vec![];
    'fill: for x in 0..3 {
        for y in 0..3 {
            for z in 0..3 {
                if pos.len() == 20 {
                    break 'fill;
                }
                pos.push([x as f64 * a, y as f64 * a, z as f64 * a]);
            }
        }
    }
    let g = Grains::new(pos, vec![R; 20], 3000.0);
    let mut dem = Dem::new(l, g, 1e-9, 0.17);
    let bonds0 = dem.counters.bonds;
    assert!(bonds0 >= 27, "{bonds0} contacts");
    let p0 = dem.grains.momentum();
    dem.run(200_000).unwrap();
    let c = contacts(&dem.grains.position, &dem.grains.radius);
    let comp = components(20, &c);
    assert!(comp.iter().all(|&x| x == 0), "the pile fell apart: {comp:?} {:?}", dem.counters);
    // relaxed: every overlap close to δ_eq, the motion damped out
    let worst = c.iter().map(|x| (x.2 / eq - 1.0).abs()).fold(0.0, f64::max);
    assert!(worst < 0.05, "overlaps not relaxed: worst {worst}");
    let scale = 20.0 * eq * dustball::dem::contact::adhesion_force(l.surface_energy, R / 2.0);
    let ke = dem.grains.kinetic_energy();
    assert!(ke < 1e-2 * scale, "still moving: kinetic energy {ke} J, bond energy scale {scale} J");
    let p1 = dem.grains.momentum();
    assert!((0..3).all(|k| (p1[k] - p0[k]).abs() < 1e-20));
}

#[test]
fn grains_sent_together_below_the_sticking_speed_mostly_stick() {
    // 20 grains converging at 0.03 m/s: sub-critical collisions make bonds, but
    // impacts of third grains also break some (the paper's Sect. 4.3.4 mechanism)
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(4);
    let mut pos = vec![];
    while pos.len() < 20 {
        let p = [(rng.random::<f64>() - 0.5) * 1.6e-4, (rng.random::<f64>() - 0.5) * 1.6e-4, (rng.random::<f64>() - 0.5) * 1.6e-4];
        if pos.iter().all(|q: &[f64; 3]| ((p[0] - q[0]).powi(2) + (p[1] - q[1]).powi(2) + (p[2] - q[2]).powi(2)).sqrt() > 2.2 * R) {
            pos.push(p);
        }
    }
    let mut g = Grains::new(pos, vec![R; 20], 3000.0);
    for i in 0..20 {
        let p = g.position[i];
        let d = (p[0] * p[0] + p[1] * p[1] + p[2] * p[2]).sqrt();
        g.velocity[i] = [-0.03 * p[0] / d, -0.03 * p[1] / d, -0.03 * p[2] / d];
        g.external_force[i] = [-2e-9 * p[0] / d, -2e-9 * p[1] / d, -2e-9 * p[2] / d];
    }
    let mut dem = Dem::new(law(), g, 1e-9, 0.17);
    dem.run(1_000_000).unwrap();
    let c = contacts(&dem.grains.position, &dem.grains.radius);
    let comp = components(20, &c);
    let largest = (0..20).map(|k| comp.iter().filter(|&&x| x == k).count()).max().unwrap();
    let k = dem.counters;
    assert!(largest >= 15, "largest piece {largest} of 20: {k:?}");
    assert_eq!(k.bonds, c.len() as u64, "bond count agrees with the geometry");
    assert_eq!(k.bonds_formed - k.bonds_broken, k.bonds);
    assert_eq!(k.supercritical_collisions, 0);
    // docs/validation.md: "bonds form and some break on third-grain impacts"
    eprintln!("{k:?}, largest piece {largest}");
    assert!(k.bonds_broken > 0, "no bond broke: {k:?}");
    assert!(k.bonds_formed > k.bonds_broken, "{k:?}");
}

#[test]
fn a_grain_landing_on_a_bonded_chain() {
    let d = eq_distance(R, R);
    for (speed, stick) in [(0.05, true), (5.0, false)] {
        let mut pos: Vec<[f64; 3]> = (0..5).map(|k| [k as f64 * d, 0.0, 0.0]).collect();
        pos.push([2.0 * d, 2.0 * R + 1e-9, 0.0]);
        let mut g = Grains::new(pos, vec![R; 6], 3000.0);
        g.velocity[5] = [0.0, -speed, 0.0];
        let mut dem = Dem::new(law(), g, 1e-10, 0.17);
        assert_eq!(dem.counters.bonds, 4);
        dem.run(60_000).unwrap();
        let k = dem.counters;
        if stick {
            assert_eq!((k.bonds, k.subcritical_collisions, k.bonds_broken), (5, 1, 0), "{k:?}");
        } else {
            assert!(k.supercritical_collisions >= 1, "{k:?}");
            assert!(k.bonds < 5 || k.bonds_broken > 0, "a 5 m/s impact should not simply stick: {k:?}");
        }
        // the chain's momentum is the incoming grain's
        let p = dem.grains.momentum();
        assert!((p[1] + dem.grains.mass[5] * speed).abs() < 1e-9 * dem.grains.mass[5] * speed);
    }
}

#[test]
fn an_unstable_time_step_is_detected_and_named() {
    let mut g = Grains::new(vec![[0.0; 3], [2.0 * R + 1e-9, 0.0, 0.0]], vec![R, R], 3000.0);
    g.velocity[0] = [10.0, 0.0, 0.0];
    let mut dem = Dem::new(law(), g, 2e-7, 0.17);
    dem.check_interval = 1;
    let e = dem.run(100).unwrap_err();
    assert_eq!(e.exit_code(), 3);
    let msg = e.to_string();
    assert!(msg.contains("time step 0.0000002 s") && msg.contains("grains 0 and 1"), "{msg}");
}

#[test]
fn touching_pairs_are_the_contacts_a_fresh_dem_starts_with() {
    // the coupled stage lists contacts without building a DEM: the same
    // list, in the same order, to the bit (unequal grains, some only near)
    let mut g = small_aggregate(1e-7, 7);
    for (i, r) in g.radius.iter_mut().enumerate() {
        *r *= 1.0 + 0.1 * ((i * 37 % 11) as f64 / 11.0);
    }
    let expected = Dem::new(law(), g.clone(), 5e-9, 0.1).contacts();
    let got = dustball::dem::system::touching_pairs(&g);
    assert!(expected.len() > g.len(), "a bonded aggregate: {} contacts for {} grains", expected.len(), g.len());
    assert_eq!(got.len(), expected.len());
    for (a, b) in got.iter().zip(&expected) {
        assert_eq!((a.0, a.1, a.2.to_bits(), a.3.to_bits()), (b.0, b.1, b.2.to_bits(), b.3.to_bits()));
    }
    // apart, no pair touches
    let mut far = g.clone();
    for p in far.position.iter_mut() {
        for x in p.iter_mut() {
            *x *= 3.0;
        }
    }
    assert!(dustball::dem::system::touching_pairs(&far).is_empty());
}

#[test]
fn retain_keeps_the_flagged_grains_in_order_in_every_column() {
    let g = small_aggregate(1e-7, 3);
    let keep: Vec<bool> = (0..g.len()).map(|i| i % 3 != 1).collect();
    let idx: Vec<usize> = (0..g.len()).filter(|&i| keep[i]).collect();
    let mut r = g.clone();
    r.retain(&keep);
    assert_eq!(r, g.permuted(&idx));
}

#[test]
fn more_damper_sweeps_make_the_step_less_dependent_on_the_pair_order() {
    // the same loaded cluster stored in two orders (so swept in two orders): one
    // forward sweep moves the grains by 9.0e-3 of their displacement apart over
    // 500 steps at 1e-8 s; 2, 4 and 8 sweeps by 6.5e-3, 2.7e-3, 7.9e-4 (measured)
    let mut g = small_aggregate(1e-7, 3);
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(5);
    for f in g.external_force.iter_mut() {
        *f = [0, 1, 2].map(|_| 2e-7 * (rng.random::<f64>() - 0.5));
    }
    let r_max = g.radius.iter().cloned().fold(0.0, f64::max);
    let order = dustball::dem::system::spatial_order(&g.position, 2.0 * r_max);
    let apart_with = |l: ContactLaw| {
        let mut a = Dem::new(l, g.clone(), 1e-8, 0.17);
        let mut b = Dem::new(l, g.permuted(&order), 1e-8, 0.17);
        a.run(500).unwrap();
        b.run(500).unwrap();
        let sq = |x: f64| x * x;
        let moved: f64 = (0..g.len()).map(|i| (0..3).map(|k| sq(a.grains.position[i][k] - g.position[i][k])).sum::<f64>()).sum::<f64>();
        let diff: f64 = order
            .iter()
            .enumerate()
            .map(|(k, &i)| (0..3).map(|d| sq(a.grains.position[i][d] - b.grains.position[k][d])).sum::<f64>())
            .sum();
        (diff / moved).sqrt()
    };
    let apart = |n: u32| apart_with(with_sweeps(n));
    let (one, two, eight, warm) = (apart(1), apart(2), apart(8), apart_with(warm()));
    println!("order dependence: 1 sweep {one:e}, 2 sweeps {two:e}, 8 sweeps {eight:e}, 1 warm-started {warm:e}");
    assert!(one > 1e-3, "one sweep should depend on the order: {one:e}");
    assert!(two < 0.85 * one && eight < 0.2 * one, "{one:e} {two:e} {eight:e}");
    assert!(warm < 0.2 * one, "the warm-started sweep: {warm:e} against {one:e}");
}

/// Two grains 2 µm apart (within the skin) closing at `speed` (m/s).
fn closing_pair(speed: f64) -> Grains {
    let r = 25e-6;
    let mut g = Grains::new(vec![[0.0; 3], [2.0 * r + 2e-6, 0.0, 0.0]], vec![r, r], 3000.0);
    g.velocity[0] = [0.5 * speed, 0.0, 0.0];
    g.velocity[1] = [-0.5 * speed, 0.0, 0.0];
    g
}

#[test]
fn the_quiet_step_is_taken_only_while_no_pair_approaches_fast() {
    // (the creep step off: it is taken before the quiet step where it can be)
    let defaults = law();
    assert_eq!((defaults.quiet_step_factor, defaults.damper_warm_start, defaults.quiet_gap_test), (2.5, true, true), "the defaults");
    let law = ContactLaw { creep_step_factor: 1.0, ..law_125() };
    // at rest, or closing slowly: 400 steps' flight in 320 steps of 1.25e-8 s
    for speed in [0.0, 0.3] {
        let mut dem = Dem::new(law, closing_pair(speed), 1e-8, 0.17);
        assert_eq!(dem.run_quiet(400).unwrap(), 320, "closing at {speed} m/s");
        assert!((dem.time_s / 4e-6 - 1.0).abs() < 1e-12, "the flight covered: {} s", dem.time_s);
        assert_eq!(dem.time_step_s, 1e-8, "the step is left as it was");
    }
    // closing at 10 m/s: the step stays 1e-8 s, and the impact is resolved there,
    // which at 1.25e-8 s it is not (the DEM refuses the impact)
    let mut dem = Dem::new(law, closing_pair(10.0), 1e-8, 0.17);
    assert_eq!(dem.run_quiet(400).unwrap(), 400);
    assert!((dem.time_s / 4e-6 - 1.0).abs() < 1e-12);
    let mut long = Dem::new(law, closing_pair(10.0), 1.25e-8, 0.17);
    let e = long.run(320).unwrap_err().to_string();
    assert!(e.contains("collide at") && e.contains("reduce dem.time_step_s"), "{e}");
    // the factor 1 keeps the step fixed; so does explicit friction
    let fixed = ContactLaw { quiet_step_factor: 1.0, ..law };
    assert_eq!(Dem::new(fixed, closing_pair(0.0), 1e-8, 0.17).run_quiet(400).unwrap(), 400);
    let explicit = ContactLaw { friction_integration: dustball::config::FrictionIntegration::Explicit, ..law };
    assert_eq!(Dem::new(explicit, closing_pair(0.0), 1e-9, 0.17).run_quiet(40).unwrap(), 40);
}

#[test]
fn the_speed_the_quiet_step_allows_is_a_third_of_what_it_resolves() {
    // 1.25e-8 s resolves a head-on impact of two 25 µm grains up to ~5-6 m/s in 3.5
    // steps to the deepest overlap: quiet below a third of that, not above
    let law = law_125();
    let quiet = |speed: f64| Dem::new(law, closing_pair(speed), 1e-8, 0.17).quiet(1.25e-8);
    assert!(quiet(1.0) && quiet(1.5));
    assert!(!quiet(2.5) && !quiet(10.0));
    // pairs that part are never fast
    assert!(quiet(-10.0));
    // the default quiet step, 2.5e-8 s: the speed it allows falls as the step's
    // fifth power, 32 times: a few cm/s
    let quiet = |speed: f64| Dem::new(law, closing_pair(speed), 1e-8, 0.17).quiet(2.5e-8);
    assert!(quiet(0.0) && quiet(0.03) && quiet(-10.0));
    assert!(!quiet(0.1) && !quiet(1.0));
}

#[test]
fn the_creep_step_is_taken_while_every_pair_creeps() {
    let law = law_125();
    // 5e-8 s resolves a head-on impact of two 25 µm grains up to ~5-7 mm/s in 3.5 steps:
    // creeping below a third of that, not above
    let quiet = |speed: f64| Dem::new(law, closing_pair(speed), 1e-8, 0.17).quiet(5e-8);
    assert!(quiet(0.0) && quiet(1e-3) && quiet(-1.0));
    assert!(!quiet(3e-3) && !quiet(0.3));
    // at rest, or closing at 1 mm/s: 500 steps' flight in 100 steps of 5e-8 s
    for speed in [0.0, 1e-3] {
        let mut dem = Dem::new(law, closing_pair(speed), 1e-8, 0.17);
        assert_eq!(dem.run_quiet(500).unwrap(), 100, "closing at {speed} m/s");
        assert!((dem.last_step_s / 5e-8 - 1.0).abs() < 1e-12, "{}", dem.last_step_s);
        assert!((dem.time_s / 5e-6 - 1.0).abs() < 1e-12, "the flight covered: {} s", dem.time_s);
        assert_eq!((dem.time_step_s, dem.counters.long_step_retries), (1e-8, 0), "the step is left as it was");
    }
    // faster: the creep step's halving 2.5e-8 s (3 mm/s; since the eighteenth
    // session, the quiet step before), the quiet step (0.3 m/s) or the base step (10 m/s)
    for (speed, steps, dt) in [(3e-3, 200, 2.5e-8), (0.3, 400, 1.25e-8), (10.0, 500, 1e-8)] {
        let mut dem = Dem::new(law, closing_pair(speed), 1e-8, 0.17);
        assert_eq!(dem.run_quiet(500).unwrap(), steps, "closing at {speed} m/s");
        assert!((dem.last_step_s / dt - 1.0).abs() < 1e-12, "closing at {speed} m/s: {}", dem.last_step_s);
        assert!((dem.time_s / 5e-6 - 1.0).abs() < 1e-12);
    }
    // the factor 1 turns it off, and so does a quiet step factor of 1 (every step fixed)
    for off in [ContactLaw { creep_step_factor: 1.0, ..law }, ContactLaw { quiet_step_factor: 1.0, ..law }] {
        let steps = Dem::new(off, closing_pair(0.0), 1e-8, 0.17).run_quiet(500).unwrap();
        assert_eq!(steps, if off.quiet_step_factor == 1.0 { 500 } else { 400 });
    }
}

#[test]
fn the_default_creep_step_falls_back_by_halvings_before_the_quiet_step() {
    let defaults = law();
    assert_eq!(defaults.creep_step_factor, 10.0, "the default of dem.creep_step_factor");
    // (every approaching pair counted: the pair below is 2 µm apart)
    // (one choice per call: the windows have their own test below)
    let law = ContactLaw { quiet_gap_test: false, step_choice_window_s: 0.0, ..defaults };
    // 1e-7 s allows a 32nd of the approach speed 5e-8 s allows (the fifth power):
    // 10 µm/s creeps at 1e-7 s, 1 mm/s only at 5e-8 s, 3 mm/s only at the quiet step
    let quiet = |speed: f64, dt: f64| Dem::new(law, closing_pair(speed), 1e-8, 0.17).quiet(dt);
    assert!(quiet(1e-5, 1e-7) && !quiet(1e-3, 1e-7) && quiet(1e-3, 5e-8) && !quiet(3e-3, 5e-8) && quiet(3e-3, 2.5e-8));
    for (speed, steps, dt) in [(0.0, 50, 1e-7), (1e-5, 50, 1e-7), (1e-3, 100, 5e-8), (3e-3, 200, 2.5e-8), (10.0, 500, 1e-8)] {
        let mut dem = Dem::new(law, closing_pair(speed), 1e-8, 0.17);
        assert_eq!(dem.run_quiet(500).unwrap(), steps, "closing at {speed} m/s");
        assert!((dem.last_step_s / dt - 1.0).abs() < 1e-12, "closing at {speed} m/s: {}", dem.last_step_s);
        assert!((dem.time_s / 5e-6 - 1.0).abs() < 1e-12, "the flight covered: {} s", dem.time_s);
        assert_eq!((dem.time_step_s, dem.counters.long_step_retries), (1e-8, 0));
    }
    // the halving stops above the quiet step: 14 tries 1.4e-7, 7e-8, 3.5e-8, then 2.5e-8 s
    let l14 = ContactLaw { creep_step_factor: 14.0, ..law };
    let mut dem = Dem::new(l14, closing_pair(1e-4), 1e-8, 0.17);
    assert_eq!(dem.run_quiet(700).unwrap(), 100, "0.1 mm/s at 7e-8 s");
    let mut dem = Dem::new(l14, closing_pair(1e-3), 1e-8, 0.17);
    assert_eq!(dem.run_quiet(700).unwrap(), 200, "1 mm/s at 3.5e-8 s");
    // a creep step that meets an impact is taken again down the ladder (1e-7,
    // 5e-8 and 2.5e-8 s cannot resolve a 1 m/s impact) and ends with the bits of
    // the step that resolves it
    let mut dem = Dem::new(law, pushed_pair(), 1e-8, 0.17);
    assert_eq!(dem.run_quiet(500).unwrap(), 500);
    assert_eq!((dem.counters.long_step_retries, dem.counters.bonds_formed), (3, 1));
    assert_eq!(dem.last_step_s, 1e-8);
    let mut base = Dem::new(ContactLaw { quiet_step_factor: 1.0, ..law }, pushed_pair(), 1e-8, 0.17);
    assert_eq!(base.run_quiet(500).unwrap(), 500);
    assert_eq!((dem.grains.position, dem.grains.velocity), (base.grains.position, base.grains.velocity));
    let counters = dustball::dem::system::Counters { long_step_retries: 0, ..dem.counters };
    assert_eq!((counters, dem.time_s, dem.external_work_J), (base.counters, base.time_s, base.external_work_J));
}

#[test]
fn a_transient_step_cut_into_windows_chooses_the_step_in_each() {
    assert_eq!(law().step_choice_window_s, 5e-7, "the default of dem.step_choice_window_s");
    let law = ContactLaw { step_choice_window_s: 0.0, ..law() };
    let windowed = ContactLaw { step_choice_window_s: 1e-6, ..law };
    // every window of a creeping pair takes what the whole call takes (1e-7 s),
    // to the bit: the same steps, run in five calls of ten
    let mut whole = Dem::new(law, closing_pair(1e-5), 1e-8, 0.17);
    let mut cut = Dem::new(windowed, closing_pair(1e-5), 1e-8, 0.17);
    assert_eq!((whole.run_quiet(500).unwrap(), cut.run_quiet(500).unwrap()), (50, 50));
    assert_eq!((&whole.grains.position, &whole.grains.velocity), (&cut.grains.position, &cut.grains.velocity));
    assert_eq!((whole.counters, cut.last_step_s), (cut.counters, 1e-7));
    assert!((whole.time_s / cut.time_s - 1.0).abs() < 1e-14, "the clock: {} against {} s", whole.time_s, cut.time_s);
    // a window as long as the call, or longer, is the whole call
    let mut long = Dem::new(ContactLaw { step_choice_window_s: 1e-3, ..law }, closing_pair(1e-5), 1e-8, 0.17);
    long.run_quiet(500).unwrap();
    assert_eq!(long.grains.position, whole.grains.position);
    // an impact at 3 m/s after 0.67 µs: the whole call takes 1e-8 s throughout,
    // the windows only until the grains have bounced apart, then 1e-7 s
    let (mut whole, mut cut) = (Dem::new(law, closing_pair(3.0), 1e-8, 0.17), Dem::new(windowed, closing_pair(3.0), 1e-8, 0.17));
    let (n_whole, n_cut) = (whole.run_quiet(1000).unwrap(), cut.run_quiet(1000).unwrap());
    println!("an impact at 3 m/s over 10 µs: {n_whole} steps in one choice, {n_cut} in windows of 1 µs");
    assert_eq!(n_whole, 1000);
    assert!(n_cut < 300, "the windows after the bounce should take the creep step: {n_cut} steps");
    assert_eq!((whole.last_step_s, cut.last_step_s), (1e-8, 1e-8), "the shortest step is reported");
    assert!((cut.time_s / 1e-5 - 1.0).abs() < 1e-12, "the flight covered: {} s", cut.time_s);
    let parting = whole.grains.velocity[1][0] - whole.grains.velocity[0][0];
    assert!(parting > 0.05, "the grains bounce apart: {parting} m/s");
    // the bounce is the fixed step's; the free flight after it differs by rounding
    for i in 0..2 {
        for c in 0..3 {
            let (a, b) = (whole.grains.velocity[i][c], cut.grains.velocity[i][c]);
            assert!((a - b).abs() <= 1e-12 * parting, "grain {i}: velocity {a} against {b}");
            let (a, b) = (whole.grains.position[i][c], cut.grains.position[i][c]);
            assert!((a - b).abs() <= 1e-15, "grain {i}: position {a} against {b}");
        }
    }
    let counters = dustball::dem::system::Counters { steps: 0, neighbour_rebuilds: 0, ..whole.counters };
    assert_eq!(counters, dustball::dem::system::Counters { steps: 0, neighbour_rebuilds: 0, ..cut.counters });
}

/// Two grains `gap` apart closing at `speed` (m/s).
fn far_pair(gap: f64, speed: f64) -> Grains {
    let r = 25e-6;
    let mut g = Grains::new(vec![[0.0; 3], [2.0 * r + gap, 0.0, 0.0]], vec![r, r], 3000.0);
    g.velocity[0] = [0.5 * speed, 0.0, 0.0];
    g.velocity[1] = [-0.5 * speed, 0.0, 0.0];
    g
}

#[test]
fn a_window_whose_long_step_meets_an_impact_is_taken_again_from_the_one_copy() {
    // two grains 8.8 µm apart closing at 3 m/s, beyond the neighbour lists' reach
    // (2.5 µm of gap): in windows of 1 µs the first windows take the creep step
    // (no pair in the lists); the grains enter the lists within the window
    // where they touch, whose long step fails there. The copy taken before the
    // first window is restored, the windows before replayed to the bit, and
    // that window goes down the ladder to 1e-8 s
    let law = ContactLaw { step_choice_window_s: 0.0, ..law() };
    let windowed = ContactLaw { step_choice_window_s: 1e-6, ..law };
    let mut cut = Dem::new(windowed, far_pair(8.8e-6, 3.0), 1e-8, 0.17);
    let steps = cut.run_quiet(1000).unwrap();
    let mut fixed = Dem::new(ContactLaw { quiet_step_factor: 1.0, ..law }, far_pair(8.8e-6, 3.0), 1e-8, 0.17);
    fixed.run_quiet(1000).unwrap();
    println!("8.8 µm apart at 3 m/s over 10 µs: {steps} steps in windows, {} retries", cut.counters.long_step_retries);
    assert!(cut.counters.long_step_retries >= 1, "the impact should be met by a long step");
    assert!(cut.last_retry.as_deref().unwrap().contains("collide at"), "{:?}", cut.last_retry);
    assert_eq!(cut.last_step_s, 1e-8);
    assert!(steps < 500, "{steps} steps");
    assert!((cut.time_s / 1e-5 - 1.0).abs() < 1e-12, "the flight covered: {} s", cut.time_s);
    // the impact taken at the fixed step: the same bounce, the free flight differing by rounding
    let c = |d: &Dem| (d.counters.bonds_formed, d.counters.subcritical_collisions, d.counters.supercritical_collisions);
    assert_eq!(c(&cut), c(&fixed));
    for i in 0..2 {
        let (a, b) = (cut.grains.velocity[i][0], fixed.grains.velocity[i][0]);
        println!("grain {i}: {a} against {b} m/s");
        assert!((a - b).abs() < 1e-9, "grain {i}: {a} against {b} m/s");
    }
}

/// Two grains at rest 2 µm apart, the first pushed towards the second: it
/// touches after 4 µs at 1 m/s.
fn pushed_pair() -> Grains {
    let mut g = closing_pair(0.0);
    let m = g.mass[0];
    g.external_force[0] = [m * 2.5e5, 0.0, 0.0];
    g
}

#[test]
fn a_creep_step_that_meets_an_impact_is_taken_again_at_the_quiet_step_to_the_bit() {
    let law = law_125();
    // at rest at the start, so the creep step is tried; 5e-8 s cannot resolve the 1 m/s impact
    let mut creep_only = Dem::new(law, pushed_pair(), 5e-8, 0.17);
    assert!(creep_only.quiet(5e-8));
    let e = creep_only.run(100).unwrap_err().to_string();
    assert!(e.contains("collide at"), "{e}");
    // run_quiet takes the transient step again at 2.5e-8 s (the creep step's
    // halving), which does not resolve it either, then at 1.25e-8 s, which does
    let mut dem = Dem::new(law, pushed_pair(), 1e-8, 0.17);
    assert_eq!(dem.run_quiet(500).unwrap(), 400);
    assert_eq!(dem.counters.long_step_retries, 2);
    assert!(dem.last_retry.as_deref().unwrap().contains("collide at"), "{:?}", dem.last_retry);
    assert!((dem.last_step_s / 1.25e-8 - 1.0).abs() < 1e-12, "{}", dem.last_step_s);
    assert_eq!(dem.counters.bonds_formed, 1);
    // the same bits as the quiet step alone: the failed try left nothing behind
    let mut quiet = Dem::new(ContactLaw { creep_step_factor: 1.0, ..law }, pushed_pair(), 1e-8, 0.17);
    assert_eq!(quiet.run_quiet(500).unwrap(), 400);
    assert_eq!(dem.grains.position, quiet.grains.position);
    assert_eq!(dem.grains.velocity, quiet.grains.velocity);
    assert_eq!(dem.grains.angular_velocity, quiet.grains.angular_velocity);
    let counters = dustball::dem::system::Counters { long_step_retries: 0, ..dem.counters };
    assert_eq!((counters, dem.time_s, dem.external_work_J), (quiet.counters, quiet.time_s, quiet.external_work_J));
}

#[test]
fn an_aggregate_compressed_at_the_creep_step_has_the_first_order_error_of_its_step() {
    // every grain pulled towards the centre (a slow compression: creep below the
    // caps), 40 transient steps of 5 µs from the load's onset, against 5e-9 s.
    // The implicit dampers are backward Euler: exact for steady creep, first
    // order in the step for the onset. Measured: the default 1e-8 s 1.5 % of the
    // deformation off, the creep step (5e-8 s) 8.4 %; against 1e-9 s 2.9 % and
    // 9.7 % (docs/validation.md, "The creep step"), with the cold damper sweep.
    // Warm-started (the default since 2026-12-25), against its own 5e-9 s: 3.4e-5
    // and 3.7e-4, so most of the cold figures was the one sweep's bias; the creep
    // step's error is still the larger, ten times the base step's
    // At the default 1e-7 s (since 2026-12-25's eighteenth session), warm-started:
    // 9.8e-4 (BOUND_1E7)
    for l in [cold(), warm()] {
        compressed_at_the_creep_step_with(ContactLaw { creep_step_factor: 5.0, ..l });
    }
    compressed_at_the_creep_step_with(warm());
}

/// The warm-started creep step of 1e-7 s against 5e-9 s on the compression
/// below: at most this fraction of the deformation (measured 9.8e-4, against
/// 3.7e-4 at 5e-8 s: first order in the step, and a little more).
const BOUND_1E7: f64 = 2e-3;

fn compressed_at_the_creep_step_with(law_: ContactLaw) {
    let law = || ContactLaw { quiet_step_factor: 1.25, ..law_ };
    let g0 = small_aggregate(1e-7, 3);
    let n = g0.len();
    let c: [f64; 3] = std::array::from_fn(|d| g0.position.iter().map(|p| p[d]).sum::<f64>() / n as f64);
    let mut g = g0.clone();
    for i in 0..n {
        let m = g.mass[i];
        g.external_force[i] = std::array::from_fn(|d| -2e1 * m * (g.position[i][d] - c[d]) / 1e-3);
    }
    let run = |law: ContactLaw, dt: f64, base_steps: u64| {
        let mut dem = Dem::new(law, g.clone(), dt, 0.17);
        let steps: u64 = (0..40).map(|_| dem.run_quiet(base_steps).unwrap()).sum();
        (dem, steps)
    };
    let fixed = ContactLaw { quiet_step_factor: 1.0, ..law() };
    let (fine, _) = run(fixed, 5e-9, 1000);
    let (base, _) = run(fixed, 1e-8, 500);
    let (creep, creep_steps) = run(law(), 1e-8, 500);
    let per_transient = (500.0 / law_.creep_step_factor).ceil() as u64;
    assert_eq!(creep_steps, 40 * per_transient, "every transient step at the creep step");
    let rms = |a: &[[f64; 3]], b: &[[f64; 3]]| {
        (a.iter().zip(b).map(|(p, q)| (0..3).map(|d| (p[d] - q[d]).powi(2)).sum::<f64>()).sum::<f64>() / n as f64).sqrt()
    };
    let moved = rms(&fine.grains.position, &g0.position);
    let (e_base, e_creep) =
        (rms(&base.grains.position, &fine.grains.position) / moved, rms(&creep.grains.position, &fine.grains.position) / moved);
    assert!(moved > 5e-8, "the aggregate deforms: {moved:e} m");
    println!(
        "warm {}, creep factor {}: the base step {e_base:.3e}, the creep step {e_creep:.3e} of the deformation",
        law_.damper_warm_start, law_.creep_step_factor
    );
    if law_.damper_warm_start && law_.creep_step_factor == 10.0 {
        assert!(
            e_base < 2e-4 && e_creep > e_base && e_creep < BOUND_1E7,
            "warm, 1e-7 s: the creep step {e_creep:.3e} against {e_base:.3e}"
        );
    } else if law_.damper_warm_start {
        assert!(e_base < 2e-4 && e_creep > e_base && e_creep < 2e-3, "warm: the creep step {e_creep:.3e} against {e_base:.3e}");
    } else {
        assert!(e_base < 0.03, "the base step: {e_base:.3e} of the deformation");
        assert!(e_creep > e_base && e_creep < 0.12 && e_creep < 8.0 * e_base, "the creep step: {e_creep:.3e} against {e_base:.3e}");
    }
    assert_eq!((creep.counters.bonds_broken, creep.counters.bonds_formed), (base.counters.bonds_broken, base.counters.bonds_formed));
}

#[test]
fn the_gap_test_leaves_out_a_pair_that_cannot_touch_within_the_transient_step() {
    let law = ContactLaw { quiet_gap_test: true, ..law_125() };
    // closing at 1 cm/s, 2 µm apart: ten times what the creep step's test allows
    // (1 mm/s), but at three times its speed it closes 0.15 µm of its gap in 5 µs
    let dem = Dem::new(law, closing_pair(1e-2), 1e-8, 0.17);
    assert!(!dem.quiet(5e-8));
    assert!(dem.quiet_within(5e-8, 5e-6));
    // a window in which three times its speed closes the gap (2e-6 / 3e-2 = 6.7e-5 s) counts it
    assert!(dem.quiet_within(5e-8, 6e-5) && !dem.quiet_within(5e-8, 7e-5));
    // run_quiet: the creep step with the gap test, its halving 2.5e-8 s without it
    // (which allows a few cm/s)
    let mut with = Dem::new(law, closing_pair(1e-2), 1e-8, 0.17);
    assert_eq!(with.run_quiet(500).unwrap(), 100);
    let mut without = Dem::new(ContactLaw { quiet_gap_test: false, ..law }, closing_pair(1e-2), 1e-8, 0.17);
    assert_eq!(without.run_quiet(500).unwrap(), 200);
    // (free flight either way: the same path to rounding)
    for (a, b) in with.grains.position.iter().zip(&without.grains.position) {
        assert!((0..3).all(|c| (a[c] - b[c]).abs() < 1e-18), "{a:?} {b:?}");
    }
    assert_eq!((with.counters.bonds_formed, with.counters.long_step_retries), (0, 0));
    // a touching pair always counts, however short the window
    let r = 25e-6;
    let mut g = Grains::new(vec![[0.0; 3], [2.0 * r - 1e-8, 0.0, 0.0]], vec![r, r], 3000.0);
    (g.velocity[0], g.velocity[1]) = ([5e-3, 0.0, 0.0], [-5e-3, 0.0, 0.0]);
    let touching = Dem::new(law, g, 1e-8, 0.17);
    assert!(!touching.quiet_within(5e-8, 1e-12));
}

#[test]
fn a_pair_the_gap_test_left_out_that_touches_after_all_is_taken_again_shorter_to_the_bit() {
    // closing at 1 cm/s from 2 µm and pushed: left out by the gap test (5 µs at
    // 3 cm/s closes 0.15 µm), it touches after ~4 µs at ~1 m/s, which neither the
    // creep step nor its halving 2.5e-8 s can resolve
    let pushed = || {
        let mut g = pushed_pair();
        (g.velocity[0], g.velocity[1]) = ([5e-3, 0.0, 0.0], [-5e-3, 0.0, 0.0]);
        g
    };
    let law = ContactLaw { quiet_gap_test: true, ..law_125() };
    let mut dem = Dem::new(law, pushed(), 1e-8, 0.17);
    assert_eq!(dem.run_quiet(500).unwrap(), 400);
    assert_eq!((dem.counters.long_step_retries, dem.counters.bonds_formed), (2, 1));
    assert!(dem.last_retry.as_deref().unwrap().contains("collide at"), "{:?}", dem.last_retry);
    assert!((dem.last_step_s / 1.25e-8 - 1.0).abs() < 1e-12, "{}", dem.last_step_s);
    // without the gap test the creep step is not tried (its halving is, and fails):
    // the same bits
    let mut plain = Dem::new(ContactLaw { quiet_gap_test: false, ..law }, pushed(), 1e-8, 0.17);
    assert_eq!(plain.run_quiet(500).unwrap(), 400);
    assert_eq!(plain.counters.long_step_retries, 1);
    assert_eq!(dem.grains.position, plain.grains.position);
    assert_eq!(dem.grains.velocity, plain.grains.velocity);
    assert_eq!(dem.grains.angular_velocity, plain.grains.angular_velocity);
}
