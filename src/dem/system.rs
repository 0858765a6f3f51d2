//! The many-grain DEM of Eqs. 21–23: translation and rotation of every grain
//! under its external (aerodynamic) force and the contact forces and moments
//! of the Ringl & Urbassek law, integrated with velocity Verlet (forces from
//! the half-step velocities). Structure-of-arrays state, Verlet neighbour lists
//! with a skin built on a cell grid, and a rayon force loop whose per-pair
//! results are summed in pair order, so the result does not depend on the
//! thread count.

use super::contact::ringl_urbassek::{contact, ContactLaw, Pair};
use crate::error::{Error, Result};
use rayon::prelude::*;
use std::collections::HashMap;

type V3 = [f64; 3];

/// Grain state, structure of arrays. A grain with `inv_mass` 0 does not move,
/// one with `inv_inertia` 0 does not turn (for tests and fixtures).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Grains {
    pub position: Vec<V3>,
    pub velocity: Vec<V3>,
    pub angular_velocity: Vec<V3>,
    pub radius: Vec<f64>,
    pub mass: Vec<f64>,
    pub inv_mass: Vec<f64>,
    pub inv_inertia: Vec<f64>,
    /// External force per grain (N), e.g. the aerodynamic force of Eq. 21.
    pub external_force: Vec<V3>,
    /// External moment per grain (N m); the paper neglects the aerodynamic one.
    pub external_torque: Vec<V3>,
}

impl Grains {
    /// Free spheres of density `rho` at rest.
    pub fn new(position: Vec<V3>, radius: Vec<f64>, rho: f64) -> Self {
        let n = position.len();
        let mass: Vec<f64> = radius.iter().map(|r| rho * 4.0 / 3.0 * std::f64::consts::PI * r * r * r).collect();
        Grains {
            inv_mass: mass.iter().map(|m| 1.0 / m).collect(),
            inv_inertia: mass.iter().zip(&radius).map(|(m, r)| 1.0 / (0.4 * m * r * r)).collect(),
            mass,
            position,
            radius,
            velocity: vec![[0.0; 3]; n],
            angular_velocity: vec![[0.0; 3]; n],
            external_force: vec![[0.0; 3]; n],
            external_torque: vec![[0.0; 3]; n],
        }
    }
    pub fn len(&self) -> usize {
        self.position.len()
    }
    pub fn is_empty(&self) -> bool {
        self.position.is_empty()
    }
    pub fn momentum(&self) -> V3 {
        let mut p = [0.0; 3];
        for i in 0..self.len() {
            if self.inv_mass[i] > 0.0 {
                for k in 0..3 {
                    p[k] += self.mass[i] * self.velocity[i][k];
                }
            }
        }
        p
    }
    /// Total angular momentum about the origin (orbital + spin).
    pub fn angular_momentum(&self) -> V3 {
        let mut l = [0.0; 3];
        for i in 0..self.len() {
            let (x, v, m) = (self.position[i], self.velocity[i], self.mass[i]);
            let c = [x[1] * v[2] - x[2] * v[1], x[2] * v[0] - x[0] * v[2], x[0] * v[1] - x[1] * v[0]];
            let inertia = 0.4 * m * self.radius[i] * self.radius[i];
            for k in 0..3 {
                l[k] += m * c[k] + inertia * self.angular_velocity[i][k];
            }
        }
        l
    }
    pub fn kinetic_energy(&self) -> f64 {
        let sq = |a: &V3| a[0] * a[0] + a[1] * a[1] + a[2] * a[2];
        (0..self.len())
            .map(|i| {
                let inertia = 0.4 * self.mass[i] * self.radius[i] * self.radius[i];
                0.5 * self.mass[i] * sq(&self.velocity[i]) + 0.5 * inertia * sq(&self.angular_velocity[i])
            })
            .sum()
    }
}

/// Bond and collision bookkeeping (Sects. 4.3.1, 4.3.4).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, serde::Serialize)]
pub struct Counters {
    pub bonds: u64,
    pub bonds_formed: u64,
    pub bonds_broken: u64,
    /// New contacts with a normal approach speed below the critical sticking speed.
    pub subcritical_collisions: u64,
    /// New contacts at or above it.
    pub supercritical_collisions: u64,
    pub neighbour_rebuilds: u64,
    pub steps: u64,
}

