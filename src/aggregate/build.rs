//! The meteoroid building procedure of Sect. 2.3.
//!
//! One build: grains drawn from the mass distribution are attached, one at a
//! time, to the grain nearest a uniformly random point of a sphere of radius
//! r_s, in a random direction, at the equilibrium overlap of Eq. 6; a grain
//! that would overlap one other grain is moved onto the circle where it has the
//! equilibrium overlap with both; one that would overlap more is tried again in
//! another direction. Porosity is measured by the convex hull of the grains at
//! fixed fractions of the target mass; once the aggregate spans the meteoroid's
//! volume and its porosity is too low, grains are removed (never one whose
//! removal splits the meteoroid). The sampling radius r_s is calibrated over
//! whole builds so that the finished hull matches Eq. 9 (docs/model.md).

use super::mass::{grain_radius, meteoroid_radius, sample_mass};
use crate::config::Config;
use crate::dem::contact::{effective_modulus, equilibrium_overlap, reduced_radius};
use crate::error::{Error, Result};
use crate::geometry::hull::sphere_union_hull_volume;
use crate::geometry::vec3::{distance, norm};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rstar::primitives::GeomWithData;
use rstar::RTree;
use std::f64::consts::PI;

type Node = GeomWithData<[f64; 3], u32>;

/// Directions per grain used for porosity during the build and at the end.
const HULL_DIRECTIONS_BUILD: usize = 42;
pub use crate::config::MIN_POROSITY;
const HULL_DIRECTIONS_FINAL: usize = 100;
/// Fractions of the target mass at which the porosity is checked.
const CHECKS: &[f64] = &[0.5, 0.6, 0.7, 0.8, 0.85, 0.9, 0.93, 0.96, 0.98, 0.99];

/// A finished aggregate, centred on its centre of mass.
#[derive(Debug, Clone, PartialEq)]
pub struct Aggregate {
    pub position: Vec<[f64; 3]>,
    pub radius: Vec<f64>,
    pub mass: Vec<f64>,
    /// Bonded partners of each grain.
    pub bonds: Vec<Vec<u32>>,
    /// Porosity by the convex hull of the grains.
    pub porosity: f64,
    /// Convex-hull volume (m³).
    pub hull_volume_m3: f64,
    /// Sampling radius r_s of the accepted build (m).
    pub sampling_radius_m: f64,
    /// Number of whole builds the calibration used.
    pub builds: u32,
    /// Grains removed by the porosity rule in the accepted build.
    pub removed: u32,
}

impl Aggregate {
    pub fn len(&self) -> usize {
        self.position.len()
    }
    pub fn is_empty(&self) -> bool {
        self.position.is_empty()
    }
    pub fn total_mass(&self) -> f64 {
        self.mass.iter().sum()
    }
}

/// Progress callback: (build number, grains so far).
pub type Progress<'a> = &'a dyn Fn(u32, usize);

/// Builds the aggregate of `[aggregate]` and `[material]`, calibrating the
/// sampling radius until the porosity is within `aggregate.porosity_tolerance`.
pub fn build(cfg: &Config, progress: Progress) -> Result<Aggregate> {
    let a = &cfg.aggregate;
    let rho = cfg.material.grain_density_kg_m3;
    let r_met = meteoroid_radius(a.mass_kg, rho, a.porosity);
    // first guess: the ball of Eq. 9 (measured: porosity 0.8975 for draconid96)
    let mut r_s = r_met;
    let mut best: Option<Aggregate> = None;
    for b in 1..=a.max_builds {
        let mut agg = build_once(cfg, r_s, &|n| progress(b, n))?;
        agg.builds = b;
        let err = agg.porosity - a.porosity;
        let done = err.abs() <= a.porosity_tolerance;
        // hull volume the target porosity asks for, for the grains we have
        let v_solid: f64 = agg.mass.iter().sum::<f64>() / rho;
        let r_target = (3.0 * v_solid / (1.0 - a.porosity) / (4.0 * PI)).cbrt();
        let r_eff = (3.0 * agg.hull_volume_m3 / (4.0 * PI)).cbrt();
        let protrusion = r_eff - r_s;
        let better = best.as_ref().map(|x| err.abs() < (x.porosity - a.porosity).abs()).unwrap_or(true);
        if better {
            best = Some(agg);
        }
        if done {
            break;
        }
        r_s = (r_target - protrusion).max(0.1 * r_met);
    }
    let agg = best.expect("at least one build");
    if (agg.porosity - a.porosity).abs() > a.porosity_tolerance {
        return Err(Error::value(
            "aggregate.porosity",
            a.porosity,
            &format!(
                "could not be reached within aggregate.porosity_tolerance = {} in aggregate.max_builds = {} builds \
                 (best {:.4}); with so few or such large grains the hull is coarse: raise the tolerance or the mass",
                a.porosity_tolerance, a.max_builds, agg.porosity
            ),
        ));
    }
    Ok(agg)
}

