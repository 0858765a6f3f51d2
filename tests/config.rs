//! Config fixtures: every `bad/` file is rejected with its message, exit code 2
//! and no artifact; every `good/` file loads. Also `--set`, scenes and defaults.

use dustball::config::{Config, ConfigSource};
use std::path::{Path, PathBuf};
use std::process::Command;

fn fixtures(kind: &str) -> Vec<PathBuf> {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures/config").join(kind);
    let mut v: Vec<PathBuf> = std::fs::read_dir(dir).unwrap().map(|e| e.unwrap().path()).collect();
    v.sort();
    assert!(!v.is_empty());
    v
}

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("dustball-cfg-{}-{name}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn run_stage(args: &[&str]) -> (i32, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_dustball-aggregate")).args(args).output().unwrap();
    (out.status.code().unwrap_or(-1), String::from_utf8_lossy(&out.stderr).to_string())
}

fn assert_empty(dir: &Path) {
    let left: Vec<_> = std::fs::read_dir(dir).unwrap().map(|e| e.unwrap().file_name()).collect();
    assert!(left.is_empty(), "artifacts written despite the error: {left:?}");
}

#[test]
fn every_bad_config_is_rejected_with_its_message() {
    for file in fixtures("bad") {
        let text = std::fs::read_to_string(&file).unwrap();
        let expect = text.lines().next().unwrap().strip_prefix("# expect: ").expect("first line # expect:");
        let run = tmp(file.file_stem().unwrap().to_str().unwrap());
        let (code, err) = run_stage(&["--config", file.to_str().unwrap(), "--run-dir", run.to_str().unwrap()]);
        assert_eq!(code, 2, "{}: exit code {code}, stderr {err}", file.display());
        assert!(err.contains(expect), "{}:\n expected `{expect}`\n got `{err}`", file.display());
        assert!(err.contains(file.to_str().unwrap()) || err.contains("config key"), "names the file or key: {err}");
        assert_empty(&run);
    }
}

#[test]
fn every_good_config_loads() {
    for file in fixtures("good") {
        Config::load(&ConfigSource { file: Some(file.clone()), ..Default::default() })
            .unwrap_or_else(|e| panic!("{}: {e}", file.display()));
    }
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let cfg = Config::load(&ConfigSource { file: Some(root.join("pipeline.toml")), ..Default::default() }).unwrap();
    assert_eq!(cfg, Config::default(), "pipeline.toml must be the paper's values, as Default");
    for scene in std::fs::read_dir(root.join("scenes")).unwrap() {
        let name = scene.unwrap().path().file_stem().unwrap().to_str().unwrap().to_string();
        Config::load(&ConfigSource { file: Some(root.join("pipeline.toml")), scene: Some(name.clone()), sets: vec![] })
            .unwrap_or_else(|e| panic!("scene {name}: {e}"));
    }
}

#[test]
fn defaults_are_table_1() {
    let c = Config::default();
    let m = &c.material;
    assert_eq!((m.grain_density_kg_m3, m.youngs_modulus_Pa, m.poisson_ratio, m.surface_energy_J_m2), (3000.0, 54e9, 0.17, 0.014));
    assert_eq!((m.critical_rolling_displacement_m, m.specific_heat_J_kg_K, m.conductivity_W_m_K), (3.2e-9, 1000.0, 3.0));
    assert_eq!((m.boiling_temperature_K, m.condensation_coefficient, m.atomic_mass_u), (2100.0, 0.5, 23.0));
    assert_eq!((m.heat_of_ablation_J_kg, m.emissivity), (3.5e6, 1.0));
    let a = &c.aggregate;
    assert_eq!((a.mass_kg, a.porosity, a.grain_mass_min_kg, a.grain_mass_max_kg, a.power_law_index), (1.35e-5, 0.9, 2.8e-10, 5.5e-10, 2.5));
    assert_eq!((c.trajectory.initial_height_m, c.trajectory.initial_speed_m_s, c.trajectory.cos_zenith), (200e3, 23730.0, 0.55));
    // A is the calibrated 3.26e-7 s, not the paper's 3e-7 s (docs/validation.md)
    assert_eq!((c.dem.time_step_s, c.dem.dissipation_s, c.dem.tangential_damping_kg_s), (1e-8, 3.26e-7, 2.5e-2));
    assert_eq!((c.coupling.displacement_std_threshold_m, c.coupling.density_change, c.coupling.speed_change), (50e-6, 0.05, 0.05));
    assert_eq!((c.flow.domain_size_m, c.flow.front_distance_m, c.flow.molecules), (0.1, 1e-3, 2_000_000));
}

