//! What observers measure (Sects. 2.6, 5.2–5.6), computed from the tracks:
//! light curve, deceleration, time–height intensity scan, trail and wake.

use crate::ablation::Track;
use crate::config::Config;
use crate::error::Result;
use crate::io::schema::{DECELERATION, LIGHTCURVE, THI_SCAN, TRAIL, WAKE};
use crate::io::{write_named, ArtifactMeta, ColumnData};
use std::path::Path;

/// Magnitude written where the meteor is dark.
pub const DARK_MAG: f64 = 99.0;

#[derive(Debug, Clone, Default, PartialEq)]
pub struct LightCurve {
    pub time_s: Vec<f64>,
    pub height_m: Vec<f64>,
    pub luminosity_W: Vec<f64>,
    pub abs_mag: Vec<f64>,
    pub grains_alive: Vec<u32>,
}

impl LightCurve {
    /// (height, magnitude) of the brightest output time.
    pub fn peak(&self) -> Option<(f64, f64)> {
        let i = (0..self.time_s.len()).max_by(|&a, &b| self.luminosity_W[a].total_cmp(&self.luminosity_W[b]))?;
        (self.luminosity_W[i] > 0.0).then(|| (self.height_m[i], self.abs_mag[i]))
    }

    /// The modelled magnitude at a height, from the luminous part of the curve in
    /// time order: the first pair of luminous samples that brackets the height.
    pub fn magnitude_at_height(&self, h: f64) -> Option<f64> {
        for i in 1..self.time_s.len() {
            let (a, b) = (i - 1, i);
            if self.luminosity_W[a] <= 0.0 || self.luminosity_W[b] <= 0.0 {
                continue;
            }
            let (ha, hb) = (self.height_m[a], self.height_m[b]);
            if (ha - h) * (hb - h) <= 0.0 && ha != hb {
                let f = (h - ha) / (hb - ha);
                return Some(self.abs_mag[a] + f * (self.abs_mag[b] - self.abs_mag[a]));
            }
        }
        None
    }
}

#[derive(Debug, Clone, Default, PartialEq)]
pub struct Products {
    pub lightcurve: LightCurve,
    /// time, height of the brightest grain, lag, height lag
    pub deceleration: [Vec<f64>; 4],
    /// time, height-bin centre, intensity
    pub thi: [Vec<f64>; 3],
    /// reference height, time, leader height, distance behind, intensity, relative
    pub trail: [Vec<f64>; 6],
    /// time, height, wake length; luminous grains
    pub wake: ([Vec<f64>; 3], Vec<u32>),
}

/// For each output index k0 + k, the samples there: (grain index, sample index).
fn index_by_time(tracks: &[Track], k0: usize, n: usize) -> Vec<Vec<(u32, u32)>> {
    let mut idx = vec![Vec::new(); n];
    for (g, t) in tracks.iter().enumerate() {
        for i in 0..t.len() {
            idx[t.first_index + i - k0].push((g as u32, i as u32));
        }
    }
    idx
}

pub fn magnitude(luminosity_w: f64, p0: f64) -> f64 {
    if luminosity_w > 0.0 {
        (-2.5 * (luminosity_w / p0).log10()).min(DARK_MAG)
    } else {
        DARK_MAG
    }
}

/// The light curve alone (what the fit needs).
pub fn lightcurve(cfg: &Config, tracks: &[Track]) -> LightCurve {
    let dt = cfg.ablation.output_interval_s;
    let k0 = tracks.iter().filter(|t| !t.is_empty()).map(|t| t.first_index).min().unwrap_or(0);
    let k1 = tracks.iter().map(|t| t.first_index + t.len()).max().unwrap_or(0);
    let n = k1.saturating_sub(k0);
    let mut lum = vec![0.0; n];
    let mut lh = vec![0.0; n];
    let mut hs = vec![0.0; n];
    let mut alive = vec![0u32; n];
    // in grain order: the sums do not depend on the thread count
    for t in tracks {
        for (i, (&h, &l)) in t.height_m.iter().zip(&t.luminosity_W).enumerate() {
            let k = t.first_index + i - k0;
            lum[k] += l;
            lh[k] += l * h;
            hs[k] += h;
            alive[k] += 1;
        }
    }
    let p0 = cfg.products.zero_magnitude_power_W;
    let mut lc = LightCurve::default();
    for k in 0..n {
        lc.time_s.push((k0 + k) as f64 * dt);
        let h = if lum[k] > 0.0 { lh[k] / lum[k] } else { hs[k] / alive[k].max(1) as f64 };
        lc.height_m.push(h);
        lc.luminosity_W.push(lum[k]);
        lc.abs_mag.push(magnitude(lum[k], p0));
        lc.grains_alive.push(alive[k]);
    }
    lc
}

