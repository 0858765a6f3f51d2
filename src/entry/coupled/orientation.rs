//! Flow solutions re-used by orientation (issue 16 item 1; docs/model.md,
//! "Flow solutions re-used by orientation").
//!
//! A rigid body's per-grain loads depend on its shape and on the flow's
//! direction in its body axes only: the free stream (+x of the frame) is
//! symmetric about its direction, and its density and speed are rescaled
//! (`FlowCache::load_factors`). A spinning body turns through orientations it
//! has seen, so the rotation condition (`coupling.rotation_angle_deg`) would
//! solve again what has been solved. The library keeps the solutions of one
//! shape, each with the flow direction in that shape's body axes; a solve
//! that finds one within `coupling.flow_reuse_angle_deg` re-uses it, rotated
//! so that its flow direction is the flow's now (the part of the turn that
//! is about the flow axis is exact, the rest is the error the angle allows).
//!
//! The shape is the set of grains (their ids), their radii and their
//! positions up to a rigid motion: a hand-over, an ablated radius or a
//! deformation of more than `coupling.flow_reuse_deformation_m` (the rms
//! residual of the best rigid fit) empties the library.

use crate::flow::FreeStream;
use crate::geometry::rigid_fit::rigid_fit;
use crate::geometry::vec3::{cross, dot, mat_t_vec, mat_vec, norm, IDENTITY, M3, V3};
use serde::{Deserialize, Serialize};

/// One stored solution.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct StoredSolution {
    /// The flow direction (the frame's +x) in the reference's body axes.
    pub direction: V3,
    /// The per-grain forces in the reference's body axes (N).
    pub force_body_N: Vec<V3>,
    pub heat_W: Vec<f64>,
    /// The free stream they were solved for.
    pub solved_for: FreeStream,
}

/// The solutions of one shape.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct FlowLibrary {
    /// The shape: grain ids, radii and positions (frame) when it was first stored.
    pub ids: Vec<u32>,
    pub radius_m: Vec<f64>,
    pub reference_m: Vec<V3>,
    /// Oldest first.
    pub solutions: Vec<StoredSolution>,
}

/// What the library's settings are (from `[coupling]`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ReuseSettings {
    pub angle_rad: f64,
    pub max_solutions: usize,
    pub deformation_m: f64,
    pub temperature_change: f64,
}

/// The shape now, as the library sees it.
pub struct Pose {
    /// The rotation from the reference's body axes to the frame's.
    pub rotation: M3,
    /// The flow direction in the reference's body axes.
    pub direction: V3,
}

/// A solution found for the pose now: per-grain forces (frame) and heats, and
/// the free stream they are at.
pub struct Reused {
    pub force_N: Vec<V3>,
    pub heat_W: Vec<f64>,
    pub solved_for: FreeStream,
    /// The angle between its flow direction and the flow's now (rad).
    pub angle_rad: f64,
}

const FLOW: V3 = [1.0, 0.0, 0.0];

impl FlowLibrary {
    pub fn len(&self) -> usize {
        self.solutions.len()
    }

    pub fn is_empty(&self) -> bool {
        self.solutions.is_empty()
    }

    /// The pose of the grains now against the library's shape, or `None` when
    /// the shape is another one (then the library is emptied and re-based on
    /// the grains now, with the identity pose).
    pub fn pose(&mut self, s: &ReuseSettings, ids: &[u32], radius_m: &[f64], position_m: &[V3], mass_kg: &[f64]) -> Option<Pose> {
        let same_grains = self.ids == ids
            && self.radius_m.len() == radius_m.len()
            && self.radius_m.iter().zip(radius_m).all(|(a, b)| (a - b).abs() <= s.deformation_m);
        let fit = if same_grains { rigid_fit(&self.reference_m, position_m, mass_kg) } else { None };
        match fit {
            Some(f) if f.rms_residual <= s.deformation_m => {
                let rotation = f.rotation;
                Some(Pose { rotation, direction: mat_t_vec(&rotation, FLOW) })
            }
            _ => {
                self.ids = ids.to_vec();
                self.radius_m = radius_m.to_vec();
                self.reference_m = position_m.to_vec();
                self.solutions.clear();
                None
            }
        }
    }

    /// The stored solution nearest to `pose` within the settings' angle and
    /// free-stream temperature change of `fs`, turned into the frame's axes.
    pub fn find(&self, s: &ReuseSettings, pose: &Pose, fs: &FreeStream) -> Option<Reused> {
        let mut best: Option<(f64, &StoredSolution)> = None;
        for sol in &self.solutions {
            if (fs.temperature_K / sol.solved_for.temperature_K - 1.0).abs() > s.temperature_change {
                continue;
            }
            let angle = dot(sol.direction, pose.direction).clamp(-1.0, 1.0).acos();
            if angle <= s.angle_rad && best.is_none_or(|(a, _)| angle < a) {
                best = Some((angle, sol));
            }
        }
        let (angle_rad, sol) = best?;
        // body axes → frame, then the shortest turn taking the stored flow direction onto +x
        let q = turn_onto(mat_vec(&pose.rotation, sol.direction), FLOW);
        let force_N = sol.force_body_N.iter().map(|f| mat_vec(&q, mat_vec(&pose.rotation, *f))).collect();
        Some(Reused { force_N, heat_W: sol.heat_W.clone(), solved_for: sol.solved_for, angle_rad })
    }