struct Builder<'a> {
    cfg: &'a Config,
    rng: ChaCha8Rng,
    tree: RTree<Node>,
    pos: Vec<[f64; 3]>,
    radius: Vec<f64>,
    mass: Vec<f64>,
    bonds: Vec<Vec<u32>>,
    alive: Vec<bool>,
    total_mass: f64,
    solid_volume: f64,
    r_max: f64,
    e_eff: f64,
    removed: u32,
}

fn dist(a: &[f64; 3], b: &[f64; 3]) -> f64 {
    distance(*a, *b)
}

fn random_unit<R: rand::Rng>(rng: &mut R) -> [f64; 3] {
    let z: f64 = 2.0 * rng.random::<f64>() - 1.0;
    let phi: f64 = 2.0 * PI * rng.random::<f64>();
    let s = (1.0 - z * z).sqrt();
    [s * phi.cos(), s * phi.sin(), z]
}

fn random_in_ball<R: rand::Rng>(rng: &mut R, r: f64) -> [f64; 3] {
    let u = random_unit(rng);
    let s = r * rng.random::<f64>().cbrt();
    [u[0] * s, u[1] * s, u[2] * s]
}

impl<'a> Builder<'a> {
    fn contact_distance(&self, i: usize, r_new: f64) -> f64 {
        let ri = self.radius[i];
        let rr = reduced_radius(ri, r_new);
        ri + r_new - equilibrium_overlap(self.cfg.material.surface_energy_J_m2, self.e_eff, rr)
    }

    /// Alive grains (other than `skip`) whose sphere overlaps a new one at c.
    fn overlapping(&self, c: &[f64; 3], r_new: f64, skip: &[usize]) -> Vec<usize> {
        let reach = r_new + self.r_max;
        self.tree
            .locate_within_distance(*c, reach * reach)
            .map(|n| n.data as usize)
            .filter(|&j| !skip.contains(&j) && dist(c, &self.pos[j]) < self.radius[j] + r_new)
            .collect()
    }

    /// Position of a new grain attached to `parent` in direction `u`, with its partners.
    fn try_place(&self, parent: usize, r_new: f64, u: [f64; 3]) -> Option<([f64; 3], Vec<u32>)> {
        let cp = self.pos[parent];
        let d_p = self.contact_distance(parent, r_new);
        let c = [cp[0] + d_p * u[0], cp[1] + d_p * u[1], cp[2] + d_p * u[2]];
        let over = self.overlapping(&c, r_new, &[parent]);
        match over.len() {
            0 => Some((c, vec![parent as u32])),
            1 => {
                let j = over[0];
                let cj = self.pos[j];
                let d_j = self.contact_distance(j, r_new);
                let axis = [cj[0] - cp[0], cj[1] - cp[1], cj[2] - cp[2]];
                let dd = norm(axis);
                if dd >= d_p + d_j || dd <= (d_p - d_j).abs() {
                    return None;
                }
                let e = [axis[0] / dd, axis[1] / dd, axis[2] / dd];
                let along = (dd * dd + d_p * d_p - d_j * d_j) / (2.0 * dd);
                let h = (d_p * d_p - along * along).sqrt();
                // the point of the circle nearest the first proposal
                let w0 = [c[0] - cp[0], c[1] - cp[1], c[2] - cp[2]];
                let proj = w0[0] * e[0] + w0[1] * e[1] + w0[2] * e[2];
                let mut w = [w0[0] - proj * e[0], w0[1] - proj * e[1], w0[2] - proj * e[2]];
                let wn = norm(w);
                if wn < 1e-12 * d_p {
                    return None;
                }
                for x in &mut w {
                    *x /= wn;
                }
                let c2 = [cp[0] + along * e[0] + h * w[0], cp[1] + along * e[1] + h * w[1], cp[2] + along * e[2] + h * w[2]];
                if self.overlapping(&c2, r_new, &[parent, j]).is_empty() {
                    Some((c2, vec![parent as u32, j as u32]))
                } else {
                    None
                }
            }
            _ => None,
        }
    }

