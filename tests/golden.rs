//! The golden reference of the coupled stage: the `small` scene's aggregate
//! flown from 158 km (0.5 s of rigid flight with its flow solutions,
//! rescalings, view factors, heat steps and rigid probes, then 0.2 ms of DEM
//! when the probe hands it over at 151.4 km, and the hand-over). Its
//! `aggregate.parquet`, `separated.parquet` and `entry_history.parquet` are
//! committed in tests/golden/small_158km/ (15 s of wall time to make). A
//! change that means to alter no physics (a refactor) must leave them
//! intact, as LAMMPS keeps a reference YAML per force style.
//!
//! Tolerance: every column but the wall times, by name, within 1e-9 of the
//! column's largest magnitude (on the machine that made them they agree bit
//! for bit; the slack is for a libm that rounds a last bit differently). A
//! column the new run has and the reference lacks is reported, not failed:
//! adding a column is allowed, and re-blessing adds it.
//!
//! A change of rounding anywhere before a renewal decision (the rotation
//! condition, the probe) moves the whole run onto another path as valid as
//! the first (other Monte Carlo noise): such a change cannot pass this test
//! and is judged against the seed-to-seed spread instead (docs/validation.md,
//! "The golden run and the coupled stage's sensitivity to round-off").
//!
//! Re-bless after a change that alters the physics on purpose, and say so in
//! the commit: `DUSTBALL_BLESS=1 cargo test --release --test golden`.

use std::path::{Path, PathBuf};

mod common;
use common::table;

const SETS: &[&str] = &["trajectory.initial_height_m=158e3", "entry.max_dem_time_s=2e-4"];
const TOLERANCE: f64 = 1e-9;

fn golden_dir() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/golden/small_158km")
}

fn run_stage(exe: &str, dir: &Path) {
    let mut c = std::process::Command::new(exe);
    c.arg("--config").arg(concat!(env!("CARGO_MANIFEST_DIR"), "/pipeline.toml")).arg("--scene").arg("small").arg("--run-dir").arg(dir);
    for s in SETS {
        c.arg("--set").arg(s);
    }
    let out = c.output().unwrap();
    assert!(out.status.success(), "{exe}: {}", String::from_utf8_lossy(&out.stderr));
}

fn compare(file: &str, new_dir: &Path) -> Vec<String> {
    let reference = table(&golden_dir().join(file));
    let new = table(&new_dir.join(file));
    let mut problems = vec![];
    for (name, want) in &reference {
        let Some((_, got)) = new.iter().find(|(n, _)| n == name) else {
            problems.push(format!("{file}: column {name} is gone"));
            continue;
        };
        if got.len() != want.len() {
            problems.push(format!("{file}: {name} has {} rows, the reference {}", got.len(), want.len()));
            continue;
        }
        let scale = want.iter().filter(|x| x.is_finite()).map(|x| x.abs()).fold(0.0, f64::max);
        let worst = got
            .iter()
            .zip(want)
            .map(|(a, b)| if a.to_bits() == b.to_bits() || (a.is_nan() && b.is_nan()) { 0.0 } else { (a - b).abs() })
            .fold(0.0, f64::max);
        if worst > TOLERANCE * scale || worst.is_nan() {
            problems.push(format!("{file}: {name} differs by {worst:e} (scale {scale:e})"));
        }
    }
    for (name, _) in &new {
        if !reference.iter().any(|(n, _)| n == name) {
            eprintln!("{file}: new column {name} (not in the reference; re-bless to add it)");
        }
    }
    problems
}

#[test]
fn the_small_scene_matches_its_golden_reference() {
    let dir = std::env::temp_dir().join(format!("dustball-golden-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    run_stage(env!("CARGO_BIN_EXE_dustball-aggregate"), &dir);
    run_stage(env!("CARGO_BIN_EXE_dustball-entry"), &dir);
    let files = ["aggregate.parquet", "separated.parquet", "entry_history.parquet"];
    if std::env::var_os("DUSTBALL_BLESS").is_some() {
        std::fs::create_dir_all(golden_dir()).unwrap();
        for f in files {
            std::fs::copy(dir.join(f), golden_dir().join(f)).unwrap();
        }
        eprintln!("blessed {}", golden_dir().display());
        return;
    }
    let problems: Vec<String> = files.iter().flat_map(|f| compare(f, &dir)).collect();
    assert!(problems.is_empty(), "the run departs from tests/golden/small_158km:\n{}", problems.join("\n"));
    let _ = std::fs::remove_dir_all(&dir);
}

/// The rigid phase carries the porosity it was last measured at (a rigid
/// rotation changes none; recomputing it at each flow solution only showed
/// the hull's discretisation, up to 3e-5 between orientations), and the DEM
/// measures it again.
#[test]
fn the_rigid_phase_carries_its_porosity() {
    let h = table(&golden_dir().join("entry_history.parquet"));
    let col = |n: &str| h.iter().find(|(c, _)| c == n).map(|(_, v)| v.clone()).unwrap();
    let (p, rigid) = (col("porosity"), col("rigid"));
    let first_dem = rigid.iter().position(|&r| r == 0.0).expect("the golden run reaches the DEM");
    assert!(first_dem > 100 && p[0] > 0.85 && p[0] < 0.95, "{first_dem} rigid rows, porosity {}", p[0]);
    assert!(p[..first_dem].iter().all(|&x| x == p[0]), "the rigid rows' porosity changed");
    assert!(p[first_dem..].iter().any(|&x| x != p[0]), "the DEM rows never measured the porosity again");
}