/// One entry of the Verlet list, with the pair's constants.
#[derive(Debug, Clone, Copy, PartialEq)]
struct PairEntry {
    i: u32,
    j: u32,
    r_red: f64,
    f_adh: f64,
    in_contact: bool,
}

/// What one pair did this step.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
struct PairOut {
    force_i: V3,
    torque_i: V3,
    torque_j: V3,
    /// Overlap (m), ≤ 0 without contact.
    overlap: f64,
    /// 0 nothing, 1 bond formed (sub-critical), 2 formed (super-critical), 3 broken.
    event: u8,
}

/// The DEM of a set of grains.
pub struct Dem {
    pub law: ContactLaw,
    pub grains: Grains,
    pub time_step_s: f64,
    /// Verlet skin (m).
    pub skin_m: f64,
    /// Normal approach speed that separates sub- from super-critical collisions (m/s).
    pub sticking_speed_m_s: f64,
    /// Largest overlap, as a fraction of the reduced radius, before a step counts as unstable.
    pub max_overlap_fraction: f64,
    /// Steps between the stability checks (energy, overlap, finiteness).
    pub check_interval: u64,
    pub counters: Counters,
    pub time_s: f64,
    /// Work done by the external forces so far (J).
    pub external_work_J: f64,
    energy_prev: Option<(f64, f64)>,
    pairs: Vec<PairEntry>,
    out: Vec<PairOut>,
    /// For each grain, its pairs (index, grain is the pair's i) in a fixed order.
    grain_pairs: Vec<(u32, bool)>,
    grain_offsets: Vec<usize>,
    force: Vec<V3>,
    torque: Vec<V3>,
    at_rebuild: Vec<V3>,
    parallel: bool,
}

fn d2(a: &V3, b: &V3) -> f64 {
    (a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)
}

/// Chunk length of the parallel loops.
const CHUNK: usize = 2048;

impl Dem {
    pub fn new(law: ContactLaw, grains: Grains, time_step_s: f64, sticking_speed_m_s: f64) -> Self {
        let n = grains.len();
        let r_max = grains.radius.iter().cloned().fold(0.0, f64::max);
        let mut d = Dem {
            law,
            time_step_s,
            skin_m: 0.1 * r_max,
            sticking_speed_m_s,
            max_overlap_fraction: 0.5,
            check_interval: 10,
            counters: Counters::default(),
            time_s: 0.0,
            external_work_J: 0.0,
            energy_prev: None,
            pairs: vec![],
            out: vec![],
            grain_pairs: vec![],
            grain_offsets: vec![0; n + 1],
            force: vec![[0.0; 3]; n],
            torque: vec![[0.0; 3]; n],
            at_rebuild: grains.position.clone(),
            grains,
            parallel: true,
        };
        d.rebuild();
        // contacts present at the start are bonds, not collisions
        for p in d.pairs.iter_mut() {
            let (i, j) = (p.i as usize, p.j as usize);
            let g = &d.grains;
            p.in_contact = d2(&g.position[i], &g.position[j]) < (g.radius[i] + g.radius[j]).powi(2);
        }
        d.counters.bonds = d.pairs.iter().filter(|p| p.in_contact).count() as u64;
        d.compute_forces();
        d.energy_prev = Some(d.energy());
        d
    }

    /// Pairs in the neighbour list.
    pub fn pair_count(&self) -> usize {
        self.pairs.len()
    }

    /// Serial loops instead of rayon (gives the same result).
    pub fn set_parallel(&mut self, parallel: bool) {
        self.parallel = parallel;
    }

