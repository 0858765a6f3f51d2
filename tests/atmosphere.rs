//! NRLMSISE-00 as the pipeline uses it, against the 17 standard test cases of
//! the reference distribution (tests/fixtures/nrlmsise00-cases.json: outputs of
//! the C version, via the nrlmsise00 crate's fixture), to 1 %.

use dustball::atmosphere::evaluate_input;
use nrlmsise00::{Input, MagneticActivity, Model};

#[test]
fn standard_cases_within_1_percent() {
    let text = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/tests/fixtures/nrlmsise00-cases.json")).unwrap();
    let v: serde_json::Value = serde_json::from_str(&text).unwrap();
    let model = Model::new();
    let f = |c: &serde_json::Value, k: &str| c[k].as_f64().unwrap();
    let cases = v["cases"].as_array().unwrap();
    assert_eq!(cases.len(), 17);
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
        let s = evaluate_input(&model, &input);
        let d = c["densities"].as_array().unwrap();
        // reference units: cm^-3 and g cm^-3
        let rho_ref = d[5].as_f64().unwrap() * 1e3;
        let n2_ref = d[2].as_f64().unwrap() * 1e6;
        let t_ref = c["temperatures"][1].as_f64().unwrap();
        let case = c["case"].as_u64().unwrap();
        assert!((s.density_kg_m3 / rho_ref - 1.0).abs() < 0.01, "case {case}: rho {} vs {rho_ref}", s.density_kg_m3);
        assert!((s.n2_number_density_m3 / n2_ref - 1.0).abs() < 0.01, "case {case}: n2");
        assert!((s.temperature_K / t_ref - 1.0).abs() < 0.01, "case {case}: T");
    }
}
