//! The config sections. `Default` reproduces the paper's Table 1 and Section 4
//! (the Draconid meteor no. 96 of Borovička et al. 2007); every key carries its
//! SI unit in its name.

use serde::{Deserialize, Serialize};

/// `[material]`: grain material, Table 1 of the paper.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Material {
    /// ρ_Grains, grain density (kg m⁻³). Default 3000, Table 1 (Borovička et al. 2007).
    pub grain_density_kg_m3: f64,
    /// E, Young modulus (Pa). Default 54e9, Table 1 (Ringl & Urbassek 2012).
    pub youngs_modulus_Pa: f64,
    /// ν, Poisson ratio (–). Default 0.17, Table 1.
    pub poisson_ratio: f64,
    /// γ, surface energy ("surface tension" in Table 1) (J m⁻²). Default 0.014 (Heim et al. 1999).
    pub surface_energy_J_m2: f64,
    /// ξ_yield, critical rolling displacement (m). Default 3.2e-9, Table 1 (Heim et al. 1999).
    pub critical_rolling_displacement_m: f64,
    /// c_p, specific heat capacity (J kg⁻¹ K⁻¹). Default 1000, Table 1 (Campbell-Brown & Koschny 2004).
    pub specific_heat_J_kg_K: f64,
    /// k, thermal conductivity (W m⁻¹ K⁻¹). Default 3, Table 1.
    pub conductivity_W_m_K: f64,
    /// T_B, boiling temperature at sea-level pressure (K). Default 2100, Table 1.
    pub boiling_temperature_K: f64,
    /// ψ, condensation coefficient (–). Default 0.5, Table 1.
    pub condensation_coefficient: f64,
    /// μ, average atomic mass of the meteoroid material (u). Default 23, Table 1.
    pub atomic_mass_u: f64,
    /// L, specific heat of ablation (J kg⁻¹). Default 3.5e6, Table 1 (Campbell-Brown & Koschny 2004).
    pub heat_of_ablation_J_kg: f64,
    /// ε, emissivity (–). Default 1 (black body), Table 1.
    pub emissivity: f64,
}

impl Default for Material {
    fn default() -> Self {
        Material {
            grain_density_kg_m3: 3000.0,
            youngs_modulus_Pa: 54e9,
            poisson_ratio: 0.17,
            surface_energy_J_m2: 0.014,
            critical_rolling_displacement_m: 32e-10,
            specific_heat_J_kg_K: 1000.0,
            conductivity_W_m_K: 3.0,
            boiling_temperature_K: 2100.0,
            condensation_coefficient: 0.5,
            atomic_mass_u: 23.0,
            heat_of_ablation_J_kg: 3.5e6,
            emissivity: 1.0,
        }
    }
}

/// The grain-mass distribution of the aggregate builder.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum MassDistribution {
    /// f(m) ∝ m^-s on [m_l, m_u], Eq. 7.
    PowerLaw,
    /// Normal with mean and standard deviation, truncated to [m_l, m_u] (Sect. 6.4).
    Gaussian,
    /// Every grain has `constant_grain_mass_kg` (Sect. 6.4).
    Constant,
}

/// `[aggregate]`: the meteoroid and its building procedure, Sects. 2.2, 2.3 and 4.1.3.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Aggregate {
    /// m_Met, meteoroid mass (kg). Default 1.35e-5, Sect. 4.1.3.
    pub mass_kg: f64,
    /// p, porosity by the convex-hull definition (–), in [0, 1). Default 0.90, Sect. 4.1.3.
    pub porosity: f64,
    /// Grain-mass distribution: "power-law" (Eq. 7, default), "gaussian" or "constant" (Sect. 6.4).
    pub mass_distribution: MassDistribution,
    /// m_l, lower grain mass (kg). Default 2.8e-10, Sect. 4.1.3.
    pub grain_mass_min_kg: f64,
    /// m_u, upper grain mass (kg). Default 5.5e-10, Sect. 4.1.3.
    pub grain_mass_max_kg: f64,
    /// s, power-law index of Eq. 7 (–). Default 2.5, Sect. 4.1.3.
    pub power_law_index: f64,
    /// Mean grain mass of the "gaussian" distribution (kg). Default 4.15e-10 (middle of [m_l, m_u]).
    pub gaussian_mean_kg: f64,
    /// Standard deviation of the "gaussian" distribution before truncation (kg). Default 0.5e-10.
    pub gaussian_sd_kg: f64,
    /// Grain mass of the "constant" distribution (kg). Default 4.15e-10.
    pub constant_grain_mass_kg: f64,
    /// Seed of the builder's random numbers. Default 1.
    pub seed: u64,
    /// Accepted |porosity − target| of the finished aggregate (–). Default 0.002.
    pub porosity_tolerance: f64,
    /// Most full builds the radius calibration may use (see docs/model.md). Default 8.
    pub max_builds: u32,
    /// Width and height of the PNG picture of the aggregate (px). Default 800.
    pub picture_size_px: u32,
    /// Largest grain count stage 1 builds (m_Met / mean grain mass, estimated
    /// before anything is allocated). Default 2,000,000 (about 3.6 GB).
    pub max_grains: u64,
}

// Derived quantities of [aggregate] (the config checks them; the builder
// uses them): the grain-mass distribution's normalisation and mean, the size
// estimate and the builder's measured costs.

/// ∫_{m_l}^{m_u} m^-s dm, the normalisation of Eq. 7 (any finite s).
pub fn power_law_norm(m_l: f64, m_u: f64, s: f64) -> f64 {
    if (s - 1.0).abs() < 1e-12 {
        (m_u / m_l).ln()
    } else {
        (m_u.powf(1.0 - s) - m_l.powf(1.0 - s)) / (1.0 - s)
    }
}

