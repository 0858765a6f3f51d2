//! `coupling.mechanics = "partial-rigid"` in the DEM phase: integrate only the
//! grains whose contacts move (issue 19; rapier's island sleeping).
//!
//! After every transient step the grains are sorted into three kinds:
//! - **DEM grains**, in one [`Dem`] (all of them at the start of a transient);
//! - **rigid clusters**: a fragment of the DEM (a connected component of its
//!   contacts) that has *settled* — its contacts unchanged over the step and
//!   its rms creep relative to its own rigid motion below
//!   `coupling.rigid_creep_speed_m_s` and not above its value one step before
//!   (the whole aggregate's hand-back test, per fragment) — and that has no
//!   other grain within reach. It flies as one [`RigidBody`] under the sum of
//!   its grains' loads at the transient step;
//! - **ballistic grains**: a lone grain with no other grain within reach,
//!   moved under its load by velocity Verlet at the transient step (exact
//!   for the load held over the step, as the DEM holds it).
//!
//! - **rigid clumps inside the DEM**: a bonded set of DEM grains (at least
//!   `coupling.partial_rigid_min_clump_grains`) whose bonds the DEM saw hold
//!   over the last transient step: unchanged, no damper at its cap, and
//!   moving rigidly at its end (relative speed and spin below
//!   `rigid_creep_speed_m_s`); no grain of it bonded to another clump
//!   ([`Dem::form_clump`]). The DEM dissolves it at the step where a
//!   contact on it is made or broken, or its grains' residual loads (what
//!   its bonds carry) have changed by more than
//!   `coupling.partial_rigid_load_change` (`dem::clump`).
//!
//! "Within reach": a surface gap below the DEM's skin plus twice the distance
//! the pair can close in one transient step at its relative speed and
//! acceleration. A sleeping cluster or grain wakes (rejoins the DEM, with its
//! rigid velocities, so no energy changes) when a grain comes within reach;
//! every boundary wakes everything, since a new flow solution changes the
//! loads inside a cluster, which its rigid body cannot feel (docs/model.md,
//! "Partial-rigid"). Sleeping drops the settled fragment's residual creep
//! (below `rigid_creep_speed_m_s`) and keeps its momentum and angular
//! momentum exactly. While no grain sleeps, this is the DEM bit for bit.

use std::collections::HashMap;

use super::measure::{creep_speed, fragments};
use super::mechanics::{canonical_contacts, dem_order, Contact, Mechanics, Population};
use super::state::Counts;
use super::timer::Stage;
use super::Setup;
use crate::dem::clump::moves_rigidly;
use crate::dem::contact::ringl_urbassek::ContactLaw;
use crate::dem::rigid::RigidBody;
use crate::dem::system::{touching_pairs, Counters, Dem, Grains as DemGrains};
use crate::error::{Error, Result};
use crate::geometry::vec3::V3;

/// A group of grains that does not take DEM steps.
struct Island {
    /// Canonical grain indices.
    members: Vec<usize>,
    /// `None`: one ballistic grain.
    body: Option<RigidBody>,
    /// Its contacts (canonical indices): fixed while it sleeps.
    contacts: Vec<Contact>,
}

/// The DEM phase of `"partial-rigid"`.
pub struct IslandMotion {
    law: ContactLaw,
    dem_dt: f64,
    sticking_speed_m_s: f64,
    steps: u64,
    creep_limit_m_s: f64,
    /// `coupling.partial_rigid_clusters`: may a multi-grain fragment sleep?
    clusters: bool,
    /// The DEM of the awake grains (`None` when every grain sleeps) and their
    /// canonical indices, in the DEM's order.
    dem: Option<Dem>,
    awake: Vec<usize>,
    /// Each grain's `grain_id` (or index), for the DEM's error messages.
    ids: Vec<u32>,
    islands: Vec<Island>,
    contacts: Vec<Contact>,
    /// Counter increments of the DEMs this transient has retired, and the
    /// counters of the current one at its start.
    retired: Counters,
    dem_start: Counters,
    previous: Counters,
    creep_m_s: (f64, f64),
    /// Each DEM fragment's creep (m/s) and contact count after the last step,
    /// keyed by its smallest canonical grain index.
    fragment_creep: HashMap<usize, (f64, usize)>,
    /// `coupling.partial_rigid_min_clump_grains` and `…_load_change`.
    min_clump: usize,
    load_change: f64,
    /// The DEM's contacts after the last step (canonical indices), and its
    /// grains' state then (canonical order; DEM grains only).
    previous_bonds: std::collections::HashSet<(u32, u32)>,
    previous_state: DemGrains,
    /// Clumps formed inside the DEM during this transient.
    pub clumps_formed: u64,
}

