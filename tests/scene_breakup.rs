//! The `breakup` scene end to end (issue 16): the `small` aggregate from
//! 120 km in the DEM for 6 ms, through its break-up, the hand-over of every
//! grain, the ablation and the products, by the stage binaries as `make all
//! SCENE=breakup` runs them. About a minute on 2 cores: the whole coupled path
//! through a break-up runs in every CI.

use std::path::{Path, PathBuf};

mod common;
use common::table;

fn run_stage(exe: &str, dir: &Path, extra: &[&str]) -> serde_json::Value {
    let out = std::process::Command::new(exe)
        .arg("--config")
        .arg(concat!(env!("CARGO_MANIFEST_DIR"), "/pipeline.toml"))
        .args(["--scene", "breakup", "--run-dir"])
        .arg(dir)
        .args(extra)
        .output()
        .unwrap();
    assert!(out.status.success(), "{exe}: {}", String::from_utf8_lossy(&out.stderr));
    serde_json::from_slice(&out.stdout).unwrap_or(serde_json::Value::Null)
}

fn column<'a>(t: &'a [(String, Vec<f64>)], name: &str) -> &'a [f64] {
    &t.iter().find(|(n, _)| n == name).unwrap_or_else(|| panic!("no column {name}")).1
}

#[test]
fn the_breakup_scene_runs_from_the_intact_aggregate_to_the_products() {
    let dir: PathBuf = std::env::temp_dir().join(format!("dustball-scene-breakup-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    run_stage(env!("CARGO_BIN_EXE_dustball-aggregate"), &dir, &[]);
    let entry = run_stage(env!("CARGO_BIN_EXE_dustball-entry"), &dir, &["--quiet"]);
    let c = &entry["coupled"];
    assert_eq!(c["rigid_steps"], 0, "in the DEM throughout: {c}");
    let grains = entry["grains"].as_u64().unwrap();
    assert_eq!(c["grains_handed_over"].as_u64(), Some(grains));
    assert!(c["mass_balance_error"].as_f64().unwrap().abs() < 1e-12, "{c}");

    // the break-up: from one piece to pieces of a few tens of grains
    let h = table(&dir.join("entry_history.parquet"));
    let (fragments, largest, broken) = (column(&h, "fragments"), column(&h, "largest_fragment_grains"), column(&h, "bonds_broken"));
    assert_eq!((fragments[0], largest[0]), (1.0, grains as f64), "starts intact");
    let last = fragments.len() - 1;
    // 6 ms at 120 km (docs/validation.md, eight seeds): 138 ± 10 fragments, the
    // largest 35 ± 20 grains, 1338 ± 42 bonds broken
    assert!(fragments[last] > 80.0 && largest[last] < 120.0, "not broken up: {} fragments, largest {}", fragments[last], largest[last]);
    assert!((1100.0..1600.0).contains(&broken[last]), "bonds broken {}", broken[last]);

    // every grain handed over, ablated, and seen in the light curve
    let sep = table(&dir.join("separated.parquet"));
    assert_eq!(column(&sep, "grain_id").len() as u64, grains);
    assert!(sep.iter().all(|(_, v)| v.iter().all(|x| x.is_finite())), "a non-finite value in separated.parquet");
    run_stage(env!("CARGO_BIN_EXE_dustball-ablate"), &dir, &[]);
    let lc = table(&dir.join("lightcurve.parquet"));
    let lum = column(&lc, "luminosity_W");
    assert!(lum.iter().all(|x| x.is_finite() && *x >= 0.0) && lum.iter().cloned().fold(0.0, f64::max) > 0.0);
    for f in ["deceleration.parquet", "thi_scan.parquet", "trail.parquet", "wake.parquet", "tracks.parquet"] {
        assert!(dir.join(f).exists(), "{f} missing");
    }
    let _ = std::fs::remove_dir_all(&dir);
}
