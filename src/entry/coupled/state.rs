//! The coupled stage's canonical state (what a checkpoint holds), in named
//! parts: the grain set, the flow cache, the radiation cache, the following
//! frame, the mechanics' choice, counters, budgets and the record (history and
//! handed-over grains).

use crate::config::Config;
use crate::dem::system::{retain_by, Grains as DemGrains};
use crate::flow::FreeStream;
use crate::geometry::vec3::V3;
use crate::io::records::Separated;
pub use crate::io::records::{HistoryRow, WallTimes};
use crate::radiation::ViewFactors;
use crate::trajectory::frame::FollowingFrame;
use serde::{Deserialize, Serialize};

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

#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct Counts {
    pub bonds: u64,
    pub bonds_formed: u64,
    pub bonds_broken: u64,
    pub supercritical: u64,
    pub yielding: u64,
    pub flow_solutions: u64,
    pub rescalings: u64,
    /// Solves answered by a stored solution of the same shape at a nearby orientation.
    pub flow_reuses: u64,
    pub view_factor_solutions: u64,
    pub probes: u64,
    /// Long DEM transient steps (`dem.creep_step_factor`, `dem.quiet_step_factor`)
    /// that failed and were taken again at a shorter step.
    pub dem_step_retries: u64,
    /// DEM steps of the DEM phase (probes not counted; `dem_steps`).
    pub dem_steps: u64,
}

/// The grains in the domain, structure of arrays, in the following frame.
/// One set, owned by the coupled stage: the DEM, the rigid body and the heat
/// balance work on its columns in place (the DEM borrows `body` for each of
/// its steps; no per-step copies).
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct GrainSet {
    pub id: Vec<u32>,
    /// The mechanics' columns: positions, velocities, spins, masses with their
    /// inverse mass and inertia, external loads, and the radius the contacts
    /// see — the radius at the start (docs/model.md: adhesion keeps a bond
    /// closed while its grains recede slowly).
    pub body: DemGrains,
    /// The radius now (m), after ablation: what the flow, the heat balance and
    /// the view factors see.
    pub radius: Vec<f64>,
    pub initial_mass: Vec<f64>,
    pub temperature: Vec<f64>,
}

impl GrainSet {
    /// Grains at rest of the given masses (the inertia of solid spheres of
    /// their radius).
    pub fn new(id: &[u32], position: &[V3], radius: &[f64], mass: &[f64], temperature_K: f64, rho: f64) -> Self {
        let mut body = DemGrains::new(position.to_vec(), radius.to_vec(), rho);
        for (i, &m) in mass.iter().enumerate() {
            body.set_mass(i, m);
        }
        GrainSet { id: id.to_vec(), body, radius: radius.to_vec(), initial_mass: mass.to_vec(), temperature: vec![temperature_K; id.len()] }
    }

    pub fn len(&self) -> usize {
        self.id.len()
    }

    pub fn is_empty(&self) -> bool {
        self.id.is_empty()
    }

    pub fn position(&self) -> &[V3] {
        &self.body.position
    }

    pub fn mass(&self) -> &[f64] {
        &self.body.mass
    }

    /// Keeps the grains with `keep[i]` (the hand-over), every column in one pass.
    pub fn retain(&mut self, keep: &[bool]) {
        retain_by(&mut self.id, keep);
        self.body.retain(keep);
        retain_by(&mut self.radius, keep);
        retain_by(&mut self.initial_mass, keep);
        retain_by(&mut self.temperature, keep);
    }
}

/// The last flow solution and its rescaling (docs/model.md, "The coupled stage").
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct FlowCache {
    /// Per-grain force (N) and heat (W) at the free stream `solved_for`.
    pub force_N: Vec<V3>,
    pub heat_W: Vec<f64>,
    /// The free stream the loads were solved for ...
    pub solved_for: FreeStream,
    /// ... and the one they are rescaled to (that of the last boundary).
    pub rescaled_to: FreeStream,
    /// Grain positions at the solve (the displacement condition).
    pub solved_positions: Vec<V3>,
    /// Angle the followed fragment has turned through since the solve (rad).
    pub rotation_since_solution_rad: f64,
    /// The solutions of the present shape by orientation (`coupling.flow_reuse_angle_deg`).
    pub library: super::orientation::FlowLibrary,
}

