//! Fitting L (and τ) to a light curve: recovery from a synthetic observation
//! with a known L and 0.1 mag noise, starting a factor of 3 off.

use dustball::ablation::single::start_at;
use dustball::aggregate::mass::{grain_radius, power_law_quantile};
use dustball::config::Config;
use dustball::entry::Separated;
use dustball::fit::{fit, read_observation, synthetic_observation, write_observation};

/// 400 grains of the Draconid mass law released together at 120 km.
fn grains(cfg: &Config) -> Separated {
    let a = &cfg.aggregate;
    let mut s = Separated::default();
    for i in 0..400u32 {
        let m = power_law_quantile((i as f64 + 0.5) / 400.0, a.grain_mass_min_kg, a.grain_mass_max_kg, a.power_law_index);
        let r = grain_radius(m, cfg.material.grain_density_kg_m3);
        let g = start_at(cfg, 120e3, cfg.trajectory.initial_speed_m_s, r, dustball::thermal::environment_temperature_K(cfg));
        s.grain_id.push(i);
        s.release_time_s.push(g.time_s);
        s.position_m.push(g.position_m);
        s.velocity_m_s.push(g.velocity_m_s);
        s.mass_kg.push(m);
        s.radius_m.push(r);
        s.temperature_K.push(g.temperature_K);
    }
    s
}

#[test]
fn recovers_l_within_2_percent_from_a_factor_3_off() {
    let cfg = Config::default();
    let sep = grains(&cfg);
    let l_true = 13.7e6;
    let obs = synthetic_observation(&cfg, &sep, l_true, 0.1, 11.0, 1, 5).unwrap();
    assert!(obs.height_m.len() > 30, "{} points", obs.height_m.len());
    for guess in [l_true / 3.0, l_true * 3.0] {
        let mut c = cfg.clone();
        c.fit.initial_heat_of_ablation_J_kg = Some(guess);
        let r = fit(&c, &sep, &obs, &|_| {}).unwrap();
        let best = r.evaluations[r.best];
        eprintln!("guess {guess:e}: L = {:e} after {} evaluations, RMS {}", best.heat_of_ablation_J_kg, r.evaluations.len(), best.rms_mag);
        assert!((best.heat_of_ablation_J_kg / l_true - 1.0).abs() < 0.02, "L = {}", best.heat_of_ablation_J_kg);
        assert!(best.rms_mag < 0.15, "RMS {} for 0.1 mag noise", best.rms_mag);
        assert_eq!(best.overlap_points as usize, obs.height_m.len());
    }
}

#[test]
fn fits_tau_in_closed_form_too() {
    let mut cfg = Config::default();
    let sep = grains(&cfg);
    cfg.ablation.luminous_efficiency = 0.03; // the "truth"
    let obs = synthetic_observation(&cfg, &sep, 8e6, 0.1, 11.0, 1, 6).unwrap();
    cfg.ablation.luminous_efficiency = 0.01; // the model starts 1.2 mag off
    cfg.fit.fit_luminous_efficiency = true;
    cfg.fit.initial_heat_of_ablation_J_kg = Some(24e6);
    let r = fit(&cfg, &sep, &obs, &|_| {}).unwrap();
    let b = r.evaluations[r.best];
    assert!((b.heat_of_ablation_J_kg / 8e6 - 1.0).abs() < 0.02, "L = {}", b.heat_of_ablation_J_kg);
    assert!((b.luminous_efficiency / 0.03 - 1.0).abs() < 0.03, "tau = {}", b.luminous_efficiency);
}

#[test]
fn observation_files_round_trip_and_bad_ones_are_named() {
    let dir = std::env::temp_dir().join(format!("dustball-fit-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let p = dir.join("obs.csv");
    let obs = dustball::fit::Observation { height_m: vec![110e3, 105e3, 100e3], abs_mag: vec![6.0, 4.5, 5.5] };
    write_observation(&p, &obs, "test").unwrap();
    assert_eq!(read_observation(&p).unwrap(), obs);
    for (name, text, expect) in [
        ("header.csv", "height,mag\n1,2\n3,4\n5,6\n", "the header must be `height_km,abs_mag`"),
        ("nan.csv", "height_km,abs_mag\n100,x\n101,2\n102,3\n", "line 2: abs_mag `x` is not a finite number"),
        ("short.csv", "height_km,abs_mag\n100,1\n", "needs at least 3 observed points"),
        ("cols.csv", "height_km,abs_mag\n100,1,2\n101,1\n102,1\n", "line 2: expected 2 columns"),
        ("metres.csv", "height_km,abs_mag\n110000,6\n105000,5\n100000,6\n", "the heights look like metres"),
        ("swapped.csv", "height_km,abs_mag\n6,110\n5,105\n-1,100\n", "observed heights must lie within 0–1000 km"),
    ] {
        let f = dir.join(name);
        std::fs::write(&f, text).unwrap();
        let e = read_observation(&f).unwrap_err();
        assert_eq!(e.exit_code(), 2);
        assert!(e.to_string().contains(name) && e.to_string().contains(expect), "{e}");
    }
}

#[test]
fn a_byte_order_mark_is_accepted() {
    let dir = std::env::temp_dir().join(format!("dustball-fit-bom-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let p = dir.join("bom.csv");
    std::fs::write(&p, "\u{feff}height_km,abs_mag\n110,6\n105,4.5\n100,5.5\n").unwrap();
    assert_eq!(read_observation(&p).unwrap().height_m, vec![110e3, 105e3, 100e3]);
}

/// No observed point inside the model's light curve: the fit is refused
/// (exit 2, the file named, the model's and the observation's heights given)
/// and nothing is written — it used to return a meaningless "best" L.
#[test]
fn a_fit_without_overlap_is_refused_and_writes_nothing() {
    let cfg = Config::default();
    let sep = grains(&cfg);
    let dir = std::env::temp_dir().join(format!("dustball-fit-overlap-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let meta = dustball::io::ArtifactMeta::new("test", &cfg, &["ablation"], None);
    dustball::entry::write_separated(&dir.join("separated.parquet"), &sep, &meta).unwrap();
    // the light curve, 40 km too low: inside the accepted heights, outside the model
    let mut obs = synthetic_observation(&cfg, &sep, 13.7e6, 0.1, 11.0, 1, 5).unwrap();
    for h in obs.height_m.iter_mut() {
        *h -= 40e3;
    }
    let p = dir.join("low.csv");
    write_observation(&p, &obs, "shifted").unwrap();
    let e = dustball::stage::fit::run(&cfg, &dir, &p, &|_| {}).unwrap_err();
    assert_eq!(e.exit_code(), 2, "{e}");
    let msg = e.to_string();
    assert!(msg.contains("low.csv") && msg.contains("only 0 of") && msg.contains("fit.min_overlap_points"), "{msg}");
    assert!(!dir.join("fit.parquet").exists() && !dir.join("fit.png").exists());
}