impl IslandMotion {
    /// Every grain awake: the DEM of all grains, as `DemMotion` makes it.
    pub fn new(setup: &Setup, grains: &DemGrains) -> Self {
        Self::named(setup, grains, None)
    }

    /// The same, the DEM's error messages naming the grains by `ids` (`grain_id`).
    pub fn named(setup: &Setup, grains: &DemGrains, ids: Option<&[u32]>) -> Self {
        let cfg = &setup.cfg;
        // the DEM's order is `DemMotion`'s, so that while nothing sleeps the two DEMs are one
        let awake = dem_order(grains, &(0..grains.len()).collect::<Vec<_>>());
        let ids: Vec<u32> = ids.map_or_else(|| (0..grains.len() as u32).collect(), |v| v.to_vec());
        let dem_ids = awake.iter().map(|&i| ids[i]).collect();
        let mut dem = Dem::new(setup.law, grains.permuted(&awake), cfg.dem.time_step_s, setup.sticking_speed_m_s).with_grain_ids(dem_ids);
        dem.clump_load_growth = cfg.coupling.partial_rigid_load_change;
        dem.clump_creep_limit_m_s = cfg.coupling.rigid_creep_speed_m_s;
        dem.clear_yielded();
        let contacts = canonical_contacts(dem.contacts(), &awake);
        let previous_bonds = contacts.iter().map(|c| (c.0, c.1)).collect();
        let c = dem.counters;
        let creep = creep_speed(grains);
        IslandMotion {
            law: setup.law,
            dem_dt: cfg.dem.time_step_s,
            sticking_speed_m_s: setup.sticking_speed_m_s,
            steps: cfg.coupling.dem_steps_per_transient_step,
            creep_limit_m_s: cfg.coupling.rigid_creep_speed_m_s,
            clusters: cfg.coupling.partial_rigid_clusters,
            dem: Some(dem),
            awake,
            ids,
            islands: vec![],
            contacts,
            retired: Counters::default(),
            dem_start: c,
            previous: c,
            creep_m_s: (creep, creep),
            fragment_creep: HashMap::new(),
            min_clump: cfg.coupling.partial_rigid_min_clump_grains,
            load_change: cfg.coupling.partial_rigid_load_change,
            previous_bonds,
            previous_state: grains.clone(),
            clumps_formed: 0,
        }
    }

    /// A DEM of the awake grains.
    fn awake_dem(&self, grains: &DemGrains) -> Dem {
        let ids: Vec<u32> = self.awake.iter().map(|&i| self.ids[i]).collect();
        let mut d = Dem::new(self.law, grains.permuted(&self.awake), self.dem_dt, self.sticking_speed_m_s).with_grain_ids(ids);
        d.clump_load_growth = self.load_change;
        d.clump_creep_limit_m_s = self.creep_limit_m_s;
        d.clear_yielded();
        d
    }

