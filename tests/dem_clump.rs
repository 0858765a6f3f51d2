//! Rigid clumps inside the DEM (issue 19): conservation through forming and
//! dissolving, an impact on a clump, a clump split and re-formed under a
//! steady load, a clump whose every bond is loaded past its caps at once.
//! Each against the same scene in the DEM alone.

use dustball::config::Config;
use dustball::dem::contact::ringl_urbassek::ContactLaw;
use dustball::dem::contact::{equilibrium_overlap, reduced_radius};
use dustball::dem::system::{Dem, Grains};

const R: f64 = 30e-6;
const DT: f64 = 5e-9;

fn law() -> ContactLaw {
    ContactLaw::new(&Config::default())
}

/// A cubic lattice of `k`³ bonded grains at the equilibrium distance, at rest.
fn lattice(k: usize) -> Grains {
    let l = law();
    let d = 2.0 * R - equilibrium_overlap(l.surface_energy, l.effective_modulus, reduced_radius(R, R));
    let mut x = vec![];
    for a in 0..k {
        for b in 0..k {
            for c in 0..k {
                x.push([a as f64 * d, b as f64 * d, c as f64 * d]);
            }
        }
    }
    let n = x.len();
    Grains::new(x, vec![R; n], 3000.0)
}

fn momentum(g: &Grains) -> [f64; 3] {
    let mut p = [0.0; 3];
    for i in 0..g.len() {
        for k in 0..3 {
            p[k] += g.mass[i] * g.velocity[i][k];
        }
    }
    p
}

fn kinetic(g: &Grains) -> f64 {
    (0..g.len())
        .map(|i| {
            let v2: f64 = g.velocity[i].iter().map(|v| v * v).sum();
            let w2: f64 = g.angular_velocity[i].iter().map(|v| v * v).sum();
            0.5 * g.mass[i] * v2 + 0.2 * g.mass[i] * R * R * w2
        })
        .sum()
}

fn max_distance(a: &Grains, b: &Grains) -> f64 {
    (0..a.len()).map(|i| dustball::geometry::vec3::distance(a.position[i], b.position[i])).fold(0.0, f64::max)
}

/// The lattice spinning rigidly at `w` about z through its centre, moving at `v`.
fn spinning(k: usize, v: [f64; 3], w: f64) -> Grains {
    let mut g = lattice(k);
    let c = g.position[g.len() / 2];
    for i in 0..g.len() {
        let r = [g.position[i][0] - c[0], g.position[i][1] - c[1], 0.0];
        g.velocity[i] = [v[0] - w * r[1], v[1] + w * r[0], v[2]];
        g.angular_velocity[i] = [0.0, 0.0, w];
    }
    g
}

#[test]
fn forming_and_dissolving_a_clump_keeps_momentum_and_angular_momentum() {
    // one damper sweep, and two (the second pass takes back and re-solves the
    // impulses a clump's grains gave their clump), and one warm-started (the
    // pairs on the clump's grains left out of the warm start)
    let cold = ContactLaw { damper_warm_start: false, ..law() };
    for l in [cold, ContactLaw { damper_sweeps: 2, ..cold }, ContactLaw { damper_warm_start: true, ..law() }] {
        forming_and_dissolving_a_clump_keeps_momentum_and_angular_momentum_with(l);
    }
}

