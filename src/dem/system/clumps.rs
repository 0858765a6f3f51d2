//! Rigid clumps inside the DEM: forming and dissolving them, and their part
//! of the step (`dem::clump` has the kinematics and the load margin).
//! Within a step a clump's body takes the half kicks of the loads on its
//! grains, the friction sweep's impulses on them, and the drift; its grains
//! are written from it. An event on one of its grains (a contact made or
//! broken) or a load margin run out dissolves it at the step's end.

use std::collections::HashSet;
use std::sync::atomic::{AtomicBool, Ordering};

use super::{Dem, PairEntry};
use crate::dem::clump::{bound, extent, residuals, Clump, Weakest};
use crate::dem::contact::reduced_radius;
use crate::dem::rigid::RigidBody;
use crate::geometry::vec3::{cross, V3};

/// A grain in no clump.
pub const NO_CLUMP: u32 = u32::MAX;

/// Fraction of its weakest bond's caps below which the rigorous bound keeps
/// a clump whatever its loads did (`dem::clump::bound`).
pub const CAP_FRACTION: f64 = 0.5;

impl Dem {
    /// The pairs (i, j) whose dampers reached a cap in a sweep since the last
    /// [`Dem::clear_yielded`] (with `track_yield`), in (i, j) order.
    pub fn yielded_pairs(&self) -> Vec<(u32, u32)> {
        let mut y: Vec<(u32, u32)> =
            self.pairs.iter().zip(&self.pair_yielded).filter(|(_, y)| y.load(Ordering::Relaxed)).map(|(p, _)| (p.i, p.j)).collect();
        y.sort_unstable();
        y
    }

    /// Forgets which pairs yielded; starts tracking it.
    pub fn clear_yielded(&mut self) {
        self.track_yield = true;
        self.pair_yielded = (0..self.pairs.len()).map(|_| AtomicBool::new(false)).collect();
    }

    /// The rigid clumps.
    pub fn clumps(&self) -> &[Clump] {
        &self.clumps
    }

    /// Whether grain `i` is in a clump.
    pub fn is_clumped(&self, i: usize) -> bool {
        self.clump_of.get(i).is_some_and(|&c| c != NO_CLUMP)
    }

    /// Grains in clumps.
    pub fn clumped_grains(&self) -> usize {
        self.clumps.iter().map(|c| c.members.len()).sum()
    }

    /// The bonds inside the clumps: (i, j, overlap, reduced radius).
    pub(super) fn clump_bonds(&self) -> Vec<(u32, u32, f64, f64)> {
        let g = &self.grains;
        let mut c = vec![];
        for cl in &self.clumps {
            for &(i, j) in &cl.bonds {
                let (a, b) = (i as usize, j as usize);
                let d = crate::geometry::vec3::distance(g.position[a], g.position[b]);
                c.push((i, j, (g.radius[a] + g.radius[b] - d).max(0.0), reduced_radius(g.radius[a], g.radius[b])));
            }
        }
        c
    }