/// Mean grain mass of the configured distribution (kg): ∫ m f(m) dm for the
/// power law of Eq. 7, the mean of the Gaussian (its truncation to [m_l, m_u]
/// shifts it by less than the interval), or the constant mass.
pub fn mean_grain_mass(a: &Aggregate) -> f64 {
    match a.mass_distribution {
        MassDistribution::PowerLaw => {
            power_law_norm(a.grain_mass_min_kg, a.grain_mass_max_kg, a.power_law_index - 1.0)
                / power_law_norm(a.grain_mass_min_kg, a.grain_mass_max_kg, a.power_law_index)
        }
        MassDistribution::Gaussian => a.gaussian_mean_kg.clamp(a.grain_mass_min_kg, a.grain_mass_max_kg),
        MassDistribution::Constant => a.constant_grain_mass_kg,
    }
}

/// Estimated grain count of an aggregate of `a.mass_kg`.
pub fn estimated_grains(a: &Aggregate) -> f64 {
    a.mass_kg / mean_grain_mass(a)
}

/// Peak memory of stage 1 per grain (bytes), measured: 62 MB for the 35,728
/// grains of draconid96 (docs/benchmarks.md), rounded up.
pub const BUILD_BYTES_PER_GRAIN: f64 = 1800.0;
/// Wall time of stage 1 per grain and build (s), measured on 2 cores
/// (20–44 µs, docs/benchmarks.md), for the ETA.
pub const BUILD_SECONDS_PER_GRAIN: f64 = 40e-6;

/// Lowest porosity the builder reaches: its sequential placement of touching
/// grains fills the sampling ball at about 0.56–0.59 (measured on `small` and
/// `draconid96`, docs/model.md), so lower targets are refused by the config check.
pub const MIN_POROSITY: f64 = 0.6;

impl Default for Aggregate {
    fn default() -> Self {
        Aggregate {
            mass_kg: 1.35e-5,
            porosity: 0.90,
            mass_distribution: MassDistribution::PowerLaw,
            grain_mass_min_kg: 2.8e-10,
            grain_mass_max_kg: 5.5e-10,
            power_law_index: 2.5,
            gaussian_mean_kg: 4.15e-10,
            gaussian_sd_kg: 0.5e-10,
            constant_grain_mass_kg: 4.15e-10,
            seed: 1,
            porosity_tolerance: 0.002,
            max_builds: 8,
            picture_size_px: 800,
            max_grains: 2_000_000,
        }
    }
}

/// `[atmosphere]`: NRLMSISE-00 inputs (Sect. 3.1.2). Defaults: the 2005 October 8
/// Draconid outburst (16:05 UT, Ondřejov, 49.91° N, 14.78° E) with that day's
/// measured indices (GFZ record); see docs/model.md.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Atmosphere {
    /// UTC date and time, RFC 3339 (e.g. "2005-10-08T16:05:00Z").
    pub date_utc: String,
    /// Geodetic latitude (deg), in [−90, 90]. Default 49.91 (Ondřejov).
    pub latitude_deg: f64,
    /// Longitude (deg east), in [−180, 360]. Default 14.78 (Ondřejov).
    pub longitude_deg: f64,
    /// Daily F10.7 solar flux of the previous day (sfu). Default 78.8 (2005-10-07).
    pub f107: f64,
    /// 81-day average F10.7 centred on the day (sfu). Default 94.2.
    pub f107a: f64,
    /// Daily geomagnetic Ap index (–). Default 26 (2005-10-08).
    pub ap: f64,
}

impl Default for Atmosphere {
    fn default() -> Self {
        Atmosphere { date_utc: "2005-10-08T16:05:00Z".into(), latitude_deg: 49.91, longitude_deg: 14.78, f107: 78.8, f107a: 94.2, ap: 26.0 }
    }
}

/// Earth model of the trajectory.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum EarthModel {
    /// Height above a spherical Earth of radius `earth_radius_m`.
    Spherical,
    /// The paper's flat Earth-fixed frame (Sect. 3.4.1).
    Flat,
}

/// `[trajectory]`: initial conditions, Sects. 3.4 and 4.2.1.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Trajectory {
    /// h_0, initial height (m). Default 200e3, Sect. 4.2.1.
    pub initial_height_m: f64,
    /// v_0, initial speed (m s⁻¹). Default 23730, Sect. 4.2.1.
    pub initial_speed_m_s: f64,
    /// cos(z_R), cosine of the radiant zenith distance (–), in (0, 1]. Default 0.55, Sect. 4.2.1.
    pub cos_zenith: f64,
    /// "spherical" (default) or "flat" (the paper's frame).
    pub earth: EarthModel,
    /// Mean Earth radius (m). Default 6.371e6.
    pub earth_radius_m: f64,
    /// Gravitational acceleration at the surface (m s⁻²). Default 9.80665.
    pub surface_gravity_m_s2: f64,
}

impl Default for Trajectory {
    fn default() -> Self {
        Trajectory {
            initial_height_m: 200e3,
            initial_speed_m_s: 23.73e3,
            cos_zenith: 0.55,
            earth: EarthModel::Spherical,
            earth_radius_m: 6.371e6,
            surface_gravity_m_s2: 9.80665,
        }
    }
}

