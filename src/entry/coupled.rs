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

use super::coupling::{renewal, AtSolution, Renewal};
use super::Separated;
use crate::config::{Config, Mechanics};
use crate::dem::collide::{sticking_speed, Collision};
use crate::dem::contact::ringl_urbassek::ContactLaw;
use crate::dem::rigid::RigidBody;
use crate::dem::system::{Dem, Grains as DemGrains};
use crate::error::{Error, Result};
use crate::flow::FreeStream;
use crate::geometry::grid::SphereGrid;
use crate::geometry::vec3::{cross, V3};
use crate::radiation::ViewFactors;
use crate::thermal::network::{self, contact_conductance, Couplings, ThermalGrains, ThermalMaterial};
use crate::trajectory::frame::FollowingFrame;
use crate::trajectory::Earth;
use serde::{Deserialize, Serialize};
use std::f64::consts::PI;
use std::time::Instant;

/// The coupled stage's checkpoint, in the run directory.
pub const CHECKPOINT_FILE: &str = "entry_checkpoint.bin";

/// One row of `entry_history.parquet`.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct HistoryRow {
    pub time_s: f64,
    pub height_m: f64,
    pub speed_m_s: f64,
    pub density_kg_m3: f64,
    pub centre_m: V3,
    pub deceleration_m_s2: f64,
    pub porosity: f64,
    pub radius_of_gyration_m: f64,
    pub creep_speed_m_s: f64,
    pub bonds: u32,
    pub bonds_formed: u32,
    pub bonds_broken: u32,
    pub supercritical_collisions: u32,
    pub yielding_contacts: u32,
    pub largest_fragment_grains: u32,
    pub fragments: u32,
    pub grains_in_domain: u32,
    pub rotation_frequency_Hz: f64,
    pub temperature_min_K: f64,
    pub temperature_mean_K: f64,
    pub temperature_max_K: f64,
    pub mass_lost_kg: f64,
    pub rigid: bool,
    pub flow_solutions: u32,
    pub flow_rescalings: u32,
    pub view_factor_solutions: u32,
    pub wall: WallTimes,
}

/// Wall time per model (s), cumulative.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct WallTimes {
    pub flow_s: f64,
    pub view_factors_s: f64,
    pub dem_s: f64,
    pub rigid_s: f64,
    pub heat_s: f64,
    pub total_s: f64,
}

/// Energy and mass bookkeeping over the run.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct Budget {
    pub initial_mass_kg: f64,
    pub mass_ablated_kg: f64,
    pub mass_handed_over_kg: f64,
    pub convective_J: f64,
    pub radiative_J: f64,
    pub ablation_J: f64,
    /// Σ c_p m T of the grains at the start (J).
    pub initial_heat_content_J: f64,
    /// Σ c_p m T carried away by the grains handed over, and by the ablated mass (J).
    pub heat_carried_away_J: f64,
    /// Largest |residual| of a grain's backward-Euler heat balance, relative to its largest term.
    pub max_heat_residual: f64,
}

/// Why the stage ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum Ending {
    MinimumHeight,
    Disintegrated,
    DemBudget,
    NoGrains,
}

impl Ending {
    pub fn name(self) -> &'static str {
        match self {
            Ending::MinimumHeight => "minimum-height",
            Ending::Disintegrated => "disintegrated",
            Ending::DemBudget => "dem-time-budget",
            Ending::NoGrains => "no-grains",
        }
    }
}

/// The canonical state (what a checkpoint holds). Grains in the following
/// frame; flow loads per grain at the free stream `flow_fs`.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct State {
    pub config_hash: String,
    /// The resolved TOML of the stage's sections, to name a changed key on resume.
    pub config_toml: String,
    /// SHA-256 of every input file (`aggregate.parquet`), checked on resume.
    pub input_hashes: std::collections::BTreeMap<String, String>,
    pub time_s: f64,
    pub dem_time_s: f64,
    pub id: Vec<u32>,
    pub position: Vec<V3>,
    pub velocity: Vec<V3>,
    pub angular_velocity: Vec<V3>,
    pub radius: Vec<f64>,
    /// The radius the contacts see: the radius at the start (docs/model.md:
    /// adhesion keeps a bond closed while its grains recede slowly).
    pub contact_radius: Vec<f64>,
    pub mass: Vec<f64>,
    pub initial_mass: Vec<f64>,
    pub temperature: Vec<f64>,
    pub frame: ([f64; 3], [f64; 3], [f64; 3], f64),
    /// Extent of the aggregate ahead of its centre at the start (m): the domain's front.
    pub front_extent_m: f64,
    pub at_positions: Vec<V3>,
    pub at_density: f64,
    pub at_speed: f64,
    /// Free-stream temperature of the last solve (K).
    pub at_temperature: f64,
    /// Angle the followed fragment has turned through since the last solve (rad).
    pub rotation_since_solution_rad: f64,
    pub vf_distances: Vec<f64>,
    pub flow_force: Vec<V3>,
    pub flow_heat: Vec<f64>,
    /// (speed, number density, temperature, molecular mass) the loads were solved for.
    pub flow_fs: [f64; 4],
    /// ... and rescaled to (the free stream of the last renewal).
    pub load_fs: [f64; 4],
    /// The view factors: large (a few GB for draconid96 at 1e5 rays), so a
    /// checkpoint stores them in a file of their own, rewritten only when they change.
    #[serde(skip)]
    pub vf: Option<ViewFactors>,
    /// Changes whenever `vf` does (a new computation, or rows dropped at a hand-over).
    pub vf_version: u64,
    pub rigid: bool,
    pub last_probe_s: f64,
    pub creep_speed_m_s: f64,
    /// Fraction of the contacts yielding at the end of the last probe.
    pub probe_yielding_fraction: f64,
    pub counts: Counts,
    pub porosity: f64,
    pub budget: Budget,
    pub separated: Separated,
    pub history: Vec<HistoryRow>,
    pub next_snapshot_s: f64,
    pub snapshots: u32,
    pub wall: WallTimes,
    pub ending: Option<Ending>,
    pub boundaries: u64,
    /// The boundary is done and the transient is to run (a checkpoint's state).
    pub in_transient: bool,
    /// The last transient ended on a condition that needs a new flow solution.
    pub solve_pending: bool,
}