    /// Pairs within the sum of the radii plus the skin, from a cell grid;
    /// contact flags carried over; the per-grain pair lists rebuilt.
    fn rebuild(&mut self) {
        let g = &self.grains;
        let n = g.len();
        let r_max = g.radius.iter().cloned().fold(0.0, f64::max);
        let reach = 2.0 * r_max + self.skin_m;
        let key = |p: &V3| ((p[0] / reach).floor() as i64, (p[1] / reach).floor() as i64, (p[2] / reach).floor() as i64);
        let mut cells: HashMap<(i64, i64, i64), Vec<u32>> = HashMap::new();
        for (i, p) in g.position.iter().enumerate() {
            cells.entry(key(p)).or_default().push(i as u32);
        }
        let old: HashMap<(u32, u32), bool> = self.pairs.iter().map(|p| ((p.i, p.j), p.in_contact)).collect();
        let mut pairs = Vec::with_capacity(self.pairs.len().max(n));
        for i in 0..n {
            let (cx, cy, cz) = key(&g.position[i]);
            for dx in -1..=1 {
                for dy in -1..=1 {
                    for dz in -1..=1 {
                        if let Some(list) = cells.get(&(cx + dx, cy + dy, cz + dz)) {
                            for &j in list {
                                let ju = j as usize;
                                if ju <= i {
                                    continue;
                                }
                                let cut = g.radius[i] + g.radius[ju] + self.skin_m;
                                if d2(&g.position[i], &g.position[ju]) < cut * cut {
                                    let in_contact = old.get(&(i as u32, j)).copied().unwrap_or(false);
                                    let r_red = g.radius[i] * g.radius[ju] / (g.radius[i] + g.radius[ju]);
                                    let f_adh = super::contact::adhesion_force(self.law.surface_energy, r_red);
                                    pairs.push(PairEntry { i: i as u32, j, r_red, f_adh, in_contact });
                                }
                            }
                        }
                    }
                }
            }
        }
        pairs.sort_by_key(|p| (p.i, p.j));
        // a contact that was in the old list but is no longer a neighbour has separated
        let kept: std::collections::HashSet<(u32, u32)> = pairs.iter().map(|p| (p.i, p.j)).collect();
        let lost = self.pairs.iter().filter(|p| p.in_contact && !kept.contains(&(p.i, p.j))).count() as u64;
        self.counters.bonds_broken += lost;
        self.counters.bonds -= lost.min(self.counters.bonds);
        // per-grain lists, in pair order
        let mut count = vec![0usize; n + 1];
        for p in &pairs {
            count[p.i as usize + 1] += 1;
            count[p.j as usize + 1] += 1;
        }
        for k in 0..n {
            count[k + 1] += count[k];
        }
        let mut fill = count.clone();
        let mut gp = vec![(0u32, false); 2 * pairs.len()];
        for (k, p) in pairs.iter().enumerate() {
            gp[fill[p.i as usize]] = (k as u32, true);
            fill[p.i as usize] += 1;
            gp[fill[p.j as usize]] = (k as u32, false);
            fill[p.j as usize] += 1;
        }
        self.grain_pairs = gp;
        self.grain_offsets = count;
        self.pairs = pairs;
        self.out = vec![PairOut::default(); self.pairs.len()];
        self.at_rebuild = g.position.clone();
        self.counters.neighbour_rebuilds += 1;
    }

