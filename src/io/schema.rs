//! Every Parquet table the pipeline passes, in one place. Units are SI and are
//! part of each column name; they are also stored in the field metadata
//! (`unit`), and `docs/artifacts.md` describes the same tables.

/// Logical column types used by the artifacts.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum DType {
    U32,
    I64,
    F64,
    Bool,
}

/// One column: name (with unit), type, unit string and description.
#[derive(Debug, Clone, Copy)]
pub struct Column {
    pub name: &'static str,
    pub dtype: DType,
    pub unit: &'static str,
    pub doc: &'static str,
    /// Derived data a reader can do without: a file lacking it is accepted
    /// and the reader computes it (always written).
    pub optional: bool,
}

/// One artifact table.
#[derive(Debug, Clone, Copy)]
pub struct TableSchema {
    /// File name inside the run directory.
    pub file: &'static str,
    /// The frame its positions and velocities are in, if any.
    pub frame: &'static str,
    pub columns: &'static [Column],
}

const fn col(name: &'static str, dtype: DType, unit: &'static str, doc: &'static str) -> Column {
    Column { name, dtype, unit, doc, optional: false }
}

/// A column a reader recomputes when a file lacks it.
const fn derived(name: &'static str, dtype: DType, unit: &'static str, doc: &'static str) -> Column {
    Column { name, dtype, unit, doc, optional: true }
}

/// `aggregate.parquet`, written by `dustball-aggregate` (Sect. 2.3). Positions
/// are relative to the meteoroid's centre of mass, axes of the moving frame
/// (flow along +x, Sect. 3.4.2).
pub const AGGREGATE: TableSchema = TableSchema {
    file: "aggregate.parquet",
    frame: "moving frame (Sect. 3.4.2), origin at the aggregate's centre of mass, flow along +x",
    columns: &[
        col("grain_id", DType::U32, "", "grain index, 0..N-1"),
        col("x_m", DType::F64, "m", "centre x"),
        col("y_m", DType::F64, "m", "centre y"),
        col("z_m", DType::F64, "m", "centre z"),
        col("radius_m", DType::F64, "m", "grain radius r_i, Eq. 8"),
        col("mass_kg", DType::F64, "kg", "grain mass m_i"),
        derived(
            "bonds",
            DType::U32,
            "",
            "number of grains in contact (at the equilibrium overlap of Eq. 6); optional on input, recomputed from the geometry",
        ),
    ],
};

const EARTH: &str = "Earth-fixed frame (Sect. 3.4.1): origin on the ground below the start point, z up, \
the trajectory in the x-z plane, motion towards +x";

/// `separated.parquet`: grains handed over to the ablation stage, one row per
/// grain (written by `dustball-entry`, or by a user).
pub const SEPARATED: TableSchema = TableSchema {
    file: "separated.parquet",
    frame: EARTH,
    columns: &[
        col("grain_id", DType::U32, "", "grain index of aggregate.parquet"),
        col("release_time_s", DType::F64, "s", "time of the hand-over since the start of the trajectory"),
        col("x_m", DType::F64, "m", "position x (Earth-fixed)"),
        col("y_m", DType::F64, "m", "position y (Earth-fixed)"),
        col("z_m", DType::F64, "m", "position z (Earth-fixed, up)"),
        col("vx_m_s", DType::F64, "m/s", "velocity x"),
        col("vy_m_s", DType::F64, "m/s", "velocity y"),
        col("vz_m_s", DType::F64, "m/s", "velocity z"),
        col("mass_kg", DType::F64, "kg", "grain mass"),
        col("radius_m", DType::F64, "m", "grain radius"),
        col("temperature_K", DType::F64, "K", "grain temperature"),
    ],
};

