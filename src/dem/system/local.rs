//! Local (multirate) stepping (`dem.local_step_max_grains`, docs/model.md,
//! "The fast pairs' contacts in substeps"): while a long step of
//! `Dem::run_quiet` is taken, the few pairs it cannot resolve, and every other
//! pair of their grains, are integrated over it in substeps, the rest of the
//! aggregate and every other pair at the long step. The substeps take the
//! whole contact law (Eqs. 24–29) with implicit dampers (backward Euler per
//! pair, a warm-started Gauss–Seidel pass over the set's pairs each substep;
//! `dem.local_substep_friction = "implicit"`, the default) or as the paper's
//! explicit scheme (`"explicit"`, substeps of 0.1 × `dem.time_step_s`).
//!
//! The split is Strang's: each long step is the half kick of the other pairs'
//! forces, the implicit damper sweep over the other pairs (the sub-stepped
//! ones are not in contact for it), the drift of the other grains, while the
//! sub-stepped grains move in velocity-Verlet substeps under their pairs'
//! contact law; then the other pairs' forces at the new positions and their
//! half kick. The sub-stepped pairs' forces are left out of the long step's,
//! so each pair's force acts once; every force acts on both grains of its
//! pair, so momentum is kept to round-off.
//!
//! Which pairs: at each long step's start, those of the candidates whose
//! approach the long step does not resolve (the quiet test, `Dem::quiet_limit`),
//! with every other pair of their grains (a halo: the grain a collision
//! accelerates pushes its neighbours through pairs already sub-stepped). The
//! candidates are every pair at the first long step of a window and after a
//! rebuild of the lists, else the pairs of the grains sub-stepped in the step
//! before. A pair joins or leaves at a step's start: its force moves between
//! the long step's forces and the substeps'; joining, it takes the normal
//! dissipation the sweep still owed it; leaving, its normal dissipation starts
//! anew in the sweep (`NormalState::at_rest`).
//!
//! The sub-stepped grains fall apart into sets joined by no sub-stepped pair
//! (each collision with its halo); each set is integrated on its own, the sets
//! in parallel, at the one substep of the fastest pair of all, so the result is
//! the serial loop's to the bit on any number of threads.

use super::{d2, steps_to_deepest_overlap, Dem};
use crate::config::FrictionIntegration;
use crate::dem::contact::implicit::{damper_impulses_along, normal_impulse_due, Body, DamperFactors, Impulses, NormalState};
use crate::dem::contact::ringl_urbassek::{contact_with, normal_force_with};
use crate::error::{Error, Result};
use crate::geometry::vec3::V3;
use rayon::prelude::*;

/// Fewest substeps to a sub-stepped pair's deepest overlap (an elastic Hertz
/// estimate at three times its approach speed, `QUIET_SPEED_MARGIN`): the
/// substeps are explicit, so they resolve each collision finely.
pub const LOCAL_COLLISION_SUBSTEPS: f64 = 20.0;

/// The longest substep, as a fraction of `dem.time_step_s`: 1e-9 s at the
/// default, the paper's step (at 2e-9 s the breaking aggregate broke 5–8
/// bonds fewer than the paper's scheme; docs/model.md).
pub const LOCAL_SUBSTEP_FRACTION: f64 = 0.1;

/// Most substeps per long step (more: the long step fails and is taken again
/// shorter).
pub const LOCAL_MAX_SUBSTEPS: usize = 4096;

/// Pair-substeps of a long step (sub-stepped pairs × substeps) from which its
/// sets of sub-stepped grains are integrated in parallel (below, the threads'
/// start costs more than they save; the result is the same bits either way).
pub const LOCAL_PARALLEL_PAIR_SUBSTEPS: usize = 10_000;

/// A sub-stepped pair: its index in the pair list and its grains' slots.
struct SubPair {
    k: usize,
    a: usize,
    b: usize,
    r_sum: f64,
}

/// A set of sub-stepped grains joined by sub-stepped pairs: its slots
/// (ascending) and its pairs in the order of the sub-stepped pairs, with the
/// grains' places in `slots` for `a` and `b`.
struct Component {
    slots: Vec<usize>,
    pairs: Vec<SubPair>,
}

/// A component after its substeps.
struct Integrated {
    x: Vec<V3>,
    v: Vec<V3>,
    w: Vec<V3>,
    in_contact: Vec<bool>,
    /// Contacts made below and above the sticking speed, and broken.
    events: [u64; 3],
    /// The least resolved new contact: its steps to the deepest overlap, its
    /// grains and its approach speed.
    unresolved: Option<(f64, usize, usize, f64)>,
}

