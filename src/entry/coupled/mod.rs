//! The coupled entry stage (Sect. 3.3): a stationary flow solution (and view
//! factors) for the current geometry, then a transient of mechanics, heat and
//! trajectory with those loads, until a termination condition (Sect. 4.2.4,
//! `coupling::renewal`) asks for the next one.
//!
//! Model only what the scene needs (docs/model.md, "The coupled stage"):
//! - density and speed changes rescale the last solution (exact in a
//!   collisionless flow); only a changed geometry (grain displacements) or a
//!   changed free-stream temperature solves the flow again;
//! - view factors are recomputed only when the aggregate deforms (they do not
//!   change under a rigid motion);
//! - the aggregate flies as one rigid body while a DEM probe finds no contact
//!   yielding, no bond formed or broken and a negligible creep; otherwise the
//!   DEM moves every grain.
//!
//! The state is canonical at every flow-solution boundary: the mechanics are
//! rebuilt from it there, and that is where checkpoints are written, so a
//! resumed run repeats an uninterrupted one bit for bit.

//!
//! How the step reads (docs/design.md, "How the coupled step reads"):
//! - [`run`]: boundary, then transient, until an ending;
//! - [`transient`]: loads → mechanics step → heat (on its own step) → frame →
//!   record → renewal check;
//! - [`boundary`]: re-base → hand over → ending → flow solve or rescale → view
//!   factors → mechanics choice.
//!
//! Each stage is stamped by one [`timer::Timer`]; the breakdown goes into the
//! history and the summary.

pub mod islands;
pub mod measure;
pub mod mechanics;
pub mod orientation;
pub mod state;
pub mod timer;

pub use measure::{centre_distances, creep_speed, deformation, fragments, porosity, radius_of_gyration};
pub use state::{Budget, Counts, Ending, FlowCache, GrainSet, HistoryRow, MechanicsState, RadiationCache, Record, State, WallTimes};

use super::coupling::{renewal, AtSolution, Renewal};
use crate::config::Config;
use crate::dem::collide::{sticking_speed, Collision};
use crate::dem::contact::ringl_urbassek::ContactLaw;
use crate::dem::system::touching_pairs;
use crate::error::{Error, Result};
use crate::flow::FreeStream;
use crate::geometry::grid::SphereGrid;
use crate::geometry::vec3::norm;
use crate::geometry::vec3::{mat_t_vec, V3};
use crate::thermal::network::{self, contact_conductance, Couplings, ThermalGrains, ThermalMaterial};
use crate::trajectory::frame::FollowingFrame;
use crate::trajectory::Earth;
use measure::{centre_of_mass, temperature_stats};
use mechanics::{Contact, Mechanics, MechanicsPolicy};
use std::f64::consts::PI;
use timer::{Stage, Timer};

/// The coupled stage's checkpoint, in the run directory.
pub const CHECKPOINT_FILE: &str = "entry_checkpoint.bin";

/// What the run needs besides its state.
pub struct Setup {
    pub cfg: Config,
    pub law: ContactLaw,
    pub thermal: ThermalMaterial,
    pub atmosphere: crate::atmosphere::AtmosphereTable,
    pub earth: Earth,
    pub sticking_speed_m_s: f64,
    /// The flow model of `flow.solver`.
    pub flow: Box<dyn crate::flow::FlowModel>,
    /// How `coupling.mechanics` chooses the mechanics.
    pub policy: Box<dyn MechanicsPolicy>,
}

impl Setup {
    pub fn new(cfg: &Config, radius_hint_m: f64) -> Result<Self> {
        let law = ContactLaw::new(cfg);
        let base = Collision {
            radius_i_m: radius_hint_m,
            radius_j_m: radius_hint_m,
            density_kg_m3: cfg.material.grain_density_kg_m3,
            speed_m_s: 0.1,
            impact_parameter_m: 0.0,
            time_step_s: cfg.dem.time_step_s,
            max_time_s: 2e-5,
        };
        let v_stick = sticking_speed(&law, &base, 1e-3)?;
        Ok(Setup {
            cfg: cfg.clone(),
            law,
            thermal: ThermalMaterial::from_config(cfg),
            atmosphere: crate::atmosphere::AtmosphereTable::new(&cfg.atmosphere)?,
            earth: Earth::new(&cfg.trajectory),
            sticking_speed_m_s: v_stick,
            flow: crate::flow::model(&cfg.flow),
            policy: mechanics::policy(cfg.coupling.mechanics),
        })
    }