    /// Makes rigid clumps of the DEM's locked cores (module docs): bonded sets
    /// of at least `min_clump` grains whose every bond has existed since the
    /// last step, never yielded in it, and moved rigidly at its end.
    fn form_clumps(&mut self) {
        let Some(dem) = &mut self.dem else {
            self.previous_bonds.clear();
            return;
        };
        let contacts = dem.contacts();
        let awake = &self.awake;
        let canon = |c: &Contact| {
            let (i, j) = (awake[c.0 as usize] as u32, awake[c.1 as usize] as u32);
            (i.min(j), i.max(j))
        };
        if self.clusters && self.law.implicit_friction() && self.awake.len() >= self.min_clump {
            let g = &dem.grains;
            let n = g.len();
            let mut locked = vec![true; n];
            let mut bonded = vec![false; n];
            let yielded: std::collections::HashSet<(u32, u32)> = dem.yielded_pairs().into_iter().collect();
            for c in &contacts {
                let (a, b) = (c.0 as usize, c.1 as usize);
                bonded[a] = true;
                bonded[b] = true;
                let held = self.previous_bonds.contains(&canon(c)) && !yielded.contains(&(c.0, c.1));
                if !held || !moves_rigidly(g, a, b, self.creep_limit_m_s) {
                    locked[a] = false;
                    locked[b] = false;
                }
            }
            for c in &contacts {
                // a grain bonded to a clump is on its boundary: a DEM grain
                let (a, b) = (c.0 as usize, c.1 as usize);
                if dem.is_clumped(a) != dem.is_clumped(b) {
                    locked[a] = false;
                    locked[b] = false;
                }
            }
            for a in 0..n {
                locked[a] &= bonded[a] && !dem.is_clumped(a);
            }
            let bonds: Vec<Contact> = contacts.iter().filter(|c| locked[c.0 as usize] && locked[c.1 as usize]).copied().collect();
            let (labels, sizes) = fragments(n, &bonds);
            let mut members: Vec<Vec<usize>> = vec![vec![]; sizes.len()];
            for a in (0..n).filter(|&a| locked[a]) {
                members[labels[a] as usize].push(a);
            }
            // and, as an island, its creep relative to its own rigid motion below the
            // limit and not above its value one step before (unless it is round-off:
            // below 1e-6 of the limit, 5e-11 m/s by default)
            let before = &self.previous_state;
            let limit = self.creep_limit_m_s;
            let settled = |m: &Vec<usize>| {
                let canonical: Vec<usize> = m.iter().map(|&a| awake[a]).collect();
                let now = creep_speed(&g.permuted(m));
                now < limit && (now <= creep_speed(&before.permuted(&canonical)) || now < 1e-6 * limit)
            };
            let chosen: Vec<Vec<usize>> = members.into_iter().filter(|m| m.len() >= self.min_clump && settled(m)).collect();
            for m in chosen {
                dem.form_clump(&m);
                self.clumps_formed += 1;
            }
        }
        self.previous_bonds = dem.contacts().iter().map(canon).collect();
        let d = &dem.grains;
        for (a, &i) in self.awake.iter().enumerate() {
            self.previous_state.position[i] = d.position[a];
            self.previous_state.velocity[i] = d.velocity[a];
            self.previous_state.angular_velocity[i] = d.angular_velocity[a];
        }
        dem.clear_yielded();
    }

    /// The counters of the whole set: bonds now (DEM and islands), events so far.
    fn totals(&self) -> Counters {
        let mut t = self.retired;
        if let Some(d) = &self.dem {
            let (c, s) = (d.counters, self.dem_start);
            t.bonds_formed += c.bonds_formed - s.bonds_formed;
            t.bonds_broken += c.bonds_broken - s.bonds_broken;
            t.subcritical_collisions += c.subcritical_collisions - s.subcritical_collisions;
            t.supercritical_collisions += c.supercritical_collisions - s.supercritical_collisions;
            t.neighbour_rebuilds += c.neighbour_rebuilds - s.neighbour_rebuilds;
            t.steps += c.steps - s.steps;
            t.long_step_retries += c.long_step_retries - s.long_step_retries;
            t.bonds = c.bonds;
            t.yielding_contacts = c.yielding_contacts;
        } else {
            t.bonds = 0;
            t.yielding_contacts = 0;
        }
        t.bonds += self.islands.iter().map(|s| s.contacts.len() as u64).sum::<u64>();
        t
    }

