//! The many-grain DEM of Eqs. 21–23: translation and rotation of every grain
//! under its external (aerodynamic) force and the contact forces and moments
//! of the Ringl & Urbassek law, integrated with velocity Verlet (forces from
//! the half-step velocities). Structure-of-arrays state, Verlet neighbour lists
//! with a skin built on a cell grid, and a rayon force loop whose per-pair
//! results are summed in pair order, so the result does not depend on the
//! thread count.

use super::contact::ringl_urbassek::{contact, ContactLaw, ContactResult, Pair};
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

/// One entry of the Verlet list.
#[derive(Debug, Clone, Copy, PartialEq)]
struct PairEntry {
    i: u32,
    j: u32,
    in_contact: bool,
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
    pub counters: Counters,
    pub time_s: f64,
    /// Work done by the external forces so far (J).
    pub external_work_J: f64,
    /// Kinetic + contact potential energy at the last step (J).
    energy_prev: f64,
    /// Its scale: kinetic energy plus F_adh δ over the contacts (J).
    energy_scale_prev: f64,
    /// Contact potential of the last force evaluation (J) and its adhesion scale.
    potential: f64,
    adhesion_scale: f64,
    pairs: Vec<PairEntry>,
    results: Vec<Option<ContactResult>>,
    force: Vec<V3>,
    torque: Vec<V3>,
    at_rebuild: Vec<V3>,
    parallel: bool,
}