impl FlowCache {
    /// The rescaling of the solved loads to `rescaled_to`: (forces × ρU²,
    /// heats × ρU³) relative to the solve's free stream.
    pub fn load_factors(&self) -> (f64, f64) {
        let (from, to) = (&self.solved_for, &self.rescaled_to);
        let kf = to.density() * to.speed_m_s.powi(2) / (from.density() * from.speed_m_s.powi(2));
        (kf, kf * to.speed_m_s / from.speed_m_s)
    }

    pub fn is_empty(&self) -> bool {
        self.force_N.is_empty()
    }

    fn retain(&mut self, keep: &[bool]) {
        retain_by(&mut self.force_N, keep);
        retain_by(&mut self.heat_W, keep);
        retain_by(&mut self.solved_positions, keep);
        // another shape: its stored solutions no longer apply
        self.library.clear();
    }
}

/// The view factors and the geometry they were computed for.
#[derive(Debug, Clone, Default, Serialize, Deserialize)]
pub struct RadiationCache {
    /// Large (a few GB for draconid96 at 1e5 rays), so a checkpoint stores
    /// them in a file of their own, rewritten only when they change.
    #[serde(skip)]
    pub view_factors: Option<ViewFactors>,
    /// Changes whenever `view_factors` does (a new computation, or rows dropped at a hand-over).
    pub version: u64,
    /// Grain distances to the centre of mass at the computation (the deformation test).
    pub centre_distances: Vec<f64>,
}

impl RadiationCache {
    /// Keeps the rows and columns of the kept grains; what a kept grain saw of
    /// a departed one now escapes to the environment.
    fn retain(&mut self, keep: &[bool]) {
        retain_by(&mut self.centre_distances, keep);
        let Some(vf) = &self.view_factors else { return };
        let n = keep.len();
        let mut new_index = vec![u32::MAX; n];
        let mut k = 0;
        for i in 0..n {
            if keep[i] {
                new_index[i] = k;
                k += 1;
            }
        }
        let mut row_start = vec![0usize];
        let (mut to, mut value, mut escape, mut buried) = (vec![], vec![], vec![], vec![]);
        for i in (0..n).filter(|&i| keep[i]) {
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
        self.view_factors =
            Some(ViewFactors { rays_per_grain: vf.rays_per_grain, row_start, to, value, escape, buried, wall_time_s: vf.wall_time_s });
        self.version += 1;
    }
}

/// What the mechanics policy decided and measured.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct MechanicsState {
    /// The current transient flies the aggregate as one rigid body.
    pub rigid: bool,
    pub last_probe_s: f64,
    /// Creep speed the last probe measured (m/s).
    pub creep_speed_m_s: f64,
    /// Fraction of the contacts yielding at the end of the last probe.
    pub probe_yielding_fraction: f64,
    /// The rms non-rigid displacement the last probe predicts over
    /// `coupling.rigid_max_interval_s` (m): its creep grown by its growth law.
    pub predicted_deformation_m: f64,
    /// The exponent p of the last probe's creep growth, c ∝ t^p.
    pub probe_growth_exponent: f64,
}

/// What the run has recorded.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct Record {
    pub history: Vec<HistoryRow>,
    /// The grains handed over (Earth-fixed).
    pub separated: Separated,
    pub next_snapshot_s: f64,
    pub snapshots: u32,
    /// The largest fragment's porosity, last measured.
    pub porosity: f64,
    /// The last measurement is of the grains' arrangement as it is: no DEM
    /// step or hand-over since (a rigid motion changes no porosity, so a flow
    /// solve in the rigid phase need not measure it again) ...
    pub porosity_current: bool,
    /// ... and `budget.mass_ablated_kg` at that measurement (ablation changes
    /// the porosity too: it is measured again once a millionth of the initial
    /// mass has gone since).
    pub porosity_mass_ablated_kg: f64,
}

