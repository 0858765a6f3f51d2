//! The two readings of the rolling and twisting damping (`dem.roll_twist_damping`,
//! docs/model.md): "consistent" η = c r_red² η_tang, "as-printed" the paper's
//! c r³ η_tang in SI numbers with r = 2 r_red. Each reading's η against its
//! formula written out here, each one's creep below the caps against load/η,
//! equal and opposite moments for unequal grains, and what the reading does to
//! the two-grain checks: the sticking speed (a normal-direction property) not
//! at all.

use dustball::config::{Config, RollTwistDamping};
use dustball::dem::checks::{creep, restitution, sticking, Friction};
use dustball::dem::collide::{collide, Collision};
use dustball::dem::contact::reduced_radius;
use dustball::dem::contact::ringl_urbassek::{contact, ContactLaw, Pair};

const RHO: f64 = 3000.0;

fn law(reading: RollTwistDamping) -> ContactLaw {
    let mut c = Config::default();
    c.dem.roll_twist_damping = reading;
    ContactLaw::new(&c)
}

/// η of each reading, written out from the config's constants.
fn eta_written(reading: RollTwistDamping, r_i: f64, r_j: f64) -> f64 {
    let c = Config::default().dem;
    let r_red = r_i * r_j / (r_i + r_j);
    match reading {
        RollTwistDamping::Consistent => c.roll_twist_damping_factor * r_red * r_red * c.tangential_damping_kg_s,
        // the paper's 0.4 r³ η_tang with r in metres; r = 2 r_red (the grain radius of equal grains)
        RollTwistDamping::AsPrinted => c.roll_twist_damping_factor * (2.0 * r_red).powi(3) * c.tangential_damping_kg_s,
    }
}

#[test]
fn the_default_is_the_consistent_reading() {
    assert_eq!(Config::default().dem.roll_twist_damping, RollTwistDamping::Consistent);
}

#[test]
fn each_reading_is_its_formula() {
    for reading in [RollTwistDamping::Consistent, RollTwistDamping::AsPrinted] {
        for (ri, rj) in [(25e-6, 25e-6), (10e-6, 40e-6), (1e-6, 1e-3)] {
            let got = law(reading).rotational_damping(reduced_radius(ri, rj));
            let want = eta_written(reading, ri, rj);
            assert!((got / want - 1.0).abs() < 1e-14, "{reading:?} {ri} {rj}: {got} vs {want}");
        }
    }
    // for 25 µm grains the printed reading is r = 25 µm times smaller (in metres)
    let ratio = eta_written(RollTwistDamping::AsPrinted, 25e-6, 25e-6) / eta_written(RollTwistDamping::Consistent, 25e-6, 25e-6);
    assert!((ratio / (8.0 * 12.5e-6) - 1.0).abs() < 1e-12, "{ratio}");
}

#[test]
fn each_reading_creeps_at_load_over_its_eta_below_the_caps() {
    let dt = Config::default().dem.time_step_s;
    let r = 25e-6;
    for reading in [RollTwistDamping::Consistent, RollTwistDamping::AsPrinted] {
        let l = law(reading);
        let eta = eta_written(reading, r, r);
        for which in [Friction::Twisting, Friction::Rolling] {
            // the as-printed damper is 1e4 times weaker: the grain reaches its
            // creep only after ten inertial times I/η (0.3 ms twisting, 1.1 ms
            // rolling, where the consistent reading takes 30 and 110 ns)
            let time = match (reading, which) {
                (RollTwistDamping::AsPrinted, Friction::Twisting) => 4e-3,
                (RollTwistDamping::AsPrinted, _) => 1.2e-2,
                _ => 4e-6,
            };
            let (measured, expected) = creep(&l, RHO, r, which, 0.9, dt, time).unwrap();
            // expected is load/η of the law; check η is the written one, then the creep
            let load = expected * l.rotational_damping(reduced_radius(r, r));
            let want = load / eta;
            eprintln!("{reading:?} {which:?}: creep {measured:.4e} rad/s, load/η {want:.4e}");
            assert!((measured / want - 1.0).abs() < 0.01, "{reading:?} {which:?}: {measured} vs {want}");
        }
    }
}