    fn insert(&mut self, c: [f64; 3], r: f64, m: f64, partners: Vec<u32>) {
        let id = self.pos.len() as u32;
        for &p in &partners {
            self.bonds[p as usize].push(id);
        }
        self.pos.push(c);
        self.radius.push(r);
        self.mass.push(m);
        self.bonds.push(partners);
        self.alive.push(true);
        self.tree.insert(Node::new(c, id));
        self.total_mass += m;
        self.solid_volume += m / self.cfg.material.grain_density_kg_m3;
        self.r_max = self.r_max.max(r);
    }

    /// True if removing grain i leaves its bonded partners connected.
    fn can_remove(&self, i: usize) -> bool {
        let nb = &self.bonds[i];
        if nb.len() <= 1 {
            return true;
        }
        let mut seen = std::collections::HashSet::new();
        let mut stack = vec![nb[0]];
        seen.insert(nb[0]);
        let mut missing: std::collections::HashSet<u32> = nb[1..].iter().cloned().collect();
        while let Some(x) = stack.pop() {
            missing.remove(&x);
            if missing.is_empty() {
                return true;
            }
            for &y in &self.bonds[x as usize] {
                if y as usize != i && seen.insert(y) {
                    stack.push(y);
                }
            }
        }
        false
    }

    fn remove(&mut self, i: usize) {
        for p in std::mem::take(&mut self.bonds[i]) {
            self.bonds[p as usize].retain(|&q| q as usize != i);
        }
        self.alive[i] = false;
        self.tree.remove(&Node::new(self.pos[i], i as u32));
        self.total_mass -= self.mass[i];
        self.solid_volume -= self.mass[i] / self.cfg.material.grain_density_kg_m3;
        self.removed += 1;
    }

    fn hull_volume(&self, directions: usize) -> f64 {
        let idx: Vec<usize> = (0..self.pos.len()).filter(|&i| self.alive[i]).collect();
        let c: Vec<[f64; 3]> = idx.iter().map(|&i| self.pos[i]).collect();
        let r: Vec<f64> = idx.iter().map(|&i| self.radius[i]).collect();
        sphere_union_hull_volume(&c, &r, directions).unwrap_or(0.0)
    }

    /// The porosity rule of Sect. 2.3 at a check: once the hull spans the
    /// meteoroid's volume, remove grains that do not split it until the
    /// porosity is no longer below the target.
    fn porosity_rule(&mut self, v_met: f64) {
        let p = self.cfg.aggregate.porosity;
        let v_hull = self.hull_volume(HULL_DIRECTIONS_BUILD);
        if v_hull < v_met {
            return;
        }
        let mut guard = 0;
        while 1.0 - self.solid_volume / v_hull < p && guard < 100_000 {
            guard += 1;
            let n = self.pos.len();
            let i = self.rng.random_range(0..n);
            // interior leaves first: removing them leaves the hull unchanged
            let r_hull = (3.0 * v_hull / (4.0 * PI)).cbrt();
            let interior = dist(&self.pos[i], &[0.0; 3]) < 0.8 * r_hull;
            if self.alive[i] && interior && self.can_remove(i) {
                self.remove(i);
            }
        }
    }
}