#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct Counts {
    pub bonds: u64,
    pub bonds_formed: u64,
    pub bonds_broken: u64,
    pub supercritical: u64,
    pub yielding: u64,
    pub flow_solutions: u64,
    pub rescalings: u64,
    pub view_factor_solutions: u64,
    pub probes: u64,
}

fn fs_array(f: &FreeStream) -> [f64; 4] {
    [f.speed_m_s, f.number_density_m3, f.temperature_K, f.molecular_mass_kg]
}

fn fs_from(a: [f64; 4]) -> FreeStream {
    FreeStream { speed_m_s: a[0], number_density_m3: a[1], temperature_K: a[2], molecular_mass_kg: a[3] }
}

/// Fragments: connected components of the contact graph. Labels sorted by
/// size (0 the largest; ties to the lowest grain index), and the sizes.
pub fn fragments(n: usize, contacts: &[(u32, u32, f64, f64)]) -> (Vec<u32>, Vec<u32>) {
    let mut parent: Vec<usize> = (0..n).collect();
    fn find(p: &mut [usize], mut i: usize) -> usize {
        while p[i] != i {
            p[i] = p[p[i]];
            i = p[i];
        }
        i
    }
    for &(i, j, _, _) in contacts {
        let (a, b) = (find(&mut parent, i as usize), find(&mut parent, j as usize));
        if a != b {
            let (lo, hi) = if a < b { (a, b) } else { (b, a) };
            parent[hi] = lo;
        }
    }
    let roots: Vec<usize> = (0..n).map(|i| find(&mut parent, i)).collect();
    let mut size = vec![0u32; n];
    for &r in &roots {
        size[r] += 1;
    }
    let mut order: Vec<usize> = (0..n).filter(|&r| size[r] > 0 && roots[r] == r).collect();
    order.sort_by(|&a, &b| size[b].cmp(&size[a]).then(a.cmp(&b)));
    let mut label = vec![0u32; n];
    for (k, &r) in order.iter().enumerate() {
        label[r] = k as u32;
    }
    let labels = roots.iter().map(|&r| label[r]).collect();
    (labels, order.iter().map(|&r| size[r]).collect())
}

/// Porosity of a set of grains: 1 − Σ V_i / V_hull (hull of the sphere union,
/// the definition of the aggregate stage).
pub fn porosity(position: &[V3], radius: &[f64]) -> f64 {
    if position.len() < 4 {
        return 0.0;
    }
    let solid: f64 = radius.iter().map(|r| 4.0 / 3.0 * PI * r * r * r).sum();
    match crate::geometry::hull::sphere_union_hull_volume(position, radius, 200) {
        Some(v) if v > 0.0 => 1.0 - solid / v,
        _ => 0.0,
    }
}

/// Mass-weighted radius of gyration about the centre of mass (m) of grains
/// given as (position, mass); 0 for none.
pub fn radius_of_gyration(grains: impl Iterator<Item = (V3, f64)> + Clone) -> f64 {
    let (mut m, mut c) = (0.0, [0.0; 3]);
    for (p, mi) in grains.clone() {
        m += mi;
        for k in 0..3 {
            c[k] += mi * p[k];
        }
    }
    if m <= 0.0 {
        return 0.0;
    }
    let c = c.map(|x| x / m);
    let s: f64 = grains.map(|(p, mi)| mi * ((p[0] - c[0]).powi(2) + (p[1] - c[1]).powi(2) + (p[2] - c[2]).powi(2))).sum();
    (s / m).sqrt()
}

/// Rms speed of the grains relative to the rigid motion that carries their
/// momentum and angular momentum (m/s): the creep a rigid body neglects.
pub fn creep_speed(g: &DemGrains) -> f64 {
    if g.is_empty() {
        return 0.0;
    }
    let rb = RigidBody::from_grains(g);
    let w = rb.angular_velocity();
    let mut s = 0.0;
    for i in 0..g.len() {
        let r = [g.position[i][0] - rb.centre_m[0], g.position[i][1] - rb.centre_m[1], g.position[i][2] - rb.centre_m[2]];
        let wr = cross(w, r);
        for k in 0..3 {
            s += (g.velocity[i][k] - rb.velocity_m_s[k] - wr[k]).powi(2);
        }
    }
    (s / g.len() as f64).sqrt()
}

/// Rms of the change of the grains' distances to their centre of mass (m):
/// zero under any rigid motion.
pub fn deformation(position: &[V3], mass: &[f64], reference: &[f64]) -> f64 {
    let d = centre_distances(position, mass);
    let n = d.len().min(reference.len());
    if n == 0 {
        return 0.0;
    }
    ((0..n).map(|i| (d[i] - reference[i]).powi(2)).sum::<f64>() / n as f64).sqrt()
}