fn forming_and_dissolving_a_clump_keeps_momentum_and_angular_momentum_with(l: ContactLaw) {
    // a spinning 27-grain lattice with a grain bonded to one face, moving
    // against it: the clump takes the face's contact forces and dampers
    let mut g = spinning(3, [0.1, 0.0, 0.0], 100.0);
    let top = g.position[g.len() - 1];
    let d = 2.0 * R - equilibrium_overlap(l.surface_energy, l.effective_modulus, reduced_radius(R, R));
    let mut x = g.position.clone();
    x.push([top[0] + d, top[1], top[2]]);
    let mut h = Grains::new(x, vec![R; 28], 3000.0);
    h.velocity[..27].copy_from_slice(&g.velocity);
    h.angular_velocity[..27].copy_from_slice(&g.angular_velocity);
    h.velocity[27] = [0.0, 0.02, -0.03];
    g = h;
    let (p0, l0) = (momentum(&g), g.angular_momentum());
    let scale_p: f64 = g.mass.iter().sum::<f64>() * 0.1;
    let scale_l = scale_p * 3.0 * R;
    let mut dem = Dem::new(l, g, DT, 0.17);
    let members: Vec<usize> = (0..27).collect();
    dem.form_clump(&members);
    assert_eq!(dem.clumps().len(), 1);
    assert_eq!(dem.clumped_grains(), 27);
    // the clump's bonds are still bonds
    assert_eq!(dem.counters.bonds, 55);
    assert_eq!(dem.contacts().len(), 55);
    let (p1, l1) = (momentum(&dem.grains), dem.grains.angular_momentum());
    dem.run(2000).unwrap();
    let (p2, l2) = (momentum(&dem.grains), dem.grains.angular_momentum());
    dem.dissolve_clumps();
    assert!(dem.clumps().is_empty());
    dem.run(1000).unwrap();
    let (p3, l3) = (momentum(&dem.grains), dem.grains.angular_momentum());
    for (p, l, when) in [(p1, l1, "formed"), (p2, l2, "after 2000 steps"), (p3, l3, "dissolved, 1000 steps later")] {
        for k in 0..3 {
            assert!((p[k] - p0[k]).abs() < 1e-12 * scale_p, "momentum {k} {when}: {} -> {}", p0[k], p[k]);
            assert!((l[k] - l0[k]).abs() < 1e-11 * scale_l, "angular momentum {k} {when}: {} -> {}", l0[k], l[k]);
        }
    }
    let k = dem.counters;
    assert_eq!(k.bonds + k.bonds_broken, 55 + k.bonds_formed, "{k:?}");
}

#[test]
fn a_clump_hit_by_a_grain_at_1_m_s_dissolves_and_the_impact_is_the_dems() {
    let lat = lattice(3);
    let c = lat.position[13];
    let mut x = lat.position.clone();
    // a grain 0.1 µm off the face x = max, heading in at 1 m/s
    let face = lat.position[26];
    x.push([face[0] + 2.0 * R + 1e-7, c[1], face[2] - 0.3 * R]);
    let mut g = Grains::new(x, vec![R; 28], 3000.0);
    g.velocity[27] = [-1.0, 0.0, 0.0];
    let mut reference = Dem::new(law(), g.clone(), DT, 0.17);
    let mut dem = Dem::new(law(), g, DT, 0.17);
    dem.form_clump(&(0..27).collect::<Vec<_>>());
    // ~150 steps to contact, the impact resolved over ~100 steps, then the lattice's response
    let (mut dissolved_at, mut contact_at) = (None, None);
    for step in 0..4000 {
        reference.step().unwrap();
        dem.step().unwrap();
        if dissolved_at.is_none() && dem.clumps().is_empty() {
            dissolved_at = Some(step);
        }
        let c = reference.counters;
        if contact_at.is_none() && c.subcritical_collisions + c.supercritical_collisions > 0 {
            contact_at = Some(step);
        }
    }
    let at = dissolved_at.expect("the impact dissolves the clump");
    let contact = contact_at.expect("an impact");
    assert!(at < contact && at + 3 >= contact, "dissolved at step {at}, just before the first contact at {contact}");
    assert_eq!(dem.clumps_dissolved, 1);
    let (a, b) = (dem.counters, reference.counters);
    assert_eq!(
        (a.bonds, a.bonds_formed, a.bonds_broken, a.subcritical_collisions, a.supercritical_collisions),
        (b.bonds, b.bonds_formed, b.bonds_broken, b.subcritical_collisions, b.supercritical_collisions),
        "{a:?} against {b:?}"
    );
    // dissolved before the contact: the impact is the DEM's (the clump's rest was the DEM's rest)
    let moved = max_distance(&reference.grains, &lattice_and(&reference.grains));
    let err = max_distance(&dem.grains, &reference.grains);
    assert!(err < 1e-9 * moved, "clump against DEM: {err:e} m (the grains moved {moved:e} m)");
    let p_ref = momentum(&reference.grains);
    let p = momentum(&dem.grains);
    assert!((p[0] - p_ref[0]).abs() < 1e-12 * dem.grains.mass[27]);
}

/// The start positions of the impact scene (to measure how far things moved).
fn lattice_and(g: &Grains) -> Grains {
    let lat = lattice(3);
    let c = lat.position[13];
    let face = lat.position[26];
    let mut x = lat.position.clone();
    x.push([face[0] + 2.0 * R + 1e-7, c[1], face[2] - 0.3 * R]);
    let mut h = g.clone();
    h.position = x;
    h
}

