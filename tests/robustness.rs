//! What a new user and a reliability probe found (issue 15): every way to a
//! silently wrong result is refused with exit code 2 naming the file or key,
//! and nothing half-written or stale is left behind. One test per finding,
//! through the stage executables.

mod common;

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn bin(name: &str) -> PathBuf {
    PathBuf::from(match name {
        "dustball-aggregate" => env!("CARGO_BIN_EXE_dustball-aggregate"),
        "dustball-entry" => env!("CARGO_BIN_EXE_dustball-entry"),
        "dustball-ablate" => env!("CARGO_BIN_EXE_dustball-ablate"),
        "dustball-flow" => env!("CARGO_BIN_EXE_dustball-flow"),
        "dustball-collide" => env!("CARGO_BIN_EXE_dustball-collide"),
        other => panic!("no stage {other}"),
    })
}

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("dustball-robust-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// A small, fast scene: ~130 grains, a short coupled run in DEM, and stage 3
/// only down to 70 km.
fn small() -> impl Iterator<Item = &'static str> {
    common::SMALL_DEM_RUN.iter().copied().chain(["ablation.min_height_m=70e3"])
}

fn stage(exe: &str, dir: &Path, extra: &[&str]) -> Command {
    let mut c = Command::new(bin(exe));
    c.arg("--config").arg(concat!(env!("CARGO_MANIFEST_DIR"), "/pipeline.toml")).arg("--run-dir").arg(dir);
    for s in small() {
        c.arg("--set").arg(s);
    }
    for s in extra {
        c.arg("--set").arg(s);
    }
    c
}

fn run(exe: &str, dir: &Path, extra: &[&str]) -> Output {
    stage(exe, dir, extra).output().unwrap()
}

fn ok(out: &Output, what: &str) {
    assert!(out.status.success(), "{what} failed: {}", String::from_utf8_lossy(&out.stderr));
}

fn refused(out: &Output, needles: &[&str]) -> String {
    let err = String::from_utf8_lossy(&out.stderr).to_string();
    assert_eq!(out.status.code(), Some(2), "expected exit 2, got {:?}: {err}", out.status.code());
    for n in needles {
        assert!(err.contains(n), "message lacks {n:?}: {err}");
    }
    err
}

fn files(dir: &Path) -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(dir).unwrap().map(|e| e.unwrap().file_name().to_string_lossy().to_string()).collect();
    v.sort();
    v
}

/// A run directory with aggregate.parquet and an instant-breakup separated.parquet.
fn prepared(name: &str) -> PathBuf {
    let d = tmp(name);
    ok(&run("dustball-aggregate", &d, &[]), "aggregate");
    ok(&run("dustball-entry", &d, &["entry.mode=\"instant-breakup\"", "entry.breakup_height_m=110e3"]), "entry");
    d
}

/// A PID no process has (for a stale lock or temporary file).
fn dead_pid() -> u32 {
    (4_000_000..4_190_000).find(|p| !Path::new(&format!("/proc/{p}")).exists()).unwrap()
}

// ---------------------------------------------------------------- item 2