pub fn centre_distances(position: &[V3], mass: &[f64]) -> Vec<f64> {
    let c = centre_of_mass(position, mass, None);
    position.iter().map(|p| ((p[0] - c[0]).powi(2) + (p[1] - c[1]).powi(2) + (p[2] - c[2]).powi(2)).sqrt()).collect()
}

fn centre_of_mass(position: &[V3], mass: &[f64], subset: Option<&[bool]>) -> V3 {
    let mut c = [0.0; 3];
    let mut m = 0.0;
    for i in 0..position.len() {
        if subset.is_some_and(|s| !s[i]) {
            continue;
        }
        m += mass[i];
        for k in 0..3 {
            c[k] += mass[i] * position[i][k];
        }
    }
    if m > 0.0 {
        [c[0] / m, c[1] / m, c[2] / m]
    } else {
        [0.0; 3]
    }
}

/// What the run needs besides its state.
pub struct Setup {
    pub cfg: Config,
    pub law: ContactLaw,
    pub thermal: ThermalMaterial,
    pub atmosphere: crate::atmosphere::AtmosphereTable,
    pub earth: Earth,
    pub sticking_speed_m_s: f64,
    pub axes: [[f64; 3]; 3],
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
            axes: crate::trajectory::moving_frame_axes(&cfg.trajectory),
        })
    }

    fn frame(&self, s: &State) -> FollowingFrame {
        FollowingFrame { origin_m: s.frame.0, velocity_m_s: s.frame.1, acceleration_m_s2: s.frame.2, axes: self.axes, time_s: s.frame.3 }
    }

    fn free_stream(&self, frame: &FollowingFrame) -> (f64, FreeStream) {
        let h = self.earth.height(&frame.origin_m);
        let v = frame.velocity_m_s;
        let speed = (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
        (h, FreeStream::from_air(&self.atmosphere.state(h), speed))
    }
}

impl State {
    /// The state at the start: the aggregate in the frame at the trajectory's start.
    pub fn start(cfg: &Config, agg: &crate::aggregate::Grains) -> State {
        Self::from_grains(cfg, &agg.id, &agg.position, &agg.radius, &agg.mass)
    }

    /// The state at the start from grain columns (positions in the moving
    /// frame, about the centre of mass).
    pub fn from_grains(cfg: &Config, id: &[u32], position: &[V3], radius: &[f64], mass: &[f64]) -> State {
        let n = id.len();
        let t0 = cfg.initial_temperature_K();
        let frame = FollowingFrame::start(&cfg.trajectory);
        let cp = cfg.material.specific_heat_J_kg_K;
        let front = position.iter().zip(radius).map(|(p, r)| -(p[0] - r)).fold(0.0, f64::max);
        let m0: f64 = mass.iter().sum();
        State {
            config_hash: cfg.section_hash(super::SECTIONS),
            config_toml: cfg.section_text(super::SECTIONS),
            input_hashes: Default::default(),
            time_s: 0.0,
            dem_time_s: 0.0,
            id: id.to_vec(),
            position: position.to_vec(),
            velocity: vec![[0.0; 3]; n],
            angular_velocity: vec![[0.0; 3]; n],
            radius: radius.to_vec(),
            contact_radius: radius.to_vec(),
            mass: mass.to_vec(),
            initial_mass: mass.to_vec(),
            temperature: vec![t0; n],
            frame: (frame.origin_m, frame.velocity_m_s, frame.acceleration_m_s2, 0.0),
            front_extent_m: front,
            at_positions: vec![],
            at_density: 0.0,
            at_speed: 0.0,
            at_temperature: 0.0,
            rotation_since_solution_rad: 0.0,
            vf_distances: vec![],
            flow_force: vec![],
            flow_heat: vec![],
            flow_fs: [0.0; 4],
            load_fs: [0.0; 4],
            vf: None,
            vf_version: 0,
            rigid: false,
            last_probe_s: f64::NEG_INFINITY,
            creep_speed_m_s: f64::NAN,
            probe_yielding_fraction: f64::NAN,
            counts: Counts::default(),
            porosity: f64::NAN,
            budget: Budget { initial_mass_kg: m0, initial_heat_content_J: mass.iter().map(|m| cp * m * t0).sum(), ..Default::default() },
            separated: Separated::default(),
            history: vec![],
            next_snapshot_s: 0.0,
            snapshots: 0,
            wall: WallTimes::default(),
            ending: None,
            boundaries: 0,
            in_transient: false,
            solve_pending: true,
        }
    }

    pub fn len(&self) -> usize {
        self.id.len()
    }

    pub fn is_empty(&self) -> bool {
        self.id.is_empty()
    }

    fn dem_grains(&self, rho: f64) -> DemGrains {
        let mut g = DemGrains::new(self.position.clone(), self.contact_radius.clone(), rho);
        g.velocity = self.velocity.clone();
        g.angular_velocity = self.angular_velocity.clone();
        // the grains' actual masses (ablation); inertia of a solid sphere
        for i in 0..self.len() {
            set_mass(&mut g, i, self.mass[i]);
        }
        g
    }