/// `entry_history.parquet`: one row per transient step of the coupled entry
/// stage (Sect. 3.3). Counts of the DEM are cumulative since the start.
pub const ENTRY_HISTORY: TableSchema = TableSchema {
    file: "entry_history.parquet",
    frame: EARTH,
    columns: &[
        col("time_s", DType::F64, "s", "time since the start of the trajectory"),
        col("height_m", DType::F64, "m", "height of the followed fragment's centre of mass"),
        col("speed_m_s", DType::F64, "m/s", "speed of the followed fragment (Earth-fixed)"),
        col("density_kg_m3", DType::F64, "kg/m^3", "atmospheric density rho_a at that height"),
        col("x_m", DType::F64, "m", "followed fragment's centre x (Earth-fixed)"),
        col("y_m", DType::F64, "m", "followed fragment's centre y (Earth-fixed)"),
        col("z_m", DType::F64, "m", "followed fragment's centre z (Earth-fixed, up)"),
        col("deceleration_m_s2", DType::F64, "m/s^2", "aerodynamic deceleration of the followed fragment"),
        col("porosity", DType::F64, "", "porosity of the largest fragment (hull of the sphere union): every entry.porosity_interval_s while the DEM runs, and at a flow solution after the arrangement changed (a rigid rotation carries the last value)"),
        col("radius_of_gyration_m", DType::F64, "m", "mass-weighted radius of gyration of the largest fragment about its centre of mass"),
        col("creep_speed_m_s", DType::F64, "m/s", "rms speed of the largest fragment's grains relative to its rigid motion (0 while rigid)"),
        col("bonds", DType::U32, "", "grain contacts now"),
        col("bonds_formed", DType::U32, "", "contacts formed since the start (collisions)"),
        col("bonds_broken", DType::U32, "", "contacts broken since the start"),
        col("supercritical_collisions", DType::U32, "", "new contacts above the sticking speed since the start"),
        col("yielding_contacts", DType::U32, "", "contacts with a friction term at its cap (last DEM step)"),
        col("largest_fragment_grains", DType::U32, "", "grains in the largest fragment (connected by contacts)"),
        col("fragments", DType::U32, "", "fragments (connected components) in the domain"),
        col("grains_in_domain", DType::U32, "", "grains not yet handed over"),
        col("rotation_frequency_Hz", DType::F64, "Hz", "|omega| / 2 pi of the largest fragment as a rigid body"),
        col("temperature_min_K", DType::F64, "K", "coldest grain in the domain"),
        col("temperature_mean_K", DType::F64, "K", "mass-weighted mean grain temperature"),
        col("temperature_max_K", DType::F64, "K", "hottest grain in the domain"),
        col("mass_lost_kg", DType::F64, "kg", "mass ablated since the start"),
        col("rigid", DType::Bool, "", "this step flew as one rigid body (else DEM)"),
        derived("dem_grains", DType::U32, "", "grains the DEM integrated in this step (not counting its rigid clumps' grains)"),
        derived("rigid_clusters", DType::U32, "", "rigid bodies in this step: 1 for the whole aggregate, or the settled fragments and the clumps inside the DEM of \"partial-rigid\""),
        derived("ballistic_grains", DType::U32, "", "lone grains with no neighbour within reach, flown ballistic in this step (\"partial-rigid\")"),
        derived("dem_step_s", DType::F64, "s", "the DEM's time step in this step: dem.time_step_s times dem.creep_step_factor (or one of its halvings) or dem.quiet_step_factor where no pair approaches fast, else times 1; the shortest of the step's windows where dem.step_choice_window_s cuts it into windows; 0 without a DEM"),
        derived("dem_steps", DType::U32, "", "DEM steps taken since the start (the rigid-phase probes not counted): its difference between rows is the steps of a transient step"),
        derived("dem_local_grains", DType::U32, "", "the most grains any long DEM step of this step took in substeps (dem.local_step_max_grains: the pairs it cannot resolve and their grains' other pairs); 0 without"),
        derived("dem_step_retries", DType::U32, "", "long DEM transient steps (dem.creep_step_factor, dem.quiet_step_factor) that failed and were taken again at a shorter step, since the start"),
        col("flow_solutions", DType::U32, "", "stationary flow solutions so far"),
        col("flow_rescalings", DType::U32, "", "rescalings of the last solution for density and speed so far"),
        col("flow_reuses", DType::U32, "", "flow solves answered by a stored solution of the same shape at a nearby orientation so far"),
        col("view_factor_solutions", DType::U32, "", "view-factor computations so far"),
        col("wall_flow_s", DType::F64, "s", "wall time in the flow solver so far"),
        col("wall_view_factors_s", DType::F64, "s", "wall time in the view factors so far"),
        col("wall_dem_s", DType::F64, "s", "wall time in the DEM so far (probes included)"),
        col("wall_rigid_s", DType::F64, "s", "wall time in the rigid body so far"),
        col("wall_heat_s", DType::F64, "s", "wall time in the heat balance so far"),
        derived("wall_loads_s", DType::F64, "s", "wall time in the per-grain loads so far"),
        derived("wall_bookkeeping_s", DType::F64, "s", "wall time in the frame, history, porosity and other measurements, renewal checks, re-bases and hand-overs so far"),
        derived("wall_output_s", DType::F64, "s", "wall time in snapshots and checkpoints so far"),
        col("wall_total_s", DType::F64, "s", "wall time of the stage so far"),
    ],
};