    /// Height (m) and free stream of the frame's origin.
    fn free_stream(&self, frame: &FollowingFrame) -> (f64, FreeStream) {
        let h = self.earth.height(&frame.origin_m);
        let v = frame.velocity_m_s;
        let speed = norm(v);
        (h, FreeStream::from_air(&self.atmosphere.state(h), speed))
    }

    /// The settings of the flow library (`coupling.flow_reuse_*`).
    fn reuse_settings(&self) -> orientation::ReuseSettings {
        let c = &self.cfg.coupling;
        orientation::ReuseSettings {
            angle_rad: c.flow_reuse_angle_deg.to_radians(),
            max_solutions: c.flow_reuse_max_solutions,
            deformation_m: c.flow_reuse_deformation_m,
            temperature_change: c.temperature_change,
        }
    }

    /// Is a grain centre inside the flow domain (its front `front_extent_m`
    /// plus `flow.front_distance_m` ahead of the frame's origin)?
    fn in_domain(&self, front_extent_m: f64, p: &V3) -> bool {
        let f = &self.cfg.flow;
        let half = 0.5 * f.domain_size_m;
        let x_front = -(f.front_distance_m + front_extent_m);
        !(p[0] < x_front || p[0] > x_front + f.domain_size_m || p[1].abs() > half || p[2].abs() > half)
    }
}

/// Progress report of the run (for the progress bar).
pub struct Progress<'a> {
    pub height_m: f64,
    pub grains: usize,
    pub bonds: u64,
    pub rigid: bool,
    pub state: &'a State,
}

/// The callers' hooks: checkpointing at each boundary, progress after each
/// transient step, snapshots (with the fragment labels).
struct Hooks<'a> {
    boundary: &'a mut dyn FnMut(&State) -> Result<()>,
    step: &'a mut dyn FnMut(&Progress),
    snapshot: &'a mut dyn FnMut(&State, &[u32]) -> Result<()>,
}

/// Runs the coupled stage from `state` to its end. `on_boundary` is called at
/// every flow-solution boundary with the canonical state (checkpointing);
/// `on_step` after every transient step (progress), `on_snapshot` when a
/// snapshot is due (with the fragment labels).
pub fn run(
    setup: &Setup,
    state: &mut State,
    on_boundary: &mut dyn FnMut(&State) -> Result<()>,
    on_step: &mut dyn FnMut(&Progress),
    on_snapshot: &mut dyn FnMut(&State, &[u32]) -> Result<()>,
) -> Result<()> {
    let mut hooks = Hooks { boundary: on_boundary, step: on_step, snapshot: on_snapshot };
    let mut timer = Timer::resume(&state.wall);
    while state.ending.is_none() {
        if !state.in_transient && boundary(setup, state, &mut timer, &mut hooks)? {
            break;
        }
        transient(setup, state, &mut timer, &mut hooks)?;
    }
    Ok(())
}