    /// Hands grain set `out` over to `separated` (Earth-fixed) and drops it.
    fn hand_over(&mut self, out: &[bool], frame: &FollowingFrame, cp: f64) {
        let keep: Vec<usize> = (0..self.len()).filter(|&i| !out[i]).collect();
        for i in (0..self.len()).filter(|&i| out[i]) {
            self.separated.grain_id.push(self.id[i]);
            self.separated.release_time_s.push(self.time_s);
            self.separated.position_m.push(frame.position_to_earth(self.position[i]));
            self.separated.velocity_m_s.push(frame.velocity_to_earth(self.velocity[i]));
            self.separated.mass_kg.push(self.mass[i]);
            self.separated.radius_m.push(self.radius[i]);
            self.separated.temperature_K.push(self.temperature[i]);
            self.budget.mass_handed_over_kg += self.mass[i];
            self.budget.heat_carried_away_J += cp * self.mass[i] * self.temperature[i];
        }
        if keep.len() == self.len() {
            return;
        }
        // view factors: rows and columns of the kept grains; what a kept grain
        // saw of a departed one now escapes to the environment
        if let Some(vf) = &self.vf {
            let mut new_index = vec![u32::MAX; self.len()];
            for (k, &i) in keep.iter().enumerate() {
                new_index[i] = k as u32;
            }
            let mut row_start = vec![0usize];
            let (mut to, mut value, mut escape, mut buried) = (vec![], vec![], vec![], vec![]);
            for &i in &keep {
                let mut esc = vf.escape[i];
                for (j, f) in vf.row(i) {
                    let nj = new_index[j as usize];
                    if nj == u32::MAX {
                        esc += f;
                    } else {
                        to.push(nj);
                        value.push(f);
                    }
                }
                row_start.push(to.len());
                escape.push(esc);
                buried.push(vf.buried[i]);
            }
            self.vf =
                Some(ViewFactors { rays_per_grain: vf.rays_per_grain, row_start, to, value, escape, buried, wall_time_s: vf.wall_time_s });
            self.vf_version += 1;
        }
        fn pick<T: Copy>(v: &[T], keep: &[usize]) -> Vec<T> {
            if v.is_empty() {
                return vec![];
            }
            keep.iter().map(|&i| v[i]).collect()
        }
        self.id = pick(&self.id, &keep);
        self.position = pick(&self.position, &keep);
        self.velocity = pick(&self.velocity, &keep);
        self.angular_velocity = pick(&self.angular_velocity, &keep);
        self.radius = pick(&self.radius, &keep);
        self.contact_radius = pick(&self.contact_radius, &keep);
        self.mass = pick(&self.mass, &keep);
        self.initial_mass = pick(&self.initial_mass, &keep);
        self.temperature = pick(&self.temperature, &keep);
        self.at_positions = pick(&self.at_positions, &keep);
        self.vf_distances = pick(&self.vf_distances, &keep);
        self.flow_force = pick(&self.flow_force, &keep);
        self.flow_heat = pick(&self.flow_heat, &keep);
    }
}

/// Coldest, mass-weighted mean and hottest grain temperature (K).
fn temperature_stats(state: &State) -> (f64, f64, f64) {
    let mtot: f64 = state.mass.iter().sum();
    let mean = state.mass.iter().zip(&state.temperature).map(|(m, t)| m * t).sum::<f64>() / mtot;
    let lo = state.temperature.iter().cloned().fold(f64::INFINITY, f64::min);
    let hi = state.temperature.iter().cloned().fold(0.0, f64::max);
    (lo, mean, hi)
}

/// The rescaling of the solved loads to the free stream of the last renewal:
/// (forces × ρU², heats × ρU³) relative to the solve's free stream.
fn load_factors(state: &State) -> (f64, f64) {
    let (from, to) = (fs_from(state.flow_fs), fs_from(state.load_fs));
    let kf = to.density() * to.speed_m_s.powi(2) / (from.density() * from.speed_m_s.powi(2));
    (kf, kf * to.speed_m_s / from.speed_m_s)
}

fn set_mass(g: &mut DemGrains, i: usize, m: f64) {
    g.mass[i] = m;
    g.inv_mass[i] = 1.0 / m;
    g.inv_inertia[i] = 1.0 / (0.4 * m * g.radius[i] * g.radius[i]);
}

/// What moves the grains during a transient: one rigid body, or the DEM.
/// (One per transient: the variants' sizes do not matter.)
#[allow(clippy::large_enum_variant)]
enum Motion {
    Rigid { body: RigidBody, grains: DemGrains },
    Dem(Box<Dem>),
}