#[test]
fn an_aggregate_without_bonds_is_accepted_and_its_contacts_come_from_the_geometry() {
    use dustball::io::schema::{Column, TableSchema, AGGREGATE};
    let d = prepared("nobonds");
    let ours = dustball::aggregate::read_aggregate(&d.join("aggregate.parquet")).unwrap();
    assert!(!ours.bonds_from_geometry);
    // the same grains written by "another generator": no bonds column
    static COLUMNS: std::sync::OnceLock<Vec<Column>> = std::sync::OnceLock::new();
    let cols = COLUMNS.get_or_init(|| AGGREGATE.columns.iter().filter(|c| c.name != "bonds").copied().collect());
    let schema = TableSchema { file: "aggregate.parquet", frame: AGGREGATE.frame, columns: cols };
    assert_eq!(schema.columns.len(), 6);
    let user = tmp("nobonds-user");
    let meta = dustball::io::ArtifactMeta::new("another-generator", &dustball::config::Config::default(), &[], None);
    use dustball::io::ColumnData as C;
    dustball::io::write_table(
        &user.join("aggregate.parquet"),
        &schema,
        vec![
            C::U32(ours.id.clone()),
            C::F64(ours.position.iter().map(|p| p[0]).collect()),
            C::F64(ours.position.iter().map(|p| p[1]).collect()),
            C::F64(ours.position.iter().map(|p| p[2]).collect()),
            C::F64(ours.radius.clone()),
            C::F64(ours.mass.clone()),
        ],
        &meta,
    )
    .unwrap();
    let theirs = dustball::aggregate::read_aggregate(&user.join("aggregate.parquet")).unwrap();
    assert!(theirs.bonds_from_geometry);
    // the builder's bonds are the geometry's contacts (each at δ_eq > 0)
    assert_eq!(theirs.bonds, ours.bonds, "contacts from the geometry differ from the builder's bonds");
    assert!(theirs.bonds.iter().sum::<u32>() > 0);
    ok(&run("dustball-entry", &user, &["entry.mode=\"instant-breakup\"", "entry.breakup_height_m=110e3"]), "entry on a user aggregate");
    assert!(user.join("separated.parquet").exists());
}

// ---------------------------------------------------------------- item 9 (sizes, late failures, stage 2 checks)

#[test]
fn an_aggregate_too_large_or_too_dense_is_refused_before_anything_is_allocated() {
    let d = tmp("size");
    let t0 = std::time::Instant::now();
    let out = run("dustball-aggregate", &d, &["aggregate.mass_kg=1e3"]);
    refused(&out, &["aggregate.mass_kg", "grains", "GB", "aggregate.max_grains"]);
    assert!(t0.elapsed().as_secs_f64() < 5.0, "refused only after {:?}", t0.elapsed());
    let out = run("dustball-aggregate", &d, &["aggregate.porosity=0"]);
    refused(&out, &["aggregate.porosity", "[0.6, 1)"]);
    assert!(files(&d).is_empty(), "written despite the errors: {:?}", files(&d));
    // the limit is a key: raising it lets the check pass
    let mut c = dustball::config::Config::default();
    c.aggregate.mass_kg = 1e-3;
    assert!(c.validate().is_err());
    c.aggregate.max_grains = 10_000_000;
    c.validate().unwrap();
}

fn write_aggregate_rows(dir: &Path, id: Vec<u32>, x: Vec<f64>, radius: Vec<f64>, mass: Vec<f64>) {
    use dustball::io::ColumnData as C;
    let n = id.len();
    let meta = dustball::io::ArtifactMeta::new("test", &dustball::config::Config::default(), &[], None);
    dustball::io::write_table(
        &dir.join("aggregate.parquet"),
        &dustball::io::schema::AGGREGATE,
        vec![C::U32(id), C::F64(x), C::F64(vec![0.0; n]), C::F64(vec![0.0; n]), C::F64(radius), C::F64(mass), C::U32(vec![0; n])],
        &meta,
    )
    .unwrap();
}

#[test]
fn the_entry_stage_checks_aggregate_parquet_down_to_the_row() {
    let cases: &[(&str, Vec<u32>, Vec<f64>, Vec<f64>, &[&str])] = &[
        ("negative-radius", vec![0, 1], vec![5e-4, 1.0], vec![3e-5, -3e-5], &["row 1", "radius_m", "-0.00003", "> 0"]),
        ("zero-mass", vec![0, 1], vec![0.0, 1e-3], vec![3e-5, 3e-5], &["row 1", "mass_kg", "0"]),
        ("ids-out-of-order", vec![0, 7], vec![0.0, 1e-3], vec![3e-5, 3e-5], &["row 1", "grain_id", "7"]),
        ("no-rows", vec![], vec![], vec![], &["no rows"]),
    ];
    for (name, id, x, r, needles) in cases {
        let d = tmp(name);
        let n = id.len();
        let mass = if *name == "zero-mass" { vec![3e-10, 0.0] } else { vec![3e-10; n] };
        write_aggregate_rows(&d, id.clone(), x.clone(), r.clone(), mass);
        let out = run("dustball-entry", &d, &["entry.mode=\"instant-breakup\""]);
        let mut want = vec!["aggregate.parquet"];
        want.extend(needles.iter());
        refused(&out, &want);
        assert_eq!(files(&d), vec!["aggregate.parquet".to_string()], "{name}: something was written");
    }
}