/// One build at sampling radius `r_s` (see the module doc).
pub fn build_once(cfg: &Config, r_s: f64, progress: &dyn Fn(usize)) -> Result<Aggregate> {
    let a = &cfg.aggregate;
    let rho = cfg.material.grain_density_kg_m3;
    let mut b = Builder {
        cfg,
        rng: ChaCha8Rng::seed_from_u64(a.seed),
        tree: RTree::new(),
        pos: vec![],
        radius: vec![],
        mass: vec![],
        bonds: vec![],
        alive: vec![],
        total_mass: 0.0,
        solid_volume: 0.0,
        r_max: 0.0,
        e_eff: effective_modulus(cfg.material.youngs_modulus_Pa, cfg.material.poisson_ratio),
        removed: 0,
    };
    let v_met = 4.0 / 3.0 * PI * meteoroid_radius(a.mass_kg, rho, a.porosity).powi(3);
    let m0 = sample_mass(a, &mut b.rng);
    let c0 = random_in_ball(&mut b.rng, r_s);
    b.insert(c0, grain_radius(m0, rho), m0, vec![]);
    let mut next_check = 0;
    let mut failures: u64 = 0;
    loop {
        let m = sample_mass(a, &mut b.rng);
        // stop when the next grain would overshoot by more than it undershoots
        if b.total_mass + 0.5 * m > a.mass_kg {
            break;
        }
        let r = grain_radius(m, rho);
        let placed = 'attempt: loop {
            let p = random_in_ball(&mut b.rng, r_s);
            let parent = b.tree.nearest_neighbor(p).expect("non-empty").data as usize;
            for _ in 0..20 {
                let u = random_unit(&mut b.rng);
                if let Some(x) = b.try_place(parent, r, u) {
                    break 'attempt x;
                }
            }
            failures += 1;
            if failures > 1_000_000 {
                return Err(Error::value(
                    "aggregate.porosity",
                    crate::config::num(a.porosity),
                    "is denser than the builder can pack: no free place for a grain in 1e6 tries (the sampling ball is full); \
                     raise aggregate.porosity",
                ));
            }
        };
        b.insert(placed.0, r, m, placed.1);
        if b.pos.len().is_multiple_of(1024) {
            progress(b.pos.len());
        }
        if next_check < CHECKS.len() && b.total_mass >= CHECKS[next_check] * a.mass_kg {
            next_check += 1;
            b.porosity_rule(v_met);
        }
    }
    let v_hull = b.hull_volume(HULL_DIRECTIONS_FINAL);
    // compact the alive grains and centre them on the centre of mass
    let keep: Vec<usize> = (0..b.pos.len()).filter(|&i| b.alive[i]).collect();
    let mut new_id = vec![u32::MAX; b.pos.len()];
    for (k, &i) in keep.iter().enumerate() {
        new_id[i] = k as u32;
    }
    let total: f64 = keep.iter().map(|&i| b.mass[i]).sum();
    let mut com = [0.0; 3];
    for &i in &keep {
        for k in 0..3 {
            com[k] += b.mass[i] * b.pos[i][k] / total;
        }
    }
    let position = keep.iter().map(|&i| [b.pos[i][0] - com[0], b.pos[i][1] - com[1], b.pos[i][2] - com[2]]).collect();
    let bonds = keep.iter().map(|&i| b.bonds[i].iter().map(|&j| new_id[j as usize]).collect()).collect();
    Ok(Aggregate {
        position,
        radius: keep.iter().map(|&i| b.radius[i]).collect(),
        mass: keep.iter().map(|&i| b.mass[i]).collect(),
        bonds,
        porosity: 1.0 - b.solid_volume / v_hull,
        hull_volume_m3: v_hull,
        sampling_radius_m: r_s,
        builds: 1,
        removed: b.removed,
    })
}