/// Progress report of the run (for the progress bar).
pub struct Progress<'a> {
    pub height_m: f64,
    pub grains: usize,
    pub bonds: u64,
    pub rigid: bool,
    pub state: &'a State,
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
    let cfg = &setup.cfg;
    let rho = cfg.material.grain_density_kg_m3;
    let wall0 = Instant::now() - std::time::Duration::from_secs_f64(state.wall.total_s);
    let half = 0.5 * cfg.flow.domain_size_m;
    let x_front = -(cfg.flow.front_distance_m + state.front_extent_m);
    while state.ending.is_none() {
        if !state.in_transient && boundary(setup, state, &wall0, on_boundary, on_snapshot)? {
            break;
        }
        // ---- transient, from the canonical state
        let mut frame = setup.frame(state);
        let rigid = state.rigid;
        let dem = Dem::new(setup.law, state.dem_grains(rho), cfg.dem.time_step_s, setup.sticking_speed_m_s);
        let mut contacts = dem.contacts();
        let (mut labels, mut sizes) = fragments(state.len(), &contacts);
        let mut reason: Option<Renewal>;
        let mut temperature_renewal: bool;
        let mut mech = if rigid {
            let grains = state.dem_grains(rho);
            Motion::Rigid { body: RigidBody::from_grains(&grains), grains }
        } else {
            Motion::Dem(Box::new(dem))
        };
        let counts0 = state.counts;
        // DEM counters at the transient's start (totals) and at the last step (quiet test)
        let dem_start = match &mech {
            Motion::Dem(d) => Some(d.counters),
            _ => None,
        };
        let mut dem_prev = dem_start;
        let load_k = load_factors(state);
        let mut heat_pending = 0.0;
        loop {
            let n = state.len();
            let dt =
                if rigid { cfg.coupling.transient_step_s } else { cfg.coupling.dem_steps_per_transient_step as f64 * cfg.dem.time_step_s };
            // loads: rescaled flow forces plus the fictitious force of the frame
            let in_largest: Vec<bool> = labels.iter().map(|&l| l == 0).collect();
            let mut f_largest = [0.0; 3];
            let mut m_largest = 0.0;
            for i in 0..n {
                if in_largest[i] {
                    m_largest += state.mass[i];
                    for k in 0..3 {
                        f_largest[k] += load_k.0 * state.flow_force[i][k];
                    }
                }
            }
            let (_, g_earth) = setup.earth.height_and_gravity(&frame.origin_m);
            let f_earth = crate::geometry::vec3::mat_t_vec(&setup.axes, f_largest);
            frame.set_acceleration(f_earth, m_largest, g_earth);
            let loads: Vec<V3> = (0..n)
                .map(|i| {
                    let fict = frame.fictitious_force(state.mass[i], g_earth);
                    let f = state.flow_force[i];
                    [load_k.0 * f[0] + fict[0], load_k.0 * f[1] + fict[1], load_k.0 * f[2] + fict[2]]
                })
                .collect();
            // mechanics
            let t = Instant::now();
            match &mut mech {
                Motion::Rigid { body, grains } => {
                    let (f, tq) = body.loads(&loads);
                    body.step(f, tq, dt);
                    body.write_grains(grains);
                    state.position.clone_from(&grains.position);
                    state.velocity.clone_from(&grains.velocity);
                    state.angular_velocity.clone_from(&grains.angular_velocity);
                    state.wall.rigid_s += t.elapsed().as_secs_f64();
                }
                Motion::Dem(d) => {
                    d.grains.external_force = loads;
                    d.run(cfg.coupling.dem_steps_per_transient_step)?;
                    state.position.clone_from(&d.grains.position);
                    state.velocity.clone_from(&d.grains.velocity);
                    state.angular_velocity.clone_from(&d.grains.angular_velocity);
                    state.dem_time_s += dt;
                    state.wall.dem_s += t.elapsed().as_secs_f64();
                    let c = d.counters;
                    let c0 = dem_start.expect("dem counters");
                    state.counts.bonds = c.bonds;
                    state.counts.bonds_formed = counts0.bonds_formed + c.bonds_formed - c0.bonds_formed;
                    state.counts.bonds_broken = counts0.bonds_broken + c.bonds_broken - c0.bonds_broken;
                    state.counts.supercritical = counts0.supercritical + c.supercritical_collisions - c0.supercritical_collisions;
                    state.counts.yielding = c.yielding_contacts;
                    contacts = d.contacts();
                    (labels, sizes) = fragments(n, &contacts);
                }
            }
            if let Motion::Rigid { .. } = &mech {
                state.counts.bonds = contacts.len() as u64;
                state.counts.yielding = 0;
            }
            // heat, on its own step (`thermal.step_s`), and at the transient's end
            heat_pending += dt;
            if heat_pending >= cfg.thermal.step_s * (1.0 - 1e-9) {
                heat_step(setup, state, &mut mech, &contacts, load_k.1, heat_pending)?;
                heat_pending = 0.0;
            }
            // trajectory
            frame.advance(dt);
            state.time_s += dt;
            state.frame = (frame.origin_m, frame.velocity_m_s, frame.acceleration_m_s2, frame.time_s);
            let (h, fs_now) = setup.free_stream(&frame);
            // history: the largest fragment's rotation, size, creep and (while
            // the DEM changes its shape) porosity
            let idx: Vec<usize> = (0..n).filter(|&i| labels[i] == 0).collect();
            let gyration = radius_of_gyration(idx.iter().map(|&i| (state.position[i], state.mass[i])));
            let (rot, creep) = match &mech {
                Motion::Rigid { body, .. } => (body.angular_velocity(), 0.0),
                Motion::Dem(d) => {
                    let sub = d.grains.permuted(&idx);
                    let rot = if sub.is_empty() { [0.0; 3] } else { RigidBody::from_grains(&sub).angular_velocity() };
                    // porosity when the time crosses a multiple of the interval
                    // (stateless, so a resumed run measures at the same times)
                    let every = cfg.entry.porosity_interval_s;
                    if (state.time_s / every).floor() > ((state.time_s - dt) / every).floor() {
                        state.porosity = porosity(&sub.position, &sub.radius);
                    }
                    (rot, creep_speed(&sub))
                }
            };
            let omega = (rot[0] * rot[0] + rot[1] * rot[1] + rot[2] * rot[2]).sqrt();
            state.rotation_since_solution_rad += omega * dt;
            let (t_min, t_mean, t_max) = temperature_stats(state);
            let a_aero = [f_earth[0] / m_largest, f_earth[1] / m_largest, f_earth[2] / m_largest];
            let v = frame.velocity_m_s;
            let speed = (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
            state.wall.total_s = wall0.elapsed().as_secs_f64();
            state.history.push(HistoryRow {
                time_s: state.time_s,
                height_m: h,
                speed_m_s: speed,
                density_kg_m3: fs_now.density(),
                centre_m: frame.origin_m,
                deceleration_m_s2: -(a_aero[0] * v[0] + a_aero[1] * v[1] + a_aero[2] * v[2]) / speed,
                porosity: state.porosity,
                radius_of_gyration_m: gyration,
                creep_speed_m_s: creep,
                bonds: state.counts.bonds as u32,
                bonds_formed: state.counts.bonds_formed as u32,
                bonds_broken: state.counts.bonds_broken as u32,
                supercritical_collisions: state.counts.supercritical as u32,
                yielding_contacts: state.counts.yielding as u32,
                largest_fragment_grains: sizes.first().copied().unwrap_or(0),
                fragments: sizes.len() as u32,
                grains_in_domain: n as u32,
                rotation_frequency_Hz: (rot[0] * rot[0] + rot[1] * rot[1] + rot[2] * rot[2]).sqrt() / (2.0 * PI),
                temperature_min_K: t_min,
                temperature_mean_K: t_mean,
                temperature_max_K: t_max,
                mass_lost_kg: state.budget.mass_ablated_kg,
                rigid,
                flow_solutions: state.counts.flow_solutions as u32,
                flow_rescalings: state.counts.rescalings as u32,
                view_factor_solutions: state.counts.view_factor_solutions as u32,
                wall: state.wall,
            });
            on_step(&Progress { height_m: h, grains: n, bonds: state.counts.bonds, rigid, state });
            if state.time_s >= state.next_snapshot_s {
                on_snapshot(state, &labels)?;
                state.snapshots += 1;
                state.next_snapshot_s += cfg.entry.snapshot_interval_s;
            }
            // does the transient end?
            let at = AtSolution {
                positions_m: std::mem::take(&mut state.at_positions),
                density_kg_m3: state.at_density,
                speed_m_s: state.at_speed,
            };
            reason = renewal(&cfg.coupling, &at, &state.position, fs_now.density(), speed);
            state.at_positions = at.positions_m;
            temperature_renewal = (fs_now.temperature_K / state.at_temperature - 1.0).abs() > cfg.coupling.temperature_change;
            // the rotation condition (docs/model.md): the followed fragment turned by more than the set angle
            let turned = state.rotation_since_solution_rad > cfg.coupling.rotation_angle_deg.to_radians();
            let out_of_domain = state
                .position
                .iter()
                .any(|p| p[0] < x_front || p[0] > x_front + cfg.flow.domain_size_m || p[1].abs() > half || p[2].abs() > half);
            let ablated = (0..n).any(|i| state.mass[i] < 1e-3 * state.initial_mass[i]);
            let low = h < cfg.entry.min_height_m;
            let budget = !rigid && cfg.entry.max_dem_time_s.is_some_and(|t| state.dem_time_s >= t);
            // the DEM may hand back to the rigid body once the creep has died down
            let settle = match &mech {
                Motion::Dem(d) if cfg.coupling.mechanics == Mechanics::Auto && sizes.len() == 1 => {
                    let c0 = dem_prev.expect("dem counters");
                    let quiet = d.counters.bonds_formed == c0.bonds_formed
                        && d.counters.bonds_broken == c0.bonds_broken
                        && d.counters.yielding_contacts as f64 <= cfg.coupling.rigid_max_yielding_fraction * d.counters.bonds.max(1) as f64;
                    quiet && creep_speed(&d.grains) < cfg.coupling.rigid_creep_speed_m_s
                }
                _ => false,
            };
            if let Motion::Dem(d) = &mech {
                dem_prev = Some(d.counters);
            }
            if reason.is_some() || temperature_renewal || turned || out_of_domain || ablated || low || budget || settle {
                if heat_pending > 0.0 {
                    heat_step(setup, state, &mut mech, &contacts, load_k.1, heat_pending)?;
                    // the last row is the state at its time: with the heat of the whole interval
                    let (lo, mean, hi) = temperature_stats(state);
                    if let Some(row) = state.history.last_mut() {
                        (row.temperature_min_K, row.temperature_mean_K, row.temperature_max_K) = (lo, mean, hi);
                        row.mass_lost_kg = state.budget.mass_ablated_kg;
                    }
                }
                state.solve_pending = matches!(reason, Some(Renewal::Displacement { .. })) || temperature_renewal || turned;
                state.in_transient = false;
                break;
            }
        }
    }
    Ok(())
}

