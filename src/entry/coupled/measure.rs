//! What the coupled stage measures on a grain set: fragments, porosity,
//! radius of gyration, creep relative to the rigid motion, deformation. Pure
//! functions of the grains.

use crate::dem::rigid::RigidBody;
use crate::dem::system::Grains as DemGrains;
use crate::geometry::vec3::distance;
use crate::geometry::vec3::{cross, V3};
use std::f64::consts::PI;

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
    position.iter().map(|p| distance(*p, c)).collect()
}

pub fn centre_of_mass(position: &[V3], mass: &[f64], subset: Option<&[bool]>) -> V3 {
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

/// Coldest, mass-weighted mean and hottest grain temperature (K).
pub fn temperature_stats(mass: &[f64], temperature: &[f64]) -> (f64, f64, f64) {
    let mtot: f64 = mass.iter().sum();
    let mean = mass.iter().zip(temperature).map(|(m, t)| m * t).sum::<f64>() / mtot;
    let lo = temperature.iter().cloned().fold(f64::INFINITY, f64::min);
    let hi = temperature.iter().cloned().fold(0.0, f64::max);
    (lo, mean, hi)
}
