//! One `validate()` for the whole config: each rule names the key, the value
//! and the allowed range.

use super::{Config, MassDistribution};
use crate::error::{Error, Result};

/// A number as a person writes it: 5.5e-10, 0.9, 54000000000 → 5.4e10, and
/// rounded to 12 significant digits so that binary noise does not show
/// (0.1 + 0.2 → 0.3, 1e-5 computed as 9.999999999999999e-6 → 1e-5).
pub fn num(v: f64) -> String {
    if !v.is_finite() || v == 0.0 {
        return format!("{v}");
    }
    let v: f64 = format!("{v:.11e}").parse().unwrap_or(v);
    if (1e-3..1e6).contains(&v.abs()) {
        format!("{v}")
    } else {
        format!("{v:e}")
    }
}

/// Fastest accepted trajectory speed (m/s): 72.8 km/s is the most a meteoroid
/// bound to the Sun can meet the Earth with; a little margin above it.
pub const MAX_METEOROID_SPEED_M_S: f64 = 75e3;

fn positive(key: &str, v: f64) -> Result<()> {
    if v.is_finite() && v > 0.0 {
        Ok(())
    } else {
        Err(Error::value(key, num(v), "must be a finite number > 0"))
    }
}

fn non_negative(key: &str, v: f64) -> Result<()> {
    if v.is_finite() && v >= 0.0 {
        Ok(())
    } else {
        Err(Error::value(key, num(v), "must be a finite number >= 0"))
    }
}

fn within(key: &str, v: f64, lo: f64, hi: f64, lo_open: bool, hi_open: bool) -> Result<()> {
    let ok_lo = if lo_open { v > lo } else { v >= lo };
    let ok_hi = if hi_open { v < hi } else { v <= hi };
    if v.is_finite() && ok_lo && ok_hi {
        Ok(())
    } else {
        let range = format!("must lie in {}{}, {}{}", if lo_open { "(" } else { "[" }, num(lo), num(hi), if hi_open { ")" } else { "]" });
        Err(Error::value(key, num(v), &range))
    }
}