/// One transient, from the canonical state and with the loads of the last
/// boundary, until a condition asks for a new boundary.
fn transient(setup: &Setup, state: &mut State, timer: &mut Timer, hooks: &mut Hooks) -> Result<()> {
    let cfg = &setup.cfg;
    let mut mech = mechanics::begin(setup, state);
    let rigid = mech.rigid();
    let (mut labels, mut sizes) = fragments(state.len(), mech.contacts());
    timer.stamp(mech.stage(), &mut state.wall);
    let counts0 = state.counts;
    let load_k = state.flow.load_factors();
    let dt = if rigid { cfg.coupling.transient_step_s } else { cfg.coupling.dem_steps_per_transient_step as f64 * cfg.dem.time_step_s };
    let mut heat_pending = 0.0;
    // (a transient starts at a boundary, also when resumed: checkpoints are written there)
    let start_s = state.time_s;
    loop {
        let (loads, a_aero) = loads(setup, state, &labels, load_k.0);
        timer.stamp(Stage::Loads, &mut state.wall);

        mech.step(&mut state.grains.body, loads, dt)?;
        mech.count(&mut state.counts, &counts0);
        if !rigid {
            state.dem_time_s += dt;
            state.record.porosity_current = false;
            (labels, sizes) = fragments(state.len(), mech.contacts());
        }
        timer.stamp(mech.stage(), &mut state.wall);

        heat_pending += dt;
        if heat_pending >= cfg.thermal.step_s * (1.0 - 1e-9) {
            heat_step(setup, state, mech.contacts(), load_k.1, heat_pending)?;
            heat_pending = 0.0;
        }
        timer.stamp(Stage::Heat, &mut state.wall);

        state.frame.advance(dt);
        state.time_s += dt;
        let (h, fs_now) = setup.free_stream(&state.frame);
        record(state, &*mech, &labels, &sizes, a_aero, h, &fs_now, dt, &cfg.entry);
        timer.stamp(Stage::Bookkeeping, &mut state.wall);

        (hooks.step)(&Progress { height_m: h, grains: state.len(), bonds: state.counts.bonds, rigid, state });
        if state.time_s >= state.record.next_snapshot_s {
            (hooks.snapshot)(state, &labels)?;
            state.record.snapshots += 1;
            state.record.next_snapshot_s += cfg.entry.snapshot_interval_s;
        }
        timer.stamp(Stage::Output, &mut state.wall);

        let ends = transient_ends(setup, state, &*mech, sizes.len(), h, &fs_now, start_s);
        timer.stamp(Stage::Bookkeeping, &mut state.wall);
        if let Some(solve) = ends {
            if heat_pending > 0.0 {
                heat_step(setup, state, mech.contacts(), load_k.1, heat_pending)?;
                // the last row is the state at its time: with the heat of the whole interval
                let (lo, mean, hi) = temperature_stats(state.grains.mass(), &state.grains.temperature);
                if let Some(row) = state.record.history.last_mut() {
                    (row.temperature_min_K, row.temperature_mean_K, row.temperature_max_K) = (lo, mean, hi);
                    row.mass_lost_kg = state.budget.mass_ablated_kg;
                }
                timer.stamp(Stage::Heat, &mut state.wall);
            }
            state.solve_pending = solve;
            state.in_transient = false;
            return Ok(());
        }
    }
}

/// The per-grain loads of a transient step: the solved flow forces rescaled
/// by `kf`, plus the fictitious force of the frame, which follows the largest
/// fragment (labels 0) under its aerodynamic force and gravity. Sets the
/// frame's acceleration; returns the loads and the largest fragment's
/// aerodynamic acceleration (Earth-fixed, m/s²).
fn loads(setup: &Setup, state: &mut State, labels: &[u32], kf: f64) -> (Vec<V3>, V3) {
    frame_loads(setup, &mut state.frame, &state.grains, &state.flow, |i| labels[i] == 0, kf)
}

/// The loads on `grains` in `frame` (its acceleration set by the grains with
/// `followed(i)`): the transient's step and the rigid-phase probe share it.
pub(crate) fn frame_loads(
    setup: &Setup,
    frame: &mut FollowingFrame,
    g: &GrainSet,
    flow: &FlowCache,
    followed: impl Fn(usize) -> bool,
    kf: f64,
) -> (Vec<V3>, V3) {
    let mut f_largest = [0.0; 3];
    let mut m_largest = 0.0;
    for i in 0..g.len() {
        if followed(i) {
            m_largest += g.body.mass[i];
            for k in 0..3 {
                f_largest[k] += kf * flow.force_N[i][k];
            }
        }
    }
    let (_, g_earth) = setup.earth.height_and_gravity(&frame.origin_m);
    let f_earth = mat_t_vec(&frame.axes, f_largest);
    frame.set_acceleration(f_earth, m_largest, g_earth);
    let loads = (0..g.len())
        .map(|i| {
            let fict = frame.fictitious_force(g.body.mass[i], g_earth);
            let f = flow.force_N[i];
            [kf * f[0] + fict[0], kf * f[1] + fict[1], kf * f[2] + fict[2]]
        })
        .collect();
    (loads, [f_earth[0] / m_largest, f_earth[1] / m_largest, f_earth[2] / m_largest])
}