#[test]
fn unequal_grains_feel_equal_and_opposite_moments_in_either_reading() {
    let (ri, rj) = (10e-6, 40e-6);
    for reading in [RollTwistDamping::Consistent, RollTwistDamping::AsPrinted] {
        let l = law(reading);
        let eta = eta_written(reading, ri, rj);
        let d = ri + rj - 1e-9;
        // the contact point from each centre: its share of the radii sum
        let (a_i, a_j) = (d * ri / (ri + rj), d * rj / (ri + rj));
        let base = Pair { x_i: [0.0; 3], x_j: [d, 0.0, 0.0], v_i: [0.0; 3], v_j: [0.0; 3], w_i: [0.0; 3], w_j: [0.0; 3], r_i: ri, r_j: rj };
        // a pure twist about the normal, and a pure roll (no sliding at the contact point)
        let w = 1e-3;
        for p in [Pair { w_i: [w, 0.0, 0.0], ..base }, Pair { w_i: [0.0, w, 0.0], w_j: [0.0, -w * a_i / a_j, 0.0], ..base }] {
            let res = contact(&l, &p).unwrap();
            assert!(!res.sliding_capped && !res.twisting_capped && !res.rolling_capped);
            for k in 0..3 {
                assert!(
                    (res.torque_i[k] + res.torque_j[k]).abs() <= 1e-12 * res.torque_i.iter().map(|x| x.abs()).fold(0.0, f64::max),
                    "{reading:?}: {res:?}"
                );
            }
            let w_rel = [p.w_i[0] - p.w_j[0], p.w_i[1] - p.w_j[1], p.w_i[2] - p.w_j[2]];
            let m = res.torque_i.iter().map(|x| x * x).sum::<f64>().sqrt();
            let wr = w_rel.iter().map(|x| x * x).sum::<f64>().sqrt();
            assert!((m / (eta * wr) - 1.0).abs() < 1e-9, "{reading:?}: moment {m} vs η ω {}", eta * wr);
        }
    }
}

#[test]
fn the_reading_changes_neither_the_sticking_speed_nor_an_impact() {
    let dt = Config::default().dem.time_step_s;
    let (c, p) = (law(RollTwistDamping::Consistent), law(RollTwistDamping::AsPrinted));
    // head-on: no rolling, no twisting, the same bits
    assert_eq!(sticking(&c, RHO, dt).unwrap(), sticking(&p, RHO, dt).unwrap());
    assert_eq!(restitution(&c, RHO, 1.0, dt).unwrap(), restitution(&p, RHO, 1.0, dt).unwrap());
    // oblique 1 m/s impact of unequal grains at half the radii sum (equal grains
    // spin up alike and do not roll on each other): the relative spin of an
    // impact puts rolling and twisting at their caps (2 F_adh ξ ≈ 1e-14 N m)
    // in either reading, so the outcome is the same
    let oblique = Collision {
        radius_i_m: 15e-6,
        radius_j_m: 35e-6,
        density_kg_m3: RHO,
        speed_m_s: 1.0,
        impact_parameter_m: 25e-6,
        time_step_s: dt,
        max_time_s: 2e-5,
    };
    let (oc, op) = (collide(&c, &oblique).unwrap(), collide(&p, &oblique).unwrap());
    eprintln!(
        "oblique 1 m/s: consistent e = {:.5}, KE ratio {:.5}; as-printed e = {:.5}, KE ratio {:.5}",
        oc.restitution, oc.kinetic_energy_ratio, op.restitution, op.kinetic_energy_ratio
    );
    for o in [oc, op] {
        assert!(o.kinetic_energy_ratio > 0.0 && o.kinetic_energy_ratio < 1.0, "{o:?}");
    }
    assert!((oc.restitution / op.restitution - 1.0).abs() < 1e-6 && (oc.kinetic_energy_ratio / op.kinetic_energy_ratio - 1.0).abs() < 1e-6);
}