// ---------------------------------------------------------------- item 7 (separated.parquet)

/// separated.parquet rewritten through arrow directly (so that NaN, negative
/// and duplicated ids can be written, as another tool could).
fn rewrite_separated(src: &Path, dst: &Path, change: impl Fn(&str, &mut Vec<f64>), grain_id: Option<Vec<i64>>, keep_meta: bool) {
    use arrow_array::{ArrayRef, Float64Array, Int64Array, RecordBatch, UInt32Array};
    use parquet::arrow::arrow_reader::ParquetRecordBatchReaderBuilder;
    let f = std::fs::File::open(src).unwrap();
    let b = ParquetRecordBatchReaderBuilder::try_new(f).unwrap();
    let kv = b.metadata().file_metadata().key_value_metadata().cloned();
    let batches: Vec<RecordBatch> = b.build().unwrap().map(|r| r.unwrap()).collect();
    let batch = arrow_select_concat(&batches);
    let mut fields = vec![];
    let mut arrays: Vec<ArrayRef> = vec![];
    for (i, field) in batch.schema().fields().iter().enumerate() {
        let name = field.name().as_str();
        let col = batch.column(i);
        if name == "grain_id" {
            if let Some(ids) = &grain_id {
                fields.push(arrow_schema::Field::new(name, arrow_schema::DataType::Int64, false));
                arrays.push(std::sync::Arc::new(Int64Array::from(ids.clone())));
                continue;
            }
            let v: Vec<u32> = col.as_any().downcast_ref::<UInt32Array>().unwrap().values().to_vec();
            fields.push(field.as_ref().clone());
            arrays.push(std::sync::Arc::new(UInt32Array::from(v)));
            continue;
        }
        let mut v: Vec<f64> = col.as_any().downcast_ref::<Float64Array>().unwrap().values().to_vec();
        change(name, &mut v);
        fields.push(field.as_ref().clone());
        arrays.push(std::sync::Arc::new(Float64Array::from(v)));
    }
    let schema = std::sync::Arc::new(arrow_schema::Schema::new(fields));
    let out = RecordBatch::try_new(schema.clone(), arrays).unwrap();
    let props = parquet::file::properties::WriterProperties::builder().set_key_value_metadata(if keep_meta { kv } else { None }).build();
    let f = std::fs::File::create(dst).unwrap();
    let mut w = parquet::arrow::ArrowWriter::try_new(f, schema, Some(props)).unwrap();
    w.write(&out).unwrap();
    w.close().unwrap();
}

fn arrow_select_concat(batches: &[arrow_array::RecordBatch]) -> arrow_array::RecordBatch {
    assert_eq!(batches.len(), 1, "the test files are one batch");
    batches[0].clone()
}

