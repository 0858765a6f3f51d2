//! What moves the grains during a transient — one rigid body or the DEM,
//! behind the [`Mechanics`] trait — and the policy of `coupling.mechanics`
//! that chooses between them at each boundary ([`MechanicsPolicy`]: always
//! rigid, always DEM, or `"auto"`'s DEM probe).

use super::measure::creep_speed;
use super::state::{Counts, State};
use super::timer::Stage;
use super::Setup;
use crate::config::Mechanics as Choice;
use crate::dem::rigid::RigidBody;
use crate::dem::system::{spatial_order, touching_pairs, Counters, Dem, Grains as DemGrains};
use crate::error::Result;
use crate::geometry::vec3::V3;

/// A contact: (i, j, overlap δ in m, reduced radius in m).
pub type Contact = (u32, u32, f64, f64);

/// What moves the grains during a transient. It works on the canonical grain
/// set's mechanical columns in place.
pub trait Mechanics {
    /// The aggregate flies as one rigid body.
    fn rigid(&self) -> bool;
    /// The timer stage its steps count under.
    fn stage(&self) -> Stage;
    /// One transient step of length `dt` under the per-grain `loads` (N).
    fn step(&mut self, grains: &mut DemGrains, loads: Vec<V3>, dt: f64) -> Result<()>;
    /// The contacts now.
    fn contacts(&self) -> &[Contact];
    /// The run's counters after a step, from those at the transient's start.
    fn count(&self, counts: &mut Counts, at_start: &Counts);
    /// Angular velocity (s⁻¹) and creep speed (m/s) of the grains `idx`
    /// (the largest fragment).
    fn fragment_motion(&self, grains: &DemGrains, idx: &[usize]) -> (V3, f64);
    /// The DEM's counters now and before its last step (`None` for a rigid body).
    fn dem_counters(&self) -> Option<(Counters, Counters)>;
    /// The rms creep speed of all grains (m/s) now and before the last step
    /// (`None` for a rigid body).
    fn creep(&self) -> Option<(f64, f64)>;
    /// How the last step moved the grains.
    fn population(&self) -> Population;
    /// The DEM's step in the last step (s; `Dem::run_quiet`; its shortest where
    /// `dem.step_choice_window_s` cut the step into windows), 0 without a DEM.
    fn dem_step_s(&self) -> f64 {
        0.0
    }
    /// The most grains a long DEM step of the last step took in substeps
    /// (`dem.local_step_max_grains`; `Dem::last_local_grains`), 0 without.
    fn dem_local_grains(&self) -> u32 {
        0
    }
}

/// How a step moved the grains (the history's `dem_grains`, `rigid_clusters`
/// and `ballistic_grains`).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Population {
    pub dem_grains: u32,
    pub rigid_clusters: u32,
    pub ballistic_grains: u32,
}

/// The aggregate as one rigid body (`dem::rigid`): its contacts do not change.
pub struct RigidMotion {
    body: RigidBody,
    contacts: Vec<Contact>,
}

impl RigidMotion {
    pub fn new(grains: &DemGrains) -> Self {
        RigidMotion { body: RigidBody::from_grains(grains), contacts: touching_pairs(grains) }
    }
}

impl Mechanics for RigidMotion {
    fn rigid(&self) -> bool {
        true
    }
    fn stage(&self) -> Stage {
        Stage::Rigid
    }
    fn step(&mut self, grains: &mut DemGrains, loads: Vec<V3>, dt: f64) -> Result<()> {
        let (f, tq) = self.body.loads(&loads);
        self.body.step(f, tq, dt);
        self.body.write_grains(grains);
        Ok(())
    }
    fn contacts(&self) -> &[Contact] {
        &self.contacts
    }
    fn count(&self, counts: &mut Counts, _at_start: &Counts) {
        counts.bonds = self.contacts.len() as u64;
        counts.yielding = 0;
    }
    fn fragment_motion(&self, _grains: &DemGrains, _idx: &[usize]) -> (V3, f64) {
        (self.body.angular_velocity(), 0.0)
    }
    fn dem_counters(&self) -> Option<(Counters, Counters)> {
        None
    }
    fn creep(&self) -> Option<(f64, f64)> {
        None
    }
    fn population(&self) -> Population {
        Population { dem_grains: 0, rigid_clusters: 1, ballistic_grains: 0 }
    }
}