    /// Moves every sleeping island by `dt` under its grains' loads.
    fn move_islands(&mut self, grains: &mut DemGrains, dt: f64) {
        for isl in &mut self.islands {
            match &mut isl.body {
                Some(b) => {
                    let f: Vec<V3> = isl.members.iter().map(|&i| grains.external_force[i]).collect();
                    let (force, torque) = b.loads(&f);
                    b.step(force, torque, dt);
                    b.write_grains_at(grains, &isl.members);
                }
                None => {
                    let i = isl.members[0];
                    let a = grains.external_force[i].map(|f| f * grains.inv_mass[i]);
                    for k in 0..3 {
                        grains.velocity[i][k] += 0.5 * dt * a[k];
                        grains.position[i][k] += dt * grains.velocity[i][k];
                        grains.velocity[i][k] += 0.5 * dt * a[k];
                    }
                }
            }
        }
    }

    /// For each grain, the group it is in: its island's index, or
    /// `islands.len() + fragment label` for a DEM grain (fragments of the
    /// DEM's contacts).
    fn groups(&self, n: usize, dem_labels: &[u32]) -> Vec<usize> {
        let mut group = vec![usize::MAX; n];
        for (k, isl) in self.islands.iter().enumerate() {
            for &i in &isl.members {
                group[i] = k;
            }
        }
        for (a, &i) in self.awake.iter().enumerate() {
            group[i] = self.islands.len() + dem_labels[a] as usize;
        }
        group
    }

    /// After a step: wakes the islands something has come within reach of,
    /// puts the DEM's isolated settled fragments and lone grains to sleep.
    /// A sleeping grain found already touching another group was not woken
    /// in time (the pair closed more than the reach in one step): an error,
    /// since the DEM would take the contact for an old bond.
    fn regroup(&mut self, grains: &DemGrains, dt: f64) -> Result<()> {
        self.sleep_and_wake(grains, dt)?;
        self.form_clumps();
        Ok(())
    }

    /// The islands: wakes and puts to sleep (`regroup`).
    fn sleep_and_wake(&mut self, grains: &DemGrains, dt: f64) -> Result<()> {
        let n = grains.len();
        let dem_contacts: Vec<Contact> = self.dem.as_ref().map(|d| d.contacts()).unwrap_or_default();
        let (dem_labels, dem_sizes) = fragments(self.awake.len(), &dem_contacts);
        let group = self.groups(n, &dem_labels);
        let n_isl = self.islands.len();
        let skin = self.dem.as_ref().map_or_else(|| 0.1 * grains.radius.iter().cloned().fold(0.0, f64::max), |d| d.skin_m);
        let (near, touching) = groups_within_reach(grains, &group, n_isl, skin, dt);
        if let Some((i, j)) = touching {
            return Err(Error::Numerical(format!(
                "partial-rigid: grains {} and {} (grain_id) touch, one of them asleep: it was not woken in time \
                 (they closed more than the reach in one transient step); reduce coupling.dem_steps_per_transient_step",
                self.ids[i], self.ids[j]
            )));
        }
        // islands that something reached wake
        let wake: Vec<bool> = (0..n_isl).map(|k| near[k]).collect();
        // the DEM's fragments: contacts per fragment, members
        let mut members: Vec<Vec<usize>> = vec![vec![]; dem_sizes.len()];
        for (a, &i) in self.awake.iter().enumerate() {
            members[dem_labels[a] as usize].push(i);
        }
        let mut n_contacts = vec![0usize; dem_sizes.len()];
        for c in &dem_contacts {
            n_contacts[dem_labels[c.0 as usize] as usize] += 1;
        }
        let mut creep_now = HashMap::new();
        let mut sleep = vec![false; dem_sizes.len()];
        for (f, m) in members.iter().enumerate() {
            if near[n_isl + f] {
                continue;
            }
            if m.len() == 1 {
                sleep[f] = true;
                continue;
            }
            if !self.clusters {
                continue;
            }
            let c = creep_speed(&grains.permuted(m));
            let key = *m.iter().min().expect("a fragment has grains");
            creep_now.insert(key, (c, n_contacts[f]));
            if let Some(&(c_before, contacts_before)) = self.fragment_creep.get(&key) {
                sleep[f] = c < self.creep_limit_m_s && c <= c_before && contacts_before == n_contacts[f];
            }
        }
        self.fragment_creep = creep_now;
        if !wake.iter().any(|&w| w) && !sleep.iter().any(|&s| s) {
            return Ok(());
        }
        // the new sorting
        let mut awake: Vec<usize> = vec![];
        let mut islands = vec![];
        for (k, isl) in std::mem::take(&mut self.islands).into_iter().enumerate() {
            if wake[k] {
                awake.extend(&isl.members);
            } else {
                islands.push(isl);
            }
        }
        for (f, m) in members.into_iter().enumerate() {
            if !sleep[f] {
                awake.extend(&m);
                continue;
            }
            let sub = grains.permuted(&m);
            let contacts =
                touching_pairs(&sub).into_iter().map(|(i, j, d, r)| (m[i as usize] as u32, m[j as usize] as u32, d, r)).collect();
            let body = (m.len() > 1).then(|| RigidBody::from_grains(&sub));
            islands.push(Island { members: m, body, contacts });
        }
        // (sorted first, so that grains of one Morton cell go by their index)
        awake.sort_unstable();
        let awake = dem_order(grains, &awake);
        // retire the DEM, start the awake grains' one
        self.retired = self.totals();
        self.islands = islands;
        self.awake = awake;
        self.dem = (!self.awake.is_empty()).then(|| self.awake_dem(grains));
        self.dem_start = self.dem.as_ref().map(|d| d.counters).unwrap_or_default();
        // fragment keys follow the new DEM order
        let keep: std::collections::HashSet<usize> = self.awake.iter().copied().collect();
        self.fragment_creep.retain(|k, _| keep.contains(k));
        Ok(())
    }