/// One backward-Euler heat step of length `dt` with the transient's loads
/// (convection rescaled by `kq`), the current contacts and the view factors;
/// the ablated mass leaves the grains (and their inertia in the mechanics).
fn heat_step(setup: &Setup, state: &mut State, mech: &mut Motion, contacts: &[(u32, u32, f64, f64)], kq: f64, dt: f64) -> Result<()> {
    let cfg = &setup.cfg;
    let cp = cfg.material.specific_heat_J_kg_K;
    let n = state.len();
    let t = Instant::now();
    let conv: Vec<f64> = state.flow_heat.iter().map(|q| q * kq).collect();
    let k_c = cfg.material.conductivity_W_m_K;
    let cond: Vec<(u32, u32, f64)> = contacts.iter().map(|&(i, j, d, r)| (i, j, contact_conductance(k_c, d, r))).collect();
    let mut tg = ThermalGrains {
        temperature_K: std::mem::take(&mut state.temperature),
        mass_kg: std::mem::take(&mut state.mass),
        radius_m: std::mem::take(&mut state.radius),
    };
    let m_before = tg.mass_kg.clone();
    let c = Couplings { convective_W: &conv, contacts: &cond, view_factors: state.vf.as_ref() };
    let b = network::step(&setup.thermal, &mut tg, &c, dt, cfg.thermal.tolerance, cfg.thermal.max_sweeps)?;
    state.temperature = tg.temperature_K;
    state.mass = tg.mass_kg;
    state.radius = tg.radius_m;
    state.budget.convective_J += b.convective_J;
    state.budget.radiative_J += b.radiative_J;
    state.budget.ablation_J += b.ablation_J;
    state.budget.mass_ablated_kg += b.mass_lost_kg;
    state.budget.max_heat_residual = state.budget.max_heat_residual.max(b.max_relative_residual);
    for i in 0..n {
        // the ablated vapour leaves at the grain's new temperature
        state.budget.heat_carried_away_J += cp * (m_before[i] - state.mass[i]) * state.temperature[i];
    }
    match mech {
        Motion::Rigid { grains, .. } => {
            for i in 0..n {
                set_mass(grains, i, state.mass[i]);
            }
        }
        Motion::Dem(d) => {
            for i in 0..n {
                set_mass(&mut d.grains, i, state.mass[i]);
            }
        }
    }
    state.wall.heat_s += t.elapsed().as_secs_f64();
    Ok(())
}