#[test]
fn a_clump_split_and_reformed_eight_times_under_a_steady_load_stays_with_the_dem() {
    // spinning at 300 rad/s under a uniform acceleration of 1e4 m/s²: the
    // DEM's bonds carry the centripetal forces elastically, the clump's rigidly
    let mut g = spinning(3, [0.0; 3], 300.0);
    for i in 0..g.len() {
        g.external_force[i] = [1e4 * g.mass[i], -5e3 * g.mass[i], 0.0];
    }
    let mut reference = Dem::new(law(), g.clone(), DT, 0.17);
    let mut dem = Dem::new(law(), g, DT, 0.17);
    let all: Vec<usize> = (0..27).collect();
    for _ in 0..8 {
        dem.form_clump(&all);
        dem.run(500).unwrap();
        assert_eq!(dem.clumps().len(), 1, "a steady load keeps it");
        dem.dissolve_clumps();
        dem.run(500).unwrap();
        reference.run(1000).unwrap();
    }
    // the centre of mass follows the load exactly in both
    let com = |g: &Grains| {
        let m: f64 = g.mass.iter().sum();
        [0, 1, 2].map(|k| (0..g.len()).map(|i| g.mass[i] * g.position[i][k]).sum::<f64>() / m)
    };
    let (a, b) = (com(&dem.grains), com(&reference.grains));
    let travel = dustball::geometry::vec3::distance(a, com(&lattice(3)));
    assert!(dustball::geometry::vec3::distance(a, b) < 1e-9 * travel, "{a:?} against {b:?}");
    // the grains within a small fraction of the rotation's travel (8e-6 s × 300 rad/s × d)
    let err = max_distance(&dem.grains, &reference.grains);
    assert!(err < 1e-3 * R, "{err:e} m");
    // no energy gained: the kinetic energy is the work of the load on the centre of mass
    let (k, k_ref) = (kinetic(&dem.grains), kinetic(&reference.grains));
    assert!((k - k_ref).abs() < 1e-6 * k_ref, "kinetic energy {k:e} J against the DEM's {k_ref:e} J");
    assert_eq!(dem.counters.bonds, 54);
    assert_eq!(dem.counters.bonds_broken, 0);
}

#[test]
fn loading_every_bond_past_its_caps_at_once_dissolves_the_clump_at_the_first_step() {
    // with the cold damper sweep to the count; warm-started, the dissolved clump's
    // first sweep is cold (its pairs were left out of the warm start) where the
    // reference's is warm: the same to within the sweep's error
    for warm in [false, true] {
        dissolves_at_the_first_step_with(ContactLaw { damper_warm_start: warm, ..law() });
    }
}

fn dissolves_at_the_first_step_with(l: ContactLaw) {
    let g = lattice(3);
    let mut dem = Dem::new(l, g.clone(), DT, 0.17);
    dem.form_clump(&(0..27).collect::<Vec<_>>());
    // then shear it: the face x = 0 pulled along +y, the face x = max along −y
    let (lo, hi) = (g.position[0][0], g.position[26][0]);
    for i in 0..27 {
        let x = g.position[i][0];
        let f = if x == lo {
            1e-5
        } else if x == hi {
            -1e-5
        } else {
            0.0
        };
        dem.grains.external_force[i] = [0.0, f, 0.0];
    }
    dem.step().unwrap();
    assert!(dem.clumps().is_empty(), "the shear is far above the caps: the clump dissolves");
    assert_eq!(dem.clumps_dissolved, 1);
    // and from there the DEM's own yield: as a DEM that never was a clump
    let mut reference = Dem::new(l, g, DT, 0.17);
    reference.grains.external_force = dem.grains.external_force.clone();
    reference.step().unwrap();
    dem.run(200).unwrap();
    reference.run(200).unwrap();
    assert!(dem.counters.yielding_contacts > 0);
    let (y, y_ref) = (dem.counters.yielding_contacts as i64, reference.counters.yielding_contacts as i64);
    if l.damper_warm_start {
        assert!((y - y_ref).abs() <= 2, "yielding {y} against {y_ref}");
    } else {
        assert_eq!(y, y_ref);
    }
    // one step rigid under the shear: ½ (F/m) dt² ~ 4e-13 m against the 1.5e-8 m it moves in 201 steps
    let moved = max_distance(&reference.grains, &lattice(3));
    let err = max_distance(&dem.grains, &reference.grains);
    assert!(err < 1e-3 * moved, "{err:e} m, moved {moved:e} m");
}
