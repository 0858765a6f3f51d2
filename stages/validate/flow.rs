//! `dustball-validate`: flow-validation.
#![allow(clippy::too_many_arguments)]

use dustball::cli::exit_on_error;
#[allow(unused_imports)]
use std::time::Instant;

pub fn flow_validation() {
    use dustball::flow::analytic::sphere_loads;
    use dustball::flow::{free_molecular::FreeMolecular, FreeStream};
    use dustball::geometry::grid::SphereGrid;
    let fm = |m: u64, seed: u64| FreeMolecular { molecules: m, batches: 32, seed, max_reflections: 10_000 };
    let r = 25e-6;
    let one = SphereGrid::new(&[[0.0; 3]], &[r]);
    println!("One sphere, r = 25 µm, N2, T∞ = 500 K, 4e6 molecules (32 batches), against the closed forms:");
    println!();
    println!("| s | T_w (K) | C_D exact | C_D Monte Carlo (1σ) | deviation | C_H exact | C_H Monte Carlo (1σ) | deviation |");
    println!("|---|---|---|---|---|---|---|---|");
    for s in [1.0, 5.0, 30.0] {
        for tw in [300.0, 1500.0] {
            let fs = FreeStream::with_speed_ratio(s, 1e19, 500.0);
            let sol = exit_on_error(fm(4_000_000, 21).solve(&one, &[tw], &fs));
            let (d, q) = sphere_loads(&fs, r, tw);
            let (kd, kq) = (fs.dynamic_pressure() * std::f64::consts::PI * r * r, fs.energy_flux() * std::f64::consts::PI * r * r);
            println!(
                "| {s} | {tw} | {:.5} | {:.5} ± {:.5} | {:+.3}% | {:.5} | {:.5} ± {:.5} | {:+.3}% |",
                d / kd,
                sol.total_force_N[0] / kd,
                sol.total_force_err_N[0] / kd,
                100.0 * (sol.total_force_N[0] / d - 1.0),
                q / kq,
                sol.total_heat_W / kq,
                sol.total_heat_err_W / kq,
                100.0 * (sol.total_heat_W / q - 1.0)
            );
        }
    }
    println!();
    println!("Statistical error against N (s = 5, T_w = 300 K):");
    println!();
    println!("| molecules | drag rel. error (1σ) | × √N | heat rel. error (1σ) | × √N |");
    println!("|---|---|---|---|---|");
    let fs = FreeStream::with_speed_ratio(5.0, 1e19, 500.0);
    for m in [31_250u64, 125_000, 500_000, 2_000_000, 8_000_000] {
        let sol = exit_on_error(fm(m, 4).solve(&one, &[300.0], &fs));
        let (ed, eq) = (sol.total_force_err_N[0] / sol.total_force_N[0], sol.total_heat_err_W / sol.total_heat_W);
        let rt = (sol.molecules as f64).sqrt();
        println!("| {} | {:.4}% | {:.3} | {:.4}% | {:.3} |", sol.molecules, 100.0 * ed, ed * rt, 100.0 * eq, eq * rt);
    }
    println!();
    println!("Two equal spheres (r = 25 µm) in line along the flow, T∞ = 200 K, T_w = 300 K, 2e6 molecules: drag of each over the isolated sphere's:");
    println!();
    println!("| gap (diameters) | s = 5: front | s = 5: rear | s = 30: front | s = 30: rear |");
    println!("|---|---|---|---|---|");
    for gap in [0.0, 1.0, 2.0, 3.0, 5.0, 7.0, 10.0] {
        let dx = 2.0 * r * (1.0 + gap);
        let grid = SphereGrid::new(&[[0.0; 3], [dx, 0.0, 0.0]], &[r, r]);
        let mut cells = vec![];
        for s in [5.0, 30.0] {
            let fs = FreeStream::with_speed_ratio(s, 1e19, 200.0);
            let (iso, _) = sphere_loads(&fs, r, 300.0);
            let sol = exit_on_error(fm(2_000_000, 6).solve(&grid, &[300.0, 300.0], &fs));
            cells.push(format!(
                "{:.4} ± {:.4} | {:.4} ± {:.4}",
                sol.force_N[0][0] / iso,
                sol.force_err_N[0][0] / iso,
                sol.force_N[1][0] / iso,
                sol.force_err_N[1][0] / iso
            ));
        }
        println!("| {gap} | {} | {} |", cells[0], cells[1]);
    }
    println!();
    println!(
        "View factor from a small sphere (r = 1e-3 R) to a sphere of radius R at centre distance d, 1e6 rays: exact (1 − √(1 − (R/d)²))/2:"
    );
    println!();
    println!("| R/d | exact | Monte Carlo (1σ) | deviation / σ |");
    println!("|---|---|---|---|");
    for d in [1.2, 2.0, 5.0] {
        let grid = SphereGrid::new(&[[0.0; 3], [d, 0.0, 0.0]], &[1e-3, 1.0]);
        let vf = dustball::radiation::view_factors(&grid, 1_000_000, 4);
        let f = vf.get(0, 1);
        let exact = 0.5 * (1.0 - (1.0 - 1.0 / (d * d)).sqrt());
        println!("| {:.3} | {exact:.5} | {f:.5} ± {:.5} | {:+.2} |", 1.0 / d, vf.error(exact), (f - exact) / vf.error(exact));
    }
}