/// One history row: the largest fragment's rotation, size, creep and (while
/// the DEM changes its shape) porosity, the counters, temperatures and timers.
#[allow(clippy::too_many_arguments)]
fn record(
    state: &mut State,
    mech: &dyn Mechanics,
    labels: &[u32],
    sizes: &[u32],
    a_aero: V3,
    h: f64,
    fs_now: &FreeStream,
    dt: f64,
    entry: &crate::config::Entry,
) {
    let g = &state.grains;
    let idx: Vec<usize> = (0..g.len()).filter(|&i| labels[i] == 0).collect();
    let gyration = radius_of_gyration(idx.iter().map(|&i| (g.body.position[i], g.body.mass[i])));
    let (rot, creep) = mech.fragment_motion(&g.body, &idx);
    let pop = mech.population();
    if !mech.rigid() {
        // porosity when the time crosses a multiple of the interval
        // (stateless, so a resumed run measures at the same times)
        let every = entry.porosity_interval_s;
        if (state.time_s / every).floor() > ((state.time_s - dt) / every).floor() {
            let (p, r): (Vec<V3>, Vec<f64>) = idx.iter().map(|&i| (g.body.position[i], g.radius[i])).unzip();
            state.record.porosity = porosity(&p, &r);
            state.record.porosity_current = true;
            state.record.porosity_mass_ablated_kg = state.budget.mass_ablated_kg;
        }
    }
    let omega = norm(rot);
    state.flow.rotation_since_solution_rad += omega * dt;
    let (t_min, t_mean, t_max) = temperature_stats(g.body.mass.as_slice(), &g.temperature);
    let v = state.frame.velocity_m_s;
    let speed = norm(v);
    let row = HistoryRow {
        time_s: state.time_s,
        height_m: h,
        speed_m_s: speed,
        density_kg_m3: fs_now.density(),
        centre_m: state.frame.origin_m,
        deceleration_m_s2: -(a_aero[0] * v[0] + a_aero[1] * v[1] + a_aero[2] * v[2]) / speed,
        porosity: state.record.porosity,
        radius_of_gyration_m: gyration,
        creep_speed_m_s: creep,
        bonds: state.counts.bonds as u32,
        bonds_formed: state.counts.bonds_formed as u32,
        bonds_broken: state.counts.bonds_broken as u32,
        supercritical_collisions: state.counts.supercritical as u32,
        yielding_contacts: state.counts.yielding as u32,
        largest_fragment_grains: sizes.first().copied().unwrap_or(0),
        fragments: sizes.len() as u32,
        grains_in_domain: g.len() as u32,
        rotation_frequency_Hz: omega / (2.0 * PI),
        temperature_min_K: t_min,
        temperature_mean_K: t_mean,
        temperature_max_K: t_max,
        mass_lost_kg: state.budget.mass_ablated_kg,
        rigid: mech.rigid(),
        dem_grains: pop.dem_grains,
        rigid_clusters: pop.rigid_clusters,
        ballistic_grains: pop.ballistic_grains,
        dem_step_s: mech.dem_step_s(),
        dem_step_retries: state.counts.dem_step_retries as u32,
        dem_steps: state.counts.dem_steps as u32,
        dem_local_grains: mech.dem_local_grains(),
        flow_solutions: state.counts.flow_solutions as u32,
        flow_rescalings: state.counts.rescalings as u32,
        flow_reuses: state.counts.flow_reuses as u32,
        view_factor_solutions: state.counts.view_factor_solutions as u32,
        wall: state.wall,
    };
    state.record.history.push(row);
}

