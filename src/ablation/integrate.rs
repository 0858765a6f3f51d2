//! The stiff-stable adaptive integrator of a separated grain.
//!
//! ROS2 (Verwer, Spee, Blom & Hundsdorfer 1999, SIAM J. Sci. Comput. 20), a
//! two-stage, second-order, L-stable Rosenbrock W-method: order 2 holds for any
//! approximation W of the Jacobian, so W carries only the stiff (r, T) block
//! (radiation and ablation cooling, whose time scale falls with the radius) and
//! the trajectory and the energy quadratures are treated explicitly (the
//! scheme reduces to Heun's method there). The embedded first-order solution
//! gives the error estimate for step-size control; outputs on the common time
//! grid come from cubic Hermite interpolation between accepted steps.

use super::grain::{luminosity, rhs, Env, N, NS, Q_ABL, Q_CONV, Q_DRAG, Q_GRAV, Q_LIGHT, Q_RAD, Q_VAP_KIN, Q_VAP_TH, R, T};
use crate::error::{Error, Result};

const GAMMA: f64 = 1.0 + std::f64::consts::FRAC_1_SQRT_2;

/// Where and how a grain starts.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GrainStart {
    pub grain_id: u32,
    pub time_s: f64,
    pub position_m: [f64; 3],
    pub velocity_m_s: [f64; 3],
    pub radius_m: f64,
    pub temperature_K: f64,
}

/// Settings common to all grains of a run.
#[derive(Debug, Clone, Copy)]
pub struct Settings {
    pub rtol: f64,
    pub output_interval_s: f64,
    pub final_mass_fraction: f64,
    pub min_height_m: f64,
    pub max_time_s: f64,
    /// A grain slower than this has stopped ablating for good (m/s).
    pub min_speed_m_s: f64,
    /// After its peak, a decelerating grain fainter than this fraction of its
    /// peak luminosity has faded for good.
    pub end_luminosity_fraction: f64,
    /// Origin and direction of `distance_m` (the start point and v̂0).
    pub track_origin_m: [f64; 3],
    pub track_direction: [f64; 3],
}

impl Settings {
    /// The settings of `[ablation]`; `distance_m` runs from (0, 0, h0) along v̂0.
    pub fn from_config(cfg: &crate::Config) -> Self {
        let a = &cfg.ablation;
        Settings {
            rtol: a.rtol,
            output_interval_s: a.output_interval_s,
            final_mass_fraction: a.final_mass_fraction,
            min_height_m: a.min_height_m,
            max_time_s: a.max_time_s,
            min_speed_m_s: a.min_speed_m_s,
            end_luminosity_fraction: a.end_luminosity_fraction,
            track_origin_m: [0.0, 0.0, cfg.trajectory.initial_height_m],
            track_direction: crate::trajectory::entry_direction(&cfg.trajectory),
        }
    }
}

/// Why a grain's integration ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum EndReason {
    /// Mass fell below `final_mass_fraction` of the initial mass.
    Ablated,
    /// Height fell below `min_height_m`.
    MinHeight,
    /// `max_time_s` reached.
    MaxTime,
    /// Slower than `min_speed_m_s`: drag has stopped it before full ablation.
    Decelerated,
    /// Past its peak, decelerated and fainter than `end_luminosity_fraction` of the peak.
    Faded,
}

/// Energy budget of one grain (J), see docs/model.md.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Budget {
    pub kinetic_start: f64,
    pub kinetic_end: f64,
    pub thermal_start: f64,
    pub thermal_end: f64,
    pub drag_work: f64,
    pub gravity_work: f64,
    pub convective_heat: f64,
    pub radiated: f64,
    pub ablation_heat: f64,
    pub vapour_kinetic: f64,
    pub vapour_thermal: f64,
    pub light: f64,
}

impl Budget {
    /// Relative residual of ΔE_kin = W_grav − W_drag − E_vap,kin.
    pub fn mechanical_residual(&self) -> f64 {
        let lhs = self.kinetic_end - self.kinetic_start;
        let rhs = self.gravity_work - self.drag_work - self.vapour_kinetic;
        let scale = self.drag_work + self.vapour_kinetic + self.gravity_work.abs() + 1e-300;
        (lhs - rhs).abs() / scale
    }
    /// Relative residual of ΔE_th = Q_conv − Q_rad − Q_abl − E_vap,th.
    pub fn thermal_residual(&self) -> f64 {
        let lhs = self.thermal_end - self.thermal_start;
        let rhs = self.convective_heat - self.radiated - self.ablation_heat - self.vapour_thermal;
        let scale = self.convective_heat + self.radiated.abs() + self.ablation_heat + self.vapour_thermal + 1e-300;
        (lhs - rhs).abs() / scale
    }
}