pub fn compute(cfg: &Config, tracks: &[Track]) -> Products {
    let p = &cfg.products;
    let dt = cfg.ablation.output_interval_s;
    let lc = lightcurve(cfg, tracks);
    let k0 = (lc.time_s.first().copied().unwrap_or(0.0) / dt).round() as usize;
    let n = lc.time_s.len();
    let mut out = Products { lightcurve: lc, ..Default::default() };
    let by_k = index_by_time(tracks, k0, n);
    // the samples at local output index k
    let at_k = |k: usize| by_k[k].iter().map(|&(g, i)| (g as usize, i as usize));

    // brightest and leading grains per output time
    let mut brightest: Vec<Option<(usize, usize)>> = vec![None; n];
    let mut leader: Vec<Option<(usize, usize)>> = vec![None; n];
    for k in 0..n {
        let mut best: Option<(usize, usize, f64)> = None;
        let mut lead: Option<(usize, usize, f64)> = None;
        for (g, i) in at_k(k) {
            let l = tracks[g].luminosity_W[i];
            if l > 0.0 && best.map(|b| l > b.2).unwrap_or(true) {
                best = Some((g, i, l));
            }
            let s = tracks[g].distance_m[i];
            if lead.map(|b| s > b.2).unwrap_or(true) {
                lead = Some((g, i, s));
            }
        }
        brightest[k] = best.map(|b| (b.0, b.1));
        leader[k] = lead.map(|b| (b.0, b.1));
    }

    // deceleration (Sect. 5.3): the brightest grain against a body moving on at
    // that grain's speed when it passed the reference height
    let h_ref = p.deceleration_reference_height_m;
    let mut reference = None;
    for k in 1..n {
        if let (Some((ga, ia)), Some((gb, ib))) = (brightest[k - 1], brightest[k]) {
            let (ha, hb) = (tracks[ga].height_m[ia], tracks[gb].height_m[ib]);
            if ha >= h_ref && hb < h_ref {
                let f = (ha - h_ref) / (ha - hb);
                let t_ref = (k0 + k - 1) as f64 * dt + f * dt;
                let s_ref = tracks[ga].distance_m[ia] + f * (tracks[gb].distance_m[ib] - tracks[ga].distance_m[ia]);
                let v_ref = tracks[ga].speed_m_s[ia] + f * (tracks[gb].speed_m_s[ib] - tracks[ga].speed_m_s[ia]);
                reference = Some((t_ref, s_ref, v_ref));
                break;
            }
        }
    }
    let cos_z = cfg.trajectory.cos_zenith;
    if let Some((t_ref, s_ref, v_ref)) = reference {
        for k in 0..n {
            if let Some((g, i)) = brightest[k] {
                let t = (k0 + k) as f64 * dt;
                let s_nd = s_ref + v_ref * (t - t_ref);
                let lag = s_nd - tracks[g].distance_m[i];
                let d = &mut out.deceleration;
                d[0].push(t);
                d[1].push(tracks[g].height_m[i]);
                d[2].push(lag);
                d[3].push(lag * cos_z);
            }
        }
    }

    // time–height intensity scan over the luminous height range
    let dh = p.thi_height_bin_m;
    let (mut hmin, mut hmax) = (f64::INFINITY, f64::NEG_INFINITY);
    for t in tracks {
        for (h, l) in t.height_m.iter().zip(&t.luminosity_W) {
            if *l > 0.0 {
                hmin = hmin.min(*h);
                hmax = hmax.max(*h);
            }
        }
    }
    if hmin.is_finite() {
        let b0 = (hmin / dh).floor() as i64;
        let b1 = (hmax / dh).floor() as i64;
        let nb = (b1 - b0 + 1) as usize;
        for k in 0..n {
            if out.lightcurve.luminosity_W[k] <= 0.0 {
                continue;
            }
            let mut bins = vec![0.0; nb];
            for (g, i) in at_k(k) {
                let l = tracks[g].luminosity_W[i];
                if l > 0.0 {
                    let b = ((tracks[g].height_m[i] / dh).floor() as i64 - b0).clamp(0, nb as i64 - 1) as usize;
                    bins[b] += l;
                }
            }
            for (b, v) in bins.iter().enumerate() {
                out.thi[0].push((k0 + k) as f64 * dt);
                out.thi[1].push((b0 + b as i64) as f64 * dh + 0.5 * dh);
                out.thi[2].push(*v);
            }
        }
    }

    // trail behind the leading grain at the configured heights
    for &h_t in &p.trail_heights_m {
        let best =
            (0..n).filter_map(|k| leader[k].map(|(g, i)| (k, (tracks[g].height_m[i] - h_t).abs()))).min_by(|a, b| a.1.total_cmp(&b.1));
        let Some((k, miss)) = best else { continue };
        let (gl, il) = leader[k].expect("leader");
        // only if the leader really passes that height (within one output step)
        let step_h = cfg.trajectory.initial_speed_m_s * cos_z * dt;
        if miss > step_h.max(p.thi_height_bin_m) {
            continue;
        }
        let s_lead = tracks[gl].distance_m[il];
        let mut bins: Vec<f64> = vec![];
        for (g, i) in at_k(k) {
            let l = tracks[g].luminosity_W[i];
            if l > 0.0 {
                let b = ((s_lead - tracks[g].distance_m[i]) / p.trail_bin_m).floor().max(0.0) as usize;
                if bins.len() <= b {
                    bins.resize(b + 1, 0.0);
                }
                bins[b] += l;
            }
        }
        let max = bins.iter().cloned().fold(0.0, f64::max);
        for (b, v) in bins.iter().enumerate() {
            let tr = &mut out.trail;
            tr[0].push(h_t);
            tr[1].push((k0 + k) as f64 * dt);
            tr[2].push(tracks[gl].height_m[il]);
            tr[3].push((b as f64 + 0.5) * p.trail_bin_m);
            tr[4].push(*v);
            tr[5].push(if max > 0.0 { v / max } else { 0.0 });
        }
    }

    // wake length: behind the leading luminous grain, the distance that holds
    // `wake_light_fraction` of the light
    for k in 0..n {
        let mut lit: Vec<(f64, f64, f64)> = at_k(k)
            .filter(|&(g, i)| tracks[g].luminosity_W[i] > 0.0)
            .map(|(g, i)| (tracks[g].distance_m[i], tracks[g].luminosity_W[i], tracks[g].height_m[i]))
            .collect();
        if lit.is_empty() {
            continue;
        }
        lit.sort_by(|a, b| b.0.total_cmp(&a.0));
        let total: f64 = lit.iter().map(|x| x.1).sum();
        let mut acc = 0.0;
        let mut length = 0.0;
        for x in &lit {
            acc += x.1;
            length = lit[0].0 - x.0;
            if acc >= p.wake_light_fraction * total {
                break;
            }
        }
        let w = &mut out.wake;
        w.0[0].push((k0 + k) as f64 * dt);
        w.0[1].push(lit[0].2);
        w.0[2].push(length);
        w.1.push(lit.len() as u32);
    }
    out
}

