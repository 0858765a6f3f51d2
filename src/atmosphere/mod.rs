//! The atmosphere (Sect. 3.1.2): NRLMSISE-00 (Picone et al. 2002) through the
//! `nrlmsise00` crate, evaluated once per height on a fine grid and
//! interpolated (linear in ln ρ, ln n_N2 and T).

use crate::config;
use crate::error::{Error, Result};
use nrlmsise00::{Input, MagneticActivity, Model};

/// The atmosphere at one point.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AirState {
    /// Total mass density ρ_a (kg m⁻³).
    pub density_kg_m3: f64,
    /// N2 number density (m⁻³).
    pub n2_number_density_m3: f64,
    /// Temperature (K).
    pub temperature_K: f64,
}

/// NRLMSISE-00 at a height above the configured site and time (no table).
pub fn nrlmsise00(cfg: &config::Atmosphere, height_m: f64) -> Result<AirState> {
    let t = crate::time::parse_utc(&cfg.date_utc)
        .ok_or_else(|| Error::value("atmosphere.date_utc", &cfg.date_utc, "must be an RFC 3339 UTC time"))?;
    let model = Model::new();
    Ok(evaluate(&model, cfg, t, height_m))
}

/// NRLMSISE-00 (gtd7) for a fully specified model input, in SI units.
pub fn evaluate_input(model: &Model, input: &Input<f64>) -> AirState {
    let out = model.gtd7(input);
    AirState { density_kg_m3: out.total_mass, n2_number_density_m3: out.molecular_nitrogen, temperature_K: out.temperature }
}

fn evaluate(model: &Model, cfg: &config::Atmosphere, t: crate::time::UtcTime, height_m: f64) -> AirState {
    let input = Input::consistent(
        t.day_of_year as i32,
        t.seconds_of_day,
        height_m / 1e3,
        cfg.latitude_deg,
        cfg.longitude_deg,
        cfg.f107a,
        cfg.f107,
        MagneticActivity::Daily { ap: cfg.ap },
    );
    evaluate_input(model, &input)
}

/// NRLMSISE-00 tabulated on a uniform height grid.
#[derive(Debug, Clone)]
pub struct AtmosphereTable {
    pub min_height_m: f64,
    pub step_m: f64,
    ln_density: Vec<f64>,
    ln_n2: Vec<f64>,
    temperature: Vec<f64>,
}

impl AtmosphereTable {
    /// Default grid: 0–1000 km every 50 m (20,001 model evaluations). Relative
    /// error of ρ against the model: below 1e-4 except within one step of the
    /// model's own jump at 72.5 km.
    pub fn new(cfg: &config::Atmosphere) -> Result<Self> {
        Self::with_grid(cfg, 0.0, 1000e3, 50.0)
    }

    pub fn with_grid(cfg: &config::Atmosphere, min_m: f64, max_m: f64, step_m: f64) -> Result<Self> {
        let t = crate::time::parse_utc(&cfg.date_utc)
            .ok_or_else(|| Error::value("atmosphere.date_utc", &cfg.date_utc, "must be an RFC 3339 UTC time"))?;
        let model = Model::new();
        let n = ((max_m - min_m) / step_m).round() as usize + 1;
        let mut ln_density = Vec::with_capacity(n);
        let mut ln_n2 = Vec::with_capacity(n);
        let mut temperature = Vec::with_capacity(n);
        for i in 0..n {
            let s = evaluate(&model, cfg, t, min_m + i as f64 * step_m);
            if !(s.density_kg_m3 > 0.0 && s.n2_number_density_m3 > 0.0 && s.temperature_K > 0.0) {
                return Err(Error::Numerical(format!("NRLMSISE-00 gave a non-positive state at {} m: {s:?}", min_m + i as f64 * step_m)));
            }
            ln_density.push(s.density_kg_m3.ln());
            ln_n2.push(s.n2_number_density_m3.ln());
            temperature.push(s.temperature_K);
        }
        Ok(AtmosphereTable { min_height_m: min_m, step_m, ln_density, ln_n2, temperature })
    }

    #[inline]
    fn locate(&self, h: f64) -> (usize, f64) {
        let x = ((h - self.min_height_m) / self.step_m).max(0.0);
        let i = (x as usize).min(self.ln_density.len() - 2);
        (i, x - i as f64) // f > 1 above the table: ln-linear extrapolation
    }

    /// ρ_a (kg m⁻³). Above the table it falls on with the last scale height;
    /// below it, it is held at the lowest value.
    #[inline]
    pub fn density(&self, h: f64) -> f64 {
        let (i, f) = self.locate(h);
        (self.ln_density[i] + f * (self.ln_density[i + 1] - self.ln_density[i])).exp()
    }

    pub fn state(&self, h: f64) -> AirState {
        let (i, f) = self.locate(h);
        let lerp = |v: &[f64]| v[i] + f * (v[i + 1] - v[i]);
        AirState {
            density_kg_m3: lerp(&self.ln_density).exp(),
            n2_number_density_m3: lerp(&self.ln_n2).exp(),
            temperature_K: lerp(&self.temperature),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn table_interpolation_matches_the_model() {
        let cfg = config::Atmosphere::default();
        let table = AtmosphereTable::with_grid(&cfg, 60e3, 300e3, 50.0).unwrap();
        let mut worst: f64 = 0.0;
        for k in 0..500 {
            let h = 70e3 + 229.7 * k as f64 + 13.0;
            let exact = nrlmsise00(&cfg, h).unwrap();
            let s = table.state(h);
            let e = (s.density_kg_m3 / exact.density_kg_m3 - 1.0).abs();
            if (h - 72.5e3).abs() < 100.0 {
                // NRLMSISE-00 itself jumps at 72.5 km; the table smears the jump over one step
                assert!(e < 3e-3, "at the 72.5 km jump: {e}");
            } else {
                worst = worst.max(e);
            }
        }
        assert!(worst < 1e-4, "table error {worst}");
    }

    #[test]
    fn density_falls_with_height() {
        let table = AtmosphereTable::new(&config::Atmosphere::default()).unwrap();
        let mut last = f64::INFINITY;
        for h in (80..400).map(|k| k as f64 * 1e3) {
            let d = table.density(h);
            assert!(d < last && d > 0.0);
            last = d;
        }
        // beyond the table: continued, never NaN
        assert!(table.density(2000e3).is_finite() && table.density(-10.0) > 0.0);
    }
}
