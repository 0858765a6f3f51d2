//! The many-grain DEM of Eqs. 21–23: translation and rotation of every grain
//! under its external (aerodynamic) force and the contact forces and moments
//! of the Ringl & Urbassek law. Structure-of-arrays state, Verlet neighbour
//! lists with a skin built on a cell grid, and a rayon force loop whose
//! per-pair results are summed in pair order, so the result does not depend
//! on the thread count.
//!
//! The step (docs/model.md, "Time integration of the dampers"), with
//! `dem.friction_integration = "implicit"`:
//! 1. half kick of the conservative and external forces;
//! 2. the friction dampers of every touching pair by backward Euler
//!    ([`super::contact::implicit`]), swept over the pairs colour by colour (no
//!    two pairs of a colour share a grain, so a colour runs in parallel and the
//!    result is the same for any thread count);
//! 3. drift;
//! 4. normal forces (Hertz, adhesion and the clamped dissipation of Eq. 25)
//!    at the new positions, and the second half kick.
//!
//! The reported velocity at the step's end carries half of the step's
//! friction impulse (the other half is taken back by the next step's first
//! kick), so that a steady creep reads F/η. With `"explicit"` the friction is a
//! force of the half-step velocities inside velocity Verlet (the paper's
//! scheme; stable only below ~5e-9 s).

mod clumps;
mod local;
pub use local::LocalStats;

pub use clumps::NO_CLUMP;

use super::clump::Clump;
use super::contact::implicit::{
    damper_impulses_along, dampers_of, normal_damper, normal_damper_of, normal_state, normal_state_of, unit_normal, Body, DamperFactors,
    DamperPair, Impulses, NormalState, NOT_STEPPED,
};
use super::contact::lanes::{lane3, set_lane3, LaneMask, Lanes, Real, LANES};
use super::contact::ringl_urbassek::{contact_with, normal_force_of, normal_force_with, ContactLaw, PairConstants};
use crate::error::{Error, Result};
use crate::geometry::vec3::norm;
use rayon::prelude::*;
use rustc_hash::{FxHashMap, FxHashSet};
use std::collections::HashMap;

use crate::geometry::vec3::V3;

/// Grain state, structure of arrays. A grain with `inv_mass` 0 does not move,
/// one with `inv_inertia` 0 does not turn (for tests and fixtures).
#[derive(Debug, Clone, Default, PartialEq, serde::Serialize, serde::Deserialize)]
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
    /// The grains reordered: grain k of the result is grain `order[k]` of self.
    pub fn permuted(&self, order: &[usize]) -> Grains {
        let pick3 = |v: &Vec<V3>| order.iter().map(|&i| v[i]).collect();
        let pick = |v: &Vec<f64>| order.iter().map(|&i| v[i]).collect();
        Grains {
            position: pick3(&self.position),
            velocity: pick3(&self.velocity),
            angular_velocity: pick3(&self.angular_velocity),
            radius: pick(&self.radius),
            mass: pick(&self.mass),
            inv_mass: pick(&self.inv_mass),
            inv_inertia: pick(&self.inv_inertia),
            external_force: pick3(&self.external_force),
            external_torque: pick3(&self.external_torque),
        }
    }

    pub fn len(&self) -> usize {
        self.position.len()
    }
    pub fn is_empty(&self) -> bool {
        self.position.is_empty()
    }
    /// Sets grain i's mass (an ablating grain), with its inverse mass and
    /// the inverse inertia of a solid sphere of its (contact) radius.
    pub fn set_mass(&mut self, i: usize, m: f64) {
        self.mass[i] = m;
        self.inv_mass[i] = 1.0 / m;
        self.inv_inertia[i] = 1.0 / (0.4 * m * self.radius[i] * self.radius[i]);
    }
    /// Keeps the grains with `keep[i]`, in order (one pass per column).
    pub fn retain(&mut self, keep: &[bool]) {
        retain_by(&mut self.position, keep);
        retain_by(&mut self.velocity, keep);
        retain_by(&mut self.angular_velocity, keep);
        retain_by(&mut self.radius, keep);
        retain_by(&mut self.mass, keep);
        retain_by(&mut self.inv_mass, keep);
        retain_by(&mut self.inv_inertia, keep);
        retain_by(&mut self.external_force, keep);
        retain_by(&mut self.external_torque, keep);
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

/// Keeps the elements `i` of `v` with `keep[i]`, in order; an empty `v`
/// stays empty (a column not filled yet).
pub fn retain_by<T>(v: &mut Vec<T>, keep: &[bool]) {
    if v.is_empty() {
        return;
    }
    let mut k = keep.iter();
    v.retain(|_| *k.next().expect("one flag per element"));
}

/// The touching pairs of grains at rest: (i, j, overlap δ, reduced radius)
/// for every pair closer than the sum of the radii, sorted by (i, j) — the
/// contacts a fresh [`Dem`] starts with (its bonds), without building one.
pub fn touching_pairs(g: &Grains) -> Vec<(u32, u32, f64, f64)> {
    let n = g.len();
    let r_max = g.radius.iter().cloned().fold(0.0, f64::max);
    if n == 0 || r_max <= 0.0 {
        return vec![];
    }
    let reach = 2.0 * r_max;
    let key = |p: &V3| ((p[0] / reach).floor() as i64, (p[1] / reach).floor() as i64, (p[2] / reach).floor() as i64);
    let mut cells: HashMap<(i64, i64, i64), Vec<u32>> = HashMap::new();
    for (i, p) in g.position.iter().enumerate() {
        cells.entry(key(p)).or_default().push(i as u32);
    }
    let mut pairs = vec![];
    for i in 0..n {
        let (cx, cy, cz) = key(&g.position[i]);
        for dx in -1..=1 {
            for dy in -1..=1 {
                for dz in -1..=1 {
                    for &j in cells.get(&(cx + dx, cy + dy, cz + dz)).map(|v| v.as_slice()).unwrap_or(&[]) {
                        let ju = j as usize;
                        if ju <= i {
                            continue;
                        }
                        let r_sum = g.radius[i] + g.radius[ju];
                        let dd = d2(&g.position[i], &g.position[ju]);
                        if dd < r_sum.powi(2) {
                            pairs.push((i as u32, j, (r_sum - dd.sqrt()).max(0.0), PairConstants::new(g.radius[i], g.radius[ju]).r_red));
                        }
                    }
                }
            }
        }
    }
    pairs.sort_by_key(|p| (p.0, p.1));
    pairs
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
    /// Contacts with a friction term at its cap (yielding) in the last step.
    pub yielding_contacts: u64,
    pub steps: u64,
    /// Long transient steps of `Dem::run_quiet` that failed and were taken
    /// again at a shorter step.
    pub long_step_retries: u64,
}

/// Wall time spent in each part of the step (s).
#[derive(Debug, Clone, Copy, Default, PartialEq, serde::Serialize)]
pub struct Timers {
    /// The drift, and the first half kick where it is a pass of its own
    /// (with clumps, or `Dem::set_kick_in_sweep(false)`).
    pub drift_s: f64,
    /// Neighbour-list rebuilds.
    pub rebuild_s: f64,
    /// The pair loop (contact law).
    pub pairs_s: f64,
    /// Summing the pair results per grain.
    pub gather_s: f64,
    /// Stability checks.
    pub check_s: f64,
    /// The implicit friction sweep (with the first half kick done in its
    /// blocks, the default without clumps).
    pub friction_s: f64,
    /// `Dem::run_quiet`: the test of the pairs' approach speeds, and the copy
    /// of the DEM a long step is taken again from if it fails.
    pub long_step_s: f64,
}

/// One entry of the Verlet list: what the loop reads for every pair (the
/// contact constants are in a parallel array, read only for touching pairs).
#[derive(Debug, Clone, Copy, PartialEq)]
struct PairEntry {
    i: u32,
    j: u32,
    r_sum: f64,
    in_contact: bool,
}

/// What one pair did this step, as grain i sees it: the force and moment on i
/// (split from the moment on j and the overlap, so that each pass reads only
/// what it needs). Zero without contact.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
struct PairOut {
    force_i: V3,
    torque_i: V3,
}

/// One lane group's per-pair numbers that change only with the neighbour
/// list (and the damper factors with the step), lane by lane: the sweep and the
/// force loop load each as one vector instead of filling it lane by lane.
/// Lanes past the group's pairs hold harmless values and are never written back.
#[derive(Debug, Clone, Copy, PartialEq)]
struct GroupPack {
    r_sum: Lanes,
    k_h: Lanes,
    r_red: Lanes,
    f_adh: Lanes,
    lever_i: Lanes,
    sliding: Lanes,
    rotation: Lanes,
}

impl GroupPack {
    const EMPTY: GroupPack = GroupPack {
        r_sum: Lanes([0.5; LANES]),
        k_h: Lanes([1.0; LANES]),
        r_red: Lanes([1e-5; LANES]),
        f_adh: Lanes([0.0; LANES]),
        lever_i: Lanes([0.5; LANES]),
        sliding: Lanes([0.0; LANES]),
        rotation: Lanes([0.0; LANES]),
    };
}

/// Flags that the parallel loops set (`Relaxed` stores), cloned by value.
#[derive(Debug, Default)]
pub(crate) struct Flags(Vec<std::sync::atomic::AtomicBool>);

impl Clone for Flags {
    fn clone(&self) -> Self {
        self.0.iter().map(|f| std::sync::atomic::AtomicBool::new(f.load(std::sync::atomic::Ordering::Relaxed))).collect()
    }
}

impl std::ops::Deref for Flags {
    type Target = [std::sync::atomic::AtomicBool];
    fn deref(&self) -> &Self::Target {
        &self.0
    }
}

impl FromIterator<std::sync::atomic::AtomicBool> for Flags {
    fn from_iter<I: IntoIterator<Item = std::sync::atomic::AtomicBool>>(it: I) -> Self {
        Flags(it.into_iter().collect())
    }
}

impl<'a> IntoIterator for &'a Flags {
    type Item = &'a std::sync::atomic::AtomicBool;
    type IntoIter = std::slice::Iter<'a, std::sync::atomic::AtomicBool>;
    fn into_iter(self) -> Self::IntoIter {
        self.0.iter()
    }
}

/// The DEM of a set of grains. `Clone` is a snapshot of its whole state (a
/// long step that fails is taken again from one: `Dem::run_quiet`).
#[derive(Clone)]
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
    pub timers: Timers,
    pub time_s: f64,
    /// Work done by the external forces so far (J).
    pub external_work_J: f64,
    energy_prev: Option<(f64, f64)>,
    /// Set by [`Dem::run`] for a step whose second half kick may wait for the
    /// next step's first (one pass over the grains instead of two).
    defer_kick: bool,
    /// The time step of a second half kick left for the next step's first kick.
    kick_due: Option<f64>,
    pairs: Vec<PairEntry>,
    consts: Vec<PairConstants>,
    out: Vec<PairOut>,
    /// The moment on j of each pair.
    out_torque_j: Vec<V3>,
    /// Largest overlap / r_red of the last pair loop, with its pair.
    worst: (f64, u32, u32),

    /// For each grain, its pairs (their indices) in (i, j) order, whatever the
    /// order the pairs are stored in: grain i's pairs as the first grain are
    /// listed in `as_i` from `as_i_start[i]` to `as_i_start[i + 1]`; its pairs
    /// as the second grain in `as_j` from `as_j_start[i]`. With implicit
    /// friction the pairs are stored in the order of the damper sweep (which
    /// then reads them one after the other); explicit: in (i, j) order.
    as_i_start: Vec<u32>,
    as_i: Vec<u32>,
    as_j: Vec<u32>,
    as_j_start: Vec<u32>,
    force: Vec<V3>,
    torque: Vec<V3>,
    at_rebuild: Vec<V3>,
    chunk_buf: Vec<(f64, f64)>,
    parallel: bool,
    /// The implicit friction sweep's order. Pairs whose two grains lie in one
    /// block of `block_grains` consecutive grains, by block (then pair index), and
    /// where each block starts: blocks share no grain and run in parallel.
    block_order: Vec<u32>,
    block_start: Vec<u32>,
    /// The other pairs by colour (then pair index), and where each colour
    /// starts. The last class (if any) holds the pairs that found no free
    /// colour and is swept serially.
    colour_order: Vec<u32>,
    colour_start: Vec<u32>,
    /// Grains per block of the sweep's order (`BLOCK`).
    block_grains: usize,
    /// The sweep's pairs in groups of at most `LANES` consecutive pairs that
    /// share no grain, solved side by side (`lane_groups`): where each group
    /// starts (and the number of pairs last), and each block's and colour
    /// class's first group (and their number last).
    group_start: Vec<u32>,
    /// Each lane group's constants, lane by lane (the damper factors for `damper_dt`).
    packs: Vec<GroupPack>,
    block_groups: Vec<u32>,
    class_groups: Vec<u32>,
    /// The lane groups side by side in the sweep and the force loop (else one
    /// pair at a time: the same bits).
    lanes: bool,
    /// The first half kick inside the sweep's blocks (`friction_sweep`) rather
    /// than a pass of its own (the same bits; `set_kick_in_sweep`).
    kick_in_sweep: bool,
    /// Each pair's backward-Euler factors, for the step `damper_dt`.
    dampers: Vec<DamperFactors>,
    damper_dt: f64,
    /// Each pair's damper impulses of the current sweep (`dem.damper_sweeps` > 1:
    /// a later pass takes them back before it solves the pair again; with
    /// `dem.damper_warm_start`, the last step's, for the step `damper_imp_dt`,
    /// applied before the sweep and taken back by each pair it solves).
    damper_imp: Vec<Impulses>,
    damper_imp_dt: f64,
    /// With `dem.damper_warm_start`, per grain the sum of the stored impulses of
    /// its pairs (linear, angular about its centre), kept by the sweep as it
    /// stores them and added to the velocities at the next step's first kick.
    warm_p: Vec<V3>,
    warm_l: Vec<V3>,
    /// Velocity and angular-velocity change of each grain by the last friction sweep.
    fric_dv: Vec<V3>,
    fric_dw: Vec<V3>,
    /// Velocity predicted for the end of the step (the normal dissipation
    /// "predicted"; the sub- or super-critical count of a new contact).
    v_pred: Vec<V3>,
    /// Per pair, what the normal dissipation "path" keeps between sweeps
    /// (written by the force loop, read by the sweep).
    normal: Vec<NormalState>,
    /// A new contact of the last pair loop that the step resolves too coarsely:
    /// (steps to its deepest overlap, i, j).
    unresolved: Option<(f64, u32, u32)>,
    /// The names its error messages give the grains (the coupled stage's
    /// `grain_id`s); empty: their indices here.
    grain_ids: Vec<u32>,
    /// Rigid clumps of its grains (`clumps`), each grain's clump (or
    /// [`NO_CLUMP`]), the damper impulses the last sweep gave each clump
    /// grain (linear, angular about its centre), the bonds of dissolved
    /// clumps that the next list rebuild takes back, and which clumps an event
    /// of this step dissolves at its end.
    clumps: Vec<Clump>,
    clump_of: Vec<u32>,
    clump_dp: Vec<V3>,
    clump_dl: Vec<V3>,
    restored: Vec<(u32, u32)>,
    clump_wake: Flags,
    /// A clump dissolves when its grains' residual loads (what its bonds
    /// carry) change by more than `clump_load_growth` of their summed
    /// magnitude at its forming, unless the rigorous bound of what its bonds
    /// carry stays below `clump_cap_fraction` of its weakest bond's caps and
    /// below a creep of `clump_creep_limit_m_s` (docs/model.md, "Partial-rigid").
    pub clump_load_growth: f64,
    pub clump_cap_fraction: f64,
    pub clump_creep_limit_m_s: f64,
    /// Clumps dissolved so far.
    pub clumps_dissolved: u64,
    /// The step of the last [`Dem::run_quiet`] (s), and the message of the
    /// last long step that failed (`counters.long_step_retries` counts them).
    pub last_step_s: f64,
    pub last_retry: Option<String>,
    /// The most grains a long step of the last [`Dem::run_quiet`] took in
    /// substeps (`dem.local_step_max_grains`; 0: none).
    pub last_local_grains: u64,
    /// With `track_yield`, which pairs had a damper at its cap in a sweep
    /// since [`Dem::clear_yielded`] (what a clump may be made of).
    pub track_yield: bool,
    pair_yielded: Flags,
    /// The local stepping's state (`dem.local_step_max_grains`, module `local`).
    local: local::Local,
}