/// Does the transient end here? `Some(solve)` if it does, `solve` when the
/// next boundary must solve the flow again (the geometry or the gas
/// temperature changed), not only rescale it (docs/model.md, the renewal
/// conditions of Sect. 4.2.4 and ours).
fn transient_ends(
    setup: &Setup,
    state: &mut State,
    mech: &dyn Mechanics,
    fragments: usize,
    h: f64,
    fs_now: &FreeStream,
    start_s: f64,
) -> Option<bool> {
    let cfg = &setup.cfg;
    let flow = &mut state.flow;
    let v = state.frame.velocity_m_s;
    let speed = norm(v);
    let at = AtSolution {
        positions_m: std::mem::take(&mut flow.solved_positions),
        density_kg_m3: flow.rescaled_to.density(),
        speed_m_s: flow.rescaled_to.speed_m_s,
    };
    let reason = renewal(&cfg.coupling, &at, state.grains.position(), fs_now.density(), speed);
    flow.solved_positions = at.positions_m;
    let temperature = (fs_now.temperature_K / flow.solved_for.temperature_K - 1.0).abs() > cfg.coupling.temperature_change;
    // the rotation condition (docs/model.md): the followed fragment turned by more than the set angle
    let turned = flow.rotation_since_solution_rad > cfg.coupling.rotation_angle_deg.to_radians();
    let g = &state.grains;
    let out_of_domain = g.position().iter().any(|p| !setup.in_domain(state.front_extent_m, p));
    let ablated = (0..g.len()).any(|i| g.body.mass[i] < 1e-3 * g.initial_mass[i]);
    let low = h < cfg.entry.min_height_m;
    let budget = !mech.rigid() && cfg.entry.max_dem_time_s.is_some_and(|t| state.dem_time_s >= t);
    // the DEM may hand back to the rigid body once the creep has died down
    let settled = setup.policy.settled(setup, mech, fragments);
    // a boundary at least every `coupling.dem_boundary_interval_s` of DEM flight (for the checkpoints)
    let interval = cfg.coupling.dem_boundary_interval_s;
    let long = !mech.rigid() && interval > 0.0 && state.time_s - start_s >= interval * (1.0 - 1e-9);
    (reason.is_some() || temperature || turned || out_of_domain || ablated || low || budget || settled || long)
        .then_some(matches!(reason, Some(Renewal::Displacement { .. })) || temperature || turned)
}

/// One backward-Euler heat step of length `dt` with the transient's loads
/// (convection rescaled by `kq`), the current contacts and the view factors;
/// the ablated mass leaves the grains (and their inertia in the mechanics).
fn heat_step(setup: &Setup, state: &mut State, contacts: &[Contact], kq: f64, dt: f64) -> Result<()> {
    let cfg = &setup.cfg;
    let cp = cfg.material.specific_heat_J_kg_K;
    let conv: Vec<f64> = state.flow.heat_W.iter().map(|q| q * kq).collect();
    let k_c = cfg.material.conductivity_W_m_K;
    let cond: Vec<(u32, u32, f64)> = contacts.iter().map(|&(i, j, d, r)| (i, j, contact_conductance(k_c, d, r))).collect();
    let g = &mut state.grains;
    // the heat balance works on the grain set's columns (lent, not copied)
    let mut tg = ThermalGrains {
        temperature_K: std::mem::take(&mut g.temperature),
        mass_kg: std::mem::take(&mut g.body.mass),
        radius_m: std::mem::take(&mut g.radius),
    };
    let m_before = tg.mass_kg.clone();
    let c = Couplings { convective_W: &conv, contacts: &cond, view_factors: state.radiation.view_factors.as_ref() };
    let result = network::step(&setup.thermal, &mut tg, &c, dt, cfg.thermal.tolerance, cfg.thermal.max_sweeps);
    (g.temperature, g.body.mass, g.radius) = (tg.temperature_K, tg.mass_kg, tg.radius_m);
    let b = result?;
    state.budget.convective_J += b.convective_J;
    state.budget.radiative_J += b.radiative_J;
    state.budget.ablation_J += b.ablation_J;
    state.budget.mass_ablated_kg += b.mass_lost_kg;
    state.budget.max_heat_residual = state.budget.max_heat_residual.max(b.max_relative_residual);
    for i in 0..g.len() {
        // the ablated vapour leaves at the grain's new temperature
        state.budget.heat_carried_away_J += cp * (m_before[i] - g.body.mass[i]) * g.temperature[i];
        let m = g.body.mass[i];
        g.body.set_mass(i, m);
    }
    Ok(())
}