    fn collect_contacts(&mut self) {
        let mut c: Vec<Contact> = match &self.dem {
            Some(d) => canonical_contacts(d.contacts(), &self.awake),
            None => vec![],
        };
        for isl in &self.islands {
            c.extend(&isl.contacts);
        }
        self.contacts = c;
    }
}

/// For each group (indexed as in `group`), whether a grain of another group
/// is within reach of one of its grains: a surface gap below `skin` plus
/// twice what the pair can close in `dt` at its relative speed and
/// acceleration. Also the first pair of grains of two groups, one of them
/// a sleeping island (a group below `islands`), that already touch. A cell
/// grid of the grains, O(n).
fn groups_within_reach(g: &DemGrains, group: &[usize], islands: usize, skin: f64, dt: f64) -> (Vec<bool>, Option<(usize, usize)>) {
    let n = g.len();
    let groups = group.iter().copied().max().map_or(0, |m| m + 1);
    let mut near = vec![false; groups];
    let mut touching = None;
    if n < 2 {
        return (near, touching);
    }
    let accel: Vec<V3> = (0..n).map(|i| g.external_force[i].map(|f| f * g.inv_mass[i])).collect();
    let closing = |i: usize, j: usize| -> f64 {
        let dv = crate::geometry::vec3::norm([
            g.velocity[i][0] - g.velocity[j][0],
            g.velocity[i][1] - g.velocity[j][1],
            g.velocity[i][2] - g.velocity[j][2],
        ]);
        let da = crate::geometry::vec3::norm([accel[i][0] - accel[j][0], accel[i][1] - accel[j][1], accel[i][2] - accel[j][2]]);
        2.0 * (dv * dt + 0.5 * da * dt * dt)
    };
    let r_max = g.radius.iter().cloned().fold(0.0, f64::max);
    let v_max = (0..n).map(|i| crate::geometry::vec3::norm(g.velocity[i])).fold(0.0, f64::max);
    let a_max = accel.iter().map(|a| crate::geometry::vec3::norm(*a)).fold(0.0, f64::max);
    let cell = 2.0 * r_max + skin + 2.0 * (2.0 * v_max * dt + a_max * dt * dt);
    let key = |p: &V3| ((p[0] / cell).floor() as i64, (p[1] / cell).floor() as i64, (p[2] / cell).floor() as i64);
    let mut cells: HashMap<(i64, i64, i64), Vec<usize>> = HashMap::new();
    for (i, p) in g.position.iter().enumerate() {
        cells.entry(key(p)).or_default().push(i);
    }
    for i in 0..n {
        let (cx, cy, cz) = key(&g.position[i]);
        for dx in -1..=1 {
            for dy in -1..=1 {
                for dz in -1..=1 {
                    let Some(list) = cells.get(&(cx + dx, cy + dy, cz + dz)) else { continue };
                    for &j in list {
                        if j <= i || group[i] == group[j] {
                            continue;
                        }
                        let gap = crate::geometry::vec3::distance(g.position[i], g.position[j]) - g.radius[i] - g.radius[j];
                        if gap < 0.0 && (group[i] < islands || group[j] < islands) && touching.is_none() {
                            touching = Some((i.min(j), i.max(j)));
                        }
                        if gap < skin + closing(i, j) {
                            near[group[i]] = true;
                            near[group[j]] = true;
                        }
                    }
                }
            }
        }
    }
    (near, touching)
}