/// `[flow]`: aerodynamic loads, Sects. 3.1, 4.2.2 and 5.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Flow {
    /// The flow model: "free-molecular" (collisionless test-particle Monte Carlo,
    /// the exact free-molecular limit), "shadowed-free-stream" (Eqs. 30–31 per
    /// grain times its unshadowed cross-section, the cheap model), "dsmc"
    /// (gas collisions included, `[flow.dsmc]`) or "auto" (DSMC below
    /// `auto_knudsen_threshold`, free-molecular above). Default "free-molecular".
    pub solver: FlowSolver,
    /// Γ, drag coefficient of a free grain, Eq. 30 (–). Default 1, Sect. 5.
    pub drag_coefficient: f64,
    /// Λ, heat-transfer coefficient of a free grain, Eq. 31 (–). Default 1, Sect. 5.
    pub heat_transfer_coefficient: f64,
    /// L, edge of the cubic simulation domain (m). Default 0.1, Sect. 4.2.2.
    pub domain_size_m: f64,
    /// d, distance of the meteoroid from the domain's front face (m). Default 1e-3, Sect. 4.2.2.
    pub front_distance_m: f64,
    /// Simulated molecules of a stationary flow solution (–). Default 2e6, Sect. 4.2.2.
    pub molecules: u64,
    /// Seed of the flow solver's random numbers. Default 2.
    pub seed: u64,
    /// Independent batches of molecules: the statistical errors are batch means,
    /// and the result is the same for any thread count (–). Default 32.
    pub batches: u32,
    /// A molecule still inside the aggregate after this many reflections is
    /// dropped and counted as trapped (–). Default 10000.
    pub max_reflections: u32,
    /// Rays per grain of the shadow quadrature of "shadowed-free-stream" (–). Default 64.
    pub shadow_rays_per_grain: u32,
    /// "auto": DSMC below this Knudsen number λ∞/D (D the aggregate's largest extent), the
    /// collisionless solver above it (–). Default 10: there the estimated error of neglecting
    /// collisions, 0.25/Kn, is 2.5 % (measured on a sphere at Kn = 10: 0.0–2.2 % at M = 4–22.7;
    /// on draconid96 at 100 km, Kn = 22: 0.4 ± 0.3 % for ~300× the cost; docs/validation.md).
    pub auto_knudsen_threshold: f64,
    /// `[flow.dsmc]`: the DSMC's settings ("dsmc", and "auto" below the threshold).
    pub dsmc: FlowDsmc,
}

/// Flow model of `flow.solver`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum FlowSolver {
    FreeMolecular,
    ShadowedFreeStream,
    /// Bird's DSMC with VHS N2 and Larsen–Borgnakke rotation.
    Dsmc,
    /// DSMC below `flow.auto_knudsen_threshold`, free-molecular above.
    Auto,
}

impl FlowSolver {
    pub fn name(&self) -> &'static str {
        match self {
            FlowSolver::FreeMolecular => "free-molecular",
            FlowSolver::Dsmc => "dsmc",
            FlowSolver::Auto => "auto",
            FlowSolver::ShadowedFreeStream => "shadowed-free-stream",
        }
    }
}

impl Default for Flow {
    fn default() -> Self {
        Flow {
            solver: FlowSolver::FreeMolecular,
            drag_coefficient: 1.0,
            heat_transfer_coefficient: 1.0,
            domain_size_m: 0.1,
            front_distance_m: 1e-3,
            molecules: 2_000_000,
            seed: 2,
            batches: 32,
            max_reflections: 10_000,
            shadow_rays_per_grain: 64,
            auto_knudsen_threshold: 10.0,
            dsmc: FlowDsmc::default(),
        }
    }
}

/// `[flow.dsmc]`: the DSMC's settings (Sect. 3.1.2 and docs/model.md, "DSMC").
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct FlowDsmc {
    /// Simulated molecules in the domain at the free-stream density (–). Default 1e6.
    pub molecules_in_domain: u64,
    /// Cells (or sub-cells) per local mean free path, at least (–). Default 3.
    pub cells_per_mean_free_path: f64,
    /// Cells per extent of the meteoroid, at least (–): near a body smaller
    /// Than λ the gas it re-emits varies on its scale. Default 2.
    pub cells_per_body_size: f64,
    /// Cells per domain edge, at most (–). Default 32.
    pub max_cells_per_axis: u32,
    /// Sub-cells per cell edge where the gas is dense, at most (–). Default 8.
    pub max_subcells_per_axis: u32,
    /// Simulated molecules per collision sub-cell, at least, on average (–):
    /// A cell is split into no more sub-cells than its mean molecule count over
    /// This allows. Sub-cells holding a molecule or two pair the same two
    /// Molecules step after step (repeated collisions that carry nothing between
    /// The gas's molecules): with 0.1 molecule per sub-cell a sphere's drag at
    /// Kn = 0.1 came out 42 % above experiment. Default 8.
    pub min_molecules_per_subcell: f64,
    /// The step as a fraction of the shortest mean collision time and of the cell crossing time (–). Default 0.25.
    pub time_step_fraction: f64,
    /// Transient before sampling, in residence times L/c_w of the gas the grains re-emit (–). Default 3.
    pub transient_flow_times: f64,
    /// Sampling, in free-stream flow-through times L/U (–). Default 20.
    pub sample_flow_times: f64,
}

impl Default for FlowDsmc {
    fn default() -> Self {
        FlowDsmc {
            molecules_in_domain: 1_000_000,
            cells_per_mean_free_path: 3.0,
            cells_per_body_size: 2.0,
            max_cells_per_axis: 32,
            max_subcells_per_axis: 8,
            min_molecules_per_subcell: 8.0,
            time_step_fraction: 0.25,
            transient_flow_times: 3.0,
            sample_flow_times: 20.0,
        }
    }
}