#[test]
fn bad_rows_in_separated_parquet_are_refused_naming_the_column() {
    let d = prepared("sep");
    let src = d.join("separated.parquet");
    let n = dustball::entry::read_separated(&src).unwrap().0.len();
    let ids: Vec<i64> = (0..n as i64).collect();
    let mut negative = ids.clone();
    negative[3] = -396;
    let mut duplicated = ids.clone();
    duplicated[5] = 4;
    let cases: Vec<(&str, Box<dyn Fn(&str, &mut Vec<f64>)>, Option<Vec<i64>>, Vec<&str>)> = vec![
        ("negative-id", Box::new(|_, _| {}), Some(negative), vec!["grain_id", "-396", "u32"]),
        ("duplicated-id", Box::new(|_, _| {}), Some(duplicated), vec!["grain_id", "grain 4", "rows 4 and 5"]),
        (
            "nan-x",
            Box::new(|c, v| {
                if c == "x_m" {
                    v[7] = f64::NAN
                }
            }),
            None,
            vec!["row 7", "x_m", "NaN", "finite"],
        ),
        (
            "inf-vx",
            Box::new(|c, v| {
                if c == "vx_m_s" {
                    v[2] = f64::INFINITY
                }
            }),
            None,
            vec!["row 2", "vx_m_s", "inf", "finite"],
        ),
    ];
    for (name, change, ids, needles) in cases {
        let dd = tmp(&format!("sep-{name}"));
        rewrite_separated(&src, &dd.join("separated.parquet"), change, ids, false);
        let out = run("dustball-ablate", &dd, &[]);
        let mut want = vec!["separated.parquet"];
        want.extend(needles);
        refused(&out, &want);
        assert_eq!(files(&dd), vec!["separated.parquet".to_string()], "{name}: something was written");
    }
}

#[test]
fn a_changed_value_or_flipped_bytes_never_pass_silently() {
    let d = prepared("flip");
    ok(&run("dustball-ablate", &d, &[]), "reference ablate");
    let reference = common::table(&d.join("tracks.parquet"));
    let src = d.join("separated.parquet");
    // one value changed, the file otherwise intact (metadata and checksum kept)
    let dd = tmp("flip-value");
    rewrite_separated(
        &src,
        &dd.join("separated.parquet"),
        |c, v| {
            if c == "z_m" {
                v[9] += 1.0
            }
        },
        None,
        true,
    );
    refused(&run("dustball-ablate", &dd, &[]), &["separated.parquet", "corrupt", "checksum"]);
    assert_eq!(files(&dd), vec!["separated.parquet".to_string()]);
    // single flipped bits anywhere: refused, or the values are untouched
    let bytes = std::fs::read(&src).unwrap();
    let (mut refusals, mut harmless) = (0, 0);
    let mut state = 0x9E3779B97F4A7C15u64;
    // (32 flips: how many land in the footer's metadata text, which no checksum
    // covers and no reader needs, depends on the file's layout)
    for k in 0..32 {
        state ^= state << 13;
        state ^= state >> 7;
        state ^= state << 17;
        let pos = 4 + (state % (bytes.len() as u64 - 12)) as usize;
        let mut b = bytes.clone();
        b[pos] ^= 1 << (state >> 61);
        let dd = tmp(&format!("flip-{k}"));
        std::fs::write(dd.join("separated.parquet"), &b).unwrap();
        let out = run("dustball-ablate", &dd, &[]);
        match out.status.code() {
            Some(2) => refusals += 1,
            Some(0) => {
                harmless += 1;
                let t = common::table(&dd.join("tracks.parquet"));
                assert_eq!(t, reference, "byte {pos} flipped: exit 0 with other tracks");
            }
            c => panic!("byte {pos} flipped: exit {c:?}: {}", String::from_utf8_lossy(&out.stderr)),
        }
    }
    eprintln!("{refusals} refused, {harmless} harmless (metadata text) of 32 flips");
    assert!(refusals >= 12, "only {refusals} of 32 flips refused");
}

// ---------------------------------------------------------------- item 4 (one writer, one set, no stale temporaries)