impl Mechanics for IslandMotion {
    fn rigid(&self) -> bool {
        false
    }
    fn stage(&self) -> Stage {
        Stage::Dem
    }
    fn step(&mut self, grains: &mut DemGrains, loads: Vec<V3>, dt: f64) -> Result<()> {
        grains.external_force = loads;
        self.previous = self.totals();
        if let Some(dem) = &mut self.dem {
            // the ablation changes masses between steps; positions and velocities are the DEM's own
            // (a clump's grains keep the masses it was made with: its body's)
            let clumped: Vec<bool> = (0..self.awake.len()).map(|a| dem.is_clumped(a)).collect();
            let d = &mut dem.grains;
            for (a, &i) in self.awake.iter().enumerate() {
                d.external_force[a] = grains.external_force[i];
                if !clumped[a] {
                    d.mass[a] = grains.mass[i];
                    d.inv_mass[a] = grains.inv_mass[i];
                    d.inv_inertia[a] = grains.inv_inertia[i];
                }
            }
            dem.run_quiet(self.steps)?;
            let d = &dem.grains;
            for (a, &i) in self.awake.iter().enumerate() {
                grains.position[i] = d.position[a];
                grains.velocity[i] = d.velocity[a];
                grains.angular_velocity[i] = d.angular_velocity[a];
            }
        }
        self.move_islands(grains, dt);
        self.creep_m_s = (creep_speed(grains), self.creep_m_s.0);
        self.regroup(grains, dt)?;
        self.collect_contacts();
        Ok(())
    }
    fn contacts(&self) -> &[Contact] {
        &self.contacts
    }
    fn count(&self, counts: &mut Counts, at_start: &Counts) {
        let c = self.totals();
        counts.bonds = c.bonds;
        counts.bonds_formed = at_start.bonds_formed + c.bonds_formed;
        counts.bonds_broken = at_start.bonds_broken + c.bonds_broken;
        counts.supercritical = at_start.supercritical + c.supercritical_collisions;
        counts.dem_step_retries = at_start.dem_step_retries + c.long_step_retries;
        counts.dem_steps = at_start.dem_steps + c.steps;
        counts.yielding = c.yielding_contacts;
    }
    fn fragment_motion(&self, grains: &DemGrains, idx: &[usize]) -> (V3, f64) {
        super::mechanics::measured_motion(grains, idx)
    }
    fn dem_counters(&self) -> Option<(Counters, Counters)> {
        Some((self.totals(), self.previous))
    }
    fn creep(&self) -> Option<(f64, f64)> {
        Some(self.creep_m_s)
    }
    fn dem_step_s(&self) -> f64 {
        self.dem.as_ref().map_or(0.0, |d| d.last_step_s)
    }
    fn dem_local_grains(&self) -> u32 {
        self.dem.as_ref().map_or(0, |d| d.last_local_grains as u32)
    }
    fn population(&self) -> Population {
        let ballistic = self.islands.iter().filter(|s| s.body.is_none()).count() as u32;
        let (clumps, clumped) = self.dem.as_ref().map_or((0, 0), |d| (d.clumps().len() as u32, d.clumped_grains() as u32));
        Population {
            dem_grains: self.awake.len() as u32 - clumped,
            rigid_clusters: self.islands.len() as u32 - ballistic + clumps,
            ballistic_grains: ballistic,
        }
    }
}