/// The boundary between two transients: re-base, hand over, end checks, flow
/// solution or rescaling, view factors, rigid body or DEM. Returns true when
/// the stage has ended.
fn boundary(
    setup: &Setup,
    state: &mut State,
    wall0: &Instant,
    on_boundary: &mut dyn FnMut(&State) -> Result<()>,
    on_snapshot: &mut dyn FnMut(&State, &[u32]) -> Result<()>,
) -> Result<bool> {
    let cfg = &setup.cfg;
    let cp = cfg.material.specific_heat_J_kg_K;
    let rho = cfg.material.grain_density_kg_m3;
    let mut frame = setup.frame(state);
    let dem = Dem::new(setup.law, state.dem_grains(rho), cfg.dem.time_step_s, setup.sticking_speed_m_s);
    let contacts = dem.contacts();
    let (mut labels, mut sizes) = fragments(state.len(), &contacts);
    // re-centre and re-base the frame on the largest fragment
    if !state.is_empty() {
        let in_largest: Vec<bool> = labels.iter().map(|&l| l == 0).collect();
        let c = centre_of_mass(&state.position, &state.mass, Some(&in_largest));
        let v = centre_of_mass(&state.velocity, &state.mass, Some(&in_largest));
        let (dc, dv) = frame.rebase(c, v);
        for i in 0..state.len() {
            for k in 0..3 {
                state.position[i][k] -= dc[k];
                state.velocity[i][k] -= dv[k];
            }
        }
        for p in state.at_positions.iter_mut() {
            for k in 0..3 {
                p[k] -= dc[k];
            }
        }
    }
    // grains out of the domain, or ablated down to a thousandth of their mass, are handed over
    let half = 0.5 * cfg.flow.domain_size_m;
    let x_front = -(cfg.flow.front_distance_m + state.front_extent_m);
    let out: Vec<bool> = (0..state.len())
        .map(|i| {
            let p = state.position[i];
            p[0] < x_front
                || p[0] > x_front + cfg.flow.domain_size_m
                || p[1].abs() > half
                || p[2].abs() > half
                || state.mass[i] < 1e-3 * state.initial_mass[i]
        })
        .collect();
    if out.iter().any(|&o| o) {
        state.hand_over(&out, &frame, cp);
    }
    // the end?
    let (h, fs) = setup.free_stream(&frame);
    let ending = if state.is_empty() {
        Some(Ending::NoGrains)
    } else if h < cfg.entry.min_height_m {
        Some(Ending::MinimumHeight)
    } else if cfg.entry.max_dem_time_s.is_some_and(|t| state.dem_time_s >= t) {
        Some(Ending::DemBudget)
    } else {
        None
    };
    if out.iter().any(|&o| o) || ending.is_some() {
        let dem = Dem::new(setup.law, state.dem_grains(rho), cfg.dem.time_step_s, setup.sticking_speed_m_s);
        (labels, sizes) = fragments(state.len(), &dem.contacts());
    }
    let ending =
        ending.or_else(|| (sizes.first().copied().unwrap_or(0) <= cfg.entry.disintegrated_max_grains).then_some(Ending::Disintegrated));
    if let Some(e) = ending {
        let all = vec![true; state.len()];
        state.frame = (frame.origin_m, frame.velocity_m_s, frame.acceleration_m_s2, frame.time_s);
        // the last snapshot: the grains as they are handed over
        on_snapshot(state, &labels)?;
        state.snapshots += 1;
        state.hand_over(&all, &frame, cp);
        state.ending = Some(e);
        state.wall.total_s = wall0.elapsed().as_secs_f64();
        on_boundary(state)?;
        return Ok(true);
    }
    // flow: solve for a new geometry or free-stream temperature, else rescale
    let need_solve = state.flow_force.is_empty() || state.solve_pending;
    if need_solve {
        let t = Instant::now();
        let grid = SphereGrid::new(&state.position, &state.radius);
        let sol = crate::flow::solve(&cfg.flow, &grid, &state.temperature, &fs)?;
        state.flow_force = sol.force_N;
        state.flow_heat = sol.heat_W;
        state.flow_fs = fs_array(&fs);
        state.at_positions = state.position.clone();
        state.at_temperature = fs.temperature_K;
        state.rotation_since_solution_rad = 0.0;
        state.counts.flow_solutions += 1;
        state.wall.flow_s += t.elapsed().as_secs_f64();
        // porosity of the largest fragment at each new geometry
        let (p, r): (Vec<V3>, Vec<f64>) =
            (0..state.len()).filter(|&i| labels[i] == 0).map(|i| (state.position[i], state.radius[i])).unzip();
        state.porosity = porosity(&p, &r);
    } else {
        state.counts.rescalings += 1;
    }
    state.load_fs = fs_array(&fs);
    state.at_density = fs.density();
    state.at_speed = fs.speed_m_s;
    // view factors when the aggregate has deformed
    if state.vf.is_none() || deformation(&state.position, &state.mass, &state.vf_distances) > cfg.coupling.view_factor_deformation_m {
        let t = Instant::now();
        let grid = SphereGrid::new(&state.position, &state.radius);
        state.vf = Some(crate::radiation::view_factors(&grid, cfg.radiation.rays_per_grain, cfg.radiation.seed));
        state.vf_distances = centre_distances(&state.position, &state.mass);
        state.counts.view_factor_solutions += 1;
        state.vf_version += 1;
        state.wall.view_factors_s += t.elapsed().as_secs_f64();
    }
    // mechanics: rigid body or DEM
    let one_piece = sizes.len() == 1;
    let rigid = match cfg.coupling.mechanics {
        Mechanics::Rigid => true,
        Mechanics::Dem => false,
        Mechanics::Auto => {
            one_piece && {
                // a rigid rotation changes no contact: probe on entering, and then at the interval
                let probe_due = !state.rigid || state.time_s - state.last_probe_s >= cfg.coupling.rigid_max_interval_s;
                if probe_due {
                    let t = Instant::now();
                    let ok = probe(setup, state, &frame)?;
                    state.wall.dem_s += t.elapsed().as_secs_f64();
                    ok
                } else {
                    state.rigid
                }
            }
        }
    };
    state.rigid = rigid;
    state.frame = (frame.origin_m, frame.velocity_m_s, frame.acceleration_m_s2, frame.time_s);
    state.boundaries += 1;
    state.solve_pending = false;
    state.in_transient = true;
    state.wall.total_s = wall0.elapsed().as_secs_f64();
    on_boundary(state)?;
    Ok(false)
}