/// Every grain in the DEM (`dem::system`), `coupling.dem_steps_per_transient_step`
/// DEM steps per transient step. The DEM holds the grains in its own order
/// ([`dem_order`]): each step copies the grain set into it and the motion
/// back.
pub struct DemMotion {
    dem: Dem,
    /// The DEM's grain k is the grain set's grain `order[k]` ([`dem_order`]).
    order: Vec<usize>,
    steps: u64,
    contacts: Vec<Contact>,
    start: Counters,
    previous: Counters,
    /// The rms creep speed of all grains (m/s) now and before the last step.
    creep_m_s: (f64, f64),
    /// Grains it integrates (its own set is lent back between steps).
    grains: usize,
}

impl DemMotion {
    /// A DEM from the grains as they are (contacts present are bonds).
    pub fn new(setup: &Setup, grains: &DemGrains) -> Self {
        Self::named(setup, grains, None)
    }

    /// The same, its error messages naming the grains by `ids` (`grain_id`).
    pub fn named(setup: &Setup, grains: &DemGrains, ids: Option<&[u32]>) -> Self {
        let cfg = &setup.cfg;
        let (creep, n) = (creep_speed(grains), grains.len());
        let order = dem_order(grains, &(0..n).collect::<Vec<_>>());
        let ids: Vec<u32> = order.iter().map(|&i| ids.map_or(i as u32, |v| v[i])).collect();
        let dem = Dem::new(setup.law, grains.permuted(&order), cfg.dem.time_step_s, setup.sticking_speed_m_s).with_grain_ids(ids);
        let contacts = canonical_contacts(dem.contacts(), &order);
        let c = dem.counters;
        DemMotion {
            dem,
            order,
            steps: cfg.coupling.dem_steps_per_transient_step,
            contacts,
            start: c,
            previous: c,
            creep_m_s: (creep, creep),
            grains: n,
        }
    }
}

impl Mechanics for DemMotion {
    fn rigid(&self) -> bool {
        false
    }
    fn stage(&self) -> Stage {
        Stage::Dem
    }
    fn step(&mut self, grains: &mut DemGrains, loads: Vec<V3>, _dt: f64) -> Result<()> {
        grains.external_force = loads;
        // the grain set as it is (the ablation changes masses between steps), in the DEM's order
        self.dem.grains = grains.permuted(&self.order);
        self.previous = self.dem.counters;
        let r = self.dem.run_quiet(self.steps).map(|_| ());
        if std::env::var_os("DUSTBALL_DEM_TRACE").is_some() {
            // the DEM's own timers and counters after each transient step (cumulative
            // since the mechanics were made; `scripts/dem_trace_summary.py`)
            let d = &self.dem;
            let line = serde_json::json!({
                "dem_time_s": d.time_s, "steps": d.counters.steps, "neighbour_rebuilds": d.counters.neighbour_rebuilds,
                "pairs": d.pair_count(), "timers": d.timers, "local": d.local_stats(),
            });
            eprintln!("dem-trace {line}");
        }
        if r.is_ok() {
            self.contacts = canonical_contacts(self.dem.contacts(), &self.order);
        }
        let d = &self.dem.grains;
        for (k, &i) in self.order.iter().enumerate() {
            grains.position[i] = d.position[k];
            grains.velocity[i] = d.velocity[k];
            grains.angular_velocity[i] = d.angular_velocity[k];
        }
        if r.is_ok() {
            self.creep_m_s = (creep_speed(grains), self.creep_m_s.0);
        }
        r
    }
    fn contacts(&self) -> &[Contact] {
        &self.contacts
    }
    fn count(&self, counts: &mut Counts, at_start: &Counts) {
        let (c, c0) = (self.dem.counters, self.start);
        counts.bonds = c.bonds;
        counts.bonds_formed = at_start.bonds_formed + c.bonds_formed - c0.bonds_formed;
        counts.bonds_broken = at_start.bonds_broken + c.bonds_broken - c0.bonds_broken;
        counts.supercritical = at_start.supercritical + c.supercritical_collisions - c0.supercritical_collisions;
        counts.dem_step_retries = at_start.dem_step_retries + c.long_step_retries - c0.long_step_retries;
        counts.dem_steps = at_start.dem_steps + c.steps - c0.steps;
        counts.yielding = c.yielding_contacts;
    }
    fn fragment_motion(&self, grains: &DemGrains, idx: &[usize]) -> (V3, f64) {
        measured_motion(grains, idx)
    }
    fn dem_counters(&self) -> Option<(Counters, Counters)> {
        Some((self.dem.counters, self.previous))
    }
    fn creep(&self) -> Option<(f64, f64)> {
        Some(self.creep_m_s)
    }
    fn population(&self) -> Population {
        Population { dem_grains: self.grains as u32, rigid_clusters: 0, ballistic_grains: 0 }
    }
    fn dem_step_s(&self) -> f64 {
        self.dem.last_step_s
    }
    fn dem_local_grains(&self) -> u32 {
        self.dem.last_local_grains as u32
    }
}