/// `[radiation]`: view factors and the environment, Sect. 2.4.2.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Radiation {
    /// Monte Carlo rays per grain for the view factors (–). Default 1e5, Sect. 2.4.2.
    pub rays_per_grain: u64,
    /// E_0, solar constant (W m⁻²) of Eq. 12. Default 1362.
    pub solar_constant_W_m2: f64,
    /// Seed of the view-factor rays. Default 3.
    pub seed: u64,
}

impl Default for Radiation {
    fn default() -> Self {
        Radiation { rays_per_grain: 100_000, solar_constant_W_m2: 1362.0, seed: 3 }
    }
}

/// `[dem]`: contact dynamics, Sects. 3.2 and 4.2.3.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Dem {
    /// dt_DEM, time step (s). Default 5e-9: the largest step that keeps the two-grain
    /// checks within their tolerances with implicit friction (docs/validation.md);
    /// the paper's 1e-9 (Sect. 4.2.3) for reference runs.
    pub time_step_s: f64,
    /// A (called D in Eq. 25), viscoelastic dissipation constant (s). Default 3.26e-7:
    /// the value that gives the critical sticking speed of 0.17 m/s for two 50 µm
    /// grains (Blum & Wurm 2000) with Eq. 25 as written and dt = 1e-9 s; the
    /// paper's 3e-7 gives 0.133 m/s (docs/validation.md).
    pub dissipation_s: f64,
    /// η_tang, tangential damping constant (kg s⁻¹). Default 2.5e-2, Sect. 4.2.3.
    pub tangential_damping_kg_s: f64,
    /// Factor c of η_roll = η_twist = c r_red² η_tang (–). Default 0.4, Sect. 4.2.3 (docs/model.md).
    pub roll_twist_damping_factor: f64,
    /// Reading of the rolling and twisting damping law (Eqs. 28–29): "consistent"
    /// (default), η = c r_red² η_tang; or "as-printed", the paper's c r³ η_tang
    /// evaluated in SI units (r in metres, the dimension left out), with
    /// r = 2 r_red = 2 r_i r_j/(r_i + r_j): the grain radius for equal grains,
    /// one η per pair so the two moments stay equal and opposite. docs/model.md.
    pub roll_twist_damping: RollTwistDamping,
    /// How the sliding, twisting and rolling dampers of Eqs. 26, 28, 29 are
    /// stepped: "implicit" (default; backward Euler per pair, stable at any step)
    /// or "explicit" (the forces of the half-step velocities, as the paper;
    /// unstable beyond ~5e-9 s). docs/model.md.
    pub friction_integration: FrictionIntegration,
    /// How the normal dissipation A v_n √δ of Eq. 25 is stepped with implicit
    /// friction: "path" (default; its impulse (2/3) k_h A Δ(δ^{3/2}) from the path
    /// the grains take, half before and half after the drift, the clamp as a floor;
    /// second order and stable at any step) or "predicted" (a force of the velocity
    /// predicted for the step's end; first order). docs/model.md.
    pub normal_dissipation: NormalDissipation,
    /// Gauss–Seidel sweeps of the implicit dampers per step (–), alternately in the
    /// sweep order and reversed; each after the first re-solves every pair against
    /// the impulses of all others. 1 (default) is one forward sweep; 2 is a
    /// symmetric Gauss–Seidel step, which removes the order dependence of one
    /// sweep (docs/model.md, "The damper sweep: one pass or symmetric"). 1 to 8.
    pub damper_sweeps: u32,
    /// Start each step's damper sweep from the impulses of the step before
    /// (scaled to the new step) instead of from none: every pair is re-solved
    /// against the others' current impulses, as in a later sweep, so one sweep
    /// leaves the error of the change over a step rather than of the whole
    /// impulse (docs/model.md, "The warm-started damper sweep"). Default true
    /// (since 2026-12-25): on the breaking aggregate one warm sweep breaks
    /// +2.0 ± 1.0 bonds against the reference's 158.9, the cold one −7.5 ± 2.3,
    /// and it holds the bias at the 2.5e-8 s quiet step (+2.4 ± 1.4; cold
    /// −12.5); false is the cold sweep (docs/validation.md).
    pub damper_warm_start: bool,
    /// The DEM's step while nothing is fast, as a multiple of `time_step_s` (–),
    /// implicit friction only. Each transient step of the coupled stage covers
    /// the same flight time; it is taken in steps of `quiet_step_factor ×
    /// time_step_s` when no pair within the neighbour lists approaches faster
    /// than a third of the speed such a step resolves (3.5 steps to the deepest
    /// overlap of a Hertz impact), else in steps of `time_step_s`. Default 2.5
    /// (since 2026-12-25; 1.25 before): with the warm-started damper sweep the
    /// breaking aggregate at 2.5e-8 s breaks +2.4 ± 1.4 bonds against the
    /// reference, and draconid96's break-up runs 1.4-1.8 times faster than at
    /// 1.25e-8 s with the cold sweep (docs/validation.md and docs/benchmarks.md,
    /// "The warm-started damper sweep"); with the cold sweep take 1.25 (2.5
    /// cold: −12.5 bonds). 1 keeps the step fixed (reference runs, and no creep
    /// step either). 1 to 4.
    pub quiet_step_factor: f64,
    /// The DEM's step while every pair creeps, as a multiple of `time_step_s`
    /// (–), tried before `quiet_step_factor` by the same test: no pair within
    /// the neighbour lists approaches faster than a third of the speed that
    /// such a step resolves. A loaded aggregate's pairs creep at µm/s to mm/s
    /// (the compression at 200 km), which a step of 5e-8 s resolves. A
    /// transient step at this step that meets an impact it cannot resolve, or
    /// any other instability, is taken again from its start at the next
    /// shorter step. Where this step fails the test, its halvings longer than
    /// the quiet step are tried before the quiet step (10: 1e-7 s, then 5e-8
    /// s, then 2.5e-8 s). Default 10 (since 2026-12-25's eighteenth session;
    /// 5 before): with the warm-started damper sweep the compression of the
    /// `small` aggregate at 200 km moves its grains within 5.0e-5 of its
    /// deformation from the 1e-8 s run over 20 ms (5: 2.2e-5), draconid96's
    /// DEM at 200 km runs 1.35 times faster than at 5 over its first 10 ms
    /// (1.9 times over the first 2 ms; 1.4e-5 of the deformation apart), and
    /// the breaking aggregate breaks +2.75 ± 1.9 bonds against the
    /// reference's 158.9 ± 8.3 (5: −1.4 ± 2.4); the bonded contact's
    /// period (~1.1 µs) takes 11 such steps (docs/validation.md and
    /// docs/benchmarks.md, "The creep step at 1e-7 s"). 1 (no creep step), or
    /// from `quiet_step_factor` to 32.
    pub creep_step_factor: f64,
    /// Whether the test of `quiet_step_factor` and `creep_step_factor` leaves
    /// out a pair apart that cannot close its gap within the transient step
    /// even at three times its approach speed (gap > 3 v_n × the transient
    /// step's flight time). Such a pair meets no impact within the step; one
    /// that does after all is caught where it touches (fewer than 3.5 steps to
    /// its deepest overlap) and the step is taken again shorter. Default true
    /// (since 2026-12-25): the breaking aggregate then takes 61 % of its
    /// transient steps at the creep step instead of 8 % and breaks −1.4 ± 2.4
    /// bonds against the reference's 158.9 (+2.4 ± 1.4 without), and
    /// draconid96 at 123 km 40 % instead of 20 % (docs/model.md, "The
    /// gap-aware quiet test"; docs/validation.md); false counts every
    /// approaching pair.
    pub quiet_gap_test: bool,
    /// The flight time over which one choice of the DEM's step holds (s):
    /// each transient step is cut into windows of this length (the last one
    /// shorter where it does not divide), and each window takes the longest
    /// step of the creep step's ladder that its own test allows (with the gap
    /// test over the window). One fast pair then holds the short step only in
    /// the windows where it is fast, not for the whole transient step. A long
    /// step that fails is taken again shorter from one copy of the DEM per
    /// transient step (the windows before it replayed to the bit). Default
    /// 5e-7 (since 2026-12-25's nineteenth session): draconid96's DEM through
    /// the start of its break-up (0.6 ms from 123 km) takes 33 % fewer steps
    /// and runs 1.35 times faster than with one choice per transient step, the
    /// two runs 2e-3 of the deformation apart with the same bonds; the
    /// breaking aggregate breaks +3.4 ± 0.8 bonds against the reference's
    /// 158.9 ± 8.3 (one choice: +1.75 ± 1.5) in 0.63 of the wall time
    /// (docs/validation.md and docs/benchmarks.md, "The step chosen per
    /// 0.5 µs"). 0: one choice per transient step (the behaviour before).
    pub step_choice_window_s: f64,
    /// Local (multirate) stepping: while a long step is taken (creep or quiet
    /// step), the pairs it cannot resolve, with every other pair of their
    /// grains, integrated over it in substeps (`local_substep_friction`;
    /// docs/model.md, "The fast pairs' contacts in substeps"), when no more than this many
    /// grains need it; 0: off (a
    /// collision anywhere holds the whole aggregate at the short step, the
    /// behaviour before). 2000 (since 2026-12-25's twentieth session):
    /// draconid96's DEM 0.6–1.5 ms into its break-up at 123 km takes 3.6 times
    /// fewer steps and runs 2.2–2.3 times faster, with the breaking aggregate
    /// inside the reference's seed-to-seed spread (docs/validation.md and
    /// docs/benchmarks.md, "The fast pairs' contacts in substeps").
    pub local_step_max_grains: usize,
    /// How the local stepping's substeps step the sliding, twisting and rolling
    /// dampers: "implicit" (default since 2026-12-25's twenty-second session;
    /// backward Euler per pair in a warm-started Gauss–Seidel pass over the
    /// set's pairs at every substep, the normal force with its dissipation
    /// explicit, substeps of at most `local_implicit_substep_s`: draconid96's
    /// break-up 1.10 times faster over 3 ms, bonds broken −0.7 %; the breaking
    /// aggregate −0.25 ± 0.6 bonds against the explicit substeps) or
    /// "explicit" (the paper's scheme, the whole contact law as forces,
    /// substeps of at most 0.1 × `time_step_s`, the default before).
    /// docs/model.md, "Implicit dampers in the substeps".
    pub local_substep_friction: FrictionIntegration,
    /// The longest substep with `local_substep_friction = "implicit"` (s):
    /// 5e-9 is the implicit dampers' step of 2026-12-15 (the normal dissipation
    /// explicit: its sticking speed −0.85 % against dt → 0). Above 0 (a long
    /// step shorter than it is one substep).
    pub local_implicit_substep_s: f64,
}

