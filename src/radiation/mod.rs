//! Radiation between the grains (Sect. 2.4.2): view factors F_{i→j} by Monte
//! Carlo rays, and the radiative heat flux of Eq. 11.
//!
//! Rays start at points uniform on grain i's surface with cosine-law
//! (diffuse) directions about its normal; F_{i→j} is the fraction of all rays
//! whose first hit is grain j, `escape` the fraction that leave. A point buried
//! inside a neighbour (the cap of a contact overlap) is not a radiating surface:
//! its ray is counted in `buried` and goes nowhere, so that
//! Σ_j F_{i→j} + escape + buried = 1 and A_i F_{i→j} is the exchange of i's
//! exposed surface — reciprocity A_i F_{i→j} = A_j F_{j→i} holds for the union
//! of spheres (docs/model.md). The view factors depend only on the relative
//! positions: they are invariant while the aggregate moves rigidly.

use crate::constants::STEFAN_BOLTZMANN;
use crate::flow::maxwell::{cosine_direction, uniform_direction};
use crate::geometry::grid::SphereGrid;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;

/// Sparse view factors, row i holding the F_{i→j} > 0 sorted by j.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct ViewFactors {
    pub rays_per_grain: u64,
    pub row_start: Vec<usize>,
    pub to: Vec<u32>,
    pub value: Vec<f64>,
    /// Fraction of each grain's rays that escape to the environment.
    pub escape: Vec<f64>,
    /// Fraction of each grain's surface buried in its neighbours.
    pub buried: Vec<f64>,
    pub wall_time_s: f64,
}

impl ViewFactors {
    pub fn len(&self) -> usize {
        self.escape.len()
    }

    pub fn is_empty(&self) -> bool {
        self.escape.is_empty()
    }

    /// Row i: (j, F_{i→j}).
    pub fn row(&self, i: usize) -> impl Iterator<Item = (u32, f64)> + '_ {
        let (a, b) = (self.row_start[i], self.row_start[i + 1]);
        self.to[a..b].iter().copied().zip(self.value[a..b].iter().copied())
    }

    /// F_{i→j} (0 when absent).
    pub fn get(&self, i: usize, j: u32) -> f64 {
        let (a, b) = (self.row_start[i], self.row_start[i + 1]);
        match self.to[a..b].binary_search(&j) {
            Ok(k) => self.value[a + k],
            Err(_) => 0.0,
        }
    }

    /// One binomial standard error of an estimated view factor F.
    pub fn error(&self, f: f64) -> f64 {
        (f * (1.0 - f) / self.rays_per_grain as f64).max(0.0).sqrt()
    }

    pub fn nonzeros(&self) -> usize {
        self.to.len()
    }
}

/// View factors between all spheres of the grid with `rays_per_grain` rays
/// each; grain i draws from the random stream (seed, i), so the result does not
/// depend on the thread count.
pub fn view_factors(grid: &SphereGrid, rays_per_grain: u64, seed: u64) -> ViewFactors {
    let start = std::time::Instant::now();
    let rays = rays_per_grain.max(1);
    // trace the grains in spatial order (cache), store the rows by index
    let order = grid.spatial_order();
    let mut rows: Vec<(Vec<(u32, f64)>, f64, f64)> = vec![(Vec::new(), 0.0, 0.0); grid.len()];
    let computed: Vec<(Vec<(u32, f64)>, f64, f64)> = order
        .par_iter()
        .map_init(
            // per-thread scratch: a hit counter per grain and the grains touched
            || (vec![0u32; grid.len()], Vec::<u32>::new()),
            |(count, touched), &i| {
                let mut rng = ChaCha8Rng::seed_from_u64(seed);
                rng.set_stream(i as u64);
                let c = grid.centre(i);
                let r = grid.radius(i);
                let (mut buried, mut hits) = (0u64, 0u64);
                for _ in 0..rays {
                    let n = uniform_direction(&mut rng);
                    let o = [c[0] + r * n[0], c[1] + r * n[1], c[2] + r * n[2]];
                    let d = cosine_direction(n, &mut rng);
                    if grid.buried_in(o, i).is_some() {
                        buried += 1;
                        continue;
                    }
                    if let Some(h) = grid.first_hit(o, d, i) {
                        let k = &mut count[h.sphere as usize];
                        if *k == 0 {
                            touched.push(h.sphere);
                        }
                        *k += 1;
                        hits += 1;
                    }
                }
                touched.sort_unstable();
                let row = touched
                    .iter()
                    .map(|&j| {
                        let f = count[j as usize] as f64 / rays as f64;
                        count[j as usize] = 0;
                        (j, f)
                    })
                    .collect();
                touched.clear();
                let escape = (rays - buried - hits) as f64 / rays as f64;
                (row, escape, buried as f64 / rays as f64)
            },
        )
        .collect();
    for (&i, r) in order.iter().zip(computed) {
        rows[i as usize] = r;
    }
    let mut row_start = Vec::with_capacity(rows.len() + 1);
    let mut to = Vec::new();
    let mut value = Vec::new();
    let mut escape = Vec::with_capacity(rows.len());
    let mut buried = Vec::with_capacity(rows.len());
    row_start.push(0);
    for (row, e, b) in rows {
        buried.push(b);
        for (j, f) in row {
            to.push(j);
            value.push(f);
        }
        row_start.push(to.len());
        escape.push(e);
    }
    ViewFactors { rays_per_grain: rays, row_start, to, value, escape, buried, wall_time_s: start.elapsed().as_secs_f64() }
}

/// Net radiative heat flux into each grain (W), Eq. 11 in its physically
/// consistent reading (docs/model.md):
/// q_i = σε [ Σ_j A_j F_{j→i} T_j⁴ + A_i e_i T_env⁴ − A_i (1 − b_i) T_i⁴ ],
/// e_i = 1 − Σ_j F_{i→j} − b_i the escape fraction (the environment term is
/// weighted by grain i's own area: Eq. 11's "1 − Σ_j A_j F_{i→j}" is not
/// dimensionally an area) and b_i the buried fraction (only the exposed
/// surface radiates). The exchange between grains uses the estimated F_{j→i}
/// themselves (not reciprocity), so what one grain emits towards another is
/// exactly what that one receives: the grains' sum is the exchange with the
/// environment alone.
pub fn radiative_heat(
    vf: &ViewFactors,
    area_m2: &[f64],
    temperature_K: &[f64],
    emissivity: f64,
    environment_temperature_K: f64,
) -> Vec<f64> {
    let n = vf.len();
    let se = STEFAN_BOLTZMANN * emissivity;
    let t4_env = environment_temperature_K.powi(4);
    let mut q: Vec<f64> =
        (0..n).map(|i| se * area_m2[i] * (vf.escape[i] * t4_env - (1.0 - vf.buried[i]) * temperature_K[i].powi(4))).collect();
    for i in 0..n {
        let emitted = se * area_m2[i] * temperature_K[i].powi(4);
        for (j, f) in vf.row(i) {
            q[j as usize] += emitted * f;
        }
    }
    q
}