/// The contacts a set's substeps made below and above the sticking speed, and
/// broken; the least resolved new contact (as in [`Integrated`]).
#[derive(Default)]
struct Events {
    counts: [u64; 3],
    unresolved: Option<(f64, usize, usize, f64)>,
}

/// The components of `n` slots joined by the pairs `ps` (union–find), the
/// largest first (ties by their first slot), each with its pairs in their
/// order in `ps`.
fn components(n: usize, ps: &[SubPair]) -> Vec<Component> {
    fn root(parent: &mut [usize], mut a: usize) -> usize {
        while parent[a] != a {
            parent[a] = parent[parent[a]];
            a = parent[a];
        }
        a
    }
    let mut parent: Vec<usize> = (0..n).collect();
    for p in ps {
        let (ra, rb) = (root(&mut parent, p.a), root(&mut parent, p.b));
        if ra != rb {
            parent[ra.max(rb)] = ra.min(rb);
        }
    }
    // per slot: its component, numbered by first slot; its place in it
    let (mut comp, mut place) = (vec![usize::MAX; n], vec![0usize; n]);
    let mut out: Vec<Component> = Vec::new();
    for s in 0..n {
        let r = root(&mut parent, s);
        if comp[r] == usize::MAX {
            comp[r] = out.len();
            out.push(Component { slots: Vec::new(), pairs: Vec::new() });
        }
        let c = comp[r];
        comp[s] = c;
        place[s] = out[c].slots.len();
        out[c].slots.push(s);
    }
    for p in ps {
        out[comp[p.a]].pairs.push(SubPair { k: p.k, a: place[p.a], b: place[p.b], r_sum: p.r_sum });
    }
    out.sort_by_key(|c| (std::cmp::Reverse(c.slots.len()), c.slots[0]));
    out
}

/// The local stepping's state within one `Dem::run` of `Dem::run_quiet`.
#[derive(Debug, Clone, Default)]
pub(crate) struct Local {
    /// The quiet test's limit of the long step while the local stepping is on.
    limit: Option<f64>,
    /// The gap test's window (s).
    window_s: f64,
    /// The longest substep (s).
    max_substep_s: f64,
    /// The next update tests every pair (the window's first step), or takes
    /// this selection made already.
    full_test: bool,
    first: Option<(Vec<u32>, Vec<u32>)>,
    /// The sub-stepped pairs' contact flags, kept from the sweep.
    in_contact: Vec<bool>,
    /// The sub-stepped pairs (indices into the pair list, sorted) and their
    /// grains (sorted).
    pairs: Vec<u32>,
    grains: Vec<u32>,
    /// Per grain: its index in `grains`, or `u32::MAX`.
    slot: Vec<u32>,
    /// The sub-stepped grains' positions at the step's start.
    x0: Vec<V3>,
    pub stats: LocalStats,
}

/// What the local stepping did (cumulative).
#[derive(Debug, Clone, Copy, Default, PartialEq, serde::Serialize)]
pub struct LocalStats {
    /// Long steps taken with sub-stepped pairs.
    pub long_steps: u64,
    /// Their substeps, and the pairs and grains sub-stepped summed over them.
    pub substeps: u64,
    pub pair_substeps: u64,
    pub grain_steps: u64,
    /// Most grains sub-stepped in one long step, and since the start of the
    /// last `Dem::run_quiet`.
    pub max_grains: u64,
    pub call_max_grains: u64,
    /// The sets of sub-stepped grains joined by sub-stepped pairs, summed over
    /// the long steps (each set is integrated on its own), and the most grains
    /// in one.
    pub components: u64,
    pub max_component_grains: u64,
    /// Long steps whose sets were integrated in parallel.
    pub parallel_long_steps: u64,
    /// Long steps whose sub-stepped pairs were not those of the step before
    /// (their forces moved between the long step's and the substeps').
    pub selection_changes: u64,
    /// Wall time of the selection and the substeps (s), and of the selection
    /// alone (`Dem::local_update`).
    pub wall_s: f64,
    pub selection_s: f64,
}

impl Local {
    /// Whether the local stepping is on (a rebuild must find its pairs again).
    pub(crate) fn on(&self) -> bool {
        self.limit.is_some()
    }
}

impl Dem {
    /// What the local stepping did so far.
    pub fn local_stats(&self) -> LocalStats {
        self.local.stats
    }

    /// Whether the local stepping can be used (implicit friction with the
    /// path dissipation, no rigid clumps, `dem.local_step_max_grains` > 0).
    pub(crate) fn local_available(&self) -> bool {
        self.law.local_step_max_grains > 0 && self.law.implicit_friction() && self.law.path_dissipation() && self.clumps.is_empty()
    }