/// Time integration of the normal dissipation of Eq. 25 (`dem.normal_dissipation`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum NormalDissipation {
    /// The impulse (2/3) k_h A Δ(δ^{3/2}) of the path, in the damper sweep.
    Path,
    /// A force of the velocity predicted for the step's end, in the force loop.
    Predicted,
}

/// Reading of the rolling and twisting damping law (`dem.roll_twist_damping`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum RollTwistDamping {
    /// η_roll = η_twist = c r_red² η_tang: dimensionally consistent (kg m² s⁻¹).
    Consistent,
    /// The paper's c r³ η_tang with r in metres (a factor r/1 m smaller).
    AsPrinted,
}

/// Time integration of the viscous friction dampers (`dem.friction_integration`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum FrictionIntegration {
    /// Each pair's dampers solved by backward Euler in a sweep over the pairs
    /// (in a fixed colouring): stable at any step, exact steady creep.
    Implicit,
    /// Friction forces of the half-step velocities inside velocity Verlet.
    Explicit,
}

impl Default for Dem {
    fn default() -> Self {
        Dem {
            time_step_s: 1e-8,
            dissipation_s: 3.26e-7,
            tangential_damping_kg_s: 2.5e-2,
            roll_twist_damping_factor: 0.4,
            roll_twist_damping: RollTwistDamping::Consistent,
            friction_integration: FrictionIntegration::Implicit,
            normal_dissipation: NormalDissipation::Path,
            damper_sweeps: 1,
            damper_warm_start: true,
            quiet_step_factor: 2.5,
            creep_step_factor: 10.0,
            quiet_gap_test: true,
            step_choice_window_s: 5e-7,
            local_step_max_grains: 2000,
            local_substep_friction: FrictionIntegration::Implicit,
            local_implicit_substep_s: 5e-9,
        }
    }
}