impl Config {
    /// Rejects physically impossible values with a message naming the key.
    pub fn validate(&self) -> Result<()> {
        let m = &self.material;
        positive("material.grain_density_kg_m3", m.grain_density_kg_m3)?;
        positive("material.youngs_modulus_Pa", m.youngs_modulus_Pa)?;
        within("material.poisson_ratio", m.poisson_ratio, -1.0, 0.5, true, true)?;
        positive("material.surface_energy_J_m2", m.surface_energy_J_m2)?;
        non_negative("material.critical_rolling_displacement_m", m.critical_rolling_displacement_m)?;
        positive("material.specific_heat_J_kg_K", m.specific_heat_J_kg_K)?;
        non_negative("material.conductivity_W_m_K", m.conductivity_W_m_K)?;
        positive("material.boiling_temperature_K", m.boiling_temperature_K)?;
        within("material.condensation_coefficient", m.condensation_coefficient, 0.0, 1.0, false, false)?;
        positive("material.atomic_mass_u", m.atomic_mass_u)?;
        positive("material.heat_of_ablation_J_kg", m.heat_of_ablation_J_kg)?;
        within("material.emissivity", m.emissivity, 0.0, 1.0, true, false)?;

        let a = &self.aggregate;
        positive("aggregate.mass_kg", a.mass_kg)?;
        if !(a.porosity.is_finite() && a.porosity >= super::sections::MIN_POROSITY && a.porosity < 1.0) {
            return Err(Error::value(
                "aggregate.porosity",
                num(a.porosity),
                &format!(
                    "must lie in [{}, 1): the builder's sequential packing of touching grains (Sect. 2.3) reaches no denser aggregate",
                    super::sections::MIN_POROSITY
                ),
            ));
        }
        positive("aggregate.grain_mass_min_kg", a.grain_mass_min_kg)?;
        positive("aggregate.grain_mass_max_kg", a.grain_mass_max_kg)?;
        if a.grain_mass_min_kg >= a.grain_mass_max_kg {
            return Err(Error::value(
                "aggregate.grain_mass_min_kg",
                num(a.grain_mass_min_kg),
                &format!("must be < aggregate.grain_mass_max_kg = {}", num(a.grain_mass_max_kg)),
            ));
        }
        // With 0 < m_l < m_u every finite s gives a normalisable f(m) = m^-s; only
        // a non-finite index (or one so large that m^(1-s) overflows) has none.
        let s = a.power_law_index;
        let norm = super::sections::power_law_norm(a.grain_mass_min_kg, a.grain_mass_max_kg, s);
        if !s.is_finite() || !norm.is_finite() || norm <= 0.0 {
            return Err(Error::value(
                "aggregate.power_law_index",
                num(s),
                "must be finite and give a normalisable m^-s on [grain_mass_min_kg, grain_mass_max_kg] \
                 (|s| up to about 30 for these masses)",
            ));
        }
        match a.mass_distribution {
            MassDistribution::Gaussian => {
                positive("aggregate.gaussian_sd_kg", a.gaussian_sd_kg)?;
                within(
                    "aggregate.gaussian_mean_kg",
                    a.gaussian_mean_kg,
                    a.grain_mass_min_kg - 3.0 * a.gaussian_sd_kg,
                    a.grain_mass_max_kg + 3.0 * a.gaussian_sd_kg,
                    false,
                    false,
                )?;
            }
            MassDistribution::Constant => positive("aggregate.constant_grain_mass_kg", a.constant_grain_mass_kg)?,
            MassDistribution::PowerLaw => {}
        }
        if a.mass_kg < a.grain_mass_max_kg.max(a.constant_grain_mass_kg) {
            return Err(Error::value("aggregate.mass_kg", num(a.mass_kg), "must be at least one grain mass (aggregate.grain_mass_max_kg)"));
        }
        within("aggregate.porosity_tolerance", a.porosity_tolerance, 0.0, 0.1, true, false)?;
        if a.max_builds == 0 {
            return Err(Error::value("aggregate.max_builds", a.max_builds, "must be >= 1"));
        }
        let grains = super::sections::estimated_grains(a);
        if grains > a.max_grains as f64 {
            return Err(Error::value(
                "aggregate.mass_kg",
                num(a.mass_kg),
                &format!(
                    "gives about {:.2e} grains (mean grain mass {} kg), about {:.1} GB for stage 1 alone; \
                     aggregate.max_grains = {} allows at most {} kg: raise aggregate.max_grains to build it",
                    grains,
                    num(super::sections::mean_grain_mass(a)),
                    grains * super::sections::BUILD_BYTES_PER_GRAIN / 1e9,
                    a.max_grains,
                    num(a.max_grains as f64 * super::sections::mean_grain_mass(a))
                ),
            ));
        }
        if !(16..=8192).contains(&a.picture_size_px) {
            return Err(Error::value("aggregate.picture_size_px", a.picture_size_px, "must lie in [16, 8192]"));
        }

        let at = &self.atmosphere;
        if crate::time::parse_utc(&at.date_utc).is_none() {
            return Err(Error::value(
                "atmosphere.date_utc",
                format!("\"{}\"", at.date_utc),
                "must be an RFC 3339 UTC time such as \"2005-10-08T16:05:00Z\"",
            ));
        }
        within("atmosphere.latitude_deg", at.latitude_deg, -90.0, 90.0, false, false)?;
        within("atmosphere.longitude_deg", at.longitude_deg, -180.0, 360.0, false, false)?;
        positive("atmosphere.f107", at.f107)?;
        positive("atmosphere.f107a", at.f107a)?;
        within("atmosphere.ap", at.ap, 0.0, 400.0, false, false)?;

        let t = &self.trajectory;
        positive("trajectory.initial_height_m", t.initial_height_m)?;
        positive("trajectory.initial_speed_m_s", t.initial_speed_m_s)?;
        // nothing bound to the Sun meets the Earth faster than 72.8 km/s
        if t.initial_speed_m_s > MAX_METEOROID_SPEED_M_S {
            return Err(Error::value(
                "trajectory.initial_speed_m_s",
                num(t.initial_speed_m_s),
                &format!("must be at most {} m/s (72.8 km/s bounds a meteoroid bound to the Sun)", num(MAX_METEOROID_SPEED_M_S)),
            ));
        }
        within("trajectory.cos_zenith", t.cos_zenith, 0.0, 1.0, true, false)?;
        positive("trajectory.earth_radius_m", t.earth_radius_m)?;
        non_negative("trajectory.surface_gravity_m_s2", t.surface_gravity_m_s2)?;

        let f = &self.flow;
        positive("flow.drag_coefficient", f.drag_coefficient)?;
        non_negative("flow.heat_transfer_coefficient", f.heat_transfer_coefficient)?;
        positive("flow.domain_size_m", f.domain_size_m)?;
        positive("flow.front_distance_m", f.front_distance_m)?;
        if f.front_distance_m >= f.domain_size_m {
            return Err(Error::value(
                "flow.front_distance_m",
                num(f.front_distance_m),
                &format!("must be < flow.domain_size_m = {}", num(f.domain_size_m)),
            ));
        }
        if f.molecules == 0 {
            return Err(Error::value("flow.molecules", 0, "must be >= 1"));
        }
        if !(2..=4096).contains(&f.batches) {
            return Err(Error::value("flow.batches", f.batches, "must lie in [2, 4096]"));
        }
        if f.molecules < f.batches as u64 {
            return Err(Error::value("flow.molecules", f.molecules, &format!("must be at least flow.batches = {}", f.batches)));
        }
        if f.max_reflections == 0 {
            return Err(Error::value("flow.max_reflections", 0, "must be >= 1"));
        }
        if f.shadow_rays_per_grain == 0 {
            return Err(Error::value("flow.shadow_rays_per_grain", 0, "must be >= 1"));
        }
        positive("flow.auto_knudsen_threshold", f.auto_knudsen_threshold)?;
        if f.dsmc.molecules_in_domain == 0 {
            return Err(Error::value("flow.dsmc.molecules_in_domain", 0, "must be >= 1"));
        }
        positive("flow.dsmc.cells_per_mean_free_path", f.dsmc.cells_per_mean_free_path)?;
        non_negative("flow.dsmc.cells_per_body_size", f.dsmc.cells_per_body_size)?;
        if f.dsmc.max_cells_per_axis < 2 || f.dsmc.max_cells_per_axis > 1024 {
            return Err(Error::value("flow.dsmc.max_cells_per_axis", f.dsmc.max_cells_per_axis, "must lie in [2, 1024]"));
        }
        if f.dsmc.max_subcells_per_axis < 1 || f.dsmc.max_subcells_per_axis > 64 {
            return Err(Error::value("flow.dsmc.max_subcells_per_axis", f.dsmc.max_subcells_per_axis, "must lie in [1, 64]"));
        }
        positive("flow.dsmc.min_molecules_per_subcell", f.dsmc.min_molecules_per_subcell)?;
        within("flow.dsmc.time_step_fraction", f.dsmc.time_step_fraction, 0.0, 1.0, true, false)?;
        positive("flow.dsmc.transient_flow_times", f.dsmc.transient_flow_times)?;
        positive("flow.dsmc.sample_flow_times", f.dsmc.sample_flow_times)?;

        let r = &self.radiation;
        if r.rays_per_grain == 0 {
            return Err(Error::value("radiation.rays_per_grain", 0, "must be >= 1"));
        }
        non_negative("radiation.solar_constant_W_m2", r.solar_constant_W_m2)?;

        let d = &self.dem;
        positive("dem.time_step_s", d.time_step_s)?;
        non_negative("dem.dissipation_s", d.dissipation_s)?;
        non_negative("dem.tangential_damping_kg_s", d.tangential_damping_kg_s)?;
        non_negative("dem.roll_twist_damping_factor", d.roll_twist_damping_factor)?;
        if !(1..=8).contains(&d.damper_sweeps) {
            return Err(Error::value("dem.damper_sweeps", d.damper_sweeps, "must be 1 to 8"));
        }
        if !(1.0..=4.0).contains(&d.quiet_step_factor) {
            return Err(Error::value("dem.quiet_step_factor", num(d.quiet_step_factor), "must be a number from 1 to 4 (1: a fixed step)"));
        }
        if !(d.creep_step_factor == 1.0 || (d.quiet_step_factor..=32.0).contains(&d.creep_step_factor)) {
            return Err(Error::value(
                "dem.creep_step_factor",
                num(d.creep_step_factor),
                &format!("must be 1 (no creep step) or a number from dem.quiet_step_factor ({}) to 32", d.quiet_step_factor),
            ));
        }
        non_negative("dem.step_choice_window_s", d.step_choice_window_s)?;
        positive("dem.local_implicit_substep_s", d.local_implicit_substep_s)?;

        if let Some(t0) = self.thermal.initial_temperature_K {
            positive("thermal.initial_temperature_K", t0)?;
        }

        let c = &self.coupling;
        positive("coupling.displacement_std_threshold_m", c.displacement_std_threshold_m)?;
        positive("coupling.density_change", c.density_change)?;
        positive("coupling.speed_change", c.speed_change)?;
        positive("coupling.temperature_change", c.temperature_change)?;
        positive("coupling.rotation_angle_deg", c.rotation_angle_deg)?;
        within("coupling.flow_reuse_angle_deg", c.flow_reuse_angle_deg, 0.0, 90.0, false, false)?;
        positive("coupling.flow_reuse_deformation_m", c.flow_reuse_deformation_m)?;
        positive("coupling.transient_step_s", c.transient_step_s)?;
        positive("coupling.rigid_creep_speed_m_s", c.rigid_creep_speed_m_s)?;
        positive("coupling.rigid_max_interval_s", c.rigid_max_interval_s)?;
        if let Some(d) = c.rigid_max_deformation_m {
            // inf: the growth test off
            if d.is_nan() || d <= 0.0 {
                return Err(Error::value(
                    "coupling.rigid_max_deformation_m",
                    num(d),
                    "must be a number > 0 (inf turns the growth test off)",
                ));
            }
        }
        within("coupling.rigid_max_yielding_fraction", c.rigid_max_yielding_fraction, 0.0, 1.0, true, true)?;
        positive("coupling.view_factor_deformation_m", c.view_factor_deformation_m)?;
        non_negative("coupling.dem_boundary_interval_s", c.dem_boundary_interval_s)?;
        if c.partial_rigid_min_clump_grains < 2 {
            return Err(Error::value(
                "coupling.partial_rigid_min_clump_grains",
                c.partial_rigid_min_clump_grains,
                "must be an integer >= 2",
            ));
        }
        let f = c.partial_rigid_load_change;
        if !(0.0..=1.0).contains(&f) {
            return Err(Error::value("coupling.partial_rigid_load_change", f, "must be in [0, 1]"));
        }
        if c.dem_steps_per_transient_step == 0 {
            return Err(Error::value("coupling.dem_steps_per_transient_step", "0", "must be an integer >= 1"));
        }
        positive("coupling.rigid_probe_time_step_s", c.rigid_probe_time_step_s)?;
        if c.rigid_probe_steps < 10 {
            return Err(Error::value("coupling.rigid_probe_steps", c.rigid_probe_steps, "must be an integer >= 10"));
        }
        positive("thermal.tolerance", self.thermal.tolerance)?;
        positive("thermal.step_s", self.thermal.step_s)?;
        if self.thermal.max_sweeps == 0 {
            return Err(Error::value("thermal.max_sweeps", "0", "must be an integer >= 1"));
        }

        let e = &self.entry;
        positive("entry.breakup_height_m", e.breakup_height_m)?;
        non_negative("entry.min_height_m", e.min_height_m)?;
        if e.min_height_m >= self.trajectory.initial_height_m {
            return Err(Error::value(
                "entry.min_height_m",
                num(e.min_height_m),
                &format!("must be below trajectory.initial_height_m = {}", num(self.trajectory.initial_height_m)),
            ));
        }
        positive("entry.snapshot_interval_s", e.snapshot_interval_s)?;
        positive("entry.porosity_interval_s", e.porosity_interval_s)?;
        non_negative("entry.checkpoint_interval_s", e.checkpoint_interval_s)?;
        if let Some(t) = e.max_dem_time_s {
            non_negative("entry.max_dem_time_s", t)?;
        }
        if e.breakup_height_m > self.trajectory.initial_height_m {
            return Err(Error::value(
                "entry.breakup_height_m",
                num(e.breakup_height_m),
                &format!("must not exceed trajectory.initial_height_m = {}", num(self.trajectory.initial_height_m)),
            ));
        }

        let ab = &self.ablation;
        if e.mode == super::EntryMode::InstantBreakup && e.breakup_height_m <= ab.min_height_m {
            return Err(Error::value(
                "entry.breakup_height_m",
                num(e.breakup_height_m),
                &format!("must be above ablation.min_height_m = {} (the grains would end where they are released)", num(ab.min_height_m)),
            ));
        }
        if let Some(l) = ab.heat_of_ablation_J_kg {
            positive("ablation.heat_of_ablation_J_kg", l)?;
        }
        within("ablation.luminous_efficiency", ab.luminous_efficiency, 0.0, 1.0, true, false)?;
        within("ablation.rtol", ab.rtol, 1e-12, 1e-2, false, false)?;
        positive("ablation.output_interval_s", ab.output_interval_s)?;
        within("ablation.final_mass_fraction", ab.final_mass_fraction, 0.0, 1.0, true, true)?;
        non_negative("ablation.min_height_m", ab.min_height_m)?;
        positive("ablation.max_time_s", ab.max_time_s)?;
        non_negative("ablation.min_speed_m_s", ab.min_speed_m_s)?;
        within("ablation.end_luminosity_fraction", ab.end_luminosity_fraction, 0.0, 1.0, false, true)?;
        if ab.max_time_s / ab.output_interval_s > 1e7 {
            return Err(Error::value(
                "ablation.output_interval_s",
                num(ab.output_interval_s),
                "gives more than 1e7 output times within ablation.max_time_s",
            ));
        }

        let p = &self.products;
        positive("products.zero_magnitude_power_W", p.zero_magnitude_power_W)?;
        positive("products.deceleration_reference_height_m", p.deceleration_reference_height_m)?;
        positive("products.thi_height_bin_m", p.thi_height_bin_m)?;
        positive("products.trail_bin_m", p.trail_bin_m)?;
        for h in &p.trail_heights_m {
            positive("products.trail_heights_m", *h)?;
        }
        within("products.wake_light_fraction", p.wake_light_fraction, 0.0, 1.0, true, false)?;
        for (k, v) in [("products.plot_width_px", p.plot_width_px), ("products.plot_height_px", p.plot_height_px)] {
            if !(100..=8192).contains(&v) {
                return Err(Error::value(k, v, "must lie in [100, 8192]"));
            }
        }

        let f = &self.fit;
        positive("fit.heat_of_ablation_min_J_kg", f.heat_of_ablation_min_J_kg)?;
        positive("fit.heat_of_ablation_max_J_kg", f.heat_of_ablation_max_J_kg)?;
        if f.heat_of_ablation_min_J_kg >= f.heat_of_ablation_max_J_kg {
            return Err(Error::value(
                "fit.heat_of_ablation_min_J_kg",
                num(f.heat_of_ablation_min_J_kg),
                &format!("must be < fit.heat_of_ablation_max_J_kg = {}", num(f.heat_of_ablation_max_J_kg)),
            ));
        }
        if let Some(l) = f.initial_heat_of_ablation_J_kg {
            within("fit.initial_heat_of_ablation_J_kg", l, f.heat_of_ablation_min_J_kg, f.heat_of_ablation_max_J_kg, false, false)?;
        }
        within("fit.relative_tolerance", f.relative_tolerance, 1e-8, 0.5, false, false)?;
        if f.min_overlap_points < 1 {
            return Err(Error::value("fit.min_overlap_points", f.min_overlap_points, "must be >= 1"));
        }
        if f.max_evaluations < 3 {
            return Err(Error::value("fit.max_evaluations", f.max_evaluations, "must be >= 3"));
        }
        Ok(())
    }
}

#[cfg(test)]
mod num_tests {
    use super::num;

    #[test]
    fn numbers_print_without_binary_noise() {
        assert_eq!(num(0.1 + 0.2), "0.3");
        assert_eq!(num(1e-5 * (1.0 - 1e-16)), "1e-5");
        assert_eq!(num(2.5e-5 + 2.5e-5), "5e-5");
        assert_eq!(num(54e9), "5.4e10");
        assert_eq!(num(0.9), "0.9");
        assert_eq!(num(120000.0), "120000");
        assert_eq!(num(-3.25e-7), "-3.25e-7");
        assert_eq!(num(f64::NAN), "NaN");
        assert_eq!(num(0.0), "0");
    }
}
