//! `dustball-tools compression-figure`: an aggregate before and after a
//! deformation, like the paper's Fig. 3a/3b (issue 18).

use dustball::cli::exit_on_error;
use dustball::geometry::rigid_fit::rigid_fit;
use dustball::io::schema::{AGGREGATE, SEPARATED};
use dustball::io::{read_table, TableData};
use dustball::plot::entry::{before_after, AggregateView};
use std::collections::HashMap;
use std::path::{Path, PathBuf};

fn grains(t: &TableData) -> (Vec<u32>, Vec<[f64; 3]>, Vec<f64>, Vec<f64>) {
    let (x, y, z) = (t.f64("x_m"), t.f64("y_m"), t.f64("z_m"));
    (t.u32("grain_id").to_vec(), (0..t.rows).map(|i| [x[i], y[i], z[i]]).collect(), t.f64("radius_m").to_vec(), t.f64("mass_kg").to_vec())
}

/// `before`: an aggregate.parquet (the aggregate's frame, flow +x); `after`:
/// the separated.parquet of a run that kept those grains (Earth-fixed). The
/// after state is mapped into the before state's frame by the best rigid
/// motion of the grains both hold (Kabsch, mass weights), so the picture and
/// the printed numbers show only the deformation.
pub fn compression_figure(before: &Path, after: &Path, caption_before: &str, caption_after: &str, out: PathBuf) {
    let (ida, xa, ra, ma) = grains(&exit_on_error(read_table(before, &AGGREGATE)));
    let (idb, xb, rb, _) = grains(&exit_on_error(read_table(after, &SEPARATED)));
    let at: HashMap<u32, usize> = ida.iter().enumerate().map(|(k, &i)| (i, k)).collect();
    let shared: Vec<(usize, usize)> = idb.iter().enumerate().filter_map(|(k, i)| at.get(i).map(|&j| (j, k))).collect();
    let fit = rigid_fit(
        &shared.iter().map(|&(j, _)| xa[j]).collect::<Vec<_>>(),
        &shared.iter().map(|&(_, k)| xb[k]).collect::<Vec<_>>(),
        &shared.iter().map(|&(j, _)| ma[j]).collect::<Vec<_>>(),
    );
    let Some(fit) = fit else {
        eprintln!("error: {} and {} share {} grains; a rigid fit needs at least 3", before.display(), after.display(), shared.len());
        std::process::exit(2);
    };
    let xb_in_a: Vec<[f64; 3]> = xb.iter().map(|p| fit.to_a(*p)).collect();
    let pa = dustball::entry::coupled::measure::porosity(&xa, &ra);
    let pb = dustball::entry::coupled::measure::porosity(&xb_in_a, &rb);
    exit_on_error(before_after(
        &out,
        "The aggregate before and after (x-z projection, the same scale)",
        &[
            AggregateView { centres: &xa, radii: &ra, caption: &format!("{caption_before}: porosity {pa:.4}") },
            AggregateView { centres: &xb_in_a, radii: &rb, caption: &format!("{caption_after}: porosity {pb:.4}") },
        ],
        700,
    ));
    println!(
        "{{\"grains_before\":{},\"grains_after\":{},\"grains_shared\":{},\"porosity_before\":{pa},\"porosity_after\":{pb},\
         \"rms_non_rigid_displacement_m\":{},\"figure\":\"{}\"}}",
        xa.len(),
        xb.len(),
        shared.len(),
        fit.rms_residual,
        out.display()
    );
}