/// `[thermal]`: heat balance of the grains, Sects. 2.4–2.5.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Thermal {
    /// Initial grain temperature (K). Default: T_env of Eq. 12 (278.4 K for ε = 1, E_0 = 1362 W m⁻²).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub initial_temperature_K: Option<f64>,
    /// The heat balance's own step in the coupled stage (s): it runs every this much simulated time
    /// (and at the end of each transient). Default 0.01 (thermal time scales are 0.1–1 s; docs/benchmarks.md).
    pub step_s: f64,
    /// Relative temperature change that ends the Jacobi sweeps of a backward-Euler heat step (–). Default 1e-10.
    pub tolerance: f64,
    /// Most Jacobi sweeps per heat step. Default 200.
    pub max_sweeps: u32,
}

impl Default for Thermal {
    fn default() -> Self {
        Thermal { initial_temperature_K: None, step_s: 0.01, tolerance: 1e-10, max_sweeps: 200 }
    }
}

/// `[coupling]`: termination conditions of a transient, Sects. 3.3 and 4.2.4.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Coupling {
    /// Standard deviation of the grain displacements that asks for a new flow solution (m). Default 50e-6.
    pub displacement_std_threshold_m: f64,
    /// Relative change of the atmospheric density that asks for a new flow solution (–). Default 0.05.
    pub density_change: f64,
    /// Relative change of the meteoroid speed that asks for a new flow solution (–). Default 0.05.
    pub speed_change: f64,
    /// Relative change of the free-stream temperature since the last solution that asks for a new one
    /// (rescaling is exact only at a fixed speed ratio) (–). Default 0.1.
    pub temperature_change: f64,
    /// Angle the followed fragment may turn through before a new flow solution (degrees). Default 5
    /// (docs/model.md: the displacement condition alone lets a small aggregate turn by 20°).
    pub rotation_angle_deg: f64,
    /// A flow solve re-uses a stored solution of the same shape whose flow
    /// direction in the body's axes is within this angle of the flow's now,
    /// turned to it (degrees; 0: off). Default 2.5 (docs/model.md, "Flow
    /// solutions re-used by orientation"; docs/benchmarks.md).
    pub flow_reuse_angle_deg: f64,
    /// Most solutions the library of one shape keeps (the oldest goes first);
    /// each holds 32 bytes per grain. Default 128.
    pub flow_reuse_max_solutions: usize,
    /// Largest change of the shape, the rms residual of the best rigid fit of
    /// the grains to the library's reference (and of any radius), for which
    /// its solutions still apply (m). Default 5e-6.
    pub flow_reuse_deformation_m: f64,
    /// "auto" (rigid body while a DEM probe finds no yielding and negligible creep, else DEM), "dem" or "rigid".
    pub mechanics: Mechanics,
    /// Transient step: heat step, rigid-body step and history row of the rigid phase (s). Default 1e-3.
    pub transient_step_s: f64,
    /// DEM steps per transient step in the DEM phase (its heat step and history row). Default 500
    /// (5 µs at the default dem.time_step_s).
    pub dem_steps_per_transient_step: u64,
    /// DEM steps of the probe that decides whether the aggregate may fly as a rigid body. Default 2000.
    pub rigid_probe_steps: u64,
    /// The probe's own DEM step (s). Default 5e-9: the step its thresholds were set at (10 µs of
    /// probe); its creep-growth exponent depends on the step (docs/model.md, "Steps counted in the
    /// coupled stage").
    pub rigid_probe_time_step_s: f64,
    /// Largest rms grain velocity relative to the rigid motion, at the probe's end, for which the aggregate
    /// flies as a rigid body (m/s). Default 5e-5 (5 µm of neglected creep per 0.1 s).
    pub rigid_creep_speed_m_s: f64,
    /// Largest fraction of the contacts at a friction cap (yielding) at the probe's end for which the
    /// aggregate flies as a rigid body (–). Default 0.5: the rolling cap is reached at µm/s (docs/model.md), so yielding alone is not deformation; the creep speed decides.
    pub rigid_max_yielding_fraction: f64,
    /// Longest rigid flight before the next probe (s). Default 0.1.
    pub rigid_max_interval_s: f64,
    /// Largest rms deformation the rigid phase may neglect until its next
    /// probe (m). The probe starts from the rigid motion, so its creep grows
    /// from zero as t^p (p from its creep at half its length and at its end);
    /// integrated over `rigid_max_interval_s` that predicts the non-rigid
    /// displacement the rigid phase would miss (docs/model.md). Default 10e-6
    /// (half of `view_factor_deformation_m`: less than the change the
    /// radiation would notice); `inf` (or none in code) is the creep-speed
    /// test alone, which misses the compression at 200 km (issue 18).
    pub rigid_max_deformation_m: Option<f64>,
    /// Rms change of the grains' distances to the centre of mass since the last view factors that asks
    /// for new ones (m). Default 20e-6.
    pub view_factor_deformation_m: f64,
    /// Longest flight in the DEM between two boundaries (s): a transient of
    /// the DEM phase ends after it even if no renewal condition asks for a new
    /// flow solution, so that the canonical state, and with it a checkpoint
    /// (`entry.checkpoint_interval_s`), comes at least this often. The
    /// boundary rescales the flow (exact for an unchanged shape) and rebuilds
    /// the DEM from the grains (docs/model.md, "Boundaries in the DEM phase").
    /// Default 1e-3 (3–4 minutes of wall time for draconid96 on 2 cores); 0:
    /// only at the renewal conditions.
    pub dem_boundary_interval_s: f64,
    /// `"partial-rigid"`: settled, isolated fragments fly as rigid clusters
    /// and locked bonded sets inside the DEM as rigid clumps (true), or only
    /// lone grains leave the DEM, flown ballistic (false: exact for the
    /// loads held over a step). Default true.
    pub partial_rigid_clusters: bool,
    /// `"partial-rigid"`: fewest grains of a rigid clump inside the DEM (a
    /// bonded set whose contacts all hold, among moving grains). A clump
    /// takes its boundary's damper impulses one sweep late, an error of the
    /// order of a grain's mass over the clump's, so small clumps stay DEM
    /// grains. Default 20.
    pub partial_rigid_min_clump_grains: usize,
    /// `"partial-rigid"`: a clump inside the DEM is made of bonds the DEM saw
    /// hold (no damper at a cap, rigid motion) under its grains' residual
    /// loads of that moment (what its bonds carry); it dissolves when those
    /// change, in its body frame, by more than this fraction of their summed
    /// magnitude (unless a rigorous bound keeps every bond below half its
    /// caps) (–). Default 0.1.
    pub partial_rigid_load_change: f64,
}