/// A grain's samples at the common output times, structure of arrays.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Track {
    pub grain_id: u32,
    /// Index k of the first sample; its time is k · output_interval_s.
    pub first_index: usize,
    pub height_m: Vec<f64>,
    pub distance_m: Vec<f64>,
    pub speed_m_s: Vec<f64>,
    pub mass_kg: Vec<f64>,
    pub temperature_K: Vec<f64>,
    pub luminosity_W: Vec<f64>,
    pub end: Option<EndReason>,
    pub end_time_s: f64,
    pub budget: Budget,
    pub steps: u32,
    pub rejected: u32,
}

impl Track {
    pub fn len(&self) -> usize {
        self.height_m.len()
    }
    pub fn is_empty(&self) -> bool {
        self.height_m.is_empty()
    }
}

#[inline]
fn solve2(h: f64, j: &[[f64; 2]; 2], b: [f64; 2]) -> [f64; 2] {
    let a11 = 1.0 - GAMMA * h * j[0][0];
    let a12 = -GAMMA * h * j[0][1];
    let a21 = -GAMMA * h * j[1][0];
    let a22 = 1.0 - GAMMA * h * j[1][1];
    let det = a11 * a22 - a12 * a21;
    [(b[0] * a22 - a12 * b[1]) / det, (a11 * b[1] - a21 * b[0]) / det]
}

fn hermite(y0: &[f64; N], f0: &[f64; N], y1: &[f64; N], f1: &[f64; N], h: f64, s: f64, out: &mut [f64; N]) {
    let s2 = s * s;
    let s3 = s2 * s;
    let (h00, h10, h01, h11) = (2.0 * s3 - 3.0 * s2 + 1.0, s3 - 2.0 * s2 + s, -2.0 * s3 + 3.0 * s2, s3 - s2);
    for i in 0..N {
        out[i] = h00 * y0[i] + h10 * h * f0[i] + h01 * y1[i] + h11 * h * f1[i];
    }
}

fn push_sample(env: &Env, set: &Settings, y: &[f64; N], track: &mut Track) {
    let p = [y[0], y[1], y[2]];
    let speed = (y[3] * y[3] + y[4] * y[4] + y[5] * y[5]).sqrt();
    let r = y[R].max(0.0);
    let d = [p[0] - set.track_origin_m[0], p[1] - set.track_origin_m[1], p[2] - set.track_origin_m[2]];
    track.height_m.push(env.earth.height(&p));
    track.distance_m.push(d[0] * set.track_direction[0] + d[1] * set.track_direction[1] + d[2] * set.track_direction[2]);
    track.speed_m_s.push(speed);
    // interpolation between steps may wiggle at round-off level: keep the mass monotone
    let m = env.model.mass(r).min(track.mass_kg.last().copied().unwrap_or(f64::INFINITY));
    track.mass_kg.push(m);
    track.temperature_K.push(y[T]);
    track.luminosity_W.push(luminosity(env.model, speed, r, y[T]));
}