/// Angular velocity (s⁻¹) and creep speed (m/s) of the grains `idx`, measured
/// from their velocities (the DEM's and the partial-rigid mechanics').
pub fn measured_motion(grains: &DemGrains, idx: &[usize]) -> (V3, f64) {
    let sub = grains.permuted(idx);
    let rot = if sub.is_empty() { [0.0; 3] } else { RigidBody::from_grains(&sub).angular_velocity() };
    (rot, creep_speed(&sub))
}

/// The order in which a DEM stores the grains `idx` of a set: along a Morton
/// curve of their centres on cells of twice their largest radius
/// (`dem::system::spatial_order`), so that a grain's neighbours lie near it
/// in memory. The grain set keeps the aggregate's order (the flow's and the
/// view factors' random streams follow it); in that order nearly every
/// neighbour of a grain misses the cache, and the DEM of draconid96 ran
/// 1.4–2 times slower (docs/benchmarks.md, "The coupled stage's DEM in
/// Morton order"). What depends on it is the DEM's round-off and the order
/// of its damper sweep, whose one-sweep bias moves with it within the
/// breaking aggregate's seed spread (docs/validation.md, "The DEM phase in
/// Morton order").
pub fn dem_order(grains: &DemGrains, idx: &[usize]) -> Vec<usize> {
    let r_max = idx.iter().map(|&i| grains.radius[i]).fold(0.0, f64::max);
    if !(r_max > 0.0 && r_max.is_finite()) {
        return idx.to_vec();
    }
    let position: Vec<V3> = idx.iter().map(|&i| grains.position[i]).collect();
    spatial_order(&position, 2.0 * r_max).into_iter().map(|k| idx[k]).collect()
}

/// A DEM's contacts (its own indices) in the grain set's indices, the DEM's
/// grain k being the set's `order[k]`; each pair as (smaller, larger).
pub fn canonical_contacts(contacts: Vec<Contact>, order: &[usize]) -> Vec<Contact> {
    contacts
        .into_iter()
        .map(|(a, b, d, r)| {
            let (i, j) = (order[a as usize] as u32, order[b as usize] as u32);
            (i.min(j), i.max(j), d, r)
        })
        .collect()
}

/// The mechanics of the next transient, for the state at a boundary.
pub fn begin(setup: &Setup, state: &mut State) -> Box<dyn Mechanics> {
    // the loads are set at each step
    state.grains.body.external_force.fill([0.0; 3]);
    if state.mechanics.rigid {
        Box::new(RigidMotion::new(&state.grains.body))
    } else if setup.cfg.coupling.mechanics == Choice::PartialRigid {
        Box::new(super::islands::IslandMotion::named(setup, &state.grains.body, Some(&state.grains.id)))
    } else {
        Box::new(DemMotion::named(setup, &state.grains.body, Some(&state.grains.id)))
    }
}

/// How `coupling.mechanics` chooses the mechanics.
pub trait MechanicsPolicy {
    /// At a boundary: does the next transient fly as a rigid body?
    /// `one_piece`: the grains form one fragment.
    fn rigid_next(&self, setup: &Setup, state: &mut State, one_piece: bool) -> Result<bool>;
    /// After a DEM step: has the DEM settled, so that the next boundary may
    /// hand back to the rigid body?
    fn settled(&self, setup: &Setup, mech: &dyn Mechanics, fragments: usize) -> bool;
}