    fn compute_forces(&mut self) {
        let g = &self.grains;
        let law = &self.law;
        let v_stick = self.sticking_speed_m_s;
        let eval = |p: &mut PairEntry, o: &mut PairOut| {
            let (i, j) = (p.i as usize, p.j as usize);
            let pair = Pair {
                x_i: g.position[i],
                x_j: g.position[j],
                v_i: g.velocity[i],
                v_j: g.velocity[j],
                w_i: g.angular_velocity[i],
                w_j: g.angular_velocity[j],
                r_i: g.radius[i],
                r_j: g.radius[j],
            };
            match contact(law, &pair) {
                Some(c) => {
                    o.event = 0;
                    if !p.in_contact {
                        p.in_contact = true;
                        let dv = [g.velocity[i][0] - g.velocity[j][0], g.velocity[i][1] - g.velocity[j][1], g.velocity[i][2] - g.velocity[j][2]];
                        let dx = [g.position[j][0] - g.position[i][0], g.position[j][1] - g.position[i][1], g.position[j][2] - g.position[i][2]];
                        let vn = (dv[0] * dx[0] + dv[1] * dx[1] + dv[2] * dx[2]) / d2(&g.position[i], &g.position[j]).sqrt();
                        o.event = if vn < v_stick { 1 } else { 2 };
                    }
                    o.force_i = c.force_i;
                    o.torque_i = c.torque_i;
                    o.torque_j = c.torque_j;
                    o.overlap = c.overlap;
                }
                None => {
                    *o = PairOut { overlap: -1.0, event: if p.in_contact { 3 } else { 0 }, ..Default::default() };
                    p.in_contact = false;
                }
            }
        };
        if self.parallel {
            self.pairs.par_iter_mut().zip(self.out.par_iter_mut()).with_min_len(CHUNK).for_each(|(p, o)| eval(p, o));
        } else {
            for (p, o) in self.pairs.iter_mut().zip(self.out.iter_mut()) {
                eval(p, o);
            }
        }
        for o in &self.out {
            match o.event {
                1 | 2 => {
                    self.counters.bonds_formed += 1;
                    self.counters.bonds += 1;
                    if o.event == 1 {
                        self.counters.subcritical_collisions += 1;
                    } else {
                        self.counters.supercritical_collisions += 1;
                    }
                }
                3 => {
                    self.counters.bonds_broken += 1;
                    self.counters.bonds -= 1;
                }
                _ => {}
            }
        }
        // per grain, its pairs in a fixed order: the same sums whatever the thread count
        let (out, gp, off) = (&self.out, &self.grain_pairs, &self.grain_offsets);
        let sum = |i: usize, f: &mut V3, t: &mut V3| {
            *f = g.external_force[i];
            *t = g.external_torque[i];
            for &(k, is_i) in &gp[off[i]..off[i + 1]] {
                let o = &out[k as usize];
                if o.overlap <= 0.0 {
                    continue;
                }
                let (sf, tq) = if is_i { (1.0, &o.torque_i) } else { (-1.0, &o.torque_j) };
                for d in 0..3 {
                    f[d] += sf * o.force_i[d];
                    t[d] += tq[d];
                }
            }
        };
        if self.parallel {
            self.force
                .par_iter_mut()
                .zip(self.torque.par_iter_mut())
                .enumerate()
                .with_min_len(CHUNK)
                .for_each(|(i, (f, t))| sum(i, f, t));
        } else {
            for (i, (f, t)) in self.force.iter_mut().zip(self.torque.iter_mut()).enumerate() {
                sum(i, f, t);
            }
        }
    }

    /// (kinetic + contact potential − external work, kinetic + adhesion scale) (J).
    fn energy(&self) -> (f64, f64) {
        let (mut potential, mut adhesion) = (0.0, 0.0);
        for (p, o) in self.pairs.iter().zip(&self.out) {
            if o.overlap > 0.0 {
                // Hertz (2/3)E√r (2/5)δ^{5/2} minus adhesion F_adh δ
                potential += 4.0 / 15.0 * self.law.effective_modulus * p.r_red.sqrt() * o.overlap.powf(2.5) - p.f_adh * o.overlap;
                adhesion += p.f_adh * o.overlap;
            }
        }
        let ke = self.grains.kinetic_energy();
        (ke + potential - self.external_work_J, ke + adhesion)
    }

    /// The largest overlap relative to the reduced radius, with its pair.
    fn worst_overlap(&self) -> (f64, u32, u32) {
        let mut worst = (0.0, 0, 0);
        for (p, o) in self.pairs.iter().zip(&self.out) {
            let f = o.overlap / p.r_red;
            if f > worst.0 {
                worst = (f, p.i, p.j);
            }
        }
        worst
    }