fn d2(a: &V3, b: &V3) -> f64 {
    (a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)
}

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
            counters: Counters::default(),
            time_s: 0.0,
            external_work_J: 0.0,
            energy_prev: 0.0,
            energy_scale_prev: 0.0,
            potential: 0.0,
            adhesion_scale: 0.0,
            pairs: vec![],
            results: vec![],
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
        d.energy_prev = d.grains.kinetic_energy() + d.potential;
        d.energy_scale_prev = d.grains.kinetic_energy() + d.adhesion_scale;
        d
    }

    /// Serial force loop instead of rayon (gives the same result).
    pub fn set_parallel(&mut self, parallel: bool) {
        self.parallel = parallel;
    }

    /// Pairs within the sum of the radii plus the skin, from a cell grid;
    /// contact flags carried over.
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
                                    pairs.push(PairEntry { i: i as u32, j, in_contact });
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
        self.pairs = pairs;
        self.results = vec![None; self.pairs.len()];
        self.at_rebuild = g.position.clone();
        self.counters.neighbour_rebuilds += 1;
    }

    fn compute_forces(&mut self) {
        let g = &self.grains;
        let law = &self.law;
        let eval = |p: &PairEntry| {
            let (i, j) = (p.i as usize, p.j as usize);
            contact(
                law,
                &Pair {
                    x_i: g.position[i],
                    x_j: g.position[j],
                    v_i: g.velocity[i],
                    v_j: g.velocity[j],
                    w_i: g.angular_velocity[i],
                    w_j: g.angular_velocity[j],
                    r_i: g.radius[i],
                    r_j: g.radius[j],
                },
            )
        };
        if self.parallel {
            self.pairs.par_iter().zip(self.results.par_iter_mut()).with_min_len(1024).for_each(|(p, r)| *r = eval(p));
        } else {
            for (p, r) in self.pairs.iter().zip(self.results.iter_mut()) {
                *r = eval(p);
            }
        }
        for i in 0..g.len() {
            self.force[i] = g.external_force[i];
            self.torque[i] = g.external_torque[i];
        }
        // sum in pair order: the same result whatever the thread count
        let (mut potential, mut adhesion_scale) = (0.0, 0.0);
        for (p, r) in self.pairs.iter_mut().zip(&self.results) {
            let (i, j) = (p.i as usize, p.j as usize);
            match r {
                Some(c) => {
                    // contact potential: Hertz (2/3)E√r (2/5)δ^{5/2} minus adhesion F_adh δ
                    let rr = g.radius[i] * g.radius[j] / (g.radius[i] + g.radius[j]);
                    let f_adh = super::contact::adhesion_force(law.surface_energy, rr);
                    potential += 4.0 / 15.0 * law.effective_modulus * rr.sqrt() * c.overlap.powf(2.5) - f_adh * c.overlap;
                    adhesion_scale += f_adh * c.overlap;
                    if !p.in_contact {
                        p.in_contact = true;
                        self.counters.bonds_formed += 1;
                        self.counters.bonds += 1;
                        let dv = [g.velocity[i][0] - g.velocity[j][0], g.velocity[i][1] - g.velocity[j][1], g.velocity[i][2] - g.velocity[j][2]];
                        let dx = [g.position[j][0] - g.position[i][0], g.position[j][1] - g.position[i][1], g.position[j][2] - g.position[i][2]];
                        let vn = (dv[0] * dx[0] + dv[1] * dx[1] + dv[2] * dx[2]) / d2(&g.position[i], &g.position[j]).sqrt();
                        if vn < self.sticking_speed_m_s {
                            self.counters.subcritical_collisions += 1;
                        } else {
                            self.counters.supercritical_collisions += 1;
                        }
                    }
                    for k in 0..3 {
                        self.force[i][k] += c.force_i[k];
                        self.force[j][k] -= c.force_i[k];
                        self.torque[i][k] += c.torque_i[k];
                        self.torque[j][k] += c.torque_j[k];
                    }
                }
                None => {
                    if p.in_contact {
                        p.in_contact = false;
                        self.counters.bonds_broken += 1;
                        self.counters.bonds -= 1;
                    }
                }
            }
        }
        self.potential = potential;
        self.adhesion_scale = adhesion_scale;
    }

    /// The largest overlap relative to the reduced radius, with its pair.
    fn worst_overlap(&self) -> (f64, u32, u32) {
        let mut worst = (0.0, 0, 0);
        for (p, r) in self.pairs.iter().zip(&self.results) {
            if let Some(c) = r {
                let (ri, rj) = (self.grains.radius[p.i as usize], self.grains.radius[p.j as usize]);
                let f = c.overlap / (ri * rj / (ri + rj));
                if f > worst.0 {
                    worst = (f, p.i, p.j);
                }
            }
        }
        worst
    }

    /// One velocity-Verlet step (forces from the half-step velocities).
    pub fn step(&mut self) -> Result<()> {
        let dt = self.time_step_s;
        let n = self.grains.len();
        let mut max_disp2: f64 = 0.0;
        {
            let g = &mut self.grains;
            for i in 0..n {
                for k in 0..3 {
                    g.velocity[i][k] += 0.5 * dt * self.force[i][k] * g.inv_mass[i];
                    g.angular_velocity[i][k] += 0.5 * dt * self.torque[i][k] * g.inv_inertia[i];
                    g.position[i][k] += dt * g.velocity[i][k];
                    if g.inv_mass[i] > 0.0 {
                        self.external_work_J += dt * g.external_force[i][k] * g.velocity[i][k];
                    }
                }
                max_disp2 = max_disp2.max(d2(&g.position[i], &self.at_rebuild[i]));
            }
        }
        if 4.0 * max_disp2 > self.skin_m * self.skin_m {
            self.rebuild();
        }
        self.compute_forces();
        let g = &mut self.grains;
        for i in 0..n {
            for k in 0..3 {
                g.velocity[i][k] += 0.5 * dt * self.force[i][k] * g.inv_mass[i];
                g.angular_velocity[i][k] += 0.5 * dt * self.torque[i][k] * g.inv_inertia[i];
            }
        }
        self.time_s += dt;
        self.counters.steps += 1;
        if let Some(i) = (0..n).find(|&i| {
            !(g.position[i].iter().chain(&g.velocity[i]).chain(&g.angular_velocity[i]).all(|v| v.is_finite()))
        }) {
            return Err(Error::Numerical(format!(
                "DEM step {} (t = {} s, time step {} s): grain {i} has a non-finite state",
                self.counters.steps, self.time_s, dt
            )));
        }
        let (f, i, j) = self.worst_overlap();
        let g = &self.grains;
        // the contacts only dissipate: a jump of the energy (less the external
        // work) by a tenth of its scale within one step is a blow-up
        let ke = self.grains.kinetic_energy();
        let energy = ke + self.potential - self.external_work_J;
        if energy - self.energy_prev > 0.1 * self.energy_scale_prev.max(1e-300) {
            return Err(Error::Numerical(format!(
                "DEM step {} (t = {} s, time step {} s): the energy jumped by {:.3e} J (scale {:.3e} J); \
                 grains {i} and {j} overlap most; reduce dem.time_step_s",
                self.counters.steps,
                self.time_s,
                dt,
                energy - self.energy_prev,
                self.energy_scale_prev
            )));
        }
        self.energy_prev = energy;
        self.energy_scale_prev = ke + self.adhesion_scale;
        if f > self.max_overlap_fraction {
            return Err(Error::Numerical(format!(
                "DEM step {} (t = {} s, time step {} s): grains {i} and {j} overlap by {:.3} of their reduced radius \
                 (limit {}); reduce dem.time_step_s",
                self.counters.steps, self.time_s, dt, f, self.max_overlap_fraction
            )));
        }
        Ok(())
    }

    /// `steps` steps.
    pub fn run(&mut self, steps: u64) -> Result<()> {
        for _ in 0..steps {
            self.step()?;
        }
        Ok(())
    }
}