/// Fewest steps to the deepest overlap of a new contact (an elastic Hertz
/// estimate) that the step may take with the normal dissipation "predicted" or
/// the explicit scheme: below it the collision is not resolved (restitution
/// off by tens of per cent; docs/validation.md) and the run stops.
pub const MIN_COLLISION_STEPS: f64 = 6.0;

/// The same with the normal dissipation "path": its impulse is exact along
/// the path, and the restitution of head-on impacts of 0.3–10 m/s stays within
/// 1.5 % of its dt → 0 value down to ~3.3 steps (docs/validation.md).
pub const MIN_COLLISION_STEPS_PATH: f64 = 3.5;

/// The quiet and creep steps' test takes a pair's approach at this many times
/// its speed now (a margin for its acceleration within the transient step), and
/// with `dem.quiet_gap_test` its gap closed at that speed within the step.
const QUIET_SPEED_MARGIN: f64 = 3.0;

/// The fewest steps to the deepest overlap that `law` resolves.
pub fn min_collision_steps(law: &ContactLaw) -> f64 {
    if law.path_dissipation() {
        MIN_COLLISION_STEPS_PATH
    } else {
        MIN_COLLISION_STEPS
    }
}

/// A shared pointer into a per-grain array, written by the friction sweep at
/// grain indices that no other pair of the same colour touches.
#[derive(Clone, Copy)]
struct GrainPtr(*mut V3);
unsafe impl Send for GrainPtr {}
unsafe impl Sync for GrainPtr {}

impl GrainPtr {
    /// The entry of grain `i` (a method, so that closures capture the wrapper).
    fn at(self, i: usize) -> *mut V3 {
        // SAFETY: callers pass an index of the array this points into
        unsafe { self.0.add(i) }
    }
}

/// A shared pointer into a per-pair or per-grain array, for the passes whose
/// tasks own disjoint sets of its entries (the sweep's blocks and colour
/// classes).
#[derive(Clone, Copy)]
struct Shared<T>(*mut T);
unsafe impl<T> Send for Shared<T> {}
unsafe impl<T> Sync for Shared<T> {}

impl<T> Shared<T> {
    /// The entry `k` (a method, so that closures capture the wrapper).
    fn at(self, k: usize) -> *mut T {
        // SAFETY: callers pass an index of the array this points into
        unsafe { self.0.add(k) }
    }
}

/// A shared pointer into a per-pair array, written by the friction sweep at
/// the pair it is solving (each pair is solved once per pass).
#[derive(Clone, Copy)]
struct PairPtr(*mut Impulses);
unsafe impl Send for PairPtr {}
unsafe impl Sync for PairPtr {}

impl PairPtr {
    /// The entry of pair `k`.
    fn at(self, k: usize) -> *mut Impulses {
        // SAFETY: callers pass an index of the array this points into
        unsafe { self.0.add(k) }
    }
}

/// Most colours of the greedy edge colouring (a grain with more neighbour
/// pairs than half this spills into a last, serial class).
const MAX_COLOURS: usize = 128;

/// A greedy edge colouring of the pairs in their order: each pair takes the
/// lowest colour that neither of its grains has yet; no two pairs of one
/// colour share a grain. A pair that finds none of [`MAX_COLOURS`] free gets
/// colour `MAX_COLOURS` (a class that may share grains).
pub fn edge_colours(n_grains: usize, pairs: &[(u32, u32)]) -> Vec<u8> {
    let mut used = vec![0u128; n_grains];
    pairs
        .iter()
        .map(|&(i, j)| {
            let free = !(used[i as usize] | used[j as usize]);
            let c = if free == 0 { MAX_COLOURS } else { free.trailing_zeros() as usize };
            if c < MAX_COLOURS {
                used[i as usize] |= 1 << c;
                used[j as usize] |= 1 << c;
            }
            c as u8
        })
        .collect()
}

/// Groups of at most [`LANES`] consecutive pairs of `pairs[from..to]` that share
/// no grain (greedy, in order): each group's first pair is pushed on `starts`.
/// Pairs that share no grain can be solved in any order with the same result,
/// so the sweep solves a group's pairs side by side.
pub fn lane_groups(pairs: &[(u32, u32)], from: usize, to: usize, starts: &mut Vec<u32>) {
    let mut k = from;
    while k < to {
        starts.push(k as u32);
        let mut grains = [u32::MAX; 2 * LANES];
        let mut m = k;
        while m < to && m - k < LANES {
            let (i, j) = pairs[m];
            let taken = &grains[..2 * (m - k)];
            if taken.contains(&i) || taken.contains(&j) {
                break;
            }
            grains[2 * (m - k)] = i;
            grains[2 * (m - k) + 1] = j;
            m += 1;
        }
        k = m;
    }
}

/// The items `k` of `0..colour.len()` for which `group(k)` is some group, by group and
/// within a group ordered by (colour, index); with the start of each group.
fn grouped_by_colour(colour: &[u8], groups: usize, group: &dyn Fn(usize) -> Option<usize>) -> (Vec<u32>, Vec<u32>) {
    let mut start = vec![0u32; groups + 1];
    for k in 0..colour.len() {
        if let Some(g) = group(k) {
            start[g + 1] += 1;
        }
    }
    for g in 0..groups {
        start[g + 1] += start[g];
    }
    let mut order: Vec<u32> = vec![0; start[groups] as usize];
    let mut fill = start.clone();
    for k in 0..colour.len() {
        if let Some(g) = group(k) {
            order[fill[g] as usize] = k as u32;
            fill[g] += 1;
        }
    }
    for g in 0..groups {
        order[start[g] as usize..start[g + 1] as usize].sort_by_key(|&k| (colour[k as usize], k));
    }
    (order, start)
}

/// An order of the points along a Morton (Z-order) curve on a grid of `cell`:
/// grains stored in this order have their neighbours close in memory, which
/// the pair loop needs (a random order of 35k grains misses the cache at
/// every neighbour).
pub fn spatial_order(position: &[V3], cell: f64) -> Vec<usize> {
    crate::geometry::morton_order(position, cell)
}

/// Σ f(k) for k in 0..n as two sums, over fixed chunks of `CHUNK` added in
/// order (so the bits do not depend on the thread count).
fn chunked_sum(n: usize, parallel: bool, f: &(dyn Fn(usize) -> (f64, f64) + Sync)) -> (f64, f64) {
    let chunk = |c: usize| {
        let mut a = (0.0, 0.0);
        for k in c * CHUNK..((c + 1) * CHUNK).min(n) {
            let t = f(k);
            a.0 += t.0;
            a.1 += t.1;
        }
        a
    };
    let chunks = n.div_ceil(CHUNK);
    let parts: Vec<(f64, f64)> = if parallel { (0..chunks).into_par_iter().map(chunk).collect() } else { (0..chunks).map(chunk).collect() };
    parts.iter().fold((0.0, 0.0), |a, b| (a.0 + b.0, a.1 + b.1))
}

fn d2(a: &V3, b: &V3) -> f64 {
    (a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)
}

/// The steps of `dt` a head-on impact at `vn` (m/s) takes to its deepest
/// overlap, δ_max / (v_n dt) with δ_max = (5 m_red v_n² / (4 k_h))^{2/5} of an
/// elastic Hertz impact; `inv_mass_sum` = 1/m_i + 1/m_j = 1/m_red.
#[inline]
fn steps_to_deepest_overlap(vn: f64, inv_mass_sum: f64, k_h: f64, dt: f64) -> f64 {
    (5.0 * vn * vn / (4.0 * inv_mass_sum * k_h)).powf(0.4) / (vn * dt)
}

/// The second half kick of the implicit step for one grain: the force and the
/// moment over `h`/2, and half of the step's friction impulse (`dv`, `dw`),
/// which the synchronised velocity carries (module docs).
#[inline(always)]
#[allow(clippy::too_many_arguments)]
fn second_half_kick(h: f64, f: &V3, t: &V3, inv_mass: f64, inv_inertia: f64, dv: &V3, dw: &V3, v: &mut V3, w: &mut V3) {
    for d in 0..3 {
        v[d] += 0.5 * h * f[d] * inv_mass;
        w[d] += 0.5 * h * t[d] * inv_inertia;
    }
    for d in 0..3 {
        v[d] += 0.5 * dv[d];
        w[d] += 0.5 * dw[d];
    }
}

/// Step 1 of the module docs for one grain: the half kick less the half of
/// the last friction impulse that the velocity carries, after the last step's
/// second half kick where it was left for this pass (`due`: `Dem::run`); the
/// velocities before the sweep go into `dv`/`dw` (the sweep's change is taken
/// at the drift).
#[allow(clippy::too_many_arguments)]
#[inline(always)]
fn first_half_kick(
    dt: f64,
    due: Option<f64>,
    force: &V3,
    torque: &V3,
    external_torque: &V3,
    inv_mass: f64,
    inv_inertia: f64,
    v: &mut V3,
    w: &mut V3,
    dv: &mut V3,
    dw: &mut V3,
) {
    if let Some(h) = due {
        // the operations of `compute_forces`' per-grain pass, in its order
        second_half_kick(h, force, external_torque, inv_mass, inv_inertia, dv, dw, v, w);
    }
    // (with the second half kick left for this pass the moments are the external
    // ones, which `torque` holds as well: one array less to read)
    let torque = if due.is_some() { external_torque } else { torque };
    for k in 0..3 {
        v[k] += 0.5 * dt * force[k] * inv_mass - 0.5 * dv[k];
        w[k] += 0.5 * dt * torque[k] * inv_inertia - 0.5 * dw[k];
    }
    *dv = *v;
    *dw = *w;
}

/// The warm start of one grain's velocities (`dem.damper_warm_start`): the sums
/// `p`, `l` of its pairs' stored impulses, added and cleared (the sweep keeps
/// them anew as it stores the new impulses).
#[inline(always)]
fn add_warm_start(inv_mass: f64, inv_inertia: f64, p: &mut V3, l: &mut V3, v: &mut V3, w: &mut V3) {
    for k in 0..3 {
        v[k] += inv_mass * p[k];
        w[k] += inv_inertia * l[k];
    }
    *p = [0.0; 3];
    *l = [0.0; 3];
}

/// Chunk length of the parallel loops.
const CHUNK: usize = 2048;
/// Grains per block of the damper sweep and the force loop: blocks run in
/// parallel, so more of them balance the threads better (draconid96: 35 blocks
/// of 1,024 grains, against 18 of 2,048, take 0.9 of the time on two threads,
/// docs/benchmarks.md), at the price of more pairs between blocks (11 % of the
/// pairs, against 8 %).
const BLOCK: usize = 1024;
/// The grains of block `b` of `block_grains` grains, of `n` grains.
fn block_range(b: usize, block_grains: usize, n: usize) -> std::ops::Range<usize> {
    b * block_grains..((b + 1) * block_grains).min(n)
}

