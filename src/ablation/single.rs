//! One grain on its own: the set-up and the read-outs used by the validation
//! against the independent reference and by the speed-against-error benchmark.

use super::grain::{Env, GrainModel};
use super::integrate::{integrate, GrainStart, Settings, Track};
use crate::atmosphere::AtmosphereTable;
use crate::config::Config;
use crate::error::Result;
use crate::trajectory::{entry_direction, straight_line_distance_to_height, Earth};

/// The run settings of `[ablation]` with another output interval.
pub fn settings(cfg: &Config, output_interval_s: f64) -> Settings {
    Settings { output_interval_s, ..Settings::from_config(cfg) }
}

/// A grain on the undecelerated line of `[trajectory]` at `height_m`, moving at `speed_m_s`.
pub fn start_at(cfg: &Config, height_m: f64, speed_m_s: f64, radius_m: f64, temperature_K: f64) -> GrainStart {
    let t = &cfg.trajectory;
    let earth = Earth::new(t);
    let s = straight_line_distance_to_height(t, &earth, height_m);
    let u = entry_direction(t);
    GrainStart {
        grain_id: 0,
        time_s: s / t.initial_speed_m_s,
        position_m: [s * u[0], 0.0, t.initial_height_m + s * u[2]],
        velocity_m_s: [speed_m_s * u[0], 0.0, speed_m_s * u[2]],
        radius_m,
        temperature_K,
    }
}

/// Integrates one grain with the config's model.
pub fn run(cfg: &Config, air: &AtmosphereTable, start: &GrainStart, output_interval_s: f64) -> Result<Track> {
    let model = GrainModel::new(cfg);
    let earth = Earth::new(&cfg.trajectory);
    let env = Env { model: &model, air, earth: &earth };
    integrate(&env, &settings(cfg, output_interval_s), start)
}

/// Height at which the mass first falls to `fraction` of the initial mass (linear between samples).
pub fn height_at_mass_fraction(t: &Track, fraction: f64) -> Option<f64> {
    let m0 = *t.mass_kg.first()?;
    (1..t.len()).find(|&i| t.mass_kg[i] <= fraction * m0).map(|i| {
        let (a, b) = (t.mass_kg[i - 1], t.mass_kg[i]);
        let f = (a - fraction * m0) / (a - b);
        t.height_m[i - 1] + f * (t.height_m[i] - t.height_m[i - 1])
    })
}

/// Height and value of the peak luminosity (parabola through the three samples around it).
pub fn peak(t: &Track) -> Option<(f64, f64)> {
    let k = (0..t.len()).max_by(|&a, &b| t.luminosity_W[a].total_cmp(&t.luminosity_W[b]))?;
    if k == 0 || k + 1 >= t.len() {
        return Some((t.height_m[k], t.luminosity_W[k]));
    }
    let (y1, y2, y3) = (t.luminosity_W[k - 1], t.luminosity_W[k], t.luminosity_W[k + 1]);
    let dk = 0.5 * (y1 - y3) / (y1 - 2.0 * y2 + y3);
    let j = if dk < 0.0 { k - 1 } else { k + 1 };
    let h = t.height_m[k] + dk.abs() * (t.height_m[j] - t.height_m[k]);
    let l = y2 - 0.25 * (y1 - y3) * dk;
    Some((h, l))
}