/// `"rigid"` or `"dem"`: always the same.
pub struct Always {
    pub rigid: bool,
}

impl MechanicsPolicy for Always {
    fn rigid_next(&self, _setup: &Setup, _state: &mut State, _one_piece: bool) -> Result<bool> {
        Ok(self.rigid)
    }
    fn settled(&self, _setup: &Setup, _mech: &dyn Mechanics, _fragments: usize) -> bool {
        false
    }
}

/// `"auto"`: the rigid body while a DEM probe finds the aggregate holding; the
/// DEM hands back once its creep has died down: below
/// `coupling.rigid_creep_speed_m_s` and no longer growing. A DEM started from
/// rest (from the rigid motion) creeps slowly at first but faster at every
/// step; without the second condition it handed back after each of its first
/// steps, and each hand-back cost a refused probe (docs/model.md).
pub struct Probe;

impl MechanicsPolicy for Probe {
    fn rigid_next(&self, setup: &Setup, state: &mut State, one_piece: bool) -> Result<bool> {
        if !one_piece {
            return Ok(false);
        }
        // a rigid rotation changes no contact: probe on entering, and then at the interval
        let due = !state.mechanics.rigid || state.time_s - state.mechanics.last_probe_s >= setup.cfg.coupling.rigid_max_interval_s;
        if due {
            probe(setup, state)
        } else {
            Ok(state.mechanics.rigid)
        }
    }
    fn settled(&self, setup: &Setup, mech: &dyn Mechanics, fragments: usize) -> bool {
        let (Some((now, before)), Some((creep, creep_before))) = (mech.dem_counters(), mech.creep()) else { return false };
        let k = &setup.cfg.coupling;
        fragments == 1
            && now.bonds_formed == before.bonds_formed
            && now.bonds_broken == before.bonds_broken
            && now.yielding_contacts as f64 <= k.rigid_max_yielding_fraction * now.bonds.max(1) as f64
            && creep < k.rigid_creep_speed_m_s
            && creep <= creep_before
    }
}

/// The policy of `coupling.mechanics`.
pub fn policy(choice: Choice) -> Box<dyn MechanicsPolicy> {
    match choice {
        Choice::Rigid => Box::new(Always { rigid: true }),
        Choice::Dem => Box::new(Always { rigid: false }),
        Choice::Auto | Choice::PartialRigid => Box::new(Probe),
    }
}

/// The DEM probe: `coupling.rigid_probe_steps` DEM steps of
/// `coupling.rigid_probe_time_step_s` from the rigid
/// motion under the current loads. The aggregate may fly as a rigid body if
/// no more than `coupling.rigid_max_yielding_fraction` of the contacts are at
/// a friction cap at the end, no bond formed or broke, and the rms grain speed
/// relative to the rigid motion at the end is below
/// `coupling.rigid_creep_speed_m_s`. The grains are not changed; the probe's
/// measurements go to `state.mechanics`.
pub fn probe(setup: &Setup, state: &mut State) -> Result<bool> {
    let cfg = &setup.cfg;
    let mut g = state.grains.body.clone();
    // start from the rigid motion
    let rb = RigidBody::from_grains(&g);
    rb.write_grains(&mut g);
    // the loads of the transient, on every grain (the probe runs on one piece)
    let mut frame = state.frame;
    (g.external_force, _) = super::frame_loads(setup, &mut frame, &state.grains, &state.flow, |_| true, state.flow.load_factors().0);
    // (in the grain set's order, not the DEM phase's [`dem_order`]: the probe's
    // yielding fraction counts contacts at their caps, and a change of rounding
    // moves it by a few contacts, enough to turn a decision near its limit)
    let mut dem = Dem::new(setup.law, g, cfg.coupling.rigid_probe_time_step_s, setup.sticking_speed_m_s);
    let c0 = dem.counters;
    // the creep at half the probe and at its end give the growth law
    let half = cfg.coupling.rigid_probe_steps / 2;
    dem.run(half)?;
    let creep_half = creep_speed(&dem.grains);
    dem.run(cfg.coupling.rigid_probe_steps - half)?;
    let c = dem.counters;
    let creep = creep_speed(&dem.grains);
    let ms = &mut state.mechanics;
    state.counts.probes += 1;
    ms.last_probe_s = state.time_s;
    ms.creep_speed_m_s = creep;
    ms.probe_yielding_fraction = c.yielding_contacts as f64 / c.bonds.max(1) as f64;
    let probe_s = cfg.coupling.rigid_probe_steps as f64 * cfg.coupling.rigid_probe_time_step_s;
    ms.probe_growth_exponent = growth_exponent(creep_half, creep);
    ms.predicted_deformation_m = predicted_deformation(creep, ms.probe_growth_exponent, probe_s, cfg.coupling.rigid_max_interval_s);
    Ok(c.bonds_formed == c0.bonds_formed
        && c.bonds_broken == c0.bonds_broken
        && ms.probe_yielding_fraction <= cfg.coupling.rigid_max_yielding_fraction
        && creep < cfg.coupling.rigid_creep_speed_m_s
        && cfg.coupling.rigid_max_deformation_m.is_none_or(|tol| ms.predicted_deformation_m <= tol))
}