impl Default for Coupling {
    fn default() -> Self {
        Coupling {
            displacement_std_threshold_m: 50e-6,
            density_change: 0.05,
            speed_change: 0.05,
            temperature_change: 0.1,
            rotation_angle_deg: 5.0,
            flow_reuse_angle_deg: 2.5,
            flow_reuse_max_solutions: 128,
            flow_reuse_deformation_m: 5e-6,
            mechanics: Mechanics::Auto,
            transient_step_s: 1e-3,
            dem_steps_per_transient_step: 500,
            rigid_probe_steps: 2000,
            rigid_probe_time_step_s: 5e-9,
            rigid_creep_speed_m_s: 5e-5,
            rigid_max_yielding_fraction: 0.5,
            rigid_max_interval_s: 0.1,
            rigid_max_deformation_m: Some(10e-6),
            view_factor_deformation_m: 20e-6,
            dem_boundary_interval_s: 1e-3,
            partial_rigid_clusters: true,
            partial_rigid_min_clump_grains: 20,
            partial_rigid_load_change: 0.1,
        }
    }
}

/// Which mechanical model moves the grains in the coupled stage.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Mechanics {
    /// Rigid body while a DEM probe finds no contact yielding and negligible creep; DEM otherwise.
    Auto,
    /// DEM throughout (the paper).
    Dem,
    /// Rigid body throughout (no break-up: for tests and comparisons).
    Rigid,
    /// `"auto"`, and in its DEM phase only the grains whose contacts move are
    /// integrated: a fragment that has settled and has nothing within reach
    /// flies as its own rigid body, a lone grain with nothing within reach
    /// ballistic; both rejoin the DEM when a grain comes within reach, and at
    /// every boundary (docs/model.md, "Partial-rigid").
    PartialRigid,
}

/// How the meteoroid breaks up in the entry stage.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum EntryMode {
    /// Every grain released at `breakup_height_m` with the meteoroid's
    /// undecelerated velocity and the initial temperature (the cheap model).
    InstantBreakup,
    /// The coupled flow–DEM–heat simulation of Sect. 3.3 (the paper).
    Coupled,
}

/// `[entry]`: stage 2.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Entry {
    /// "coupled" (flow, DEM and heat coupled, Sect. 3.3) or "instant-breakup" (every grain released at once).
    pub mode: EntryMode,
    /// Height of the instant break-up (m). Default 120e3, where the paper's meteoroid had disintegrated (Sect. 4.3.4).
    pub breakup_height_m: f64,
    /// The coupled stage ends below this height (m). Default 110e3 (the paper stopped at 119 km, Sect. 4.3.5).
    pub min_height_m: f64,
    /// The meteoroid counts as disintegrated when no fragment has more grains than this. Default 10.
    pub disintegrated_max_grains: u32,
    /// Simulated time between grain snapshots (s). Default 0.1.
    pub snapshot_interval_s: f64,
    /// Simulated time between porosity measurements (convex hull of the largest
    /// fragment) while the DEM runs (s); a rigid body keeps its porosity, and
    /// each new flow solution measures it too. Default 1e-4.
    pub porosity_interval_s: f64,
    /// Wall time between checkpoints (s). Default 600.
    pub checkpoint_interval_s: f64,
    /// Simulated time the DEM may run in all before the remaining grains are handed over as they are (s).
    /// Absent: no limit (the paper). A budget for scenes that must finish in minutes.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub max_dem_time_s: Option<f64>,
}