/// The boundary between two transients: re-base → hand over → ending → flow
/// solve or rescale → view factors → mechanics choice. Returns true when the
/// stage has ended.
fn boundary(setup: &Setup, state: &mut State, timer: &mut Timer, hooks: &mut Hooks) -> Result<bool> {
    let cfg = &setup.cfg;
    let (mut labels, mut sizes) = fragments(state.len(), &touching_pairs(&state.grains.body));
    rebase(state, &labels);
    // grains out of the domain, or ablated down to a thousandth of their mass, are handed over
    let g = &state.grains;
    let out: Vec<bool> = (0..g.len())
        .map(|i| !setup.in_domain(state.front_extent_m, &g.body.position[i]) || g.body.mass[i] < 1e-3 * g.initial_mass[i])
        .collect();
    let handed = out.iter().any(|&o| o);
    if handed {
        state.hand_over(&out, cfg.material.specific_heat_J_kg_K);
    }
    let (h, fs) = setup.free_stream(&state.frame);
    let ending = if state.is_empty() {
        Some(Ending::NoGrains)
    } else if h < cfg.entry.min_height_m {
        Some(Ending::MinimumHeight)
    } else if cfg.entry.max_dem_time_s.is_some_and(|t| state.dem_time_s >= t) {
        Some(Ending::DemBudget)
    } else {
        None
    };
    if handed || ending.is_some() {
        (labels, sizes) = fragments(state.len(), &touching_pairs(&state.grains.body));
    }
    let ending =
        ending.or_else(|| (sizes.first().copied().unwrap_or(0) <= cfg.entry.disintegrated_max_grains).then_some(Ending::Disintegrated));
    timer.stamp(Stage::Bookkeeping, &mut state.wall);
    if let Some(e) = ending {
        // the last snapshot: the grains as they are handed over
        (hooks.snapshot)(state, &labels)?;
        state.record.snapshots += 1;
        let all = vec![true; state.len()];
        state.hand_over(&all, cfg.material.specific_heat_J_kg_K);
        state.ending = Some(e);
        timer.stamp(Stage::Bookkeeping, &mut state.wall);
        (hooks.boundary)(state)?;
        return Ok(true);
    }

    let solved = flow_solve_or_rescale(setup, state, &fs)?;
    timer.stamp(Stage::Flow, &mut state.wall);
    let ablated = state.budget.mass_ablated_kg - state.record.porosity_mass_ablated_kg > 1e-6 * state.budget.initial_mass_kg;
    if solved && (!state.record.porosity_current || ablated) {
        // porosity of the largest fragment at a new geometry (not after a
        // rigid rotation: it changes none)
        let g = &state.grains;
        let (p, r): (Vec<V3>, Vec<f64>) = (0..g.len()).filter(|&i| labels[i] == 0).map(|i| (g.body.position[i], g.radius[i])).unzip();
        state.record.porosity = porosity(&p, &r);
        state.record.porosity_current = true;
        state.record.porosity_mass_ablated_kg = state.budget.mass_ablated_kg;
        timer.stamp(Stage::Bookkeeping, &mut state.wall);
    }

    view_factors_if_deformed(setup, state);
    timer.stamp(Stage::ViewFactors, &mut state.wall);

    state.mechanics.rigid = setup.policy.rigid_next(setup, state, sizes.len() == 1)?;
    state.boundaries += 1;
    state.solve_pending = false;
    state.in_transient = true;
    timer.stamp(Stage::Dem, &mut state.wall);

    (hooks.boundary)(state)?;
    timer.stamp(Stage::Output, &mut state.wall);
    Ok(false)
}

/// Re-centres the frame on the largest fragment (labels 0): its centre of
/// mass at the origin, at rest.
fn rebase(state: &mut State, labels: &[u32]) {
    if state.is_empty() {
        return;
    }
    let in_largest: Vec<bool> = labels.iter().map(|&l| l == 0).collect();
    let body = &mut state.grains.body;
    let c = centre_of_mass(&body.position, &body.mass, Some(&in_largest));
    let v = centre_of_mass(&body.velocity, &body.mass, Some(&in_largest));
    let (dc, dv) = state.frame.rebase(c, v);
    for i in 0..body.len() {
        for k in 0..3 {
            body.position[i][k] -= dc[k];
            body.velocity[i][k] -= dv[k];
        }
    }
    for p in state.flow.solved_positions.iter_mut() {
        for k in 0..3 {
            p[k] -= dc[k];
        }
    }
}