    /// Stores a solution solved at `pose` (the oldest goes when the library is full).
    pub fn store(&mut self, s: &ReuseSettings, pose: &Pose, force_N: &[V3], heat_W: &[f64], solved_for: &FreeStream) {
        if s.max_solutions == 0 {
            return;
        }
        if self.solutions.len() >= s.max_solutions {
            self.solutions.remove(0);
        }
        self.solutions.push(StoredSolution {
            direction: pose.direction,
            force_body_N: force_N.iter().map(|f| mat_t_vec(&pose.rotation, *f)).collect(),
            heat_W: heat_W.to_vec(),
            solved_for: *solved_for,
        });
    }

    /// Empties the library (a shape it no longer describes).
    pub fn clear(&mut self) {
        *self = FlowLibrary::default();
    }
}

/// The shortest rotation taking the unit vector `a` onto the unit vector `b`
/// (Rodrigues; `a` = −`b` is not met here: the angles are a few degrees).
pub fn turn_onto(a: V3, b: V3) -> M3 {
    let v = cross(a, b);
    let c = dot(a, b);
    let s = norm(v);
    if s < 1e-300 {
        return IDENTITY;
    }
    let k = [v[0] / s, v[1] / s, v[2] / s];
    let kk = |i: usize, j: usize| k[i] * k[j] * (1.0 - c);
    [
        [c + kk(0, 0), kk(0, 1) - s * k[2], kk(0, 2) + s * k[1]],
        [kk(1, 0) + s * k[2], c + kk(1, 1), kk(1, 2) - s * k[0]],
        [kk(2, 0) - s * k[1], kk(2, 1) + s * k[0], c + kk(2, 2)],
    ]
}

#[cfg(test)]
mod tests {
    use super::*;

    fn rot_z(deg: f64) -> M3 {
        let (s, c) = deg.to_radians().sin_cos();
        [[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]]
    }

    fn rot_x(deg: f64) -> M3 {
        let (s, c) = deg.to_radians().sin_cos();
        [[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]]
    }

    fn settings() -> ReuseSettings {
        ReuseSettings { angle_rad: 2.5f64.to_radians(), max_solutions: 4, deformation_m: 1e-6, temperature_change: 0.1 }
    }

    fn shape() -> (Vec<u32>, Vec<f64>, Vec<V3>, Vec<f64>) {
        let p: Vec<V3> = crate::geometry::hull::fibonacci_directions(50)
            .iter()
            .enumerate()
            .map(|(i, d)| {
                let r = 1e-3 * (1.0 + 0.3 * (i % 3) as f64);
                [r * d[0] + 2e-4, r * d[1], r * d[2] - 1e-4]
            })
            .collect();
        ((0..50).collect(), vec![3e-5; 50], p, (0..50).map(|i| 1e-10 * (1.0 + (i % 5) as f64)).collect())
    }

    fn turned(p: &[V3], m: &M3) -> Vec<V3> {
        p.iter().map(|x| mat_vec(m, *x)).collect()
    }

    #[test]
    fn the_shortest_turn_takes_a_onto_b_and_is_a_rotation() {
        let a = [0.6, 0.8, 0.0];
        let b = [0.0, 0.6, 0.8];
        let q = turn_onto(a, b);
        let qa = mat_vec(&q, a);
        for k in 0..3 {
            assert!((qa[k] - b[k]).abs() < 1e-15);
        }
        // orthogonal, det 1, axis ⟂ both
        let qt_q =
            crate::geometry::vec3::mat_mul(&[[q[0][0], q[1][0], q[2][0]], [q[0][1], q[1][1], q[2][1]], [q[0][2], q[1][2], q[2][2]]], &q);
        for (i, row) in qt_q.iter().enumerate() {
            for (j, x) in row.iter().enumerate() {
                assert!((x - if i == j { 1.0 } else { 0.0 }).abs() < 1e-15);
            }
        }
        let axis = cross(a, b);
        let qaxis = mat_vec(&q, axis);
        for k in 0..3 {
            assert!((qaxis[k] - axis[k]).abs() < 1e-15);
        }
    }