/// The exponent p of the probe's creep growth c(t) ∝ t^p from its creep at
/// half its length and at its end: log2(c_end / c_half), within [0, 2]. From
/// the rigid motion the DEM's creep grows so over milliseconds, with p ≈ 1
/// where contacts are past their caps (0.97 at 200 km) and p ≈ 0.8 where
/// none is (400 km: the viscous network's creep still rising; docs/model.md).
/// 0 (a steady or decaying creep) where the creep does not grow.
pub fn growth_exponent(creep_half_m_s: f64, creep_end_m_s: f64) -> f64 {
    if creep_half_m_s > 0.0 && creep_end_m_s > 0.0 {
        (creep_end_m_s / creep_half_m_s).log2().clamp(0.0, 2.0)
    } else {
        0.0
    }
}

/// The rms non-rigid displacement (m) a rigid phase of `horizon_s` would
/// miss, from a probe of `probe_s` that started at the rigid motion and ended
/// with the rms creep speed `creep_m_s`, its creep growing as t^p: the DEM
/// from the same state would move the grains by ∫₀ᵀ c (t/L)^p dt =
/// c L (T/L)^(p+1) / (p + 1). For p = 1 that is ½ (c/L) T², for p = 0 the
/// steady creep c T. An upper estimate once the creep saturates (it does,
/// after milliseconds to 0.1 s: docs/validation.md).
pub fn predicted_deformation(creep_m_s: f64, p: f64, probe_s: f64, horizon_s: f64) -> f64 {
    creep_m_s * probe_s * (horizon_s / probe_s).powf(p + 1.0) / (p + 1.0)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_growth_law_integrates_to_its_closed_forms() {
        let (c, l, t) = (2e-6, 1e-5, 0.1);
        // linear growth: ½ (c/L) T²; steady creep: c T
        assert!((predicted_deformation(c, 1.0, l, t) / (0.5 * c / l * t * t) - 1.0).abs() < 1e-14);
        assert!((predicted_deformation(c, 0.0, l, t) / (c * t) - 1.0).abs() < 1e-14);
        // p = 0.5: c L (T/L)^1.5 / 1.5, against a midpoint sum of c (t/L)^p
        let n = 200_000;
        let sum: f64 = (0..n).map(|k| c * ((k as f64 + 0.5) * t / n as f64 / l).powf(0.5) * t / n as f64).sum();
        assert!((predicted_deformation(c, 0.5, l, t) / sum - 1.0).abs() < 1e-6);
        // the exponent from two creep speeds
        assert!((growth_exponent(1e-6, 2e-6) - 1.0).abs() < 1e-15);
        assert!((growth_exponent(1e-6, 2f64.powf(0.8) * 1e-6) - 0.8).abs() < 1e-12);
        assert_eq!(growth_exponent(2e-6, 1e-6), 0.0, "a decaying creep is taken as steady");
        assert_eq!(growth_exponent(1e-6, 1e-3), 2.0, "clamped");
        assert_eq!(growth_exponent(0.0, 1e-6), 0.0);
    }
}