/// The flow: solved for a new geometry or free-stream temperature (or a
/// stored solution of the same shape at a nearby orientation re-used), else
/// the last solution rescaled. Returns whether it was solved or re-used.
fn flow_solve_or_rescale(setup: &Setup, state: &mut State, fs: &FreeStream) -> Result<bool> {
    let g = &state.grains;
    let flow = &mut state.flow;
    let solve = flow.is_empty() || state.solve_pending;
    if solve {
        let reuse = setup.reuse_settings();
        let pose = if reuse.angle_rad > 0.0 { flow.library.pose(&reuse, &g.id, &g.radius, g.position(), g.mass()) } else { None };
        let found = pose.as_ref().and_then(|p| flow.library.find(&reuse, p, fs));
        if let Some(r) = found {
            flow.force_N = r.force_N;
            flow.heat_W = r.heat_W;
            flow.solved_for = r.solved_for;
            state.counts.flow_reuses += 1;
        } else {
            let grid = SphereGrid::new(g.position(), &g.radius);
            let sol = crate::flow::solve_with(&*setup.flow, &grid, &g.temperature, fs)?;
            flow.force_N = sol.force_N;
            flow.heat_W = sol.heat_W;
            flow.solved_for = *fs;
            state.counts.flow_solutions += 1;
            if reuse.angle_rad > 0.0 {
                // a new shape has the identity pose against itself
                let pose = pose.unwrap_or(orientation::Pose { rotation: crate::geometry::vec3::IDENTITY, direction: [1.0, 0.0, 0.0] });
                flow.library.store(&reuse, &pose, &flow.force_N, &flow.heat_W, fs);
            }
        }
        flow.solved_positions = g.position().to_vec();
        flow.rotation_since_solution_rad = 0.0;
    } else {
        state.counts.rescalings += 1;
    }
    flow.rescaled_to = *fs;
    Ok(solve)
}

/// The view factors, recomputed when the aggregate has deformed by more than
/// `coupling.view_factor_deformation_m` since they were (a rigid motion
/// changes none of them).
fn view_factors_if_deformed(setup: &Setup, state: &mut State) {
    let cfg = &setup.cfg;
    let (g, rad) = (&state.grains, &mut state.radiation);
    if rad.view_factors.is_none() || deformation(g.position(), g.mass(), &rad.centre_distances) > cfg.coupling.view_factor_deformation_m {
        let grid = SphereGrid::new(g.position(), &g.radius);
        rad.view_factors = Some(crate::radiation::view_factors(&grid, cfg.radiation.rays_per_grain, cfg.radiation.seed));
        rad.centre_distances = centre_distances(g.position(), g.mass());
        rad.version += 1;
        state.counts.view_factor_solutions += 1;
    }
}

/// Checks a loaded checkpoint against the config.
pub fn check_resumable(
    state: &State,
    cfg: &Config,
    inputs: &std::collections::BTreeMap<String, String>,
    path: &std::path::Path,
) -> Result<()> {
    let h = cfg.section_hash(super::SECTIONS);
    if state.config_hash != h {
        let changed = crate::config::changed_keys(&state.config_toml, &cfg.section_text(super::SECTIONS));
        let list = if changed.is_empty() { "(the sections' text)".to_string() } else { changed.join("; ") };
        return Err(Error::input(
            path,
            format!("the checkpoint was written with another config: {list}; run without --resume to start afresh, or resume with the old values"),
        ));
    }
    for (file, hash) in inputs {
        match state.input_hashes.get(file) {
            Some(old) if old == hash => {}
            Some(_) => {
                return Err(Error::input(
                    path,
                    format!(
                        "the checkpoint was made from another {file} (its SHA-256 changed since); run without --resume to start afresh"
                    ),
                ))
            }
            None => {
                return Err(Error::input(
                    path,
                    format!("the checkpoint does not record which {file} it was made from; run without --resume"),
                ))
            }
        }
    }
    Ok(())
}