    /// Makes the grains `members` (DEM indices; bonded to each other) one
    /// rigid clump: a [`RigidBody`] with their momentum and angular momentum
    /// (their motion relative to it is dropped), their bonds kept, their
    /// pairs out of the list. The implicit friction scheme only.
    pub fn form_clump(&mut self, members: &[usize]) {
        assert!(self.law.implicit_friction(), "rigid clumps need dem.friction_integration = \"implicit\"");
        let mut m: Vec<usize> = members.to_vec();
        m.sort_unstable();
        assert!(m.iter().all(|&i| !self.is_clumped(i)), "a grain is in one clump at most");
        let sub = self.grains.permuted(&m);
        let body = RigidBody::from_grains(&sub);
        let set: HashSet<u32> = m.iter().map(|&i| i as u32).collect();
        let within = |p: &PairEntry| p.in_contact && set.contains(&p.i) && set.contains(&p.j);
        // (in (i, j) order, whatever the order the pairs are stored in)
        let mut inner: Vec<usize> = (0..self.pairs.len()).filter(|&k| within(&self.pairs[k])).collect();
        inner.sort_unstable_by_key(|&k| (self.pairs[k].i, self.pairs[k].j));
        let bonds: Vec<(u32, u32)> = inner.iter().map(|&k| (self.pairs[k].i, self.pairs[k].j)).collect();
        let overlaps = inner.iter().map(|&k| (self.consts[k].r_red, self.overlap(k).max(0.0)));
        let r_max = sub.radius.iter().cloned().fold(0.0, f64::max);
        let weakest = Weakest::of(&self.law, overlaps, r_max);
        let g = &mut self.grains;
        let inverse = m.iter().map(|&i| (g.inv_mass[i], g.inv_inertia[i])).collect();
        for &i in &m {
            g.inv_mass[i] = 0.0;
            g.inv_inertia[i] = 0.0;
        }
        body.write_grains_at(g, &m);
        let n = g.len();
        self.clump_dp.resize(n, [0.0; 3]);
        self.clump_dl.resize(n, [0.0; 3]);
        for &i in &m {
            self.v_pred[i] = self.grains.velocity[i];
            self.fric_dv[i] = [0.0; 3];
            self.fric_dw[i] = [0.0; 3];
        }
        self.clumps.push(Clump {
            members: m.iter().map(|&i| i as u32).collect(),
            body,
            inverse,
            bonds,
            extent_m: extent(&sub),
            weakest,
            margin: Default::default(),
            held: vec![],
            held_sum_N: 0.0,
            force: [0.0; 3],
            torque: [0.0; 3],
        });
        self.refresh_clumps();
        // what its bonds hold now: the loads the DEM found them to carry without yielding
        let cl = self.clumps.last_mut().expect("just formed");
        let g = &self.grains;
        let res = residuals(
            &cl.body,
            cl.force,
            cl.torque,
            cl.members.iter().map(|&i| (g.position[i as usize], g.mass[i as usize], self.force[i as usize])),
        );
        cl.held = res.iter().map(|r| cl.body.to_body_frame(*r)).collect();
        cl.held_sum_N = res.iter().map(|r| crate::geometry::vec3::norm(*r)).sum();
    }

    /// Dissolves every clump: its grains DEM grains again, with their rigid
    /// velocities, its bonds bonds.
    pub fn dissolve_clumps(&mut self) {
        for w in &self.clump_wake {
            w.store(true, Ordering::Relaxed);
        }
        self.dissolve_woken();
    }

    /// Dissolves the clumps an event or the margin woke this step.
    pub(super) fn dissolve_woken(&mut self) {
        if !self.clump_wake.iter().any(|w| w.load(Ordering::Relaxed)) {
            return;
        }
        let woken: Vec<bool> = self.clump_wake.iter().map(|w| w.load(Ordering::Relaxed)).collect();
        let clumps = std::mem::take(&mut self.clumps);
        for (c, cl) in clumps.into_iter().enumerate() {
            if !woken[c] {
                self.clumps.push(cl);
                continue;
            }
            let m: Vec<usize> = cl.members.iter().map(|&i| i as usize).collect();
            cl.body.write_grains_at(&mut self.grains, &m);
            for (&i, &(im, ii)) in m.iter().zip(&cl.inverse) {
                self.grains.inv_mass[i] = im;
                self.grains.inv_inertia[i] = ii;
                self.v_pred[i] = self.grains.velocity[i];
                self.fric_dv[i] = [0.0; 3];
                self.fric_dw[i] = [0.0; 3];
            }
            self.restored.extend(&cl.bonds);
            self.clumps_dissolved += 1;
        }
        self.refresh_clumps();
    }

    /// After the clumps changed: each grain's clump, the neighbour list
    /// without the pairs inside a clump (and with the bonds of dissolved
    /// ones), the forces, the clumps' loads, and the energy reference (the
    /// potential of a clump's bonds is not in the sum while it lasts).
    fn refresh_clumps(&mut self) {
        self.clump_of = vec![NO_CLUMP; self.grains.len()];
        for (c, cl) in self.clumps.iter().enumerate() {
            for &i in &cl.members {
                self.clump_of[i as usize] = c as u32;
            }
        }
        self.clump_wake = (0..self.clumps.len()).map(|_| AtomicBool::new(false)).collect();
        // (the warm start of the damper sweep leaves out the pairs on a clump's grain:
        // with the clumps changed, the next sweep starts cold)
        self.clear_warm_start();
        self.rebuild();
        self.compute_forces(None);
        self.gather_clumps();
        self.energy_prev = Some(self.energy());
    }