/// Integrates one grain from its start to the end of its ablation.
pub fn integrate(env: &Env, set: &Settings, start: &GrainStart) -> Result<Track> {
    let dt_out = set.output_interval_s;
    let mut y = [0.0; N];
    y[..3].copy_from_slice(&start.position_m);
    y[3..6].copy_from_slice(&start.velocity_m_s);
    y[R] = start.radius_m;
    y[T] = start.temperature_K;
    let r_end = start.radius_m * set.final_mass_fraction.cbrt();
    let mut t = start.time_s;
    let mut next_k = (t / dt_out - 1e-9).ceil().max(0.0) as usize;
    let mut track = Track { grain_id: start.grain_id, first_index: next_k, ..Default::default() };
    let speed0 = (y[3] * y[3] + y[4] * y[4] + y[5] * y[5]).sqrt();
    let m0 = env.model.mass(y[R]);
    track.budget.kinetic_start = 0.5 * m0 * speed0 * speed0;
    track.budget.thermal_start = env.model.specific_heat * m0 * y[T];
    // error scales: position 1e4 m, speed 1e3 m/s, radius r0, temperature 300 K floors
    let floor = [1e4, 1e4, 1e4, 1e3, 1e3, 1e3, start.radius_m, 300.0];

    let mut f0 = [0.0; N];
    let mut jac = rhs(env, &y, &mut f0);
    let mut h = (0.1 * dt_out).min(1e-3);
    let mut f1 = [0.0; N];
    let mut y1 = [0.0; N];
    let mut yn = [0.0; N];
    let mut fnew = [0.0; N];
    let mut tmp = [0.0; N];
    let mut peak_lum: f64 = 0.0;
    let mut speed_at_peak = f64::INFINITY;
    let end = loop {
        if t >= set.max_time_s {
            break EndReason::MaxTime;
        }
        h = h.min(set.max_time_s - t);
        if h < 1e-13 {
            return Err(Error::Numerical(format!(
                "grain {}: the ablation step fell below 1e-13 s at t = {t} s (r = {} m, T = {} K); \
                 try a larger ablation.rtol",
                start.grain_id, y[R], y[T]
            )));
        }
        // stage 1
        let mut k1 = f0;
        let s1 = solve2(h, &jac, [f0[R], f0[T]]);
        k1[R] = s1[0];
        k1[T] = s1[1];
        for i in 0..N {
            y1[i] = y[i] + h * k1[i];
        }
        if !(y1[R] > 0.0 && y1[T] > 0.0) {
            h *= 0.25;
            track.rejected += 1;
            continue;
        }
        rhs(env, &y1, &mut f1);
        // stage 2
        let mut k2 = [0.0; N];
        for i in 0..N {
            k2[i] = f1[i] - 2.0 * k1[i];
        }
        let s2 = solve2(h, &jac, [k2[R], k2[T]]);
        k2[R] = s2[0];
        k2[T] = s2[1];
        let mut err2 = 0.0;
        for i in 0..N {
            yn[i] = y[i] + h * (1.5 * k1[i] + 0.5 * k2[i]);
        }
        // dr/dt = −Φ/ρ ≤ 0: the radius never grows (a round-off guard)
        yn[R] = yn[R].min(y[R]);
        for i in 0..NS {
            let sc = set.rtol * y[i].abs().max(yn[i].abs()).max(floor[i]);
            let e = 0.5 * h * (k1[i] + k2[i]) / sc;
            err2 += e * e;
        }
        let err = (err2 / NS as f64).sqrt();
        let finite = yn.iter().all(|v| v.is_finite()) && yn[T] > 0.0;
        if !finite || err > 1.0 {
            track.rejected += 1;
            h *= if finite { (0.9 / err.sqrt()).clamp(0.2, 0.9) } else { 0.25 };
            continue;
        }
        // the grain is used up within this step
        if yn[R] <= r_end {
            let frac = (y[R] - r_end) / (y[R] - yn[R]);
            if yn[R] < 0.5 * r_end && frac < 0.98 && h * frac > 1e-12 {
                h *= frac * 1.01; // land near the end instead of far past it
                track.rejected += 1;
                continue;
            }
            // linear interpolation to the crossing; outputs before it
            let t_c = t + frac * h;
            for i in 0..N {
                tmp[i] = y[i] + frac * (yn[i] - y[i]);
            }
            while (next_k as f64) * dt_out <= t_c + 1e-12 {
                let s = ((next_k as f64) * dt_out - t) / h;
                for i in 0..N {
                    f1[i] = y[i] + s * (yn[i] - y[i]);
                }
                push_sample(env, set, &f1, &mut track);
                next_k += 1;
            }
            y = tmp;
            t = t_c;
            track.steps += 1;
            break EndReason::Ablated;
        }
        jac = rhs(env, &yn, &mut fnew);
        // outputs inside (t, t + h]
        while (next_k as f64) * dt_out <= t + h + 1e-12 {
            let s = ((next_k as f64) * dt_out - t) / h;
            hermite(&y, &f0, &yn, &fnew, h, s.clamp(0.0, 1.0), &mut tmp);
            tmp[R] = tmp[R].clamp(yn[R], y[R]); // monotone between the steps
            push_sample(env, set, &tmp, &mut track);
            next_k += 1;
        }
        let h_prev = h;
        t += h;
        y = yn;
        f0 = fnew;
        track.steps += 1;
        let height = env.earth.height(&[y[0], y[1], y[2]]);
        if height < set.min_height_m {
            break EndReason::MinHeight;
        }
        let speed = (y[3] * y[3] + y[4] * y[4] + y[5] * y[5]).sqrt();
        if speed < set.min_speed_m_s {
            break EndReason::Decelerated;
        }
        // heating ∝ ρ v³ only falls once drag has taken over: a faded remnant stays dark
        let lum = f0[Q_LIGHT]; // = Eq. 20 at the new state, from its right-hand side
        if lum > peak_lum {
            peak_lum = lum;
            speed_at_peak = speed;
        } else if lum < set.end_luminosity_fraction * peak_lum && speed < 0.8 * speed_at_peak {
            break EndReason::Faded;
        }
        h = h_prev * (0.9 / err.max(1e-10).sqrt()).clamp(0.2, 4.0);
    };
    let speed = (y[3] * y[3] + y[4] * y[4] + y[5] * y[5]).sqrt();
    let m = env.model.mass(y[R].max(0.0));
    let b = &mut track.budget;
    b.kinetic_end = 0.5 * m * speed * speed;
    b.thermal_end = env.model.specific_heat * m * y[T];
    b.drag_work = y[Q_DRAG];
    b.gravity_work = y[Q_GRAV];
    b.convective_heat = y[Q_CONV];
    b.radiated = y[Q_RAD];
    b.ablation_heat = y[Q_ABL];
    b.vapour_kinetic = y[Q_VAP_KIN];
    b.vapour_thermal = y[Q_VAP_TH];
    b.light = y[Q_LIGHT];
    track.end = Some(end);
    track.end_time_s = t;
    if track.is_empty() {
        track.first_index = next_k;
    }
    Ok(track)
}