impl Default for Entry {
    fn default() -> Self {
        Entry {
            mode: EntryMode::Coupled,
            breakup_height_m: 120e3,
            min_height_m: 110e3,
            disintegrated_max_grains: 10,
            snapshot_interval_s: 0.1,
            porosity_interval_s: 1e-4,
            checkpoint_interval_s: 600.0,
            max_dem_time_s: None,
        }
    }
}

/// `[ablation]`: separated grains, Sect. 5.1.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Ablation {
    /// L of the separated grains (J kg⁻¹), in Eqs. 34 and 35. Default: `material.heat_of_ablation_J_kg`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub heat_of_ablation_J_kg: Option<f64>,
    /// τ, luminous efficiency of Eq. 20 (–). Default 0.01 (docs/model.md).
    pub luminous_efficiency: f64,
    /// Relative tolerance of the adaptive integrator (–). Default 1e-4: heights of
    /// mass loss and peak within 40 m, peak magnitude within 0.005 (docs/benchmarks.md).
    pub rtol: f64,
    /// Interval of the output times, common to all grains (s). Default 0.02 (50 per second).
    pub output_interval_s: f64,
    /// A grain ends when its mass falls below this fraction of its initial mass (–). Default 1e-4.
    pub final_mass_fraction: f64,
    /// A grain ends below this height (m). Default 60e3.
    pub min_height_m: f64,
    /// A grain ends after this long since the start of the trajectory (s). Default 60.
    pub max_time_s: f64,
    /// A grain ends when drag has slowed it below this speed (m s⁻¹): the heating,
    /// ∝ v³, is then too weak to ablate it again. Default 3000.
    pub min_speed_m_s: f64,
    /// A grain past its peak, slowed below 0.8 of its speed there and fainter
    /// than this fraction of its peak luminosity ends (–). Default 1e-4 (10 mag).
    pub end_luminosity_fraction: f64,
}

impl Default for Ablation {
    fn default() -> Self {
        Ablation {
            heat_of_ablation_J_kg: None,
            luminous_efficiency: 0.01,
            rtol: 1e-4,
            output_interval_s: 0.02,
            final_mass_fraction: 1e-4,
            min_height_m: 60e3,
            max_time_s: 60.0,
            min_speed_m_s: 3000.0,
            end_luminosity_fraction: 1e-4,
        }
    }
}

/// `[products]`: what observers measure, Sects. 2.6 and 5.2–5.6.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Products {
    /// P0, power of a zero-magnitude meteor (W), M = −2.5 log10(I/P0). Default 1500 (docs/model.md).
    pub zero_magnitude_power_W: f64,
    /// Height at which the brightest grain's velocity defines the undecelerated body (m). Default 102e3, Sect. 5.3.
    pub deceleration_reference_height_m: f64,
    /// Height bin of the time–height intensity scan (m). Default 100.
    pub thi_height_bin_m: f64,
    /// Heights of the leading grain at which the trail is sampled (m). Default 107.5, 97.0, 90.5 km (Fig. 10).
    pub trail_heights_m: Vec<f64>,
    /// Distance bin along the trail (m). Default 5.
    pub trail_bin_m: f64,
    /// The wake is the distance behind the leading luminous grain holding this fraction of the light (–). Default 0.95.
    pub wake_light_fraction: f64,
    /// Width and height of the PNG plots (px). Default 900 × 600.
    pub plot_width_px: u32,
    pub plot_height_px: u32,
}

impl Default for Products {
    fn default() -> Self {
        Products {
            zero_magnitude_power_W: 1500.0,
            deceleration_reference_height_m: 102e3,
            thi_height_bin_m: 100.0,
            trail_heights_m: vec![107.5e3, 97.0e3, 90.5e3],
            trail_bin_m: 5.0,
            wake_light_fraction: 0.95,
            plot_width_px: 900,
            plot_height_px: 600,
        }
    }
}

/// `[fit]`: fitting L (and τ) to an observed light curve, Sect. 5.2.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Fit {
    /// First guess of L (J kg⁻¹). Default: the ablation stage's L.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub initial_heat_of_ablation_J_kg: Option<f64>,
    /// Lower bound of L (J kg⁻¹). Default 1e5.
    pub heat_of_ablation_min_J_kg: f64,
    /// Upper bound of L (J kg⁻¹). Default 2e8.
    pub heat_of_ablation_max_J_kg: f64,
    /// Also fit τ (in closed form: a magnitude offset for each L). Default false.
    pub fit_luminous_efficiency: bool,
    /// Stop when the bracket of L is this narrow, relative (–). Default 1e-3.
    pub relative_tolerance: f64,
    /// Most ablation runs (–). Default 40.
    pub max_evaluations: u32,
    /// Fewest observed points the best L's light curve must cover, or the fit is refused (–). Default 5.
    pub min_overlap_points: u32,
}

impl Default for Fit {
    fn default() -> Self {
        Fit {
            initial_heat_of_ablation_J_kg: None,
            heat_of_ablation_min_J_kg: 1e5,
            heat_of_ablation_max_J_kg: 2e8,
            fit_luminous_efficiency: false,
            relative_tolerance: 1e-3,
            max_evaluations: 40,
            min_overlap_points: 5,
        }
    }
}
