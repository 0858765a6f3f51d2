//! Stage 1: the building procedure of Sect. 2.3, on a small aggregate and on
//! the full draconid96 one (run these in release mode).

use dustball::aggregate::{build, mass, read_aggregate, Aggregate};
use dustball::config::{Config, MassDistribution};
use dustball::dem::contact::{effective_modulus, equilibrium_overlap, reduced_radius};
use dustball::geometry::hull::{fibonacci_directions, hull_volume, sphere_union_hull_volume};
use dustball::geometry::spheres::{components, contacts};

fn small() -> Config {
    let mut c = Config::default();
    c.aggregate.mass_kg = 1.2e-6; // ~3000 grains
    c.aggregate.porosity_tolerance = 0.004;
    c
}

fn check(cfg: &Config, agg: &Aggregate) {
    let a = &cfg.aggregate;
    let n = agg.len();
    // total mass within one grain mass of the target
    assert!((agg.total_mass() - a.mass_kg).abs() <= a.grain_mass_max_kg, "mass {}", agg.total_mass());
    // radii follow Eq. 8
    for (m, r) in agg.mass.iter().zip(&agg.radius) {
        assert!((mass::grain_radius(*m, cfg.material.grain_density_kg_m3) - r).abs() < 1e-15);
    }
    // porosity by the convex hull, measured again with a finer sphere sampling.
    // This uses the builder's own hull (an independent one, scipy's, is
    // tests/python/test_aggregate_artifact.py); what it checks on its own is
    // the builder's shortcut of sampling only the spheres that can touch the
    // hull: the hull of every sphere's points must have the same volume.
    let v = sphere_union_hull_volume(&agg.position, &agg.radius, 400).unwrap();
    let every: Vec<[f64; 3]> = agg
        .position
        .iter()
        .zip(&agg.radius)
        .flat_map(|(c, r)| fibonacci_directions(400).into_iter().map(move |u| [c[0] + r * u[0], c[1] + r * u[1], c[2] + r * u[2]]))
        .collect();
    let v_all = hull_volume(&every).unwrap();
    assert!((v / v_all - 1.0).abs() < 1e-12, "hull of the candidates {v} against the hull of all spheres {v_all}");
    let solid: f64 = agg.mass.iter().sum::<f64>() / cfg.material.grain_density_kg_m3;
    let p = 1.0 - solid / v;
    assert!((p - a.porosity).abs() < 0.005, "porosity {p}");
    assert!((p - agg.porosity).abs() < 5e-4, "reported {} vs measured {p}", agg.porosity);
    // every contact is a bond at the equilibrium overlap of Eq. 6, within 1e-6
    let e_eff = effective_modulus(cfg.material.youngs_modulus_Pa, cfg.material.poisson_ratio);
    let pairs = contacts(&agg.position, &agg.radius);
    assert!(pairs.len() >= n - 1);
    let mut worst: f64 = 0.0;
    for &(i, j, d) in &pairs {
        let rr = reduced_radius(agg.radius[i as usize], agg.radius[j as usize]);
        let eq = equilibrium_overlap(cfg.material.surface_energy_J_m2, e_eff, rr);
        worst = worst.max(((d - eq) / eq).abs());
    }
    assert!(worst < 1e-6, "worst relative deviation from Eq. 6: {worst}");
    // the contacts are exactly the builder's bonds
    let bonds: usize = agg.bonds.iter().map(|b| b.len()).sum::<usize>() / 2;
    assert_eq!(bonds, pairs.len());
    // one connected piece
    let comp = components(n, &pairs);
    assert!(comp.iter().all(|&c| c == 0), "aggregate falls apart");
    // centred on the centre of mass
    for k in 0..3 {
        let c: f64 = agg.position.iter().zip(&agg.mass).map(|(p, m)| p[k] * m).sum::<f64>() / agg.total_mass();
        assert!(c.abs() < 1e-12, "centre of mass {c}");
    }
}