/// The canonical state (what a checkpoint holds), at a flow-solution boundary.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct State {
    pub config_hash: String,
    /// The resolved TOML of the stage's sections, to name a changed key on resume.
    pub config_toml: String,
    /// SHA-256 of every input file (`aggregate.parquet`), checked on resume.
    pub input_hashes: std::collections::BTreeMap<String, String>,
    pub time_s: f64,
    pub dem_time_s: f64,
    pub grains: GrainSet,
    pub frame: FollowingFrame,
    /// Extent of the aggregate ahead of its centre at the start (m): the domain's front.
    pub front_extent_m: f64,
    pub flow: FlowCache,
    pub radiation: RadiationCache,
    pub mechanics: MechanicsState,
    pub counts: Counts,
    pub budget: Budget,
    pub record: Record,
    pub wall: WallTimes,
    pub ending: Option<Ending>,
    pub boundaries: u64,
    /// The boundary is done and the transient is to run (a checkpoint's state).
    pub in_transient: bool,
    /// The last transient ended on a condition that needs a new flow solution.
    pub solve_pending: bool,
}

impl State {
    /// The state at the start: the aggregate in the frame at the trajectory's start.
    pub fn start(cfg: &Config, agg: &crate::aggregate::Grains) -> State {
        Self::from_grains(cfg, &agg.id, &agg.position, &agg.radius, &agg.mass)
    }

    /// The state at the start from grain columns (positions in the moving
    /// frame, about the centre of mass).
    pub fn from_grains(cfg: &Config, id: &[u32], position: &[V3], radius: &[f64], mass: &[f64]) -> State {
        let t0 = crate::thermal::initial_temperature_K(cfg);
        let cp = cfg.material.specific_heat_J_kg_K;
        let front = position.iter().zip(radius).map(|(p, r)| -(p[0] - r)).fold(0.0, f64::max);
        let m0: f64 = mass.iter().sum();
        State {
            config_hash: cfg.section_hash(super::super::SECTIONS),
            config_toml: cfg.section_text(super::super::SECTIONS),
            input_hashes: Default::default(),
            time_s: 0.0,
            dem_time_s: 0.0,
            grains: GrainSet::new(id, position, radius, mass, t0, cfg.material.grain_density_kg_m3),
            frame: FollowingFrame::start(&cfg.trajectory),
            front_extent_m: front,
            flow: FlowCache::default(),
            radiation: RadiationCache::default(),
            mechanics: MechanicsState {
                rigid: false,
                last_probe_s: f64::NEG_INFINITY,
                creep_speed_m_s: f64::NAN,
                probe_yielding_fraction: f64::NAN,
                predicted_deformation_m: f64::NAN,
                probe_growth_exponent: f64::NAN,
            },
            counts: Counts::default(),
            budget: Budget { initial_mass_kg: m0, initial_heat_content_J: mass.iter().map(|m| cp * m * t0).sum(), ..Default::default() },
            record: Record { porosity: f64::NAN, ..Default::default() },
            wall: WallTimes::default(),
            ending: None,
            boundaries: 0,
            in_transient: false,
            solve_pending: true,
        }
    }

    pub fn len(&self) -> usize {
        self.grains.len()
    }

    pub fn is_empty(&self) -> bool {
        self.grains.is_empty()
    }

    /// Hands the grains with `out[i]` over to `record.separated` (Earth-fixed)
    /// and drops them from the grain set and the caches.
    pub fn hand_over(&mut self, out: &[bool], cp: f64) {
        let g = &self.grains;
        for i in (0..g.len()).filter(|&i| out[i]) {
            let s = &mut self.record.separated;
            s.grain_id.push(g.id[i]);
            s.release_time_s.push(self.time_s);
            s.position_m.push(self.frame.position_to_earth(g.body.position[i]));
            s.velocity_m_s.push(self.frame.velocity_to_earth(g.body.velocity[i]));
            s.mass_kg.push(g.body.mass[i]);
            s.radius_m.push(g.radius[i]);
            s.temperature_K.push(g.temperature[i]);
            self.budget.mass_handed_over_kg += g.body.mass[i];
            self.budget.heat_carried_away_J += cp * g.body.mass[i] * g.temperature[i];
        }
        if !out.iter().any(|&o| o) {
            return;
        }
        let keep: Vec<bool> = out.iter().map(|&o| !o).collect();
        self.radiation.retain(&keep);
        self.record.porosity_current = false;
        self.grains.retain(&keep);
        self.flow.retain(&keep);
    }
}