/// `snapshots/snapshot_NNNNNN.parquet`: the grain state of the coupled stage
/// at `entry.snapshot_interval_s`, in the following frame.
pub const SNAPSHOT: TableSchema = TableSchema {
    file: "snapshots/snapshot.parquet",
    frame: "following frame (docs/model.md): axes of the moving frame (flow along +x), origin on the followed fragment",
    columns: &[
        col("grain_id", DType::U32, "", "grain index of aggregate.parquet"),
        col("time_s", DType::F64, "s", "time since the start of the trajectory"),
        col("height_m", DType::F64, "m", "height of the frame's origin"),
        col("x_m", DType::F64, "m", "centre x"),
        col("y_m", DType::F64, "m", "centre y"),
        col("z_m", DType::F64, "m", "centre z"),
        col("vx_m_s", DType::F64, "m/s", "velocity x relative to the frame"),
        col("vy_m_s", DType::F64, "m/s", "velocity y relative to the frame"),
        col("vz_m_s", DType::F64, "m/s", "velocity z relative to the frame"),
        col("wx_rad_s", DType::F64, "rad/s", "angular velocity x"),
        col("wy_rad_s", DType::F64, "rad/s", "angular velocity y"),
        col("wz_rad_s", DType::F64, "rad/s", "angular velocity z"),
        col("temperature_K", DType::F64, "K", "grain temperature"),
        col("mass_kg", DType::F64, "kg", "grain mass"),
        col("radius_m", DType::F64, "m", "grain radius"),
        col("fragment_id", DType::U32, "", "fragment (0 = the largest, by size)"),
    ],
};

/// `tracks.parquet`: every separated grain at the common output times.
pub const TRACKS: TableSchema = TableSchema {
    file: "tracks.parquet",
    frame: EARTH,
    columns: &[
        col("grain_id", DType::U32, "", "grain index"),
        col("time_s", DType::F64, "s", "time since the start of the trajectory"),
        col("height_m", DType::F64, "m", "height above the surface"),
        col("distance_m", DType::F64, "m", "distance from the start point along the initial direction of flight"),
        col("speed_m_s", DType::F64, "m/s", "speed"),
        col("mass_kg", DType::F64, "kg", "mass"),
        col("temperature_K", DType::F64, "K", "temperature"),
        col("luminosity_W", DType::F64, "W", "luminous power of Eq. 20, -tau v^2/2 dm/dt"),
    ],
};

/// `lightcurve.parquet` (Fig. 7).
pub const LIGHTCURVE: TableSchema = TableSchema {
    file: "lightcurve.parquet",
    frame: EARTH,
    columns: &[
        col("time_s", DType::F64, "s", "output time"),
        col("height_m", DType::F64, "m", "luminosity-weighted mean height of the grains (mean height while dark)"),
        col("luminosity_W", DType::F64, "W", "Eq. 20 summed over the grains"),
        col("abs_mag", DType::F64, "mag", "-2.5 log10(I / P0); 99 where I = 0"),
        col("luminous", DType::Bool, "", "I > 0"),
        col("grains_alive", DType::U32, "", "grains still integrated"),
    ],
};

/// `deceleration.parquet` (Fig. 8, Sect. 5.3).
pub const DECELERATION: TableSchema = TableSchema {
    file: "deceleration.parquet",
    frame: EARTH,
    columns: &[
        col("time_s", DType::F64, "s", "output time"),
        col("height_m", DType::F64, "m", "height of the brightest grain"),
        col("lag_m", DType::F64, "m", "distance of the brightest grain behind the undecelerated body, along the track"),
        col("height_lag_m", DType::F64, "m", "height of the brightest grain minus that of the undecelerated body"),
    ],
};

/// `thi_scan.parquet`: time-height intensity scan (Fig. 9).
pub const THI_SCAN: TableSchema = TableSchema {
    file: "thi_scan.parquet",
    frame: EARTH,
    columns: &[
        col("time_s", DType::F64, "s", "output time"),
        col("height_m", DType::F64, "m", "centre of the height bin"),
        col("intensity_W", DType::F64, "W", "luminous power of the grains in the bin"),
    ],
};

/// `trail.parquet`: intensity along the trail behind the leading grain (Fig. 10).
pub const TRAIL: TableSchema = TableSchema {
    file: "trail.parquet",
    frame: EARTH,
    columns: &[
        col("reference_height_m", DType::F64, "m", "configured height of the leading grain"),
        col("time_s", DType::F64, "s", "output time at which the leading grain is nearest that height"),
        col("leader_height_m", DType::F64, "m", "height of the leading grain then"),
        col("distance_behind_m", DType::F64, "m", "centre of the distance bin behind the leading grain"),
        col("intensity_W", DType::F64, "W", "luminous power in the bin"),
        col("relative_intensity", DType::F64, "", "intensity / its maximum at this height"),
    ],
};

