//! NRLMSISE-00 as the pipeline uses it, against the 17 standard test cases of
//! the reference distribution (tests/fixtures/nrlmsise00-cases.json: outputs of
//! the C version, via the nrlmsise00 crate's fixture): all eleven outputs
//! (nine densities, two temperatures) to round-off, as docs/validation.md
//! states.

use dustball::atmosphere::evaluate_input;
use nrlmsise00::{Input, MagneticActivity, Model};

/// Relative deviation allowed: round-off of a port of the C code (the fixture
/// prints 16-17 significant digits, and the cgs-to-SI factors are exact).
const ROUND_OFF: f64 = 1e-12;

#[test]
fn standard_cases_to_round_off_in_all_eleven_outputs() {
    let text = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/tests/fixtures/nrlmsise00-cases.json")).unwrap();
    let v: serde_json::Value = serde_json::from_str(&text).unwrap();
    let model = Model::new();
    let f = |c: &serde_json::Value, k: &str| c[k].as_f64().unwrap();
    let cases = v["cases"].as_array().unwrap();
    assert_eq!(cases.len(), 17);
    let mut worst: f64 = 0.0;
    for c in cases {
        let magnetic = if c["ap_history"].is_null() {
            MagneticActivity::Daily { ap: f(c, "ap_daily") }
        } else {
            let h: Vec<f64> = c["ap_history"].as_array().unwrap().iter().map(|x| x.as_f64().unwrap()).collect();
            MagneticActivity::History { ap: h.try_into().unwrap() }
        };
        let input = Input {
            day_of_year: f(c, "day_of_year") as i32,
            seconds_of_day: f(c, "seconds_of_day"),
            altitude_km: f(c, "altitude_km"),
            latitude_deg: f(c, "latitude_deg"),
            longitude_deg: f(c, "longitude_deg"),
            local_solar_time_h: f(c, "local_solar_time_h"),
            f107_average: f(c, "f107_average"),
            f107: f(c, "f107"),
            magnetic,
        };
        let case = c["case"].as_u64().unwrap();
        let out = model.gtd7(&input);
        // the model's SI outputs (m^-3, kg m^-3) against the reference's cgs ones
        let got = [
            out.helium,
            out.atomic_oxygen,
            out.molecular_nitrogen,
            out.molecular_oxygen,
            out.argon,
            out.total_mass,
            out.hydrogen,
            out.atomic_nitrogen,
            out.anomalous_oxygen,
            out.exospheric_temperature,
            out.temperature,
        ];
        let d = c["densities"].as_array().unwrap();
        let t = c["temperatures"].as_array().unwrap();
        let reference: Vec<f64> =
            (0..9).map(|k| d[k].as_f64().unwrap() * if k == 5 { 1e3 } else { 1e6 }).chain(t.iter().map(|x| x.as_f64().unwrap())).collect();
        for (k, (&g, &r)) in got.iter().zip(&reference).enumerate() {
            let rel = if r == 0.0 { g.abs() } else { (g / r - 1.0).abs() };
            worst = worst.max(rel);
            assert!(rel < ROUND_OFF, "case {case}, output {k}: {g} against {r} (relative {rel:e})");
        }
        // the pipeline's own reading of the model is those same numbers
        let s = evaluate_input(&model, &input);
        assert_eq!(s.density_kg_m3, out.total_mass);
        assert_eq!(s.n2_number_density_m3, out.molecular_nitrogen);
        assert_eq!(s.temperature_K, out.temperature);
    }
    eprintln!("worst relative deviation over 17 cases x 11 outputs: {worst:e}");
}