/// The DEM probe: `coupling.rigid_probe_steps` DEM steps from the rigid
/// motion under the current loads. The aggregate may fly as a rigid body if
/// no more than `coupling.rigid_max_yielding_fraction` of the contacts are at
/// a friction cap at the end, no bond formed or broke, and the rms grain speed
/// relative to the rigid motion at the end is below
/// `coupling.rigid_creep_speed_m_s`. The state is not changed.
fn probe(setup: &Setup, state: &mut State, frame: &FollowingFrame) -> Result<bool> {
    let cfg = &setup.cfg;
    let rho = cfg.material.grain_density_kg_m3;
    let mut g = state.dem_grains(rho);
    // start from the rigid motion
    let rb = RigidBody::from_grains(&g);
    rb.write_grains(&mut g);
    let kf = load_factors(state).0;
    let mut f_tot = [0.0; 3];
    let m: f64 = state.mass.iter().sum();
    for f in &state.flow_force {
        for k in 0..3 {
            f_tot[k] += kf * f[k];
        }
    }
    let (_, g_earth) = setup.earth.height_and_gravity(&frame.origin_m);
    let mut fr = *frame;
    fr.set_acceleration(crate::geometry::vec3::mat_t_vec(&setup.axes, f_tot), m, g_earth);
    for i in 0..g.len() {
        let fict = fr.fictitious_force(state.mass[i], g_earth);
        let f = state.flow_force[i];
        g.external_force[i] = [kf * f[0] + fict[0], kf * f[1] + fict[1], kf * f[2] + fict[2]];
    }
    let mut dem = Dem::new(setup.law, g, cfg.dem.time_step_s, setup.sticking_speed_m_s);
    let c0 = dem.counters;
    dem.run(cfg.coupling.rigid_probe_steps)?;
    let c = dem.counters;
    let creep = creep_speed(&dem.grains);
    state.counts.probes += 1;
    state.last_probe_s = state.time_s;
    state.creep_speed_m_s = creep;
    state.probe_yielding_fraction = c.yielding_contacts as f64 / c.bonds.max(1) as f64;
    Ok(c.bonds_formed == c0.bonds_formed
        && c.bonds_broken == c0.bonds_broken
        && state.probe_yielding_fraction <= cfg.coupling.rigid_max_yielding_fraction
        && creep < cfg.coupling.rigid_creep_speed_m_s)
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