/// Least pairs per task of the friction sweep and the force loop's colour
/// classes: a class of twice this runs in parallel (draconid96's pairs between
/// blocks come in eight classes of 5–1,374 pairs; at 1,024 none ran in parallel).
const SWEEP_CHUNK: usize = 256;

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
            timers: Timers::default(),
            time_s: 0.0,
            external_work_J: 0.0,
            energy_prev: None,
            defer_kick: false,
            kick_due: None,
            pairs: vec![],
            consts: vec![],
            out: vec![],
            out_torque_j: vec![],
            worst: (0.0, 0, 0),

            as_i_start: vec![0; n + 1],
            as_i: vec![],
            as_j: vec![],
            as_j_start: vec![0; n + 1],
            force: vec![[0.0; 3]; n],
            torque: vec![[0.0; 3]; n],
            at_rebuild: grains.position.clone(),
            chunk_buf: vec![],
            parallel: true,
            dampers: vec![],
            damper_dt: 0.0,
            damper_imp: vec![],
            damper_imp_dt: 0.0,
            warm_p: vec![],
            warm_l: vec![],
            block_order: vec![],
            block_start: vec![0],
            colour_order: vec![],
            colour_start: vec![0],
            group_start: vec![],
            packs: vec![],
            block_grains: BLOCK,
            block_groups: vec![0],
            class_groups: vec![0],
            lanes: true,
            kick_in_sweep: true,
            fric_dv: vec![[0.0; 3]; n],
            fric_dw: vec![[0.0; 3]; n],
            v_pred: grains.velocity.clone(),
            normal: vec![],
            unresolved: None,
            grain_ids: vec![],
            clumps: vec![],
            clump_of: vec![NO_CLUMP; n],
            clump_dp: vec![],
            clump_dl: vec![],
            restored: vec![],
            clump_wake: Flags::default(),
            clump_load_growth: 0.1,
            clump_cap_fraction: clumps::CAP_FRACTION,
            clump_creep_limit_m_s: f64::INFINITY,
            clumps_dissolved: 0,
            last_step_s: 0.0,
            last_retry: None,
            last_local_grains: 0,
            track_yield: false,
            pair_yielded: Flags::default(),
            local: local::Local::default(),
            grains,
        };
        d.rebuild();
        // contacts present at the start are bonds, not collisions
        for p in d.pairs.iter_mut() {
            let (i, j) = (p.i as usize, p.j as usize);
            let g = &d.grains;
            p.in_contact = d2(&g.position[i], &g.position[j]) < (g.radius[i] + g.radius[j]).powi(2);
        }
        d.counters.bonds = d.pairs.iter().filter(|p| p.in_contact).count() as u64;
        d.compute_forces(None);
        // a bond present at the start has no normal dissipation due from before it
        for s in d.normal.iter_mut() {
            s.last = s.now;
        }
        d.energy_prev = Some(d.energy());
        d
    }

    /// The contacts: (i, j, overlap δ, reduced radius), in (i, j) order
    /// (the bonds inside rigid clumps among them).
    pub fn contacts(&self) -> Vec<(u32, u32, f64, f64)> {
        let g = &self.grains;
        let mut c: Vec<(u32, u32, f64, f64)> = self
            .pairs
            .iter()
            .zip(&self.consts)
            .filter(|(p, _)| p.in_contact)
            .map(|(p, k)| {
                let d = d2(&g.position[p.i as usize], &g.position[p.j as usize]).sqrt();
                (p.i, p.j, (p.r_sum - d).max(0.0), k.r_red)
            })
            .collect();
        c.extend(self.clump_bonds());
        c.sort_by_key(|p| (p.0, p.1));
        c
    }

    /// Names the grains in error messages by `ids` (one per grain, in this
    /// DEM's order: the coupled stage's `grain_id`s).
    pub fn with_grain_ids(mut self, ids: Vec<u32>) -> Self {
        assert_eq!(ids.len(), self.grains.len());
        self.grain_ids = ids;
        self
    }

    /// "grain 3", or "grain 3 (grain_id)" when the grains are named.
    fn grain_name(&self, i: usize) -> String {
        match self.grain_ids.get(i) {
            Some(id) => format!("{id} (grain_id)"),
            None => format!("{i}"),
        }
    }

    /// "grains 3 and 4", or with `grain_id`s "grains 12 and 40 (grain_id)".
    fn pair_name(&self, i: usize, j: usize) -> String {
        match (self.grain_ids.get(i), self.grain_ids.get(j)) {
            (Some(a), Some(b)) => format!("grains {a} and {b} (grain_id)"),
            _ => format!("grains {i} and {j}"),
        }
    }

    /// Pairs in the neighbour list.
    pub fn pair_count(&self) -> usize {
        self.pairs.len()
    }

    /// Serial loops instead of rayon (gives the same result).
    pub fn set_parallel(&mut self, parallel: bool) {
        self.parallel = parallel;
    }

    /// Blocks of `grains` consecutive grains in the implicit sweep's order (the
    /// default 1,024): another size is another order of the Gauss–Seidel sweep,
    /// the same physics to its splitting error (a test); the list is rebuilt.
    pub fn set_sweep_block_grains(&mut self, grains: usize) {
        self.block_grains = grains.max(1);
        self.rebuild();
    }

    /// The first half kick as a pass over the grains of its own instead of
    /// inside the damper sweep's blocks (gives the same result to the bit).
    pub fn set_kick_in_sweep(&mut self, kick_in_sweep: bool) {
        self.kick_in_sweep = kick_in_sweep;
    }

    /// The damper sweep and the force loop one pair at a time instead of
    /// [`LANES`] pairs side by side (gives the same result to the bit).
    pub fn set_lanes(&mut self, lanes: bool) {
        self.lanes = lanes;
    }

    /// Pairs within the sum of the radii plus the skin, from a cell grid;
    /// contact flags carried over; the per-grain pair lists rebuilt.
    /// The neighbour lists made again now from the positions as they are
    /// (what a step does when a grain has moved half the skin; for benchmarks:
    /// `dustball-bench dem`).
    pub fn rebuild_lists(&mut self) {
        let t = std::time::Instant::now();
        self.rebuild();
        self.timers.rebuild_s += t.elapsed().as_secs_f64();
    }

    fn rebuild(&mut self) {
        // (the local stepping's pairs found again in the new lists)
        let local = self.local.on().then(|| self.local_pair_grains());
        let g = &self.grains;
        let n = g.len();
        let r_max = g.radius.iter().cloned().fold(0.0, f64::max);
        let reach = 2.0 * r_max + self.skin_m;
        let key = |p: &V3| ((p[0] / reach).floor() as i64, (p[1] / reach).floor() as i64, (p[2] / reach).floor() as i64);
        // the cells: the grains sorted by cell (then index), each cell's run found by a hash
        let keys: Vec<(i64, i64, i64)> = g.position.iter().map(key).collect();
        let mut by_cell: Vec<u32> = (0..n as u32).collect();
        by_cell.sort_unstable_by_key(|&i| (keys[i as usize], i));
        let mut cells: FxHashMap<(i64, i64, i64), (u32, u32)> = FxHashMap::default();
        cells.reserve(n);
        for (s, &i) in by_cell.iter().enumerate() {
            let e = cells.entry(keys[i as usize]).or_insert((s as u32, s as u32));
            e.1 = s as u32 + 1;
        }
        let clump_of = &self.clump_of;
        let state = |k: usize| self.normal.get(k).copied().unwrap_or_default();
        let mut old: FxHashMap<(u32, u32), (bool, NormalState)> =
            self.pairs.iter().enumerate().map(|(k, p)| ((p.i, p.j), (p.in_contact, state(k)))).collect();
        // the damper impulses kept for the next sweep go with their pairs
        let old_imp: FxHashMap<(u32, u32), Impulses> = if self.damper_imp.len() == self.pairs.len() {
            self.pairs.iter().zip(&self.damper_imp).map(|(p, imp)| ((p.i, p.j), *imp)).collect()
        } else {
            FxHashMap::default()
        };
        // the bonds of dissolved clumps are bonds again (their normal dissipation starts anew)
        let at_rest = |&(i, j): &(u32, u32)| {
            let r_sum = g.radius[i as usize] + g.radius[j as usize];
            NormalState::at_rest(r_sum - d2(&g.position[i as usize], &g.position[j as usize]).sqrt())
        };
        old.extend(self.restored.drain(..).map(|b| (b, (true, at_rest(&b)))));
        // each grain's pairs with the grains after it, in parallel (the lists are
        // sorted below, so the order they are found in does not matter)
        let skin = self.skin_m;
        let neighbours = |i: usize| {
            let (cx, cy, cz) = keys[i];
            let mut found: Vec<(PairEntry, NormalState)> = Vec::new();
            for dx in -1..=1 {
                for dy in -1..=1 {
                    for dz in -1..=1 {
                        if let Some(&(from, to)) = cells.get(&(cx + dx, cy + dy, cz + dz)) {
                            for &j in &by_cell[from as usize..to as usize] {
                                let ju = j as usize;
                                if ju <= i || (clump_of[i] != NO_CLUMP && clump_of[i] == clump_of[ju]) {
                                    continue;
                                }
                                let cut = g.radius[i] + g.radius[ju] + skin;
                                if d2(&g.position[i], &g.position[ju]) < cut * cut {
                                    let (in_contact, state) = old.get(&(i as u32, j)).copied().unwrap_or_default();
                                    let r_sum = g.radius[i] + g.radius[ju];
                                    found.push((PairEntry { i: i as u32, j, r_sum, in_contact }, state));
                                }
                            }
                        }
                    }
                }
            }
            found
        };
        let mut found: Vec<(PairEntry, NormalState)> = if self.parallel {
            (0..n).into_par_iter().with_min_len(CHUNK).flat_map_iter(neighbours).collect()
        } else {
            (0..n).flat_map(neighbours).collect()
        };
        // (each pair once: the order by (i, j) is the one order)
        found.sort_unstable_by_key(|e| (e.0.i, e.0.j));
        let (mut pairs, mut normal): (Vec<PairEntry>, Vec<NormalState>) = found.into_iter().unzip();
        // a contact that was in the old list but is no longer a neighbour has separated
        let kept: FxHashSet<(u32, u32)> = pairs.iter().map(|p| (p.i, p.j)).collect();
        let inside = |p: &PairEntry| clump_of[p.i as usize] != NO_CLUMP && clump_of[p.i as usize] == clump_of[p.j as usize];
        let lost = self.pairs.iter().filter(|p| p.in_contact && !kept.contains(&(p.i, p.j)) && !inside(p)).count() as u64;
        self.counters.bonds_broken += lost;
        self.counters.bonds -= lost.min(self.counters.bonds);
        // per-grain lists, in pair order
        let mut as_i_start = vec![0u32; n + 1];
        let mut as_j_start = vec![0u32; n + 1];
        for p in &pairs {
            as_i_start[p.i as usize + 1] += 1;
            as_j_start[p.j as usize + 1] += 1;
        }
        for k in 0..n {
            as_i_start[k + 1] += as_i_start[k];
            as_j_start[k + 1] += as_j_start[k];
        }
        let mut fill = as_j_start.clone();
        let mut as_j = vec![0u32; pairs.len()];
        for (k, p) in pairs.iter().enumerate() {
            as_j[fill[p.j as usize] as usize] = k as u32;
            fill[p.j as usize] += 1;
        }
        self.as_i_start = as_i_start;
        self.as_j_start = as_j_start;
        let mut as_i: Vec<u32> = (0..pairs.len() as u32).collect();
        if self.law.implicit_friction() {
            // Grains are stored in Morton order: most pairs lie inside one block of
            // `block_grains` grains. Within a block the pairs go colour by colour, so that
            // consecutive pairs rarely share a grain (each would wait for the last one's
            // result); the pairs between blocks go in colour classes.
            let ij: Vec<(u32, u32)> = pairs.iter().map(|p| (p.i, p.j)).collect();
            let colour = edge_colours(n, &ij);
            let block_grains = self.block_grains;
            let block = |g: u32| g as usize / block_grains;
            let inner = |k: usize| (block(ij[k].0) == block(ij[k].1)).then(|| block(ij[k].0));
            let (block_order, block_start) = grouped_by_colour(&colour, n.div_ceil(block_grains), &inner);
            let classes = colour.iter().map(|&c| c as usize + 1).max().unwrap_or(0);
            let cross = |k: usize| (block(ij[k].0) != block(ij[k].1)).then(|| colour[k] as usize);
            let (colour_order, colour_start) = grouped_by_colour(&colour, classes, &cross);
            // the pairs stored in that order (every pair is in a block or a class)
            let order: Vec<u32> = block_order.iter().chain(&colour_order).copied().collect();
            assert_eq!(order.len(), pairs.len());
            for (new, &old) in order.iter().enumerate() {
                as_i[old as usize] = new as u32;
            }
            for k in as_j.iter_mut() {
                *k = as_i[*k as usize];
            }
            pairs = order.iter().map(|&k| pairs[k as usize]).collect();
            normal = order.iter().map(|&k| normal[k as usize]).collect();
            let blocked = block_order.len() as u32;
            (self.block_order, self.block_start) = ((0..blocked).collect(), block_start);
            (self.colour_order, self.colour_start) = ((blocked..pairs.len() as u32).collect(), colour_start);
            // the lane groups, block by block, then class by class
            let ij: Vec<(u32, u32)> = pairs.iter().map(|p| (p.i, p.j)).collect();
            let mut group_start = Vec::with_capacity(pairs.len() / LANES + 2);
            let mut ranges = |starts: &[u32], offset: u32| -> Vec<u32> {
                let mut first = Vec::with_capacity(starts.len());
                for w in starts.windows(2) {
                    first.push(group_start.len() as u32);
                    lane_groups(&ij, (offset + w[0]) as usize, (offset + w[1]) as usize, &mut group_start);
                }
                first.push(group_start.len() as u32);
                first
            };
            self.block_groups = ranges(&self.block_start, 0);
            self.class_groups = ranges(&self.colour_start, blocked);
            group_start.push(pairs.len() as u32);
            self.group_start = group_start;
            self.damper_dt = 0.0; // factors for the new list at the next sweep
        }
        self.as_i = as_i;
        self.as_j = as_j;
        self.consts = pairs.iter().map(|p| PairConstants::new(g.radius[p.i as usize], g.radius[p.j as usize])).collect();
        self.packs.clear();
        if self.law.implicit_friction() {
            let law = &self.law;
            for w in self.group_start.windows(2) {
                let mut pack = GroupPack::EMPTY;
                for (l, k) in (w[0] as usize..w[1] as usize).enumerate() {
                    let c = &self.consts[k];
                    pack.r_sum.0[l] = pairs[k].r_sum;
                    pack.k_h.0[l] = c.k_hertz(law);
                    (pack.r_red.0[l], pack.f_adh.0[l], pack.lever_i.0[l]) = (c.r_red, c.f_adh(law), c.lever_i);
                }
                self.packs.push(pack);
            }
        }
        if self.track_yield {
            let was: FxHashSet<(u32, u32)> = self.yielded_pairs().into_iter().collect();
            self.pair_yielded = pairs.iter().map(|p| std::sync::atomic::AtomicBool::new(was.contains(&(p.i, p.j)))).collect();
        }
        // (a new pair, or one whose impulses were not kept, starts from none; the
        // impulses of a pair no longer listed leave the warm start's sums: a guard,
        // since a pair stores impulses only while it touches at the sweep, and
        // one that leaves the lists has been apart for a while; the tests never
        // met one, tried on purpose)
        if self.warm_p.len() == n && !old_imp.is_empty() {
            let listed: FxHashSet<(u32, u32)> = pairs.iter().map(|p| (p.i, p.j)).collect();
            for (&(i, j), imp) in old_imp.iter().filter(|(k, imp)| !listed.contains(k) && **imp != Impulses::default()) {
                let (i, j) = (i as usize, j as usize);
                for c in 0..3 {
                    self.warm_p[i][c] -= imp.linear[c];
                    self.warm_p[j][c] += imp.linear[c];
                    self.warm_l[i][c] -= imp.angular_i[c];
                    self.warm_l[j][c] -= imp.angular_j[c];
                }
            }
        }
        self.damper_imp =
            if old_imp.is_empty() { vec![] } else { pairs.iter().map(|p| old_imp.get(&(p.i, p.j)).copied().unwrap_or_default()).collect() };
        self.pairs = pairs;
        self.normal = normal;
        // (with implicit friction the pair loop adds its forces to the grains directly)
        let buffered = if self.law.implicit_friction() { 0 } else { self.pairs.len() };
        self.out = vec![PairOut::default(); buffered];
        self.out_torque_j = vec![[0.0; 3]; buffered];

        self.at_rebuild = g.position.clone();
        self.counters.neighbour_rebuilds += 1;
        if let Some(old) = local {
            self.local_remap(&old);
        }
    }

    /// Contact forces and moments per grain; with `kick_dt`, also the second
    /// half kick v += ½ dt F/m, ω += ½ dt M/I (fused: one pass over the grains).
    fn compute_forces(&mut self, kick_dt: Option<f64>) {
        let t0 = std::time::Instant::now();
        let g = &self.grains;
        let law = &self.law;
        let implicit = law.implicit_friction();
        let path = law.path_dissipation();
        let v_pred = &self.v_pred;
        let v_stick = self.sticking_speed_m_s;
        // a new contact is resolved by about this many steps to its deepest overlap
        let resolution = |k: &PairConstants, i: usize, j: usize, vn: f64| -> f64 {
            let inv = g.inv_mass[i] + g.inv_mass[j];
            match kick_dt {
                Some(dt) if vn > 0.0 && inv > 0.0 => steps_to_deepest_overlap(vn, inv, k.k_hertz(law), dt),
                _ => f64::INFINITY,
            }
        };
        // returns the pair's event: 0 nothing, 1/2 bond formed (sub-/super-critical), 3 broken
        // returns the event and the overlap relative to r_red (0 without contact)
        // "path": a step has passed since the last force loop (else the same positions again)
        let shift = kick_dt.is_some();
        let dt_state = kick_dt.unwrap_or(self.time_step_s);
        let eval_pair =
            |p: &mut PairEntry, k: &PairConstants, o: &mut PairOut, tj: &mut V3, ns: &mut NormalState| -> (u8, f64, bool, f64) {
                let (i, j) = (p.i as usize, p.j as usize);
                let (xi, xj) = (&g.position[i], &g.position[j]);
                let d_vec = [xj[0] - xi[0], xj[1] - xi[1], xj[2] - xi[2]];
                let dd = d_vec[0] * d_vec[0] + d_vec[1] * d_vec[1] + d_vec[2] * d_vec[2];
                if dd >= p.r_sum * p.r_sum || dd == 0.0 {
                    *o = PairOut::default();
                    *tj = [0.0; 3];
                    if path && (ns.now >= 0.0 || ns.last >= 0.0) {
                        *ns = NormalState { last: if shift { ns.now } else { ns.last }, now: NOT_STEPPED, slope: 0.0 };
                    }
                    let ev = if p.in_contact { 3 } else { 0 };
                    p.in_contact = false;
                    return (ev, 0.0, false, f64::INFINITY);
                }
                let d = dd.sqrt();
                let overlap = p.r_sum - d;
                let new_contact = |p: &mut PairEntry, vn: f64| {
                    if p.in_contact {
                        0
                    } else {
                        p.in_contact = true;
                        if vn < v_stick {
                            1
                        } else {
                            2
                        }
                    }
                };
                if implicit {
                    // normal forces only: the friction is the sweep's (no moment about the centres)
                    let (vi, vj) = (&v_pred[i], &v_pred[j]);
                    let vn = ((vi[0] - vj[0]) * d_vec[0] + (vi[1] - vj[1]) * d_vec[1] + (vi[2] - vj[2]) * d_vec[2]) / d;
                    // "path": the dissipation is the sweep's impulse, the force is conservative
                    let f_n = normal_force_with(law, k, overlap, if path { 0.0 } else { vn });
                    if path {
                        let k_n = g.inv_mass[i] + g.inv_mass[j];
                        *ns = normal_state(law.dissipation, k.k_hertz(law), overlap, ns, shift, vn, f_n, k_n, dt_state);
                    }
                    let f = f_n / d;
                    o.force_i = [f * d_vec[0], f * d_vec[1], f * d_vec[2]];
                    let ev = new_contact(p, vn);
                    let res = if ev > 0 { resolution(k, i, j, vn) } else { f64::INFINITY };
                    return (ev, overlap / k.r_red, false, res);
                }
                let (vi, vj) = (&g.velocity[i], &g.velocity[j]);
                let v_rel = [vi[0] - vj[0], vi[1] - vj[1], vi[2] - vj[2]];
                let c = contact_with(law, k, d_vec, d, overlap, v_rel, g.angular_velocity[i], g.angular_velocity[j]);
                let vn = (v_rel[0] * d_vec[0] + v_rel[1] * d_vec[1] + v_rel[2] * d_vec[2]) / d;
                let ev = new_contact(p, vn);
                let res = if ev > 0 { resolution(k, i, j, vn) } else { f64::INFINITY };
                o.force_i = c.force_i;
                o.torque_i = c.torque_i;
                *tj = c.torque_j;
                (ev, overlap / k.r_red, c.sliding_capped || c.twisting_capped || c.rolling_capped, res)
            };
        // a contact made or broken on a clump's grain dissolves the clump at the step's end
        let (clump_of, wake) = (&self.clump_of, &self.clump_wake);
        // (or one that two more steps at the pair's relative speed would make)
        let dt_now = kick_dt.unwrap_or(self.time_step_s);
        let eval = |p: &mut PairEntry, k: &PairConstants, o: &mut PairOut, tj: &mut V3, ns: &mut NormalState| {
            let r = eval_pair(p, k, o, tj, ns);
            if !wake.is_empty() {
                let (ci, cj) = (clump_of[p.i as usize], clump_of[p.j as usize]);
                let on_clump = ci != NO_CLUMP || cj != NO_CLUMP;
                let coming = on_clump && r.0 == 0 && !p.in_contact && {
                    let (i, j) = (p.i as usize, p.j as usize);
                    let gap = d2(&g.position[i], &g.position[j]).sqrt() - p.r_sum;
                    let dv = [0, 1, 2].map(|c| g.velocity[i][c] - g.velocity[j][c]);
                    gap < 2.0 * norm(dv) * dt_now
                };
                if r.0 > 0 || coming {
                    for c in [ci, cj] {
                        if c != NO_CLUMP {
                            wake[c as usize].store(true, std::sync::atomic::Ordering::Relaxed);
                        }
                    }
                }
            }
            r
        };
        // event counts are integers: their parallel sum is exact in any order;
        // the worst overlap (relative to r_red) is a max with ties to the lower
        // pair index: also order independent; so is the least-resolved new contact
        type Acc = ([u64; 4], f64, usize, f64, usize);
        let tally = |mut a: Acc, (ev, rel, capped, res, k): (u8, f64, bool, f64, usize)| {
            if ev > 0 {
                a.0[ev as usize - 1] += 1;
            }
            a.0[3] += capped as u64;
            if rel > a.1 || (rel == a.1 && k < a.2) {
                a.1 = rel;
                a.2 = k;
            }
            if res < a.3 || (res == a.3 && k < a.4) {
                a.3 = res;
                a.4 = k;
            }
            a
        };
        let merge = |a: Acc, b: Acc| -> Acc {
            let ([x0, x1, x2, x3], [y0, y1, y2, y3]) = (a.0, b.0);
            let w = if b.1 > a.1 || (b.1 == a.1 && b.2 < a.2) { (b.1, b.2) } else { (a.1, a.2) };
            let r = if b.3 < a.3 || (b.3 == a.3 && b.4 < a.4) { (b.3, b.4) } else { (a.3, a.4) };
            ([x0 + y0, x1 + y1, x2 + y2, x3 + y3], w.0, w.1, r.0, r.1)
        };
        let none: Acc = ([0; 4], 0.0, usize::MAX, f64::INFINITY, usize::MAX);
        let ([sub, sup, broken, capped], worst, worst_k, least_res, least_k) = if implicit {
            // The pairs in the damper sweep's order, each adding its force to its two grains
            // directly: the pairs of a block touch only that block's grains, those of a colour
            // class no common grain, so the sums need no per-pair buffer and are added in the
            // same order for any thread count.
            // (each block's grains start from their external forces in the block's task,
            // before its pairs: the pairs between blocks come after every block)
            let (n, bgr) = (g.len(), self.block_grains);
            let init_in_blocks = self.blocks_cover_the_grains();
            if !init_in_blocks {
                self.force.copy_from_slice(&g.external_force);
            }
            let (pp, pn, pf) = (Shared(self.pairs.as_mut_ptr()), Shared(self.normal.as_mut_ptr()), Shared(self.force.as_mut_ptr()));
            let consts = &self.consts;
            let pair = |a: Acc, k: usize| -> Acc {
                // SAFETY: pair k is evaluated once, by one task; its grains belong to no
                // pair evaluated at the same time (the sweep's exclusivity, `friction_sweep`)
                let (p, ns) = unsafe { (&mut *pp.at(k), &mut *pn.at(k)) };
                let (mut o, mut tj) = (PairOut::default(), [0.0; 3]);
                let (ev, rel, capped, res) = eval(p, &consts[k], &mut o, &mut tj, ns);
                if rel > 0.0 {
                    let (fi, fj) = unsafe { (&mut *pf.at(p.i as usize), &mut *pf.at(p.j as usize)) };
                    for d in 0..3 {
                        fi[d] += o.force_i[d];
                        fj[d] -= o.force_i[d];
                    }
                }
                tally(a, (ev, rel, capped, res, k))
            };
            // The pairs of a lane group (they share no grain) side by side where they
            // touch: every lane does the scalar operations (module `lanes`), so the
            // forces, states and events are those of `pair` to the bit; a pair apart,
            // or any pair of a system with rigid clumps, goes through `pair`.
            let gs = &self.group_start;
            let packs = &self.packs;
            let lanes = self.lanes && wake.is_empty() && gs.last() == Some(&(self.pairs.len() as u32)) && packs.len() + 1 == gs.len();
            let group = |mut a: Acc, gr: usize| -> Acc {
                let (from, to) = (gs[gr] as usize, gs[gr + 1] as usize);
                if !lanes || to - from == 1 {
                    return (from..to).fold(a, pair);
                }
                let splat = Lanes::splat;
                let mut touching = [false; LANES];
                let mut d_vec = [splat(1.0), splat(0.0), splat(0.0)];
                let mut v_rel = [splat(0.0); 3];
                let (mut dd, mut k_n) = (splat(1.0), splat(0.0));
                let pack = &packs[gr];
                let (r_sum, r_red, f_adh, k_h) = (pack.r_sum, pack.r_red, pack.f_adh, pack.k_h);
                let mut ns = NormalState { last: splat(NOT_STEPPED), now: splat(NOT_STEPPED), slope: splat(0.0) };
                for (l, k) in (from..to).enumerate() {
                    // SAFETY: as in `pair` (read only here)
                    let p = unsafe { &*pp.at(k) };
                    let (i, j) = (p.i as usize, p.j as usize);
                    let (xi, xj) = (&g.position[i], &g.position[j]);
                    let dv = [xj[0] - xi[0], xj[1] - xi[1], xj[2] - xi[2]];
                    let ddl = dv[0] * dv[0] + dv[1] * dv[1] + dv[2] * dv[2];
                    if ddl >= p.r_sum * p.r_sum || ddl == 0.0 {
                        continue;
                    }
                    touching[l] = true;
                    set_lane3(&mut d_vec, l, dv);
                    let (vi, vj) = (&v_pred[i], &v_pred[j]);
                    set_lane3(&mut v_rel, l, [vi[0] - vj[0], vi[1] - vj[1], vi[2] - vj[2]]);
                    dd.0[l] = ddl;
                    k_n.0[l] = g.inv_mass[i] + g.inv_mass[j];
                    // SAFETY: as in `pair`
                    let s = unsafe { &*pn.at(k) };
                    (ns.last.0[l], ns.now.0[l], ns.slope.0[l]) = (s.last, s.now, s.slope);
                }
                if !touching.contains(&true) {
                    return (from..to).fold(a, pair);
                }
                let d = dd.sqrt();
                let overlap = r_sum - d;
                let vn = (v_rel[0] * d_vec[0] + v_rel[1] * d_vec[1] + v_rel[2] * d_vec[2]) / d;
                // "path": the dissipation is the sweep's impulse, the force is conservative
                let f_n = normal_force_of(law, f_adh, k_h, overlap, if path { splat(0.0) } else { vn });
                let state = if path { normal_state_of(law.dissipation, k_h, overlap, &ns, shift, vn, f_n, k_n, dt_state) } else { ns };
                let f = f_n / d;
                let force = [f * d_vec[0], f * d_vec[1], f * d_vec[2]];
                let rel = overlap / r_red;
                // the group's tally in registers (`tally`'s rules, whose result does not
                // depend on the order; written out: a local `Acc` through `tally` stays in
                // memory, and the force loop took 1.2 times as long, measured), then the
                // pairs apart through `pair`
                let (mut events, mut worst, mut least) = ([0u64; 3], (0.0f64, usize::MAX), (f64::INFINITY, usize::MAX));
                for (l, k) in (from..to).enumerate() {
                    if !touching[l] {
                        continue;
                    }
                    // SAFETY: as in `pair`
                    let (p, s) = unsafe { (&mut *pp.at(k), &mut *pn.at(k)) };
                    if path {
                        *s = NormalState { last: state.last.0[l], now: state.now.0[l], slope: state.slope.0[l] };
                    }
                    let vn = vn.0[l];
                    let ev = if p.in_contact {
                        0
                    } else {
                        p.in_contact = true;
                        if vn < v_stick {
                            1
                        } else {
                            2
                        }
                    };
                    let res = if ev > 0 { resolution(&consts[k], p.i as usize, p.j as usize, vn) } else { f64::INFINITY };
                    let rel = rel.0[l];
                    if rel > 0.0 {
                        let fo = lane3(&force, l);
                        // SAFETY: as in `pair`
                        let (fi, fj) = unsafe { (&mut *pf.at(p.i as usize), &mut *pf.at(p.j as usize)) };
                        for d in 0..3 {
                            fi[d] += fo[d];
                            fj[d] -= fo[d];
                        }
                    }
                    if ev > 0 {
                        events[ev as usize - 1] += 1;
                    }
                    if rel > worst.0 || (rel == worst.0 && k < worst.1) {
                        worst = (rel, k);
                    }
                    if res < least.0 || (res == least.0 && k < least.1) {
                        least = (res, k);
                    }
                }
                a = merge(a, ([events[0], events[1], events[2], 0], worst.0, worst.1, least.0, least.1));
                for (l, k) in (from..to).enumerate() {
                    if !touching[l] {
                        a = pair(a, k);
                    }
                }
                a
            };
            let span = |from: u32, to: u32| (from as usize..to as usize).fold(none, pair);
            let (bs, cs, blocked) = (&self.block_start, &self.colour_start, self.block_order.len() as u32);
            let (bg, cg) = (&self.block_groups, &self.class_groups);
            let block = |b: usize| {
                if init_in_blocks {
                    let grains = block_range(b, bgr, n);
                    // SAFETY: block b's grains are this task's alone (as for its pairs)
                    let f = unsafe { std::slice::from_raw_parts_mut(pf.at(grains.start), grains.len()) };
                    f.copy_from_slice(&g.external_force[grains]);
                }
                if lanes {
                    (bg[b] as usize..bg[b + 1] as usize).fold(none, group)
                } else {
                    span(bs[b], bs[b + 1])
                }
            };
            let blocks = bs.len() - 1;
            let mut a = if self.parallel && blocks > 1 {
                (0..blocks).into_par_iter().map(block).reduce(|| none, merge)
            } else {
                (0..blocks).map(block).fold(none, merge)
            };
            for c in 0..cs.len() - 1 {
                let (from, to) = (blocked + cs[c], blocked + cs[c + 1]);
                let parallel = self.parallel && c < MAX_COLOURS && (to - from) as usize >= 2 * SWEEP_CHUNK;
                let groups = cg[c] as usize..cg[c + 1] as usize;
                a = merge(
                    a,
                    match (parallel, lanes) {
                        (true, true) => {
                            groups.into_par_iter().with_min_len(SWEEP_CHUNK / LANES).fold(|| none, group).reduce(|| none, merge)
                        }
                        (true, false) => (from as usize..to as usize)
                            .into_par_iter()
                            .with_min_len(SWEEP_CHUNK)
                            .fold(|| none, pair)
                            .reduce(|| none, merge),
                        (false, true) => groups.fold(none, group),
                        (false, false) => span(from, to),
                    },
                );
            }
            a
        } else if self.parallel {
            self.pairs
                .par_iter_mut()
                .zip(self.consts.par_iter())
                .zip(self.out.par_iter_mut())
                .zip(self.out_torque_j.par_iter_mut())
                .zip(self.normal.par_iter_mut())
                .enumerate()
                .with_min_len(CHUNK)
                .fold(
                    || none,
                    |a, (idx, ((((p, k), o), tj), ns))| {
                        let (ev, rel, capped, res) = eval(p, k, o, tj, ns);
                        tally(a, (ev, rel, capped, res, idx))
                    },
                )
                .reduce(|| none, merge)
        } else {
            let mut a = none;
            for (idx, ((((p, k), o), tj), ns)) in self
                .pairs
                .iter_mut()
                .zip(self.consts.iter())
                .zip(self.out.iter_mut())
                .zip(self.out_torque_j.iter_mut())
                .zip(self.normal.iter_mut())
                .enumerate()
            {
                let (ev, rel, capped, res) = eval(p, k, o, tj, ns);
                a = tally(a, (ev, rel, capped, res, idx));
            }
            a
        };
        self.worst = if worst > 0.0 { (worst, self.pairs[worst_k].i, self.pairs[worst_k].j) } else { (0.0, 0, 0) };
        if least_res < min_collision_steps(&self.law) {
            let p = &self.pairs[least_k];
            self.unresolved = Some((least_res, p.i, p.j));
        }
        self.counters.bonds_formed += sub + sup;
        self.counters.subcritical_collisions += sub;
        self.counters.supercritical_collisions += sup;
        self.counters.bonds += sub + sup;
        self.counters.bonds_broken += broken;
        if !implicit {
            self.counters.yielding_contacts = capped;
        }
        self.counters.bonds -= broken.min(self.counters.bonds);
        // the pairs the local stepping sub-steps act in its substeps only
        self.local_exclude();
        let t1 = std::time::Instant::now();
        self.timers.pairs_s += (t1 - t0).as_secs_f64();
        if implicit && kick_dt.is_some() && self.defer_kick {
            // the second half kick goes into the next step's first (`Dem::run`); the
            // moments are the external ones, which `torque` holds already
            self.kick_due = kick_dt;
            return;
        }
        // per grain (explicit friction), its pairs in (i, j) order: the same sums whatever the thread count
        let (out, out_tj, ais, ai, aj, ajs) = (&self.out, &self.out_torque_j, &self.as_i_start, &self.as_i, &self.as_j, &self.as_j_start);
        let (fdv, fdw) = (&self.fric_dv, &self.fric_dw);
        let g = &mut self.grains;
        let (fe, te, im, ii) = (&g.external_force, &g.external_torque, &g.inv_mass, &g.inv_inertia);
        let sum = |i: usize, f: &mut V3, t: &mut V3, v: &mut V3, w: &mut V3| {
            *t = te[i];
            if implicit {
                // the force is summed already (the pair loop), the moments are the sweep's
            } else {
                *f = fe[i];
                for &k in &ai[ais[i] as usize..ais[i + 1] as usize] {
                    let o = &out[k as usize];
                    for d in 0..3 {
                        f[d] += o.force_i[d];
                        t[d] += o.torque_i[d];
                    }
                }
                for &k in &aj[ajs[i] as usize..ajs[i + 1] as usize] {
                    let (fo, tq) = (&out[k as usize].force_i, &out_tj[k as usize]);
                    for d in 0..3 {
                        f[d] -= fo[d];
                        t[d] += tq[d];
                    }
                }
            }
            if let Some(dt) = kick_dt {
                if implicit {
                    second_half_kick(dt, f, t, im[i], ii[i], &fdv[i], &fdw[i], v, w);
                } else {
                    for d in 0..3 {
                        v[d] += 0.5 * dt * f[d] * im[i];
                        w[d] += 0.5 * dt * t[d] * ii[i];
                    }
                }
            }
        };
        if self.parallel {
            self.force
                .par_iter_mut()
                .zip(self.torque.par_iter_mut())
                .zip(g.velocity.par_iter_mut())
                .zip(g.angular_velocity.par_iter_mut())
                .enumerate()
                .with_min_len(CHUNK)
                .for_each(|(i, (((f, t), v), w))| sum(i, f, t, v, w));
        } else {
            for (i, (((f, t), v), w)) in
                self.force.iter_mut().zip(self.torque.iter_mut()).zip(g.velocity.iter_mut()).zip(g.angular_velocity.iter_mut()).enumerate()
            {
                sum(i, f, t, v, w);
            }
        }
        self.timers.gather_s += t1.elapsed().as_secs_f64();
    }

    /// (kinetic + contact potential − external work, kinetic + adhesion scale) (J).
    fn energy(&self) -> (f64, f64) {
        let consts = &self.consts;
        let g = &self.grains;
        let overlap = |k: usize| self.overlap(k);
        let sq = |a: &V3| a[0] * a[0] + a[1] * a[1] + a[2] * a[2];
        // fixed chunks summed in order: the same bits for any thread count
        let pair_terms = |k: usize| {
            let ov = overlap(k);
            if ov > 0.0 {
                // Hertz (2/3)E√r (2/5)δ^{5/2} minus adhesion F_adh δ
                let c = &consts[k];
                let f_adh = c.f_adh(&self.law);
                (0.4 * c.k_hertz(&self.law) * ov * ov * ov.sqrt() - f_adh * ov, f_adh * ov)
            } else {
                (0.0, 0.0)
            }
        };
        let kinetic = |i: usize| {
            let inertia = 0.4 * g.mass[i] * g.radius[i] * g.radius[i];
            (0.5 * g.mass[i] * sq(&g.velocity[i]) + 0.5 * inertia * sq(&g.angular_velocity[i]), 0.0)
        };
        let (potential, adhesion) = chunked_sum(self.pairs.len(), self.parallel, &pair_terms);
        let (ke, _) = chunked_sum(g.len(), self.parallel, &kinetic);
        (ke + potential - self.external_work_J, ke + adhesion)
    }

    /// Overlap of pair k at the current positions (m); ≤ 0 without contact.
    /// The same number the pair loop used this step (positions do not change
    /// between the pair loop and the checks).
    fn overlap(&self, k: usize) -> f64 {
        let p = &self.pairs[k];
        let (a, b) = (&self.grains.position[p.i as usize], &self.grains.position[p.j as usize]);
        let dd = d2(a, b);
        if dd >= p.r_sum * p.r_sum || dd == 0.0 {
            -1.0
        } else {
            p.r_sum - dd.sqrt()
        }
    }

    /// The largest overlap relative to the reduced radius, with its pair, as
    /// the last pair loop found it.
    fn worst_overlap(&self) -> (f64, u32, u32) {
        self.worst
    }

    /// Non-finite state, an energy jump (the contacts only dissipate) or an
    /// overlap beyond the bound: the step was unstable.
    fn check(&mut self) -> Result<()> {
        let g = &self.grains;
        let dt = self.time_step_s;
        let bad = |i: &usize| !(g.position[*i].iter().chain(&g.velocity[*i]).chain(&g.angular_velocity[*i]).all(|v| v.is_finite()));
        let first_bad =
            if self.parallel { (0..g.len()).into_par_iter().with_min_len(CHUNK).find_first(bad) } else { (0..g.len()).find(bad) };
        if let Some(i) = first_bad {
            return Err(Error::Numerical(format!(
                "DEM step {} (t = {} s, time step {} s): grain {} has a non-finite state",
                self.counters.steps,
                self.time_s,
                dt,
                self.grain_name(i)
            )));
        }
        let (f, i, j) = self.worst_overlap();
        let (energy, scale) = self.energy();
        if let Some((e0, s0)) = self.energy_prev {
            if energy - e0 > 0.1 * s0.max(scale).max(1e-300) {
                let culprit = if f > 0.0 {
                    format!("{} overlap most", self.pair_name(i as usize, j as usize))
                } else {
                    let sq = |a: &V3| a[0] * a[0] + a[1] * a[1] + a[2] * a[2];
                    let k = (0..g.len()).max_by(|&a, &b| sq(&g.velocity[a]).total_cmp(&sq(&g.velocity[b]))).unwrap_or(0);
                    format!("grain {} is the fastest", self.grain_name(k))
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
                "DEM step {} (t = {} s, time step {} s): {} overlap by {:.3} of their reduced radius \
                 (limit {}); reduce dem.time_step_s",
                self.counters.steps,
                self.time_s,
                dt,
                self.pair_name(i as usize, j as usize),
                f,
                self.max_overlap_fraction
            )));
        }
        Ok(())
    }

    /// Whether the sweep's blocks (the last neighbour list's) are those of the
    /// grains as they are: then each grain belongs to one block's task.
    fn blocks_cover_the_grains(&self) -> bool {
        self.block_start.len() == self.grains.len().div_ceil(self.block_grains) + 1
    }

    /// One step: implicit dampers between the half kicks (module docs), or
    /// velocity Verlet with every force of the half-step velocities.
    pub fn step(&mut self) -> Result<()> {
        if self.law.implicit_friction() {
            self.step_implicit()
        } else {
            self.step_explicit()
        }
    }

    /// Steps 1–4 of the module docs.
    fn step_implicit(&mut self) -> Result<()> {
        // 0. the pairs whose normal forces this long step takes in substeps (`local`)
        self.local_update()?;
        let t_start = std::time::Instant::now();
        let dt = self.time_step_s;
        let parallel = self.parallel;
        // 1. half kick, less the half of the last friction impulse that the velocity carries
        // (a clump: its half kick, its grains' velocities from it)
        if !self.clumps.is_empty() {
            self.flush_kick();
        }
        self.clump_kick(0.5 * dt);
        // without clumps the kick goes into the sweep's first pass, block by block
        // (`friction_sweep`): a block's grains are kicked just before its pairs are
        // swept, by the task that sweeps them, and the pairs between blocks come after
        // every block (the same operations on each grain, so the same bits)
        // a warm-started sweep (`dem.damper_warm_start`) has the last
        // step's impulses added to the velocities after the kick, before the sweep
        let warm = self.prepare_warm_start(dt);
        let fused = self.kick_in_sweep && self.clumps.is_empty() && self.blocks_cover_the_grains();
        let due = self.kick_due.take();
        if !fused {
            let (force, torque) = (&self.force, &self.torque);
            let g = &mut self.grains;
            let (im, ii, te) = (&g.inv_mass, &g.inv_inertia, &g.external_torque);
            let (pp, pl) = (GrainPtr(self.warm_p.as_mut_ptr()), GrainPtr(self.warm_l.as_mut_ptr()));
            let kick = |i: usize, (((v, w), dv), dw): (((&mut V3, &mut V3), &mut V3), &mut V3)| {
                first_half_kick(dt, due, &force[i], &torque[i], &te[i], im[i], ii[i], v, w, dv, dw);
                if warm {
                    // SAFETY: grain i is this iteration's alone
                    unsafe { add_warm_start(im[i], ii[i], &mut *pp.at(i), &mut *pl.at(i), v, w) };
                }
            };
            if parallel {
                g.velocity
                    .par_iter_mut()
                    .zip(g.angular_velocity.par_iter_mut())
                    .zip(self.fric_dv.par_iter_mut())
                    .zip(self.fric_dw.par_iter_mut())
                    .enumerate()
                    .with_min_len(CHUNK)
                    .for_each(|(i, x)| kick(i, x));
            } else {
                for (i, x) in g
                    .velocity
                    .iter_mut()
                    .zip(g.angular_velocity.iter_mut())
                    .zip(self.fric_dv.iter_mut())
                    .zip(self.fric_dw.iter_mut())
                    .enumerate()
                {
                    kick(i, x);
                }
            }
        }
        let t_sweep = std::time::Instant::now();
        self.timers.drift_s += (t_sweep - t_start).as_secs_f64();
        // 2. the dampers (a clump takes its grains' impulses)
        for pass in 0..self.law.damper_sweeps {
            self.friction_sweep(dt, pass, (fused && pass == 0).then_some(due), warm && pass == 0);
        }
        self.damper_imp_dt = dt;
        self.clump_impulses();
        let t_drift = std::time::Instant::now();
        self.timers.friction_s += (t_drift - t_sweep).as_secs_f64();
        // 3. drift (and the velocity the normal dissipation will see at the step's end)
        let (force, at_rebuild) = (&self.force, &self.at_rebuild);
        let g = &mut self.grains;
        let (im, fe, v, w) = (&g.inv_mass, &g.external_force, &g.velocity, &g.angular_velocity);
        type Out<'a> = (((&'a mut V3, &'a mut V3), &'a mut V3), &'a mut V3);
        let drift = |i: usize, (((x, vp), dv), dw): Out| -> (f64, f64) {
            let mut work = 0.0;
            for k in 0..3 {
                dv[k] = v[i][k] - dv[k];
                dw[k] = w[i][k] - dw[k];
                x[k] += dt * v[i][k];
                vp[k] = v[i][k] + 0.5 * dt * force[i][k] * im[i] + 0.5 * dv[k];
                if im[i] > 0.0 {
                    work += dt * fe[i][k] * v[i][k];
                }
            }
            (d2(x, &at_rebuild[i]), work)
        };
        let chunk_result = |c: usize, x: &mut [V3], vp: &mut [V3], dv: &mut [V3], dw: &mut [V3]| -> (f64, f64) {
            let mut acc = (0.0f64, 0.0f64);
            for k in 0..x.len() {
                let r = drift(c * CHUNK + k, (((&mut x[k], &mut vp[k]), &mut dv[k]), &mut dw[k]));
                acc = (acc.0.max(r.0), acc.1 + r.1);
            }
            acc
        };
        let (max_disp2, work) = if parallel {
            self.chunk_buf.clear();
            g.position
                .par_chunks_mut(CHUNK)
                .zip(self.v_pred.par_chunks_mut(CHUNK))
                .zip(self.fric_dv.par_chunks_mut(CHUNK))
                .zip(self.fric_dw.par_chunks_mut(CHUNK))
                .enumerate()
                .map(|(c, (((x, vp), dv), dw))| chunk_result(c, x, vp, dv, dw))
                .collect_into_vec(&mut self.chunk_buf);
            self.chunk_buf.iter().fold((0.0f64, 0.0f64), |a, b| (a.0.max(b.0), a.1 + b.1))
        } else {
            let mut acc = (0.0f64, 0.0f64);
            for (c, (((x, vp), dv), dw)) in g
                .position
                .chunks_mut(CHUNK)
                .zip(self.v_pred.chunks_mut(CHUNK))
                .zip(self.fric_dv.chunks_mut(CHUNK))
                .zip(self.fric_dw.chunks_mut(CHUNK))
                .enumerate()
            {
                let r = chunk_result(c, x, vp, dv, dw);
                acc = (acc.0.max(r.0), acc.1 + r.1);
            }
            acc
        };
        self.external_work_J += work;
        // a clump's grains go where its body takes them
        let (clump_disp2, clump_work) = self.clump_drift(dt);
        self.external_work_J += clump_work;
        self.timers.drift_s += t_drift.elapsed().as_secs_f64();
        // 3'. the sub-stepped grains where their pairs' normal forces take them (`local`)
        let (local_disp2, local_work) = self.local_substeps(dt)?;
        self.external_work_J += local_work;
        // 4. normal forces at the new positions, second half kick
        self.finish_step(max_disp2.max(clump_disp2).max(local_disp2), dt)
    }

    /// The largest difference between a grain's kept warm-start sums
    /// (`warm_p`, `warm_l`) and the sums of its pairs' stored impulses, relative
    /// to the largest stored impulse (0 without a warm start): an invariant the
    /// sweep and the neighbour-list rebuild keep (a test).
    pub fn warm_start_residual(&self) -> f64 {
        let n = self.grains.len();
        if self.warm_p.len() != n || self.damper_imp.len() != self.pairs.len() {
            return 0.0;
        }
        let (mut p, mut l) = (vec![[0.0; 3]; n], vec![[0.0; 3]; n]);
        let mut scale = 0.0f64;
        for (pr, imp) in self.pairs.iter().zip(&self.damper_imp) {
            let (i, j) = (pr.i as usize, pr.j as usize);
            for c in 0..3 {
                p[i][c] += imp.linear[c];
                p[j][c] -= imp.linear[c];
                l[i][c] += imp.angular_i[c];
                l[j][c] += imp.angular_j[c];
            }
            scale = scale.max(norm(imp.linear)).max(norm(imp.angular_i) / pr.r_sum);
        }
        let mut worst = 0.0f64;
        for i in 0..n {
            worst = worst.max(norm([0, 1, 2].map(|c| p[i][c] - self.warm_p[i][c])));
            worst = worst.max(norm([0, 1, 2].map(|c| l[i][c] - self.warm_l[i][c])) / self.grains.radius[i]);
        }
        if scale > 0.0 {
            worst / scale
        } else {
            worst
        }
    }

    /// The next damper sweep cold (the stored impulses and their sums dropped).
    pub(crate) fn clear_warm_start(&mut self) {
        self.damper_imp.clear();
        self.warm_p.clear();
        self.warm_l.clear();
    }

    /// Whether this step's damper sweep is warm-started (`dem.damper_warm_start`):
    /// the impulses each pair took in the last step, scaled to
    /// the step `dt` (a steady load's impulse is its force times the step), are
    /// added to the velocities of its grains at the first kick (from the per-grain
    /// sums `warm_p`, `warm_l`), and the sweep takes each pair's back first, then
    /// solves the pair again or drops them (a pair it does not solve: apart, or
    /// no longer bonded). A pair on a clump's grain is left out (solved cold:
    /// its impulses go to the clump, not to the grain's velocity). Otherwise
    /// the sums start from zero.
    fn prepare_warm_start(&mut self, dt: f64) -> bool {
        if !self.law.damper_warm_start {
            // (no sums kept: the cold sweep)
            return false;
        }
        let n = self.grains.len();
        let warm = self.damper_imp.len() == self.pairs.len() && self.warm_p.len() == n;
        if !warm {
            self.warm_p = vec![[0.0; 3]; n];
            self.warm_l = vec![[0.0; 3]; n];
            return false;
        }
        if self.damper_imp_dt > 0.0 && self.damper_imp_dt != dt {
            let s = dt / self.damper_imp_dt;
            for imp in self.damper_imp.iter_mut() {
                *imp = Impulses {
                    linear: imp.linear.map(|c| c * s),
                    angular_i: imp.angular_i.map(|c| c * s),
                    angular_j: imp.angular_j.map(|c| c * s),
                };
            }
            for v in self.warm_p.iter_mut().chain(self.warm_l.iter_mut()) {
                *v = v.map(|c| c * s);
            }
        }
        true
    }

    /// The sliding, twisting and rolling dampers of every touching pair over
    /// `dt`, colour class by colour class (module docs); counts the contacts
    /// with a damper at its cap. Pass 0 also gives the normal dissipation's
    /// impulses; a later pass (`dem.damper_sweeps` > 1) goes in the reverse
    /// order when odd and re-solves each pair against the others' impulses: it
    /// takes back the pair's impulses of the pass before and solves it again
    /// (one symmetric Gauss–Seidel step of the coupled backward-Euler system for
    /// two passes; an isolated pair is a fixed point).
    ///
    /// `kick` (`Some(due)`, pass 0 without clumps): each block's grains take
    /// their first half kick (`first_half_kick` with `due`) by the block's task
    /// before its pairs are swept.
    ///
    /// `warm` (pass 0, `dem.damper_warm_start`): the velocities carry the stored
    /// impulses of every pair off the clumps (added at the first kick,
    /// [`Dem::prepare_warm_start`]); each takes its own back before anything
    /// else, as in a later pass.
    fn friction_sweep(&mut self, dt: f64, pass: u32, kick: Option<Option<f64>>, warm: bool) {
        if self.damper_dt != dt || self.dampers.len() != self.pairs.len() {
            let (g, law) = (&self.grains, &self.law);
            self.dampers = self
                .pairs
                .iter()
                .zip(&self.consts)
                .map(|(p, k)| {
                    let (i, j) = (p.i as usize, p.j as usize);
                    DamperFactors::new(
                        law,
                        k,
                        (g.radius[i], g.radius[j]),
                        (g.inv_mass[i], g.inv_inertia[i]),
                        (g.inv_mass[j], g.inv_inertia[j]),
                        dt,
                    )
                })
                .collect();
            for (pack, w) in self.packs.iter_mut().zip(self.group_start.windows(2)) {
                for (l, k) in (w[0] as usize..w[1] as usize).enumerate() {
                    (pack.sliding.0[l], pack.rotation.0[l]) = (self.dampers[k].sliding, self.dampers[k].rotation);
                }
            }
            self.damper_dt = dt;
        }
        let law = &self.law;
        let (store, reverse) = (law.damper_sweeps > 1 || law.damper_warm_start, pass % 2 == 1);
        if store && self.damper_imp.len() != self.pairs.len() {
            self.damper_imp = vec![Impulses::default(); self.pairs.len()];
        }
        let (pairs, consts, dampers) = (&self.pairs, &self.consts, &self.dampers);
        let g = &mut self.grains;
        let (x, im, ii) = (&g.position, &g.inv_mass, &g.inv_inertia);
        let (pv, pw) = (GrainPtr(g.velocity.as_mut_ptr()), GrainPtr(g.angular_velocity.as_mut_ptr()));
        let (pdv, pdw) = (GrainPtr(self.fric_dv.as_mut_ptr()), GrainPtr(self.fric_dw.as_mut_ptr()));
        let (force, torque, te, n_grains, block_grains) = (&self.force, &self.torque, &g.external_torque, g.len(), self.block_grains);
        let (pwp, pwl) = (GrainPtr(self.warm_p.as_mut_ptr()), GrainPtr(self.warm_l.as_mut_ptr()));
        let kick_block = |b: usize| {
            if let Some(due) = kick {
                for i in block_range(b, block_grains, n_grains) {
                    // SAFETY: block b's grains are this task's alone (the blocks share
                    // no grain, and the pairs between blocks are swept after them)
                    let (v, w, dv, dw) = unsafe { (&mut *pv.at(i), &mut *pw.at(i), &mut *pdv.at(i), &mut *pdw.at(i)) };
                    first_half_kick(dt, due, &force[i], &torque[i], &te[i], im[i], ii[i], v, w, dv, dw);
                    if warm {
                        // SAFETY: as above
                        unsafe { add_warm_start(im[i], ii[i], &mut *pwp.at(i), &mut *pwl.at(i), v, w) };
                    }
                }
            }
        };
        // the per-grain sums of the stored impulses follow each store (`warm_p`, `warm_l`)
        let keep_sums = law.damper_warm_start;
        let add_sums = |i: usize, j: usize, new: &Impulses, old: Option<&Impulses>| {
            // SAFETY: the caller's exclusivity (one task per pair and its grains now)
            let (pi, li, pj, lj) = unsafe { (&mut *pwp.at(i), &mut *pwl.at(i), &mut *pwp.at(j), &mut *pwl.at(j)) };
            for c in 0..3 {
                let (dp, dli, dlj) = match old {
                    Some(o) => (new.linear[c] - o.linear[c], new.angular_i[c] - o.angular_i[c], new.angular_j[c] - o.angular_j[c]),
                    None => (new.linear[c], new.angular_i[c], new.angular_j[c]),
                };
                pi[c] += dp;
                pj[c] -= dp;
                li[c] += dli;
                lj[c] += dlj;
            }
        };
        // a clump's grain is kinematic in the sweep (no inverse mass): it takes
        // the impulse into `clump_dp`/`clump_dl` for its clump
        let (clump_of, clumped) = (&self.clump_of, !self.clumps.is_empty());
        let (pdp, pdl) = (GrainPtr(self.clump_dp.as_mut_ptr()), GrainPtr(self.clump_dl.as_mut_ptr()));
        let pimp = PairPtr(self.damper_imp.as_mut_ptr());
        let yielded = &self.pair_yielded;
        let path = law.path_dissipation() && pass == 0;
        let normal = &self.normal;
        // a warm start's impulses are taken back by every pair, solved or not, before
        // anything else (their linear part lies in the last step's tangent plane: the
        // normal dissipation sees nearly the same approach speed either way)
        let take_back = |i: usize, j: usize, imp: &Impulses| {
            if warm && *imp != Impulses::default() {
                // SAFETY: the caller's exclusivity (one task per pair and its grains now)
                let (vi, wi, vj, wj) = unsafe { (&mut *pv.at(i), &mut *pw.at(i), &mut *pv.at(j), &mut *pw.at(j)) };
                let mut bi = Body { v: *vi, w: *wi, inv_mass: im[i], inv_inertia: ii[i] };
                let mut bj = Body { v: *vj, w: *wj, inv_mass: im[j], inv_inertia: ii[j] };
                imp.negated().apply(&mut bi, &mut bj);
                (*vi, *wi, *vj, *wj) = (bi.v, bi.w, bj.v, bj.w);
            }
        };
        let relax = |k: u32| -> u64 {
            // SAFETY: each pair is solved once per pass, by one task
            let mut slot = if store { Some(unsafe { &mut *pimp.at(k as usize) }) } else { None };
            let before = match slot.as_deref_mut() {
                Some(s) if pass > 0 => *s,
                // (pass 0: a pair that returns early has no impulses to take back later)
                Some(s) => std::mem::take(s),
                None => Impulses::default(),
            };
            let p = &pairs[k as usize];
            let on_clump = clumped && (clump_of[p.i as usize] != NO_CLUMP || clump_of[p.j as usize] != NO_CLUMP);
            if !on_clump {
                take_back(p.i as usize, p.j as usize, &before);
            }
            // (a pair just apart still takes the second half of its last step)
            let due = path && normal[k as usize].last >= 0.0;
            if !(p.in_contact || due) {
                return 0;
            }
            let (i, j) = (p.i as usize, p.j as usize);
            let (xi, xj) = (&x[i], &x[j]);
            let d_vec = [xj[0] - xi[0], xj[1] - xi[1], xj[2] - xi[2]];
            let d = norm(d_vec);
            let overlap = p.r_sum - d;
            if d == 0.0 || (overlap <= 0.0 && !path) {
                return 0;
            }
            // SAFETY: i ≠ j, and no pair swept at the same time touches grain i or j (the
            // blocks share no grain; within a colour class no two pairs share one:
            // edge_colours), so these are the only references to their entries now
            let (vi, wi, vj, wj) = unsafe { (&mut *pv.at(i), &mut *pw.at(i), &mut *pv.at(j), &mut *pw.at(j)) };
            let mut bi = Body { v: *vi, w: *wi, inv_mass: im[i], inv_inertia: ii[i] };
            let mut bj = Body { v: *vj, w: *wj, inv_mass: im[j], inv_inertia: ii[j] };
            let n = unit_normal(d_vec, d);
            if path {
                // the normal dissipation of Eq. 25, as the impulse of the path
                let u = (bi.v[0] - bj.v[0]) * n[0] + (bi.v[1] - bj.v[1]) * n[1] + (bi.v[2] - bj.v[2]) * n[2];
                let jn = normal_damper(law.dissipation, consts[k as usize].k_hertz(law), &normal[k as usize], u, im[i] + im[j], dt);
                for c in 0..3 {
                    bi.v[c] -= jn * n[c] * im[i];
                    bj.v[c] += jn * n[c] * im[j];
                }
                if on_clump {
                    // SAFETY: as for the velocities (the same grains, the same exclusivity)
                    let (dpi, dpj) = unsafe { (&mut *pdp.at(i), &mut *pdp.at(j)) };
                    for c in 0..3 {
                        if clump_of[i] != NO_CLUMP {
                            dpi[c] -= jn * n[c];
                        }
                        if clump_of[j] != NO_CLUMP {
                            dpj[c] += jn * n[c];
                        }
                    }
                }
                if overlap <= 0.0 {
                    (*vi, *vj) = (bi.v, bj.v);
                    return 0;
                }
            }
            // a clump's grain gives its impulses (those taken back with a minus) to its clump
            let to_clump = |imp: &Impulses, sign: f64| {
                // SAFETY: as for the velocities (the same grains, the same exclusivity)
                let (dpi, dli, dpj, dlj) = unsafe { (&mut *pdp.at(i), &mut *pdl.at(i), &mut *pdp.at(j), &mut *pdl.at(j)) };
                if clump_of[i] != NO_CLUMP {
                    for c in 0..3 {
                        dpi[c] += sign * imp.linear[c];
                        dli[c] += sign * imp.angular_i[c];
                    }
                }
                if clump_of[j] != NO_CLUMP {
                    for c in 0..3 {
                        dpj[c] -= sign * imp.linear[c];
                        dlj[c] += sign * imp.angular_j[c];
                    }
                }
            };
            if pass > 0 {
                // the pair's impulses of the pass before, taken back
                before.negated().apply(&mut bi, &mut bj);
                if on_clump {
                    to_clump(&before, -1.0);
                }
            }
            let (y, imp) = damper_impulses_along(law, &consts[k as usize], &dampers[k as usize], n, d, overlap, dt, &bi, &bj);
            imp.apply(&mut bi, &mut bj);
            if on_clump {
                to_clump(&imp, 1.0);
            }
            if let Some(s) = slot {
                *s = imp;
                if keep_sums && !on_clump {
                    add_sums(i, j, &imp, (pass > 0).then_some(&before));
                }
            }
            (*vi, *wi, *vj, *wj) = (bi.v, bi.w, bj.v, bj.w);
            if y.any() && !yielded.is_empty() {
                yielded[k as usize].store(true, std::sync::atomic::Ordering::Relaxed);
            }
            y.any() as u64
        };
        // The same as `relax` for the pairs `from..to` of one lane group (they share
        // no grain), side by side: every lane does the scalar operations (module
        // `lanes`), so the results are those of `relax` to the bit.
        let packs = &self.packs;
        let relax_lanes = |gr: usize, from: usize, to: usize| -> u64 {
            let splat = Lanes::splat;
            let pack = &packs[gr];
            // lanes without a pair to solve keep harmless values and are not written back
            let mut gathered = [false; LANES];
            let mut before = Impulses::<Lanes>::default();
            let (mut bi, mut bj) = (Body::<Lanes>::default(), Body::<Lanes>::default());
            let mut d_vec = [splat(1.0), splat(0.0), splat(0.0)];
            let (r_sum, k_h) = (pack.r_sum, pack.k_h);
            let mut ns = NormalState { last: splat(NOT_STEPPED), now: splat(NOT_STEPPED), slope: splat(0.0) };
            let pair = DamperPair { r_red: pack.r_red, lever_i: pack.lever_i, sliding: pack.sliding, rotation: pack.rotation };
            for (l, k) in (from..to).enumerate() {
                if store {
                    // SAFETY: each pair is solved once per pass, by one task
                    let s = unsafe { &mut *pimp.at(k) };
                    let b = if pass > 0 { *s } else { std::mem::take(s) };
                    set_lane3(&mut before.linear, l, b.linear);
                    set_lane3(&mut before.angular_i, l, b.angular_i);
                    set_lane3(&mut before.angular_j, l, b.angular_j);
                }
                let p = &pairs[k];
                let due = path && normal[k].last >= 0.0;
                if !(p.in_contact || due) {
                    // (a warm start's impulses taken back here: the lane is not written back)
                    take_back(
                        p.i as usize,
                        p.j as usize,
                        &Impulses {
                            linear: lane3(&before.linear, l),
                            angular_i: lane3(&before.angular_i, l),
                            angular_j: lane3(&before.angular_j, l),
                        },
                    );
                    continue;
                }
                gathered[l] = true;
                let (i, j) = (p.i as usize, p.j as usize);
                set_lane3(&mut d_vec, l, [x[j][0] - x[i][0], x[j][1] - x[i][1], x[j][2] - x[i][2]]);
                // SAFETY: the grains of a lane group are the only ones read or written
                // by this task now (as in `relax`), and no two lanes share one
                let (vi, wi, vj, wj) = unsafe { (&*pv.at(i), &*pw.at(i), &*pv.at(j), &*pw.at(j)) };
                set_lane3(&mut bi.v, l, *vi);
                set_lane3(&mut bi.w, l, *wi);
                set_lane3(&mut bj.v, l, *vj);
                set_lane3(&mut bj.w, l, *wj);
                (bi.inv_mass.0[l], bi.inv_inertia.0[l], bj.inv_mass.0[l], bj.inv_inertia.0[l]) = (im[i], ii[i], im[j], ii[j]);
                let s = &normal[k];
                (ns.last.0[l], ns.now.0[l], ns.slope.0[l]) = (s.last, s.now, s.slope);
            }
            let zero = splat(0.0);
            let d = (d_vec[0] * d_vec[0] + d_vec[1] * d_vec[1] + d_vec[2] * d_vec[2]).sqrt();
            let overlap = r_sum - d;
            let touching = overlap.gt(zero);
            let solved = LaneMask::from_bools(gathered) & d.ne(zero) & (touching | LaneMask::from_bools([path; LANES]));
            if warm {
                // the warm start's impulses taken back first, as in `relax`
                before.negated().apply(&mut bi, &mut bj);
                for (l, k) in (from..to).enumerate() {
                    if gathered[l] && !solved.lane(l) {
                        // (not written back: taken back on the grains themselves)
                        let b = Impulses {
                            linear: lane3(&before.linear, l),
                            angular_i: lane3(&before.angular_i, l),
                            angular_j: lane3(&before.angular_j, l),
                        };
                        take_back(pairs[k].i as usize, pairs[k].j as usize, &b);
                    }
                }
            }
            let n = unit_normal(d_vec, d);
            if path {
                let u = (bi.v[0] - bj.v[0]) * n[0] + (bi.v[1] - bj.v[1]) * n[1] + (bi.v[2] - bj.v[2]) * n[2];
                let jn = normal_damper_of(law.dissipation, k_h, &ns, u, bi.inv_mass + bj.inv_mass, dt);
                for c in 0..3 {
                    bi.v[c] = bi.v[c] - jn * n[c] * bi.inv_mass;
                    bj.v[c] = bj.v[c] + jn * n[c] * bj.inv_mass;
                }
            }
            // (a pair just apart takes only the normal dissipation)
            let (vi_normal, vj_normal) = (bi.v, bj.v);
            // (and the spins as they are: changed only by a warm start taken back)
            let (wi_normal, wj_normal) = (bi.w, bj.w);
            if pass > 0 {
                before.negated().apply(&mut bi, &mut bj);
            }
            let (y, imp) = dampers_of(law, &pair, n, d, overlap, dt, &bi, &bj);
            imp.apply(&mut bi, &mut bj);
            let mut yielding = 0;
            for (l, k) in (from..to).enumerate() {
                if !solved.lane(l) {
                    continue;
                }
                let (i, j) = (pairs[k].i as usize, pairs[k].j as usize);
                // SAFETY: as in the gather
                let (vi, wi, vj, wj) = unsafe { (&mut *pv.at(i), &mut *pw.at(i), &mut *pv.at(j), &mut *pw.at(j)) };
                if !touching.lane(l) {
                    (*vi, *vj) = (lane3(&vi_normal, l), lane3(&vj_normal, l));
                    (*wi, *wj) = (lane3(&wi_normal, l), lane3(&wj_normal, l));
                    continue;
                }
                (*vi, *wi, *vj, *wj) = (lane3(&bi.v, l), lane3(&bi.w, l), lane3(&bj.v, l), lane3(&bj.w, l));
                if store {
                    // SAFETY: as above
                    let s = unsafe { &mut *pimp.at(k) };
                    *s = Impulses {
                        linear: lane3(&imp.linear, l),
                        angular_i: lane3(&imp.angular_i, l),
                        angular_j: lane3(&imp.angular_j, l),
                    };
                    if keep_sums {
                        let old = Impulses {
                            linear: lane3(&before.linear, l),
                            angular_i: lane3(&before.angular_i, l),
                            angular_j: lane3(&before.angular_j, l),
                        };
                        add_sums(i, j, s, (pass > 0).then_some(&old));
                    }
                }
                let any = y.sliding.lane(l) || y.twisting.lane(l) || y.rolling.lane(l);
                if any && !yielded.is_empty() {
                    yielded[k].store(true, std::sync::atomic::Ordering::Relaxed);
                }
                yielding += any as u64;
            }
            yielding
        };
        // a lane group: side by side, or one pair at a time (clumps, or a group of one)
        let gs = &self.group_start;
        let lanes = self.lanes && !clumped && gs.last() == Some(&(pairs.len() as u32)) && packs.len() + 1 == gs.len();
        let group = |g: usize| -> u64 {
            let (from, to) = (gs[g] as usize, gs[g + 1] as usize);
            if lanes && to - from > 1 {
                relax_lanes(g, from, to)
            } else {
                (from as u32..to as u32).map(relax).sum::<u64>()
            }
        };
        // (without lane groups, one pair per step of the sweep's order)
        let blocks = self.block_start.len() - 1;
        let block = |b: usize| {
            kick_block(b);
            if lanes {
                let order = self.block_groups[b] as usize..self.block_groups[b + 1] as usize;
                return if reverse { order.rev().map(group).sum::<u64>() } else { order.map(group).sum::<u64>() };
            }
            let order = self.block_order[self.block_start[b] as usize..self.block_start[b + 1] as usize].iter();
            if reverse {
                order.rev().map(|&k| relax(k)).sum::<u64>()
            } else {
                order.map(|&k| relax(k)).sum::<u64>()
            }
        };
        let sweep_blocks = || {
            if self.parallel && blocks > 1 {
                (0..blocks).into_par_iter().map(block).sum::<u64>()
            } else {
                (0..blocks).map(block).sum::<u64>()
            }
        };
        let sweep_classes = || {
            let classes = self.colour_start.len() - 1;
            let mut yielding = 0;
            for n in 0..classes {
                let c = if reverse { classes - 1 - n } else { n };
                let class = &self.colour_order[self.colour_start[c] as usize..self.colour_start[c + 1] as usize];
                let parallel = self.parallel && c < MAX_COLOURS && class.len() >= 2 * SWEEP_CHUNK;
                if lanes {
                    let order = self.class_groups[c] as usize..self.class_groups[c + 1] as usize;
                    yielding += if parallel {
                        order.into_par_iter().with_min_len(SWEEP_CHUNK / LANES).map(group).sum::<u64>()
                    } else if reverse {
                        order.rev().map(group).sum::<u64>()
                    } else {
                        order.map(group).sum::<u64>()
                    };
                    continue;
                }
                // the spill class (pairs without a free colour) may share grains: serial
                yielding += if parallel {
                    class.par_iter().with_min_len(SWEEP_CHUNK).map(|&k| relax(k)).sum::<u64>()
                } else if reverse {
                    class.iter().rev().map(|&k| relax(k)).sum::<u64>()
                } else {
                    class.iter().map(|&k| relax(k)).sum::<u64>()
                };
            }
            yielding
        };
        // the reverse pass undoes the forward order exactly: classes last to first, then the blocks
        self.counters.yielding_contacts = if reverse {
            let classes = sweep_classes();
            classes + sweep_blocks()
        } else {
            let blocks = sweep_blocks();
            blocks + sweep_classes()
        };
    }

    /// Velocity Verlet with the forces of the half-step velocities.
    fn step_explicit(&mut self) -> Result<()> {
        let t_start = std::time::Instant::now();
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
        // fixed chunks: the work sums are added in chunk order (same bits for any thread count)
        let chunk_result = |c: usize, x: &mut [V3], v: &mut [V3], w: &mut [V3]| -> (f64, f64) {
            let mut acc = (0.0f64, 0.0f64);
            for k in 0..x.len() {
                let i = c * CHUNK + k;
                let r = kick_drift(i, &mut x[k], &mut v[k], &mut w[k], g.inv_mass[i], g.inv_inertia[i], &g.external_force[i]);
                acc = (acc.0.max(r.0), acc.1 + r.1);
            }
            acc
        };
        let (max_disp2, work) = if self.parallel {
            self.chunk_buf.clear();
            g.position
                .par_chunks_mut(CHUNK)
                .zip(g.velocity.par_chunks_mut(CHUNK))
                .zip(g.angular_velocity.par_chunks_mut(CHUNK))
                .enumerate()
                .map(|(c, ((x, v), w))| chunk_result(c, x, v, w))
                .collect_into_vec(&mut self.chunk_buf);
            self.chunk_buf.iter().fold((0.0f64, 0.0f64), |a, b| (a.0.max(b.0), a.1 + b.1))
        } else {
            let mut acc = (0.0f64, 0.0f64);
            for (c, ((x, v), w)) in
                g.position.chunks_mut(CHUNK).zip(g.velocity.chunks_mut(CHUNK)).zip(g.angular_velocity.chunks_mut(CHUNK)).enumerate()
            {
                let r = chunk_result(c, x, v, w);
                acc = (acc.0.max(r.0), acc.1 + r.1);
            }
            acc
        };
        self.external_work_J += work;
        self.timers.drift_s += t_start.elapsed().as_secs_f64();
        self.finish_step(max_disp2, dt)
    }

    /// Neighbour lists if a grain moved more than half the skin, forces at the
    /// new positions with the second half kick, and the checks when due.
    fn finish_step(&mut self, max_disp2: f64, dt: f64) -> Result<()> {
        if 4.0 * max_disp2 > self.skin_m * self.skin_m {
            let t = std::time::Instant::now();
            self.rebuild();
            self.timers.rebuild_s += t.elapsed().as_secs_f64();
        }
        self.compute_forces(Some(dt));
        if !self.clumps.is_empty() {
            self.gather_clumps();
            self.clump_kick(0.5 * dt);
        }
        self.time_s += dt;
        self.counters.steps += 1;
        self.dissolve_woken();
        if let Some((steps, i, j)) = self.unresolved.take() {
            self.flush_kick();
            let g = &self.grains;
            let (a, b) = (i as usize, j as usize);
            let rel = [0, 1, 2].map(|k| g.velocity[a][k] - g.velocity[b][k]);
            return Err(Error::Numerical(format!(
                "DEM step {} (t = {} s, time step {} s): {} collide at {:.3} m/s, which the step resolves \
                 in only {steps:.1} steps to the deepest overlap (at least {} are needed); reduce dem.time_step_s",
                self.counters.steps,
                self.time_s,
                dt,
                self.pair_name(a, b),
                norm(rel),
                min_collision_steps(&self.law)
            )));
        }
        if self.counters.steps.is_multiple_of(self.check_interval) {
            let t = std::time::Instant::now();
            let r = self.check();
            self.timers.check_s += t.elapsed().as_secs_f64();
            r?;
        }
        Ok(())
    }

    /// `steps` steps (the stability checks also run after the last one).
    pub fn run(&mut self, steps: u64) -> Result<()> {
        for n in 0..steps {
            // A step's second half kick can go into the next step's first kick, one
            // pass over the grains instead of two with the same operations (the same
            // bits): not after the run's last step or a checked step (the velocities
            // are read then), nor with clumps (their kicks come between).
            self.defer_kick = self.law.implicit_friction()
                && self.clumps.is_empty()
                && n + 1 < steps
                && !(self.counters.steps + 1).is_multiple_of(self.check_interval);
            let r = self.step();
            self.defer_kick = false;
            if r.is_err() {
                self.flush_kick();
            }
            r?;
        }
        self.check()
    }

    /// `base_steps` steps' worth of flight (`base_steps × time_step_s`), in
    /// the longest step of `creep_step_factor × time_step_s`, its halvings
    /// while they are longer than the quiet step, and
    /// `quiet_step_factor × time_step_s` at which nothing is fast (implicit
    /// friction; docs/model.md, "The quiet step" and "The creep step"): no pair
    /// of the neighbour lists approaches at a third of the speed that the longer
    /// step would resolve in [`min_collision_steps`] steps to the deepest
    /// overlap. The same flight time at any step (the longer step shortened to
    /// divide it); `time_step_s` is left as it was. A long step that fails
    /// (an impact it cannot resolve after all, or any other instability) is
    /// taken again from a snapshot at the next shorter step, down to
    /// `time_step_s`, whose failure is the error; the wall time of the failed
    /// try stays in the timers. Returns the steps taken.
    ///
    /// With `dem.step_choice_window_s` > 0 the flight is cut into windows of
    /// that many base steps (rounded, at least one; the last one shorter), each
    /// with its own choice; `last_step_s` is then the shortest step any window
    /// took. One copy of the DEM is taken, before the first window that tries a
    /// long step: a long step that fails in window k restores it and replays the
    /// windows from there (their tests see the same states, so they choose as
    /// before, to the bit), window k now from the next shorter step. Without
    /// windows this is the single choice above, to the bit.
    pub fn run_quiet(&mut self, base_steps: u64) -> Result<u64> {
        let base = self.time_step_s;
        let (quiet, creep) = (self.law.quiet_step_factor, self.law.creep_step_factor);
        // the creep step, its halvings while longer than the quiet step, the quiet step
        let mut factors = Vec::with_capacity(4);
        if self.law.implicit_friction() && quiet > 1.0 {
            let mut f = creep;
            while f > quiet {
                factors.push(f);
                f *= 0.5;
            }
            factors.push(quiet);
        }
        let w = self.law.step_choice_window_s;
        let per = if w > 0.0 { ((w / base).round() as u64).clamp(1, base_steps.max(1)) } else { base_steps.max(1) };
        let windows: Vec<u64> = (0..base_steps.div_ceil(per)).map(|k| per.min(base_steps - k * per)).collect();
        // per window: the first rung it may try (raised by a failure there), and the steps and step it took
        let mut first_rung = vec![0usize; windows.len()];
        let mut took = vec![(0u64, base); windows.len()];
        // the copy a failed long step is taken again from: the window it was made at, the DEM then
        let mut snapshot: Option<(usize, Box<Dem>)> = None;
        self.local.stats.call_max_grains = 0;
        let mut k = 0;
        while k < windows.len() {
            let n = windows[k];
            // (one pass over the pairs answers the test for every rung)
            let t0 = std::time::Instant::now();
            let gap_window = if self.law.quiet_gap_test { base * n as f64 } else { f64::INFINITY };
            let mut fastest = None;
            // local stepping: the window's first rung, the pairs it cannot resolve in
            // substeps, while they are few (their grains and their other pairs' grains)
            let top = first_rung[k];
            let local = (self.local_available() && top < factors.len())
                .then(|| {
                    let long_steps = (n as f64 / factors[top]).ceil() as u64;
                    let limit = self.quiet_limit(base * factors[top]);
                    (long_steps < n).then(|| self.local_selection(limit, gap_window, None).map(|sel| (limit, long_steps, sel))).flatten()
                })
                .flatten();
            let chosen = match &local {
                Some((_, long_steps, _)) => Some((top, *long_steps)),
                None => factors.iter().enumerate().skip(first_rung[k]).find_map(|(r, &factor)| {
                    let long_steps = (n as f64 / factor).ceil() as u64;
                    let allowed = long_steps < n
                        && *fastest.get_or_insert_with(|| self.fastest_approach(gap_window)) <= self.quiet_limit(base * factor);
                    allowed.then_some((r, long_steps))
                }),
            };
            let Some((rung, long_steps)) = chosen else {
                self.timers.long_step_s += t0.elapsed().as_secs_f64();
                self.run(n)?;
                took[k] = (n, base);
                k += 1;
                continue;
            };
            if snapshot.is_none() {
                snapshot = Some((k, Box::new(self.clone())));
            }
            self.timers.long_step_s += t0.elapsed().as_secs_f64();
            self.time_step_s = base * n as f64 / long_steps as f64;
            // (with no pair to sub-step yet: a pair new to the lists joins at a step's start)
            if let Some((limit, _, sel)) = local.as_ref() {
                self.local_begin(*limit, gap_window, Some(sel.clone()), base);
            }
            let r = self.run(long_steps);
            if local.is_some() && r.is_ok() {
                self.local_end();
            }
            let long_dt = std::mem::replace(&mut self.time_step_s, base);
            match r {
                Ok(()) => {
                    took[k] = (long_steps, long_dt);
                    k += 1;
                }
                Err(Error::Numerical(m)) => {
                    let (from, copy) = snapshot.as_ref().expect("taken before the long step");
                    let (timers, retries) = (self.timers, self.counters.long_step_retries);
                    *self = (**copy).clone();
                    (self.timers, self.counters.long_step_retries) = (timers, retries + 1);
                    self.last_retry = Some(format!("a step of {long_dt:e} s: {m}"));
                    first_rung[k] = rung + 1;
                    k = *from;
                }
                Err(e) => return Err(e),
            }
        }
        self.last_local_grains = self.local.stats.call_max_grains;
        self.last_step_s = took.iter().map(|t| t.1).fold(f64::INFINITY, f64::min);
        if took.is_empty() {
            self.last_step_s = base;
        }
        Ok(took.iter().map(|t| t.0).sum())
    }

    /// Whether every pair of the neighbour lists that approaches, at three times
    /// its approach speed, would still meet [`min_collision_steps`] at step `dt`.
    pub fn quiet(&self, dt: f64) -> bool {
        self.fastest_approach(f64::INFINITY) <= self.quiet_limit(dt)
    }

    /// [`Dem::quiet`] for a window of `window_s` of flight with the gap test
    /// (`dem.quiet_gap_test`): a pair apart that cannot close its gap within
    /// the window at three times its approach speed does not count.
    pub fn quiet_within(&self, dt: f64, window_s: f64) -> bool {
        self.fastest_approach(window_s) <= self.quiet_limit(dt)
    }

    /// What [`Dem::fastest_approach`] may be for the step `dt` to be quiet:
    /// steps_to_deepest_overlap(3 v, inv, k_h, dt) < need, without its power, is
    /// (5 (3v)² / (4 inv k_h))^0.4 < need 3v dt  ⟺  3v inv² k_h² > 25 / (16 (need dt)⁵).
    fn quiet_limit(&self, dt: f64) -> f64 {
        25.0 / (16.0 * (min_collision_steps(&self.law) * dt).powi(5))
    }

    /// [`Dem::fastest_approach`]'s measure of pair `k`: 3 v_n (inv k_h)² (0
    /// parting or out of reach within `window_s`, infinite at zero distance).
    #[inline(always)]
    fn approach_metric(&self, k: usize, window_s: f64) -> f64 {
        let (g, law) = (&self.grains, &self.law);
        let p = &self.pairs[k];
        let (i, j) = (p.i as usize, p.j as usize);
        let (xi, xj) = (&g.position[i], &g.position[j]);
        let d_vec = [xj[0] - xi[0], xj[1] - xi[1], xj[2] - xi[2]];
        let d = norm(d_vec);
        let (vi, vj) = (&g.velocity[i], &g.velocity[j]);
        let vn = ((vi[0] - vj[0]) * d_vec[0] + (vi[1] - vj[1]) * d_vec[1] + (vi[2] - vj[2]) * d_vec[2]) / d;
        let inv = g.inv_mass[i] + g.inv_mass[j];
        if vn.is_nan() {
            // (a zero distance: never quiet)
            return f64::INFINITY;
        }
        // a touching pair's rebound needs the step its approach did: it counts
        // at its parting speed, one apart that parts does not
        let vn = if vn < 0.0 && d < p.r_sum { -vn } else { vn };
        if vn <= 0.0 || inv <= 0.0 {
            // parting, or at rest relative to each other
            return 0.0;
        }
        if d - p.r_sum > QUIET_SPEED_MARGIN * vn * window_s {
            // apart, and not touching within the window
            return 0.0;
        }
        let k_h = self.consts[k].k_hertz(law);
        QUIET_SPEED_MARGIN * vn * (inv * k_h) * (inv * k_h)
    }

    /// The largest 3 v_n (inv k_h)² over the pairs of the neighbour lists that
    /// approach (v_n > 0; inv the sum of their inverse masses, k_h their Hertz
    /// factor), 0 if none does, infinite for a pair at zero distance: one pass
    /// answers [`Dem::quiet`] for every step. A pair apart whose gap exceeds
    /// 3 v_n `window_s` is left out (it cannot touch within the window at three
    /// times its speed: `dem.quiet_gap_test`; infinite: every pair counts).
    fn fastest_approach(&self, window_s: f64) -> f64 {
        let approach = |k: usize| self.approach_metric(k, window_s);
        let n = self.pairs.len();
        if self.parallel {
            (0..n).into_par_iter().with_min_len(CHUNK).map(approach).reduce(|| 0.0, f64::max)
        } else {
            (0..n).map(approach).fold(0.0, f64::max)
        }
    }

    /// A second half kick left for the next step (`Dem::run`), given now.
    fn flush_kick(&mut self) {
        if let Some(h) = self.kick_due.take() {
            let g = &mut self.grains;
            let (force, dv, dw) = (&self.force, &self.fric_dv, &self.fric_dw);
            let (te, im, ii) = (&g.external_torque, &g.inv_mass, &g.inv_inertia);
            // (each grain on its own: the same bits on any number of threads)
            let kick =
                |(i, (v, w)): (usize, (&mut V3, &mut V3))| second_half_kick(h, &force[i], &te[i], im[i], ii[i], &dv[i], &dw[i], v, w);
            if self.parallel {
                g.velocity.par_iter_mut().zip(g.angular_velocity.par_iter_mut()).enumerate().with_min_len(CHUNK).for_each(kick);
            } else {
                g.velocity.iter_mut().zip(g.angular_velocity.iter_mut()).enumerate().for_each(kick);
            }
        }
    }
}
