//! The cheap break-up model: every grain released at once at a given height,
//! with the undecelerated meteoroid's velocity and the initial temperature.

use super::Separated;
use crate::aggregate::Grains;
use crate::config::Config;
use crate::trajectory::{entry_direction, moving_frame_axes, straight_line_distance_to_height, Earth};

/// The meteoroid follows the straight line from (0, 0, h0) at v0 until the
/// break-up height; each grain keeps its place in the aggregate (moving-frame
/// offsets rotated into the Earth-fixed frame).
pub fn release(cfg: &Config, grains: &Grains) -> Separated {
    let t = &cfg.trajectory;
    let earth = Earth::new(t);
    let s = straight_line_distance_to_height(t, &earth, cfg.entry.breakup_height_m);
    let u = entry_direction(t);
    let centre = [s * u[0], s * u[1], t.initial_height_m + s * u[2]];
    let v = t.initial_speed_m_s;
    let vel = [v * u[0], v * u[1], v * u[2]];
    let time = s / v;
    let axes = moving_frame_axes(t);
    let temp = crate::thermal::initial_temperature_K(cfg);
    let n = grains.id.len();
    let mut out = Separated::default();
    for i in 0..n {
        let q = grains.position[i];
        let mut p = centre;
        for (k, axis) in axes.iter().enumerate() {
            for d in 0..3 {
                p[d] += q[k] * axis[d];
            }
        }
        out.grain_id.push(grains.id[i]);
        out.release_time_s.push(time);
        out.position_m.push(p);
        out.velocity_m_s.push(vel);
        out.mass_kg.push(grains.mass[i]);
        out.radius_m.push(grains.radius[i]);
        out.temperature_K.push(temp);
    }
    out
}