    /// The grains the local stepping would sub-step now for the long step's
    /// `limit` (the quiet test's) and the gap test's `window_s`: the pairs that
    /// fail the test and every other pair of their grains. None when more than
    /// `dem.local_step_max_grains` grains, or when a failing pair is at zero
    /// distance.
    pub(crate) fn local_selection(&self, limit: f64, window_s: f64, candidates: Option<&[u32]>) -> Option<(Vec<u32>, Vec<u32>)> {
        let failing = |k: usize| {
            let m = self.approach_metric(k, window_s);
            (m > limit).then_some(m)
        };
        let core: Vec<(u32, f64)> = match candidates {
            None => {
                (0..self.pairs.len()).into_par_iter().with_min_len(super::CHUNK).filter_map(|k| failing(k).map(|m| (k as u32, m))).collect()
            }
            Some(c) => c.iter().filter_map(|&k| failing(k as usize).map(|m| (k, m))).collect(),
        };
        if core.iter().any(|c| !c.1.is_finite()) {
            return None;
        }
        let max = self.law.local_step_max_grains;
        let mut grains: Vec<u32> = core.iter().flat_map(|&(k, _)| [self.pairs[k as usize].i, self.pairs[k as usize].j]).collect();
        grains.sort_unstable();
        grains.dedup();
        if grains.len() > max {
            return None;
        }
        // the halo: every pair of these grains
        let mut pairs: Vec<u32> = grains.iter().flat_map(|&g| self.pairs_of(g as usize)).collect();
        pairs.sort_unstable();
        pairs.dedup();
        let mut all: Vec<u32> = pairs.iter().flat_map(|&k| [self.pairs[k as usize].i, self.pairs[k as usize].j]).collect();
        all.sort_unstable();
        all.dedup();
        (all.len() <= max).then_some((pairs, all))
    }