    /// Non-finite state, an energy jump (the contacts only dissipate) or an
    /// overlap beyond the bound: the step was unstable.
    fn check(&mut self) -> Result<()> {
        let g = &self.grains;
        let dt = self.time_step_s;
        if let Some(i) = (0..g.len()).find(|&i| {
            !(g.position[i].iter().chain(&g.velocity[i]).chain(&g.angular_velocity[i]).all(|v| v.is_finite()))
        }) {
            return Err(Error::Numerical(format!(
                "DEM step {} (t = {} s, time step {} s): grain {i} has a non-finite state",
                self.counters.steps, self.time_s, dt
            )));
        }
        let (f, i, j) = self.worst_overlap();
        let (energy, scale) = self.energy();
        if let Some((e0, s0)) = self.energy_prev {
            if energy - e0 > 0.1 * s0.max(scale).max(1e-300) {
                let culprit = if f > 0.0 {
                    format!("grains {i} and {j} overlap most")
                } else {
                    let sq = |a: &V3| a[0] * a[0] + a[1] * a[1] + a[2] * a[2];
                    let k = (0..g.len()).max_by(|&a, &b| sq(&g.velocity[a]).total_cmp(&sq(&g.velocity[b]))).unwrap_or(0);
                    format!("grain {k} is the fastest")
                };
                return Err(Error::Numerical(format!(
                    "DEM step {} (t = {} s, time step {} s): the energy jumped by {:.3e} J (scale {:.3e} J); \
                     {culprit}; reduce dem.time_step_s",
                    self.counters.steps,
                    self.time_s,
                    dt,
                    energy - e0,
                    s0
                )));
            }
        }
        self.energy_prev = Some((energy, scale));
        if f > self.max_overlap_fraction {
            return Err(Error::Numerical(format!(
                "DEM step {} (t = {} s, time step {} s): grains {i} and {j} overlap by {:.3} of their reduced radius \
                 (limit {}); reduce dem.time_step_s",
                self.counters.steps, self.time_s, dt, f, self.max_overlap_fraction
            )));
        }
        Ok(())
    }

    /// One velocity-Verlet step (forces from the half-step velocities).
    pub fn step(&mut self) -> Result<()> {
        let dt = self.time_step_s;
        let (force, torque, at_rebuild) = (&self.force, &self.torque, &self.at_rebuild);
        let g = &mut self.grains;
        let kick_drift = |i: usize, x: &mut V3, v: &mut V3, w: &mut V3, im: f64, ii: f64, fe: &V3| -> (f64, f64) {
            let mut work = 0.0;
            for k in 0..3 {
                v[k] += 0.5 * dt * force[i][k] * im;
                w[k] += 0.5 * dt * torque[i][k] * ii;
                x[k] += dt * v[k];
                if im > 0.0 {
                    work += dt * fe[k] * v[k];
                }
            }
            (d2(x, &at_rebuild[i]), work)
        };
        let (max_disp2, work) = if self.parallel {
            g.position
                .par_iter_mut()
                .zip(g.velocity.par_iter_mut())
                .zip(g.angular_velocity.par_iter_mut())
                .enumerate()
                .with_min_len(CHUNK)
                .map(|(i, ((x, v), w))| kick_drift(i, x, v, w, g.inv_mass[i], g.inv_inertia[i], &g.external_force[i]))
                .collect::<Vec<_>>()
                .into_iter()
                .fold((0.0f64, 0.0f64), |a, b| (a.0.max(b.0), a.1 + b.1))
        } else {
            let mut acc = (0.0f64, 0.0f64);
            for i in 0..g.len() {
                let r = kick_drift(i, &mut g.position[i], &mut g.velocity[i], &mut g.angular_velocity[i], g.inv_mass[i], g.inv_inertia[i], &g.external_force[i]);
                acc = (acc.0.max(r.0), acc.1 + r.1);
            }
            acc
        };
        self.external_work_J += work;
        if 4.0 * max_disp2 > self.skin_m * self.skin_m {
            self.rebuild();
        }
        self.compute_forces();
        let (force, torque) = (&self.force, &self.torque);
        let g = &mut self.grains;
        let kick = |i: usize, v: &mut V3, w: &mut V3, im: f64, ii: f64| {
            for k in 0..3 {
                v[k] += 0.5 * dt * force[i][k] * im;
                w[k] += 0.5 * dt * torque[i][k] * ii;
            }
        };
        if self.parallel {
            g.velocity
                .par_iter_mut()
                .zip(g.angular_velocity.par_iter_mut())
                .enumerate()
                .with_min_len(CHUNK)
                .for_each(|(i, (v, w))| kick(i, v, w, g.inv_mass[i], g.inv_inertia[i]));
        } else {
            for i in 0..g.len() {
                kick(i, &mut g.velocity[i], &mut g.angular_velocity[i], g.inv_mass[i], g.inv_inertia[i]);
            }
        }
        self.time_s += dt;
        self.counters.steps += 1;
        if self.counters.steps % self.check_interval == 0 {
            self.check()?;
        }
        Ok(())
    }

    /// `steps` steps (the stability checks also run after the last one).
    pub fn run(&mut self, steps: u64) -> Result<()> {
        for _ in 0..steps {
            self.step()?;
        }
        self.check()
    }
}