/// `wake.parquet`: wake length against height (Fig. 11).
pub const WAKE: TableSchema = TableSchema {
    file: "wake.parquet",
    frame: EARTH,
    columns: &[
        col("time_s", DType::F64, "s", "output time"),
        col("height_m", DType::F64, "m", "height of the leading luminous grain"),
        col(
            "wake_length_m",
            DType::F64,
            "m",
            "distance behind the leading luminous grain holding products.wake_light_fraction of the light",
        ),
        col("luminous_grains", DType::U32, "", "grains with I > 0"),
    ],
};

/// `fit.parquet`: every evaluation of `dustball-fit`.
pub const FIT: TableSchema = TableSchema {
    file: "fit.parquet",
    frame: "",
    columns: &[
        col("evaluation", DType::U32, "", "evaluation number"),
        col("heat_of_ablation_J_kg", DType::F64, "J/kg", "L"),
        col("luminous_efficiency", DType::F64, "", "tau"),
        col("rms_mag", DType::F64, "mag", "RMS magnitude difference over the overlapping heights"),
        col("overlap_points", DType::U32, "", "observed points inside the modelled light curve"),
        col("best", DType::Bool, "", "the best evaluation"),
    ],
};

const MOVING: &str = "moving frame (Sect. 3.4.2): flow along +x, axes of aggregate.parquet";

/// `grain_loads.parquet`: one stationary flow solution (`dustball-flow`), one
/// row per grain.
pub const GRAIN_LOADS: TableSchema = TableSchema {
    file: "grain_loads.parquet",
    frame: MOVING,
    columns: &[
        col("grain_id", DType::U32, "", "grain index of aggregate.parquet (0 for a single sphere)"),
        col("fx_N", DType::F64, "N", "aerodynamic force x (along the flow)"),
        col("fy_N", DType::F64, "N", "aerodynamic force y"),
        col("fz_N", DType::F64, "N", "aerodynamic force z"),
        col("heat_W", DType::F64, "W", "net convective heat flux into the grain"),
        col("hits", DType::I64, "", "molecule-grain interactions (free-molecular) or unshadowed rays (shadowed-free-stream)"),
        col("fx_err_N", DType::F64, "N", "one standard error of fx_N (batch means; 0 for the deterministic shadowed-free-stream)"),
        col("fy_err_N", DType::F64, "N", "one standard error of fy_N"),
        col("fz_err_N", DType::F64, "N", "one standard error of fz_N"),
        col("heat_err_W", DType::F64, "W", "one standard error of heat_W"),
        col("wall_temperature_K", DType::F64, "K", "grain temperature the molecules were re-emitted at"),
    ],
};

/// `view_factors.parquet`: the non-zero view factors F_{i→j}, one row per pair.
pub const VIEW_FACTORS: TableSchema = TableSchema {
    file: "view_factors.parquet",
    frame: "",
    columns: &[
        col("from_grain_id", DType::U32, "", "emitting grain i"),
        col("to_grain_id", DType::U32, "", "receiving grain j"),
        col("view_factor", DType::F64, "", "F_{i->j}: fraction of i's diffuse emission whose first hit is j"),
        col("view_factor_err", DType::F64, "", "one binomial standard error of view_factor"),
    ],
};

/// `view_factor_grains.parquet`: per grain, what of its emission no grain receives.
pub const VIEW_FACTOR_GRAINS: TableSchema = TableSchema {
    file: "view_factor_grains.parquet",
    frame: "",
    columns: &[
        col("grain_id", DType::U32, "", "grain index"),
        col("area_m2", DType::F64, "m^2", "surface area A_i = 4 pi r_i^2 of Eq. 11"),
        col("escape_fraction", DType::F64, "", "fraction of the emission that reaches the environment"),
        col("buried_fraction", DType::F64, "", "fraction of the surface inside neighbours (contact caps), not radiating"),
    ],
};

/// All schemas, for documentation and round-trip tests.
pub const ALL: &[&TableSchema] = &[
    &AGGREGATE,
    &SEPARATED,
    &ENTRY_HISTORY,
    &SNAPSHOT,
    &TRACKS,
    &LIGHTCURVE,
    &DECELERATION,
    &THI_SCAN,
    &TRAIL,
    &WAKE,
    &FIT,
    &GRAIN_LOADS,
    &VIEW_FACTORS,
    &VIEW_FACTOR_GRAINS,
];
