//! Pairs of touching spheres (uniform cell grid) and connected pieces.

use super::vec3::distance;
use std::collections::HashMap;

/// All pairs (i < j) whose spheres overlap, with the overlap δ_ij of Eq. 4 (m).
pub fn contacts(centres: &[[f64; 3]], radii: &[f64]) -> Vec<(u32, u32, f64)> {
    let n = centres.len();
    if n == 0 {
        return vec![];
    }
    let r_max = radii.iter().cloned().fold(0.0, f64::max);
    let cell = 2.0 * r_max;
    let key = |p: &[f64; 3]| ((p[0] / cell).floor() as i64, (p[1] / cell).floor() as i64, (p[2] / cell).floor() as i64);
    let mut grid: HashMap<(i64, i64, i64), Vec<u32>> = HashMap::new();
    for (i, p) in centres.iter().enumerate() {
        grid.entry(key(p)).or_default().push(i as u32);
    }
    let mut out = vec![];
    for (i, p) in centres.iter().enumerate() {
        let (cx, cy, cz) = key(p);
        for dx in -1..=1 {
            for dy in -1..=1 {
                for dz in -1..=1 {
                    if let Some(list) = grid.get(&(cx + dx, cy + dy, cz + dz)) {
                        for &j in list {
                            let j = j as usize;
                            if j <= i {
                                continue;
                            }
                            let q = &centres[j];
                            let d = distance(*p, *q);
                            let overlap = radii[i] + radii[j] - d;
                            if overlap > 0.0 {
                                out.push((i as u32, j as u32, overlap));
                            }
                        }
                    }
                }
            }
        }
    }
    out.sort_by_key(|a| (a.0, a.1));
    out
}

/// Connected pieces of a contact graph: a piece id per node (0-based, by first node).
pub fn components(n: usize, edges: &[(u32, u32, f64)]) -> Vec<u32> {
    let mut parent: Vec<usize> = (0..n).collect();
    fn find(p: &mut [usize], mut x: usize) -> usize {
        while p[x] != x {
            p[x] = p[p[x]];
            x = p[x];
        }
        x
    }
    for &(a, b, _) in edges {
        let (ra, rb) = (find(&mut parent, a as usize), find(&mut parent, b as usize));
        if ra != rb {
            parent[ra.max(rb)] = ra.min(rb);
        }
    }
    let mut ids = HashMap::new();
    (0..n)
        .map(|i| {
            let r = find(&mut parent, i);
            let next = ids.len() as u32;
            *ids.entry(r).or_insert(next)
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    #[test]
    fn finds_touching_pairs_and_pieces() {
        let c = [[0.0, 0.0, 0.0], [1.9, 0.0, 0.0], [10.0, 0.0, 0.0], [3.8, 0.0, 0.0]];
        let r = [1.0, 1.0, 1.0, 1.0];
        let e = contacts(&c, &r);
        assert_eq!(e.len(), 2);
        assert!((e[0].2 - 0.1).abs() < 1e-12);
        let comp = components(4, &e);
        assert_eq!(comp, vec![0, 0, 1, 0]);
    }
}
