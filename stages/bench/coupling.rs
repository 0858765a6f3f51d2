//! `dustball-bench`: coupling.
#![allow(clippy::too_many_arguments)]

use dustball::cli::exit_on_error;
#[allow(unused_imports)]
use std::time::Instant;

pub fn coupling_bench(cfg: &dustball::Config, run_dir: &std::path::Path, factors: &[f64]) {
    use dustball::entry::coupled::{self, Setup, State};
    let agg = exit_on_error(dustball::aggregate::read_aggregate(&run_dir.join("aggregate.parquet")));
    let air = exit_on_error(dustball::atmosphere::AtmosphereTable::new(&cfg.atmosphere));
    let r_mean = agg.radius.iter().sum::<f64>() / agg.radius.len() as f64;
    let mut rows = vec![];
    for &f in factors {
        let mut c = cfg.clone();
        let k = &mut c.coupling;
        k.displacement_std_threshold_m *= f;
        k.density_change *= f;
        k.speed_change *= f;
        k.temperature_change *= f;
        k.view_factor_deformation_m *= f;
        k.rotation_angle_deg *= f;
        let setup = exit_on_error(Setup::new(&c, r_mean));
        let mut s = State::start(&c, &agg);
        let t = Instant::now();
        exit_on_error(coupled::run(&setup, &mut s, &mut |_| Ok(()), &mut |_| {}, &mut |_, _| Ok(())));
        let wall = t.elapsed().as_secs_f64();
        let onset = s.record.history.iter().find(|r| !r.rigid).map(|r| r.height_m).unwrap_or(f64::NAN);
        let end = s.record.history.last().map(|r| r.height_m).unwrap_or(f64::NAN);
        let tracks = exit_on_error(dustball::ablation::simulate(&c, &s.record.separated, &air, &|| {}));
        let lc = dustball::products::lightcurve(&c, &tracks);
        rows.push((
            f,
            wall,
            s.counts.flow_solutions,
            s.counts.rescalings,
            onset,
            end,
            lc,
            s.record.history.last().map(|r| r.rotation_frequency_Hz).unwrap_or(0.0),
        ));
    }
    println!("| factor | wall (s) | flow solutions | rescalings | DEM onset height (km) | hand-over height (km) | rotation at hand-over (Hz) | peak (mag) at (km) | max abs. mag. difference from factor {} |", factors[0]);
    println!("|---|---|---|---|---|---|---|---|---|");
    let reference = rows[0].6.clone();
    for (f, wall, sol, resc, onset, end, lc, rot) in &rows {
        let (ph, pm) = lc.peak().unwrap_or((f64::NAN, f64::NAN));
        // compare magnitudes at the reference's heights where both are brighter than +8
        let mut dmax: f64 = 0.0;
        for (i, &h) in reference.height_m.iter().enumerate() {
            if reference.abs_mag[i] < 8.0 {
                if let Some(m) = lc.magnitude_at_height(h) {
                    dmax = dmax.max((m - reference.abs_mag[i]).abs());
                }
            }
        }
        println!(
            "| {f} | {wall:.1} | {sol} | {resc} | {:.3} | {:.3} | {rot:.2} | {pm:.2} at {:.2} | {dmax:.3} |",
            onset / 1e3,
            end / 1e3,
            ph / 1e3
        );
    }
}