#[test]
fn a_second_writer_is_refused_naming_the_holder_and_a_dead_ones_lock_is_taken_over() {
    let d = prepared("lock");
    let lock = d.join(".dustball.lock");
    // a live holder (this test process)
    std::fs::write(&lock, format!("{} dustball-ablate 0\n", std::process::id())).unwrap();
    let out = run("dustball-ablate", &d, &[]);
    refused(&out, &["in use", "dustball-ablate", &format!("pid {}", std::process::id()), ".dustball.lock"]);
    assert!(!d.join("tracks.parquet").exists());
    // a holder that is gone (kill -9), and its temporary file
    let dead = dead_pid();
    std::fs::write(&lock, format!("{dead} dustball-ablate 0\n")).unwrap();
    let stale = d.join(format!(".tracks.parquet.tmp-{dead}"));
    std::fs::write(&stale, vec![0u8; 1000]).unwrap();
    ok(&run("dustball-ablate", &d, &[]), "ablate after a dead writer");
    assert!(!lock.exists(), "lock left behind");
    assert!(!stale.exists(), "stale temporary file left behind");
    assert!(!files(&d).iter().any(|f| f.contains(".tmp-") || f.ends_with(".incomplete")), "{:?}", files(&d));
}

#[test]
fn a_killed_stage_leaves_no_mix_of_two_runs() {
    let d = prepared("kill");
    // a first complete set of products with one luminous efficiency
    ok(&run("dustball-ablate", &d, &["ablation.luminous_efficiency=0.01"]), "first ablate");
    assert!(d.join("lightcurve.parquet").exists());
    // a second run with another, killed during its integration
    let mut child = stage("dustball-ablate", &d, &["ablation.luminous_efficiency=0.02", "ablation.rtol=1e-10"]).spawn().unwrap();
    let marker = d.join(".dustball-ablate.incomplete");
    let t0 = std::time::Instant::now();
    while !marker.exists() && t0.elapsed().as_secs_f64() < 20.0 {
        std::thread::sleep(std::time::Duration::from_millis(2));
    }
    // the old outputs are being removed once the marker is there; the
    // integration (at a tight tolerance) then runs for seconds
    std::thread::sleep(std::time::Duration::from_millis(300));
    child.kill().unwrap();
    let status = child.wait().unwrap();
    assert!(!status.success(), "the run ended before it was killed");
    assert!(marker.exists(), "the set is not marked incomplete");
    // nothing of the first run's set is left beside the second's
    for f in ["tracks.parquet", "lightcurve.parquet", "lightcurve.png", "wake.parquet"] {
        assert!(!d.join(f).exists(), "{f} of the old run survived a new one");
    }
    // the next run completes the set and clears the marker
    ok(&run("dustball-ablate", &d, &["ablation.luminous_efficiency=0.02"]), "rerun");
    assert!(!marker.exists());
    let meta = common::metadata(&d.join("lightcurve.parquet"));
    let tracks = common::metadata(&d.join("tracks.parquet"));
    assert_eq!(meta["dustball.config_hash"], tracks["dustball.config_hash"], "tracks and products from different runs");
}

// ---------------------------------------------------------------- item 5 (a fresh run clears what it owns)

#[test]
fn a_fresh_run_clears_the_outputs_of_an_earlier_one() {
    let d = tmp("fresh");
    ok(&run("dustball-aggregate", &d, &[]), "aggregate");
    ok(&run("dustball-entry", &d, &[]), "coupled entry");
    let snaps = files(&d.join("snapshots"));
    assert!(snaps.len() >= 3, "{snaps:?}");
    assert!(d.join("entry_history.parquet").exists() && d.join("temperature_cut.png").exists());
    // a shorter coupled run writes fewer snapshots: none of the old ones stay
    ok(&run("dustball-entry", &d, &["entry.snapshot_interval_s=1e-3"]), "coupled entry, fewer snapshots");
    let fewer = files(&d.join("snapshots"));
    assert!(fewer.len() < snaps.len(), "{fewer:?}");
    let hash = common::metadata(&d.join("separated.parquet"))["dustball.config_hash"].clone();
    for s in &fewer {
        assert_eq!(common::metadata(&d.join("snapshots").join(s))["dustball.config_hash"], hash, "{s} is stale");
    }
    // an instant break-up leaves nothing of the coupled run
    ok(&run("dustball-entry", &d, &["entry.mode=\"instant-breakup\"", "entry.breakup_height_m=110e3"]), "instant break-up");
    assert!(files(&d.join("snapshots")).is_empty());
    for f in ["entry_history.parquet", "entry_checkpoint.bin", "rotation_vs_height.png", "temperature_cut.png", "grain_density.png"] {
        assert!(!d.join(f).exists(), "{f} survived an instant-breakup run");
    }
}