    /// Each clump's force and torque about its centre of mass from its grains'
    /// (external and boundary contact) forces, and its load margin: one run
    /// out wakes it.
    pub(super) fn gather_clumps(&mut self) {
        let g = &self.grains;
        for (c, cl) in self.clumps.iter_mut().enumerate() {
            let x0 = cl.body.centre_m;
            let mut f = [0.0; 3];
            let mut t = [0.0; 3];
            for &i in &cl.members {
                let i = i as usize;
                let r = [g.position[i][0] - x0[0], g.position[i][1] - x0[1], g.position[i][2] - x0[2]];
                let ti = cross(r, self.force[i]);
                for d in 0..3 {
                    f[d] += self.force[i][d];
                    t[d] += ti[d] + self.torque[i][d];
                }
            }
            cl.force = f;
            cl.torque = t;
            let grains = cl.members.iter().map(|&i| (g.position[i as usize], g.mass[i as usize], self.force[i as usize]));
            let res = residuals(&cl.body, f, t, grains);
            cl.margin = bound(&res, cl.extent_m, &cl.weakest);
            let m = &cl.margin;
            // below the rigorous bound it holds whatever its loads; else while
            // its residual loads stay within `clump_load_growth` of those its
            // bonds were seen to hold (body frame)
            let safe = m.rolling.max(m.sliding) < self.clump_cap_fraction && m.creep_m_s < self.clump_creep_limit_m_s;
            if !safe && !cl.held.is_empty() {
                let change: f64 =
                    res.iter().zip(&cl.held).map(|(r, h)| crate::geometry::vec3::distance(cl.body.to_body_frame(*r), *h)).sum();
                if change > self.clump_load_growth * cl.held_sum_N {
                    self.clump_wake[c].store(true, Ordering::Relaxed);
                }
            }
        }
    }

    /// Half a kick `h` of each clump by its loads; its grains' velocities
    /// from it.
    pub(super) fn clump_kick(&mut self, h: f64) {
        for cl in &mut self.clumps {
            cl.body.kick(cl.force, cl.torque, h);
            write_velocities(
                &cl.body,
                &cl.members,
                &mut self.grains.position,
                &mut self.grains.velocity,
                &mut self.grains.angular_velocity,
            );
        }
    }

    /// The friction sweep's impulses on each clump's grains, to its body.
    pub(super) fn clump_impulses(&mut self) {
        for cl in &mut self.clumps {
            let x0 = cl.body.centre_m;
            let mut p = [0.0; 3];
            let mut l = [0.0; 3];
            for &i in &cl.members {
                let i = i as usize;
                let x = self.grains.position[i];
                let tq = cross([x[0] - x0[0], x[1] - x0[1], x[2] - x0[2]], self.clump_dp[i]);
                for d in 0..3 {
                    p[d] += self.clump_dp[i][d];
                    l[d] += tq[d] + self.clump_dl[i][d];
                }
                self.clump_dp[i] = [0.0; 3];
                self.clump_dl[i] = [0.0; 3];
            }
            cl.body.apply_impulse(p, l);
        }
    }

    /// Each clump's drift: its grains' positions, velocities (also as the
    /// velocity the normal dissipation sees) from it. Returns the largest
    /// squared displacement of a clump grain since the list was built, and
    /// the external forces' work over the step (J), at the velocities of the
    /// drift (as the grains').
    pub(super) fn clump_drift(&mut self, dt: f64) -> (f64, f64) {
        let mut disp2 = 0.0f64;
        let mut work = 0.0;
        let g = &mut self.grains;
        for cl in &mut self.clumps {
            write_velocities(&cl.body, &cl.members, &mut g.position, &mut g.velocity, &mut g.angular_velocity);
            for &i in &cl.members {
                let i = i as usize;
                work += dt * (0..3).map(|d| g.external_force[i][d] * g.velocity[i][d]).sum::<f64>();
            }
            cl.body.drift(dt);
            let m: Vec<usize> = cl.members.iter().map(|&i| i as usize).collect();
            cl.body.write_grains_at(g, &m);
            for &i in &m {
                self.v_pred[i] = g.velocity[i];
                disp2 = disp2.max(super::d2(&g.position[i], &self.at_rebuild[i]));
            }
        }
        (disp2, work)
    }
}

/// The grains' velocities v = V + Ω × (x − X) and ω = Ω from a body, at
/// their present positions.
fn write_velocities(body: &RigidBody, members: &[u32], x: &mut [V3], v: &mut [V3], w: &mut [V3]) {
    let omega = body.angular_velocity();
    let (c, vc) = (body.centre_m, body.velocity_m_s);
    for &i in members {
        let i = i as usize;
        let r = [x[i][0] - c[0], x[i][1] - c[1], x[i][2] - c[2]];
        let s = cross(omega, r);
        v[i] = [vc[0] + s[0], vc[1] + s[1], vc[2] + s[2]];
        w[i] = omega;
    }
}
