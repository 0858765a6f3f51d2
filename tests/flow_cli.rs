//! `dustball-flow` from the command line: the JSON contract, the artifact, and
//! bad input (exit 2, nothing written).

use std::path::Path;
use std::process::Command;

fn flow(dir: &Path, args: &[&str]) -> (i32, String, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_dustball-flow"))
        .arg("--config")
        .arg(concat!(env!("CARGO_MANIFEST_DIR"), "/pipeline.toml"))
        .arg("--run-dir")
        .arg(dir)
        .args(args)
        .output()
        .unwrap();
    (out.status.code().unwrap_or(-1), String::from_utf8_lossy(&out.stdout).into_owned(), String::from_utf8_lossy(&out.stderr).into_owned())
}

fn tmp(name: &str) -> std::path::PathBuf {
    let d = std::env::temp_dir().join(format!("dustball-flow-cli-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

#[test]
fn single_sphere_prints_the_contract_and_matches_the_closed_form() {
    let d = tmp("sphere");
    let (code, out, err) = flow(
        &d,
        &[
            "--sphere-radius-m",
            "25e-6",
            "--speed-m-s",
            "23730",
            "--temperature-K",
            "200",
            "--number-density-m3",
            "1e19",
            "--wall-temperature-K",
            "300",
            "--molecules",
            "400000",
        ],
    );
    assert_eq!(code, 0, "{err}");
    let j: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert_eq!(j["force_N"].as_array().unwrap().len(), 3);
    assert!(j["heat_W"].as_f64().unwrap() > 0.0);
    let cd = j["drag_coefficient"].as_f64().unwrap();
    let ch = j["heat_transfer_coefficient"].as_f64().unwrap();
    let cd0 = j["closed_form"]["drag_coefficient"].as_f64().unwrap();
    let ch0 = j["closed_form"]["heat_transfer_coefficient"].as_f64().unwrap();
    assert!((cd / cd0 - 1.0).abs() < 5e-3 && (ch / ch0 - 1.0).abs() < 5e-3, "{cd} vs {cd0}, {ch} vs {ch0}");
    assert!(d.join("grain_loads.parquet").exists());
}

#[test]
fn bad_requests_exit_2_and_write_nothing() {
    let d = tmp("bad");
    let cases: &[(&[&str], &str)] = &[
        (&["--sphere-radius-m", "1e-5", "--speed-m-s", "2e4"], "give --height-m"),
        (&["--sphere-radius-m=-1e-5", "--height-m", "1e5"], "--sphere-radius-m -0.00001: must be"),
        (&["--sphere-radius-m", "1e-5", "--height-m", "1e5", "--temperature-K", "300"], "drop --temperature-K"),
        (&["--sphere-radius-m", "1e-5", "--height-m", "nan"], "--height-m NaN"),
        (&["--height-m", "1e5"], "aggregate.parquet"),
        (&["--sphere-radius-m", "1e-5", "--height-m", "1e5", "--set", "flow.solver=\"navier-stokes\""], "flow.solver"),
    ];
    for (args, needle) in cases {
        let (code, _, err) = flow(&d, args);
        assert_eq!(code, 2, "{args:?}: {err}");
        assert!(err.contains(needle), "{args:?}: message {err:?} should name {needle:?}");
        assert!(!d.join("grain_loads.parquet").exists(), "{args:?} wrote an artifact");
    }
}