/// Writes the five product tables and their plots.
pub fn write(run_dir: &Path, p: &Products, meta: &ArtifactMeta) -> Result<()> {
    let f = |v: &Vec<f64>| ColumnData::F64(v.clone());
    let lc = &p.lightcurve;
    write_named(
        &run_dir.join(LIGHTCURVE.file),
        &LIGHTCURVE,
        vec![
            ("time_s", f(&lc.time_s)),
            ("height_m", f(&lc.height_m)),
            ("luminosity_W", f(&lc.luminosity_W)),
            ("abs_mag", f(&lc.abs_mag)),
            ("luminous", ColumnData::Bool(lc.luminosity_W.iter().map(|&l| l > 0.0).collect())),
            ("grains_alive", ColumnData::U32(lc.grains_alive.clone())),
        ],
        meta,
    )?;
    // the products' column arrays, named in the order their fields document
    let named = |names: &[&'static str], cols: &[Vec<f64>]| -> Vec<(&'static str, ColumnData)> {
        names.iter().copied().zip(cols.iter().map(f)).collect()
    };
    let d = &p.deceleration;
    write_named(&run_dir.join(DECELERATION.file), &DECELERATION, named(&["time_s", "height_m", "lag_m", "height_lag_m"], d), meta)?;
    write_named(&run_dir.join(THI_SCAN.file), &THI_SCAN, named(&["time_s", "height_m", "intensity_W"], &p.thi), meta)?;
    let trail = ["reference_height_m", "time_s", "leader_height_m", "distance_behind_m", "intensity_W", "relative_intensity"];
    write_named(&run_dir.join(TRAIL.file), &TRAIL, named(&trail, &p.trail), meta)?;
    let mut wake = named(&["time_s", "height_m", "wake_length_m"], &p.wake.0);
    wake.push(("luminous_grains", ColumnData::U32(p.wake.1.clone())));
    write_named(&run_dir.join(WAKE.file), &WAKE, wake, meta)
}