/// Kolmogorov–Smirnov statistic of the grain masses against Eq. 7.
fn ks_power_law(cfg: &Config, masses: &[f64]) -> f64 {
    let a = &cfg.aggregate;
    let mut m = masses.to_vec();
    m.sort_by(f64::total_cmp);
    let n = m.len() as f64;
    let mut d: f64 = 0.0;
    for (i, x) in m.iter().enumerate() {
        let f = mass::power_law_cdf(*x, a.grain_mass_min_kg, a.grain_mass_max_kg, a.power_law_index);
        d = d.max((f - i as f64 / n).abs()).max(((i + 1) as f64 / n - f).abs());
    }
    d
}

#[test]
fn small_aggregate_has_every_property() {
    let cfg = small();
    let agg = build(&cfg, &|_, _| {}).unwrap();
    assert!(agg.len() > 2000 && agg.len() < 4000, "{} grains", agg.len());
    check(&cfg, &agg);
    let d = ks_power_law(&cfg, &agg.mass);
    let crit = 1.628 / (agg.len() as f64).sqrt(); // 1% level
    assert!(d < crit, "KS D = {d} ≥ {crit}");
}

#[test]
fn ks_test_can_fail_on_the_wrong_law() {
    // the same statistic rejects a Gaussian aggregate tested against Eq. 7
    let mut cfg = small();
    cfg.aggregate.mass_distribution = MassDistribution::Gaussian;
    let agg = build(&cfg, &|_, _| {}).unwrap();
    let d = ks_power_law(&cfg, &agg.mass);
    assert!(d > 1.628 / (agg.len() as f64).sqrt(), "KS should reject, D = {d}");
    check(&cfg, &agg);
}

#[test]
fn constant_distribution_gives_equal_grains() {
    let mut cfg = small();
    cfg.aggregate.mass_distribution = MassDistribution::Constant;
    let agg = build(&cfg, &|_, _| {}).unwrap();
    assert!(agg.mass.iter().all(|&m| m == cfg.aggregate.constant_grain_mass_kg));
    check(&cfg, &agg);
}

#[test]
fn same_seed_same_bytes_other_seed_other_aggregate() {
    let dir = std::env::temp_dir().join(format!("dustball-agg-{}", std::process::id()));
    let cfg = small();
    let a = dir.join("a");
    let b = dir.join("b");
    let c = dir.join("c");
    dustball::stage::aggregate::run(&cfg, &a, &|_, _| {}).unwrap();
    dustball::stage::aggregate::run(&cfg, &b, &|_, _| {}).unwrap();
    let mut other = cfg.clone();
    other.aggregate.seed = 7;
    dustball::stage::aggregate::run(&other, &c, &|_, _| {}).unwrap();
    let fa = std::fs::read(a.join("aggregate.parquet")).unwrap();
    let fb = std::fs::read(b.join("aggregate.parquet")).unwrap();
    let fc = std::fs::read(c.join("aggregate.parquet")).unwrap();
    assert_eq!(fa, fb, "same seed must give the same file byte for byte");
    assert_ne!(fa, fc);
    let ga = read_aggregate(&a.join("aggregate.parquet")).unwrap();
    let gc = read_aggregate(&c.join("aggregate.parquet")).unwrap();
    assert_ne!(ga.position, gc.position);
    // provenance
    let meta = ga.table.meta().unwrap();
    assert_eq!(meta.stage, "dustball-aggregate");
    assert_eq!(meta.seed, Some(1));
    assert_eq!(meta.sections, vec!["material", "aggregate"]);
    assert_eq!(meta.config_hash, cfg.section_hash(&["material", "aggregate"]));
    assert!(meta.config_toml.contains("porosity = 0.9"));
    assert!(a.join("aggregate.png").exists());
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn draconid96_full_aggregate() {
    let cfg = Config::default();
    let t0 = std::time::Instant::now();
    let agg = build(&cfg, &|_, _| {}).unwrap();
    eprintln!("draconid96: {} grains in {:.2} s", agg.len(), t0.elapsed().as_secs_f64());
    assert!(agg.len() > 30_000 && agg.len() < 40_000);
    check(&cfg, &agg);
    let d = ks_power_law(&cfg, &agg.mass);
    assert!(d < 1.628 / (agg.len() as f64).sqrt(), "KS D = {d}");
}