#[test]
fn set_overrides_one_key_and_bad_sets_are_rejected() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let base = Some(root.join("pipeline.toml"));
    let c = Config::load(&ConfigSource {
        file: base.clone(),
        scene: None,
        sets: vec!["aggregate.porosity=0.8".into(), "trajectory.earth=\"flat\"".into(), "aggregate.seed=9".into()],
    })
    .unwrap();
    assert_eq!(c.aggregate.porosity, 0.8);
    assert_eq!(c.aggregate.seed, 9);
    assert_eq!(c.trajectory.earth, dustball::config::EarthModel::Flat);
    // the section hash changes with the section and only with it
    let d = Config::default();
    assert_ne!(c.section_hash(&["aggregate"]), d.section_hash(&["aggregate"]));
    assert_eq!(c.section_hash(&["material"]), d.section_hash(&["material"]));

    let cfg = root.join("pipeline.toml");
    for (set, expect) in [
        ("aggregate.porosity=1.5", "config key `aggregate.porosity` = 1.5 is not allowed"),
        ("trajectory.earth=flat", "the value must be a TOML value"),
        ("porosity=0.5", "the key must be section.key"),
        ("aggregate.porosty=0.5", "unknown config key `aggregate.porosty`"),
        ("aggregate.porosity", "expected section.key=value"),
        ("trajectory.initial_speed_m_s=1e6", "config key `trajectory.initial_speed_m_s` = 1e6 is not allowed: must be at most 75000 m/s"),
        (
            "dem.roll_twist_damping=\"printed\"",
            "`dem.roll_twist_damping`: unknown variant `printed`, expected `consistent` or `as-printed`",
        ),
    ] {
        let run = tmp(&format!("set-{}", set.len()));
        let (code, err) = run_stage(&["--config", cfg.to_str().unwrap(), "--run-dir", run.to_str().unwrap(), "--set", set]);
        assert_eq!(code, 2, "--set {set}: {err}");
        assert!(err.contains(expect), "--set {set}: expected `{expect}`, got `{err}`");
        assert_empty(&run);
    }
}

#[test]
fn missing_config_or_scene_is_named() {
    let run = tmp("missing");
    let (code, err) = run_stage(&["--config", "/nonexistent/pipeline.toml", "--run-dir", run.to_str().unwrap()]);
    assert_eq!(code, 2);
    assert!(err.contains("/nonexistent/pipeline.toml") && err.contains("cannot read"), "{err}");
    let cfg = Path::new(env!("CARGO_MANIFEST_DIR")).join("pipeline.toml");
    let (code, err) = run_stage(&["--config", cfg.to_str().unwrap(), "--scene", "no-such-scene", "--run-dir", run.to_str().unwrap()]);
    assert_eq!(code, 2);
    assert!(err.contains("scenes/no-such-scene.toml"), "{err}");
    assert!(err.contains("no scene `no-such-scene`: the scenes are: breakup, draconid96, small"), "{err}");
    assert_empty(&run);
}

/// Settings that used to run and give empty products with exit 0 are refused.
#[test]
fn a_release_below_the_end_of_the_ablation_is_refused() {
    let cfg = Path::new(env!("CARGO_MANIFEST_DIR")).join("pipeline.toml");
    let run = tmp("breakup-below");
    let (code, err) = run_stage(&[
        "--config",
        cfg.to_str().unwrap(),
        "--run-dir",
        run.to_str().unwrap(),
        "--set",
        "entry.mode=\"instant-breakup\"",
        "--set",
        "entry.breakup_height_m=50e3",
    ]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("`entry.breakup_height_m` = 50000 is not allowed: must be above ablation.min_height_m = 60000"), "{err}");
    assert_empty(&run);
}