    /// The pairs (indices) of grain `g`.
    fn pairs_of(&self, g: usize) -> impl Iterator<Item = u32> + '_ {
        let a = &self.as_i[self.as_i_start[g] as usize..self.as_i_start[g + 1] as usize];
        let b = &self.as_j[self.as_j_start[g] as usize..self.as_j_start[g + 1] as usize];
        a.iter().chain(b).copied()
    }

    /// The local stepping on for the coming long steps at the quiet test's
    /// `limit` and the gap test's `window_s` (the window's first step tests
    /// every pair).
    /// `first`: the selection for the first step, made already (else it tests
    /// every pair). `base_s` is `dem.time_step_s`.
    pub(crate) fn local_begin(&mut self, limit: f64, window_s: f64, first: Option<(Vec<u32>, Vec<u32>)>, base_s: f64) {
        let n = self.grains.len();
        self.local.limit = Some(limit);
        self.local.window_s = window_s;
        self.local.max_substep_s = match self.law.local_substep_friction {
            FrictionIntegration::Explicit => LOCAL_SUBSTEP_FRACTION * base_s,
            FrictionIntegration::Implicit => self.law.local_implicit_substep_s,
        };
        self.local.full_test = first.is_none();
        self.local.first = first;
        if self.local.slot.len() != n {
            self.local.slot = vec![u32::MAX; n];
        }
    }

    /// The local stepping off: the sub-stepped pairs' forces back among the
    /// long step's, their normal dissipation anew (no kick may be due).
    pub(crate) fn local_end(&mut self) {
        self.local.limit = None;
        let pairs = std::mem::take(&mut self.local.pairs);
        for &k in &pairs {
            self.move_pair_force(k as usize, 1.0);
            self.normal[k as usize] = NormalState::at_rest(self.pair_overlap(k as usize));
        }
        for &g in &self.local.grains {
            self.local.slot[g as usize] = u32::MAX;
        }
        self.local.grains.clear();
    }

    /// Pair `k`'s normal dissipation still due from its last step in the sweep
    /// (the second half of its path), given to its grains now: it joins the
    /// substeps, which dissipate from here on.
    fn take_dissipation_due(&mut self, k: usize) {
        let p = self.pairs[k];
        let (i, j) = (p.i as usize, p.j as usize);
        let k_h = self.consts[k].k_hertz(&self.law);
        let jn = normal_impulse_due(self.law.dissipation, k_h, &self.normal[k], self.time_step_s);
        if jn == 0.0 {
            return;
        }
        let g = &mut self.grains;
        let d_vec = [0, 1, 2].map(|c| g.position[j][c] - g.position[i][c]);
        let d = crate::geometry::vec3::norm(d_vec);
        if d == 0.0 {
            return;
        }
        for c in 0..3 {
            let n = d_vec[c] / d;
            g.velocity[i][c] -= jn * n * g.inv_mass[i];
            g.velocity[j][c] += jn * n * g.inv_mass[j];
        }
    }

    /// Pair `k`'s overlap now (≤ 0 apart).
    fn pair_overlap(&self, k: usize) -> f64 {
        let p = &self.pairs[k];
        p.r_sum - d2(&self.grains.position[p.i as usize], &self.grains.position[p.j as usize]).sqrt()
    }

    /// The conservative normal force of pair `k` at the positions now (on i,
    /// as the force loop adds it with the path dissipation), `sign` times it
    /// added to the grains' forces.
    fn move_pair_force(&mut self, k: usize, sign: f64) {
        let p = self.pairs[k];
        let (i, j) = (p.i as usize, p.j as usize);
        let (xi, xj) = (self.grains.position[i], self.grains.position[j]);
        let d_vec = [xj[0] - xi[0], xj[1] - xi[1], xj[2] - xi[2]];
        let dd = d_vec[0] * d_vec[0] + d_vec[1] * d_vec[1] + d_vec[2] * d_vec[2];
        if dd >= p.r_sum * p.r_sum || dd == 0.0 {
            return;
        }
        let d = dd.sqrt();
        let f = normal_force_with(&self.law, &self.consts[k], p.r_sum - d, 0.0) / d;
        for c in 0..3 {
            self.force[i][c] += sign * f * d_vec[c];
            self.force[j][c] -= sign * f * d_vec[c];
        }
    }

    /// At a long step's start: the pairs sub-stepped in it (their forces out of
    /// the long step's, those that leave back in), and their grains' positions.
    pub(crate) fn local_update(&mut self) -> Result<()> {
        let Some(limit) = self.local.limit else { return Ok(()) };
        let t0 = std::time::Instant::now();
        let selection = match self.local.first.take() {
            Some(first) => Some(first),
            None => {
                let candidates: Option<Vec<u32>> = if self.local.full_test {
                    None
                } else {
                    let mut c: Vec<u32> = self.local.grains.iter().flat_map(|&g| self.pairs_of(g as usize)).collect();
                    c.sort_unstable();
                    c.dedup();
                    Some(c)
                };
                self.local_selection(limit, self.local.window_s, candidates.as_deref())
            }
        };
        self.local.full_test = false;
        let Some((pairs, grains)) = selection else {
            return Err(Error::Numerical(format!(
                "DEM step {} (t = {} s): the local stepping would need more than dem.local_step_max_grains = {} grains",
                self.counters.steps, self.time_s, self.law.local_step_max_grains
            )));
        };
        if pairs != self.local.pairs {
            self.local.stats.selection_changes += 1;
            // a kick left for this step gives the last step's forces
            self.flush_kick();
            let old = std::mem::take(&mut self.local.pairs);
            let (mut a, mut b) = (0, 0);
            while a < old.len() || b < pairs.len() {
                let (o, n) = (old.get(a).copied().unwrap_or(u32::MAX), pairs.get(b).copied().unwrap_or(u32::MAX));
                if o < n {
                    // leaves: back among the long step's forces
                    self.move_pair_force(o as usize, 1.0);
                    self.normal[o as usize] = NormalState::at_rest(self.pair_overlap(o as usize));
                    a += 1;
                } else if n < o {
                    self.move_pair_force(n as usize, -1.0);
                    self.take_dissipation_due(n as usize);
                    self.normal[n as usize] = NormalState::default();
                    b += 1;
                } else {
                    a += 1;
                    b += 1;
                }
            }
            for &g in &self.local.grains {
                self.local.slot[g as usize] = u32::MAX;
            }
            for (s, &g) in grains.iter().enumerate() {
                self.local.slot[g as usize] = s as u32;
            }
            self.local.pairs = pairs;
            self.local.grains = grains;
        }
        let g = &self.grains;
        self.local.x0 = self.local.grains.iter().map(|&i| g.position[i as usize]).collect();
        // the sweep leaves the sub-stepped pairs to the substeps (they are not in contact for it)
        self.local.in_contact =
            self.local.pairs.iter().map(|&k| std::mem::replace(&mut self.pairs[k as usize].in_contact, false)).collect();
        let took = t0.elapsed().as_secs_f64();
        self.local.stats.wall_s += took;
        self.local.stats.selection_s += took;
        Ok(())
    }

    /// After the long step's drift over `dt`: the sub-stepped grains moved
    /// instead by their pairs' normal forces in substeps, from their positions
    /// at the step's start and the velocities the sweep left. Counts the
    /// contacts made and broken; returns the largest squared displacement
    /// since the last list rebuild and the external work's correction.
    pub(crate) fn local_substeps(&mut self, dt: f64) -> Result<(f64, f64)> {
        if self.local.pairs.is_empty() {
            return Ok((0.0, 0.0));
        }
        let t0 = std::time::Instant::now();
        for (&k, &c) in self.local.pairs.iter().zip(&self.local.in_contact) {
            self.pairs[k as usize].in_contact = c;
        }
        let law = &self.law;
        let ng = self.local.grains.len();
        let gr = &mut self.grains;
        let grains = &self.local.grains;
        let slot = &self.local.slot;
        let mut x: Vec<V3> = self.local.x0.clone();
        let v_drift: Vec<V3> = grains.iter().map(|&i| gr.velocity[i as usize]).collect();
        let mut v = v_drift.clone();
        let mut w: Vec<V3> = grains.iter().map(|&i| gr.angular_velocity[i as usize]).collect();
        let im: Vec<f64> = grains.iter().map(|&i| gr.inv_mass[i as usize]).collect();
        let ii: Vec<f64> = grains.iter().map(|&i| gr.inv_inertia[i as usize]).collect();
        // the pairs by their grains' slots
        let ps: Vec<SubPair> = self
            .local
            .pairs
            .iter()
            .map(|&k| {
                let p = &self.pairs[k as usize];
                SubPair { k: k as usize, a: slot[p.i as usize] as usize, b: slot[p.j as usize] as usize, r_sum: p.r_sum }
            })
            .collect();
        // the substep: fine enough for every pair's approach now (three times it)
        let mut fastest = 0.0f64;
        for p in &ps {
            let d_vec = [0, 1, 2].map(|c| x[p.b][c] - x[p.a][c]);
            let d = crate::geometry::vec3::norm(d_vec);
            let vn = (0..3).map(|c| (v[p.a][c] - v[p.b][c]) * d_vec[c]).sum::<f64>() / d;
            let inv = im[p.a] + im[p.b];
            let k_h = self.consts[p.k].k_hertz(law);
            fastest = fastest.max(super::QUIET_SPEED_MARGIN * vn.abs() * (inv * k_h) * (inv * k_h));
        }
        let resolved = (25.0 / (16.0 * fastest)).powf(0.2) / LOCAL_COLLISION_SUBSTEPS;
        let h_max = self.local.max_substep_s.min(if fastest > 0.0 { resolved } else { f64::INFINITY });
        let m = (dt / h_max).ceil().max(1.0);
        if m.is_nan() || m > LOCAL_MAX_SUBSTEPS as f64 {
            return Err(Error::Numerical(format!(
                "DEM step {} (t = {} s, time step {dt} s): the local stepping would need {m} substeps (at most {LOCAL_MAX_SUBSTEPS})",
                self.counters.steps, self.time_s
            )));
        }
        let m = m as usize;
        let h = dt / m as f64;
        let v_stick = self.sticking_speed_m_s;
        // the sub-stepped grains fall apart into sets joined by no sub-stepped
        // pair (each collision with its halo): each set is integrated on its own,
        // in parallel, with the same substep (so each grain's forces sum the same
        // pairs in the same order as one loop over all of them: the same bits)
        let comps = components(ng, &ps);
        if self.parallel && comps.len() > 1 && ps.len() * m >= LOCAL_PARALLEL_PAIR_SUBSTEPS {
            self.local.stats.parallel_long_steps += 1;
        }
        let consts = &self.consts;
        let pairs = &self.pairs;
        let implicit = law.local_substep_friction == FrictionIntegration::Implicit;
        let radius = &gr.radius;
        // pair p of set c at the positions x and velocities v (the set's slots): None
        // apart, else (x_b − x_a, its length, the approach speed); with `count`, a
        // contact made (below or above the sticking speed) or broken is counted, and
        // the least resolved new contact noted
        #[allow(clippy::too_many_arguments)]
        let touch = |c: &Component, p: &SubPair, x: &[V3], v: &[V3], im: &[f64], on: &mut bool, count: bool, ev: &mut Events| {
            let d_vec = [0, 1, 2].map(|c| x[p.b][c] - x[p.a][c]);
            let dd = d_vec[0] * d_vec[0] + d_vec[1] * d_vec[1] + d_vec[2] * d_vec[2];
            if !(dd < p.r_sum * p.r_sum && dd != 0.0) {
                if count && *on {
                    *on = false;
                    ev.counts[2] += 1;
                }
                return None;
            }
            let d = dd.sqrt();
            let vn = (0..3).map(|c| (v[p.a][c] - v[p.b][c]) * d_vec[c]).sum::<f64>() / d;
            if count && !*on {
                *on = true;
                ev.counts[if vn < v_stick { 0 } else { 1 }] += 1;
                let res =
                    if vn > 0.0 { steps_to_deepest_overlap(vn, im[p.a] + im[p.b], consts[p.k].k_hertz(law), h) } else { f64::INFINITY };
                if res < super::MIN_COLLISION_STEPS && ev.unresolved.is_none_or(|u| res < u.0) {
                    ev.unresolved = Some((res, grains[c.slots[p.a]] as usize, grains[c.slots[p.b]] as usize, vn));
                }
            }
            Some((d_vec, d, vn))
        };
        let warm = law.damper_warm_start;
        // `dem.local_substep_friction = "implicit"`: per substep the half kick of the
        // normal forces, the dampers of every touching pair over the substep (backward
        // Euler, one Gauss–Seidel pass in the set's pair order, started from each
        // pair's impulses of the substep before when `dem.damper_warm_start`), the
        // drift, the normal forces (Eqs. 1 and 25, the dissipation of the velocity
        // after the dampers) at the new positions and their half kick
        let implicit_substeps = |c: &Component,
                                 mut x: Vec<V3>,
                                 mut v: Vec<V3>,
                                 mut w: Vec<V3>,
                                 im: Vec<f64>,
                                 ii: Vec<f64>,
                                 mut in_contact: Vec<bool>|
         -> Integrated {
            let n = c.slots.len();
            let factors: Vec<DamperFactors> = c
                .pairs
                .iter()
                .map(|p| {
                    let (ga, gb) = (grains[c.slots[p.a]] as usize, grains[c.slots[p.b]] as usize);
                    DamperFactors::new(law, &consts[p.k], (radius[ga], radius[gb]), (im[p.a], ii[p.a]), (im[p.b], ii[p.b]), h)
                })
                .collect();
            let mut stored = vec![Impulses::default(); c.pairs.len()];
            let mut force = vec![[0.0f64; 3]; n];
            let mut ev = Events::default();
            let mut normal_forces = |x: &[V3], v: &[V3], force: &mut [V3], count: bool| {
                force.iter_mut().for_each(|f| *f = [0.0; 3]);
                for (p, on) in c.pairs.iter().zip(in_contact.iter_mut()) {
                    let Some((d_vec, d, vn)) = touch(c, p, x, v, &im, on, count, &mut ev) else { continue };
                    let f = normal_force_with(law, &consts[p.k], p.r_sum - d, vn) / d;
                    for c in 0..3 {
                        force[p.a][c] += f * d_vec[c];
                        force[p.b][c] -= f * d_vec[c];
                    }
                }
            };
            normal_forces(&x, &v, &mut force, false);
            for _ in 0..m {
                for s in 0..n {
                    for c in 0..3 {
                        v[s][c] += 0.5 * h * force[s][c] * im[s];
                    }
                }
                if warm {
                    for (p, imp) in c.pairs.iter().zip(&stored) {
                        let (mut bi, mut bj) = (
                            Body { v: v[p.a], w: w[p.a], inv_mass: im[p.a], inv_inertia: ii[p.a] },
                            Body { v: v[p.b], w: w[p.b], inv_mass: im[p.b], inv_inertia: ii[p.b] },
                        );
                        imp.apply(&mut bi, &mut bj);
                        (v[p.a], w[p.a], v[p.b], w[p.b]) = (bi.v, bi.w, bj.v, bj.w);
                    }
                }
                for ((p, f), imp) in c.pairs.iter().zip(&factors).zip(stored.iter_mut()) {
                    let (mut bi, mut bj) = (
                        Body { v: v[p.a], w: w[p.a], inv_mass: im[p.a], inv_inertia: ii[p.a] },
                        Body { v: v[p.b], w: w[p.b], inv_mass: im[p.b], inv_inertia: ii[p.b] },
                    );
                    // (the warm start's impulses taken back first)
                    imp.negated().apply(&mut bi, &mut bj);
                    *imp = Impulses::default();
                    let d_vec = [0, 1, 2].map(|c| x[p.b][c] - x[p.a][c]);
                    let dd = d_vec[0] * d_vec[0] + d_vec[1] * d_vec[1] + d_vec[2] * d_vec[2];
                    if dd < p.r_sum * p.r_sum && dd != 0.0 {
                        let d = dd.sqrt();
                        let nrm = d_vec.map(|c| c / d);
                        let (_, new) = damper_impulses_along(law, &consts[p.k], f, nrm, d, p.r_sum - d, h, &bi, &bj);
                        new.apply(&mut bi, &mut bj);
                        if warm {
                            *imp = new;
                        }
                    }
                    (v[p.a], w[p.a], v[p.b], w[p.b]) = (bi.v, bi.w, bj.v, bj.w);
                }
                for s in 0..n {
                    for c in 0..3 {
                        x[s][c] += h * v[s][c];
                    }
                }
                normal_forces(&x, &v, &mut force, true);
                for s in 0..n {
                    for c in 0..3 {
                        v[s][c] += 0.5 * h * force[s][c] * im[s];
                    }
                }
            }
            Integrated { x, v, w, in_contact, events: ev.counts, unresolved: ev.unresolved }
        };
        let work = |c: &Component| -> Integrated {
            let n = c.slots.len();
            let mut x: Vec<V3> = c.slots.iter().map(|&s| x[s]).collect();
            let mut v: Vec<V3> = c.slots.iter().map(|&s| v[s]).collect();
            let mut w: Vec<V3> = c.slots.iter().map(|&s| w[s]).collect();
            let im: Vec<f64> = c.slots.iter().map(|&s| im[s]).collect();
            let ii: Vec<f64> = c.slots.iter().map(|&s| ii[s]).collect();
            let mut in_contact: Vec<bool> = c.pairs.iter().map(|p| pairs[p.k].in_contact).collect();
            let mut force = vec![[0.0f64; 3]; n];
            let mut torque = vec![[0.0f64; 3]; n];
            let mut ev = Events::default();
            // forces on the slots at x with the approach speeds of v; contacts made and broken
            let mut forces = |x: &[V3], v: &[V3], w: &[V3], force: &mut [V3], torque: &mut [V3], count: bool| {
                force.iter_mut().for_each(|f| *f = [0.0; 3]);
                torque.iter_mut().for_each(|t| *t = [0.0; 3]);
                for (p, on) in c.pairs.iter().zip(in_contact.iter_mut()) {
                    let Some((d_vec, d, _)) = touch(c, p, x, v, &im, on, count, &mut ev) else { continue };
                    // the whole contact law, explicit (Eqs. 24–29)
                    let v_rel = [0, 1, 2].map(|c| v[p.a][c] - v[p.b][c]);
                    let r = contact_with(law, &consts[p.k], d_vec, d, p.r_sum - d, v_rel, w[p.a], w[p.b]);
                    for c in 0..3 {
                        force[p.a][c] += r.force_i[c];
                        force[p.b][c] -= r.force_i[c];
                        torque[p.a][c] += r.torque_i[c];
                        torque[p.b][c] += r.torque_j[c];
                    }
                }
            };
            if implicit {
                return implicit_substeps(c, x, v, w, im, ii, in_contact);
            }
            forces(&x, &v, &w, &mut force, &mut torque, false);
            for _ in 0..m {
                for s in 0..n {
                    for c in 0..3 {
                        v[s][c] += 0.5 * h * force[s][c] * im[s];
                        w[s][c] += 0.5 * h * torque[s][c] * ii[s];
                        x[s][c] += h * v[s][c];
                    }
                }
                forces(&x, &v, &w, &mut force, &mut torque, true);
                for s in 0..n {
                    for c in 0..3 {
                        v[s][c] += 0.5 * h * force[s][c] * im[s];
                        w[s][c] += 0.5 * h * torque[s][c] * ii[s];
                    }
                }
            }
            Integrated { x, v, w, in_contact, events: ev.counts, unresolved: ev.unresolved }
        };
        // (the largest sets first, so that two threads share the work evenly)
        let done: Vec<Integrated> = if self.parallel && comps.len() > 1 && ps.len() * m >= LOCAL_PARALLEL_PAIR_SUBSTEPS {
            comps.par_iter().with_max_len(1).map(work).collect()
        } else {
            comps.iter().map(work).collect()
        };
        let mut events = [0u64; 3];
        let mut unresolved: Option<(f64, usize, usize, f64)> = None;
        for (c, r) in comps.iter().zip(done) {
            for (l, &s) in c.slots.iter().enumerate() {
                (x[s], v[s], w[s]) = (r.x[l], r.v[l], r.w[l]);
            }
            for (p, on) in c.pairs.iter().zip(r.in_contact) {
                self.pairs[p.k].in_contact = on;
            }
            for (e, n) in events.iter_mut().zip(r.events) {
                *e += n;
            }
            if let Some(u) = r.unresolved {
                if unresolved.is_none_or(|best| u.0 < best.0) {
                    unresolved = Some(u);
                }
            }
        }
        if let Some((res, a, b, vn)) = unresolved {
            return Err(Error::Numerical(format!(
                "DEM step {} (t = {} s, substep {h} s): {} collide at {vn:.3} m/s, which the local substep resolves in only \
                 {res:.1} steps to the deepest overlap",
                self.counters.steps,
                self.time_s,
                self.pair_name(a, b)
            )));
        }
        let [sub, sup, broken] = events;
        self.counters.bonds_formed += sub + sup;
        self.counters.subcritical_collisions += sub;
        self.counters.supercritical_collisions += sup;
        self.counters.bonds += sub + sup;
        self.counters.bonds_broken += broken;
        self.counters.bonds -= broken.min(self.counters.bonds);
        // the grains where their substeps took them; the velocity the force loop's
        // normal dissipation and event counts see at the step's end, as the drift's
        let (mut disp2, mut work) = (0.0f64, 0.0);
        let gr = &mut self.grains;
        for (s, &i) in self.local.grains.iter().enumerate() {
            let i = i as usize;
            for c in 0..3 {
                if gr.inv_mass[i] > 0.0 {
                    work += gr.external_force[i][c] * (x[s][c] - self.local.x0[s][c] - dt * v_drift[s][c]);
                }
                gr.position[i][c] = x[s][c];
                gr.velocity[i][c] = v[s][c];
                gr.angular_velocity[i][c] = w[s][c];
                self.v_pred[i][c] = v[s][c] + 0.5 * dt * self.force[i][c] * gr.inv_mass[i] + 0.5 * self.fric_dv[i][c];
            }
            disp2 = disp2.max(d2(&gr.position[i], &self.at_rebuild[i]));
        }
        let st = &mut self.local.stats;
        st.long_steps += 1;
        st.substeps += m as u64;
        st.pair_substeps += (m * ps.len()) as u64;
        st.grain_steps += ng as u64;
        st.max_grains = st.max_grains.max(ng as u64);
        st.components += comps.len() as u64;
        st.max_component_grains = st.max_component_grains.max(comps[0].slots.len() as u64);
        st.call_max_grains = st.call_max_grains.max(ng as u64);
        st.wall_s += t0.elapsed().as_secs_f64();
        Ok((disp2, work))
    }

    /// After the long step's force loop: the sub-stepped pairs' forces out of
    /// the long step's (their normal dissipation is the substeps').
    pub(crate) fn local_exclude(&mut self) {
        if self.local.limit.is_none() {
            return;
        }
        let pairs = std::mem::take(&mut self.local.pairs);
        for &k in &pairs {
            self.move_pair_force(k as usize, -1.0);
            self.normal[k as usize] = NormalState::default();
        }
        self.local.pairs = pairs;
    }

    /// After a rebuild of the neighbour lists: the sub-stepped pairs by their
    /// grains in the new lists (a pair no longer listed drops out: apart
    /// beyond the lists' reach, its force is zero).
    pub(crate) fn local_remap(&mut self, old: &[(u32, u32)]) {
        let mut pairs: Vec<u32> = old
            .iter()
            .filter_map(|&(i, j)| {
                self.as_i[self.as_i_start[i as usize] as usize..self.as_i_start[i as usize + 1] as usize]
                    .iter()
                    .copied()
                    .find(|&k| self.pairs[k as usize].j == j)
            })
            .collect();
        pairs.sort_unstable();
        self.local.pairs = pairs;
        // (pairs new to the lists: the next step tests every pair)
        self.local.full_test = true;
    }

    /// The sub-stepped pairs as grain pairs (for `local_remap`).
    pub(crate) fn local_pair_grains(&self) -> Vec<(u32, u32)> {
        self.local.pairs.iter().map(|&k| (self.pairs[k as usize].i, self.pairs[k as usize].j)).collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn pair(a: usize, b: usize) -> SubPair {
        SubPair { k: 10 * a + b, a, b, r_sum: 1.0 }
    }

    #[test]
    fn components_split_the_slots_by_their_pairs_largest_first() {
        // slots 0-1-4 (a chain), 2-3, 5 alone, 6-7-8 joined late (8-6 after 7-8)
        let ps = [pair(0, 1), pair(2, 3), pair(1, 4), pair(7, 8), pair(8, 6)];
        let c = components(9, &ps);
        let slots: Vec<Vec<usize>> = c.iter().map(|c| c.slots.clone()).collect();
        assert_eq!(slots, vec![vec![0, 1, 4], vec![6, 7, 8], vec![2, 3], vec![5]]);
        // each component's pairs in their order, by the slots' places in it
        let pairs = |i: usize| c[i].pairs.iter().map(|p| (p.k, p.a, p.b)).collect::<Vec<_>>();
        assert_eq!(pairs(0), vec![(1, 0, 1), (14, 1, 2)]);
        assert_eq!(pairs(1), vec![(78, 1, 2), (86, 2, 0)]);
        assert_eq!(pairs(2), vec![(23, 0, 1)]);
        assert!(c[3].pairs.is_empty());
        // every slot once, every pair once
        let mut all: Vec<usize> = slots.concat();
        all.sort();
        assert_eq!(all, (0..9).collect::<Vec<_>>());
        assert_eq!(c.iter().map(|c| c.pairs.len()).sum::<usize>(), ps.len());
    }
}