// ---------------------------------------------------------------- items 6 and 11 (resume, Ctrl-C)

#[test]
fn ctrl_c_checkpoints_and_resume_checks_every_input_and_names_a_changed_key() {
    let d = tmp("resume");
    ok(&run("dustball-aggregate", &d, &[]), "aggregate");
    // (a DEM phase long enough to be still running when the Ctrl-C comes: 3e-3 s
    // of flight took ~20 s at first, under 1 s since the creep step of 1e-7 s)
    let slow = ["entry.max_dem_time_s=2e-2", "entry.snapshot_interval_s=1"];
    let child =
        stage("dustball-entry", &d, &slow).stdout(std::process::Stdio::null()).stderr(std::process::Stdio::piped()).spawn().unwrap();
    // Ctrl-C once the stage runs; the handler is in place within ms
    std::thread::sleep(std::time::Duration::from_millis(1500));
    let pid = child.id().to_string();
    assert!(Command::new("kill").args(["-INT", &pid]).status().unwrap().success());
    let out = child.wait_with_output().unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(130), "{err}");
    assert!(err.contains("checkpoint written") && err.contains("--resume"), "{err}");
    assert!(d.join("entry_checkpoint.bin").exists());
    assert!(d.join(".dustball-entry.incomplete").exists());
    assert!(!d.join(".dustball.lock").exists(), "lock left behind after Ctrl-C");
    // a changed key is named, with both values
    let out = stage("dustball-entry", &d, &[slow[0], slow[1], "entry.min_height_m=121e3"]).arg("--resume").output().unwrap();
    refused(&out, &["entry_checkpoint.bin", "entry.min_height_m", "120000.0 → 121000.0"]);
    // another aggregate (other seed) is refused too
    let agg = std::fs::read(d.join("aggregate.parquet")).unwrap();
    ok(&run("dustball-aggregate", &d, &["aggregate.seed=5"]), "aggregate, other seed");
    let out = stage("dustball-entry", &d, &slow).arg("--resume").output().unwrap();
    refused(&out, &["aggregate.parquet", "another"]);
    // the original aggregate back: the resume completes
    std::fs::write(d.join("aggregate.parquet"), agg).unwrap();
    let out = stage("dustball-entry", &d, &slow).arg("--resume").output().unwrap();
    ok(&out, "resume");
    assert!(d.join("separated.parquet").exists());
    assert!(!d.join(".dustball-entry.incomplete").exists());
}

// ---------------------------------------------------------------- item 8 (settings that gave wrong results with exit 0)

#[test]
fn settings_that_gave_empty_or_wrong_results_are_refused() {
    let d = tmp("settings");
    // a DEM step longer than the collision: it used to report "restitution 1.0"
    let out = Command::new(bin("dustball-collide"))
        .args(["--diameter-m", "30e-6", "--speed-m-s", "1", "--set", "dem.time_step_s=1e-3"])
        .output()
        .unwrap();
    refused(&out, &["dem.time_step_s", "0.001", "must be at most", "deepest overlap"]);
    assert!(out.stdout.is_empty(), "a result was printed: {}", String::from_utf8_lossy(&out.stdout));
    // a meteoroid faster than any bound to the Sun: no tracks at all
    refused(&run("dustball-aggregate", &d, &["trajectory.initial_speed_m_s=1e6"]), &["trajectory.initial_speed_m_s", "75000 m/s"]);
    // a break-up below the end of the ablation: empty products
    refused(
        &run("dustball-entry", &d, &["entry.mode=\"instant-breakup\"", "entry.breakup_height_m=50e3"]),
        &["entry.breakup_height_m", "ablation.min_height_m"],
    );
    assert!(files(&d).is_empty(), "{:?}", files(&d));
}