    /// A turn about the flow axis is re-used exactly: the stored forces come
    /// back turned with the body.
    #[test]
    fn a_turn_about_the_flow_axis_reuses_the_solution_turned_with_the_body() {
        let s = settings();
        let (id, r, p, m) = shape();
        let fs = FreeStream::n2(2e4, 1e18, 200.0);
        let mut lib = FlowLibrary::default();
        assert!(lib.pose(&s, &id, &r, &p, &m).is_none(), "a new shape has no pose");
        let pose0 = lib.pose(&s, &id, &r, &p, &m).unwrap();
        let f: Vec<V3> = (0..50).map(|i| [1e-9 * (1.0 + i as f64), 2e-10 * i as f64, -3e-10]).collect();
        let q: Vec<f64> = (0..50).map(|i| 1e-6 * i as f64).collect();
        lib.store(&s, &pose0, &f, &q, &fs);
        let rx = rot_x(73.0);
        let pose = lib.pose(&s, &id, &r, &turned(&p, &rx), &m).unwrap();
        let got = lib.find(&s, &pose, &fs).expect("the same flow direction in the body");
        assert!(got.angle_rad < 1e-7, "{}", got.angle_rad);
        for i in 0..50 {
            let want = mat_vec(&rx, f[i]);
            for k in 0..3 {
                assert!((got.force_N[i][k] - want[k]).abs() < 1e-9 * norm(f[i]), "grain {i}: {:?} against {want:?}", got.force_N[i]);
            }
            assert_eq!(got.heat_W[i], q[i]);
        }
    }

    /// A turn off the flow axis is found within the angle and not beyond it;
    /// the re-used forces keep their component along the flow.
    #[test]
    fn a_turn_off_the_flow_axis_is_found_within_the_angle_only() {
        let s = settings();
        let (id, r, p, m) = shape();
        let fs = FreeStream::n2(2e4, 1e18, 200.0);
        let mut lib = FlowLibrary::default();
        lib.pose(&s, &id, &r, &p, &m);
        let pose0 = lib.pose(&s, &id, &r, &p, &m).unwrap();
        let f: Vec<V3> = vec![[1e-9, 0.0, 0.0]; 50];
        lib.store(&s, &pose0, &f, &[0.0; 50], &fs);
        let near = lib.pose(&s, &id, &r, &turned(&p, &rot_z(2.0)), &m).unwrap();
        let got = lib.find(&s, &near, &fs).expect("2 degrees is within 2.5");
        assert!((got.angle_rad - 2f64.to_radians()).abs() < 1e-9);
        for fi in &got.force_N {
            assert!((fi[0] - 1e-9).abs() < 1e-21 && fi[1].abs() < 1e-21 && fi[2].abs() < 1e-21, "{fi:?}");
        }
        let far = lib.pose(&s, &id, &r, &turned(&p, &rot_z(3.0)), &m).unwrap();
        assert!(lib.find(&s, &far, &fs).is_none(), "3 degrees is beyond 2.5");
        // another gas temperature (> 10 %) is another solution
        let hot = FreeStream::n2(2e4, 1e18, 230.0);
        assert!(lib.find(&s, &near, &hot).is_none());
        let warm = FreeStream::n2(2.1e4, 3e18, 215.0);
        assert!(lib.find(&s, &near, &warm).is_some(), "density and speed are rescaled, 7.5 % warmer is within 10 %");
    }

    #[test]
    fn a_new_shape_empties_the_library_and_it_holds_at_most_its_size() {
        let s = settings();
        let (id, r, p, m) = shape();
        let fs = FreeStream::n2(2e4, 1e18, 200.0);
        let mut lib = FlowLibrary::default();
        lib.pose(&s, &id, &r, &p, &m);
        for deg in [0.0, 10.0, 20.0, 30.0, 40.0, 50.0] {
            let pose = lib.pose(&s, &id, &r, &turned(&p, &rot_z(deg)), &m).unwrap();
            lib.store(&s, &pose, &[[1e-9, 0.0, 0.0]; 50], &[0.0; 50], &fs);
        }
        assert_eq!(lib.len(), 4);
        // the oldest (0 and 10 degrees) went
        let pose = lib.pose(&s, &id, &r, &p, &m).unwrap();
        assert!(lib.find(&s, &pose, &fs).is_none());
        let pose = lib.pose(&s, &id, &r, &turned(&p, &rot_z(20.0)), &m).unwrap();
        assert!(lib.find(&s, &pose, &fs).is_some());
        // a deformation beyond the tolerance
        let mut q = p.clone();
        q[7][0] += 2e-5;
        assert!(lib.pose(&s, &id, &r, &q, &m).is_none());
        assert!(lib.is_empty());
        // an ablated radius
        let pose = lib.pose(&s, &id, &r, &q, &m).unwrap();
        lib.store(&s, &pose, &[[1e-9, 0.0, 0.0]; 50], &[0.0; 50], &fs);
        let mut r2 = r.clone();
        r2[3] -= 2e-6;
        assert!(lib.pose(&s, &id, &r2, &q, &m).is_none());
        assert!(lib.is_empty());
        // a grain handed over
        assert!(lib.pose(&s, &id[1..], &r2[1..], &q[1..], &m[1..]).is_none());
        assert_eq!(lib.ids.len(), 49);
    }
}