// ---------------------------------------------------------------- item 10 (colour pictures)

/// The RGB pixels of a PNG.
fn png(path: &Path) -> (u32, u32, Vec<u8>) {
    let dec = png::Decoder::new(std::io::BufReader::new(std::fs::File::open(path).unwrap()));
    let mut r = dec.read_info().unwrap();
    let mut buf = vec![0; r.output_buffer_size().unwrap()];
    let info = r.next_frame(&mut buf).unwrap();
    assert_eq!(info.color_type, png::ColorType::Rgb, "{}", path.display());
    (info.width, info.height, buf)
}

/// A colour bar in the right-hand 130 px: a column whose colours run through
/// the colour map from t = 0 (bottom) to 1 (top), and dark label text (tick
/// numbers and the unit) to its right.
fn assert_colour_bar(path: &Path) {
    use dustball::plot::raster::colormap;
    let (w, h, px) = png(path);
    let at = |x: u32, y: u32| {
        let i = ((y * w + x) * 3) as usize;
        [px[i], px[i + 1], px[i + 2]]
    };
    let near = |a: [u8; 3], b: [u8; 3]| a.iter().zip(&b).all(|(x, y)| (*x as i32 - *y as i32).abs() <= 6);
    let (bottom, top) = (colormap(0.0), colormap(1.0));
    let column = (w - 130..w).find(|&x| {
        let col: Vec<[u8; 3]> = (0..h).map(|y| at(x, y)).collect();
        col.iter().any(|&c| near(c, top)) && col.iter().any(|&c| near(c, bottom))
    });
    let x = column.unwrap_or_else(|| panic!("{}: no colour bar in the right-hand 130 px", path.display()));
    let y_top = (0..h).find(|&y| near(at(x, y), top)).unwrap();
    let y_bottom = (0..h).rev().find(|&y| near(at(x, y), bottom)).unwrap();
    assert!(y_bottom > y_top + h / 3, "{}: the bar is not from t = 0 at the bottom to 1 at the top", path.display());
    let dark = (x + 1..w).flat_map(|xx| (0..h).map(move |y| (xx, y))).filter(|&(xx, y)| at(xx, y).iter().all(|&c| c < 90)).count();
    assert!(dark > 200, "{}: no labels beside the colour bar ({dark} dark pixels)", path.display());
    // axes: dark pixels in the left-hand 80 px (tick labels and the axis title)
    let axes = (0..80).flat_map(|xx| (0..h).map(move |y| (xx, y))).filter(|&(xx, y)| at(xx, y).iter().all(|&c| c < 90)).count();
    assert!(axes > 200, "{}: no axis labels ({axes} dark pixels)", path.display());
}

#[test]
fn every_colour_picture_has_a_labelled_colour_bar_and_axes() {
    let d = tmp("pictures");
    ok(&run("dustball-aggregate", &d, &[]), "aggregate");
    ok(&run("dustball-entry", &d, &[]), "entry");
    ok(&run("dustball-ablate", &d, &[]), "ablate");
    let out = Command::new(bin("dustball-flow"))
        .arg("--config")
        .arg(concat!(env!("CARGO_MANIFEST_DIR"), "/pipeline.toml"))
        .arg("--run-dir")
        .arg(&d)
        .args(["--set", "flow.molecules=20000", "--height-m", "120e3"])
        .output()
        .unwrap();
    ok(&out, "flow");
    for f in ["temperature_cut.png", "grain_density.png", "thi_scan.png", "grain_heat.png"] {
        assert_colour_bar(&d.join(f));
    }
}
