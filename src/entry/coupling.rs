//! When the coupled stage needs a new stationary flow solution (Sect. 4.2.4):
//! the termination conditions of a transient, as a pure function.
//!
//! - the standard deviation of the grain displacements |x_i − x_i0| since the
//!   last solution above `coupling.displacement_std_threshold_m` (the paper's
//!   reading: the spread of the displacement magnitudes, so a translation of
//!   the whole aggregate — which the following frame removes anyway — does not
//!   count, while deformation and rotation do: a rigid rotation by θ of a ball
//!   of radius R gives a spread of 0.23 θ R (uniform ball or its surface), so
//!   50 µm on draconid96 (R ≈ 1.8 mm) is a rotation of about 7°: a separate
//!   rotation condition would add nothing);
//! - the atmospheric density changed by more than `coupling.density_change`
//!   (relative);
//! - the meteoroid's speed changed by more than `coupling.speed_change`
//!   (relative). The paper takes the fastest grain's speed; here the speed of
//!   the followed fragment (the frame's), which a single escaping grain
//!   cannot move.
//!
//! While none holds, the last solution is rescaled for density and speed
//! (`FlowSolution::rescaled`).

use crate::config::Coupling;
use crate::geometry::vec3::distance;

use crate::geometry::vec3::V3;

/// Why a new flow solution is needed.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Renewal {
    Displacement { std_m: f64 },
    Density { relative_change: f64 },
    Speed { relative_change: f64 },
}

/// The state at the last stationary solution.
#[derive(Debug, Clone, PartialEq)]
pub struct AtSolution {
    pub positions_m: Vec<V3>,
    pub density_kg_m3: f64,
    pub speed_m_s: f64,
}

/// Population standard deviation of |x_i − x_i0| (m).
pub fn displacement_std(from: &[V3], to: &[V3]) -> f64 {
    let n = from.len().min(to.len());
    if n == 0 {
        return 0.0;
    }
    let d: Vec<f64> = (0..n).map(|i| distance(to[i], from[i])).collect();
    let mean = d.iter().sum::<f64>() / n as f64;
    (d.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / n as f64).sqrt()
}

/// The first condition that holds, in the order displacement, density, speed.
pub fn renewal(cfg: &Coupling, at: &AtSolution, positions_m: &[V3], density_kg_m3: f64, speed_m_s: f64) -> Option<Renewal> {
    let std_m = displacement_std(&at.positions_m, positions_m);
    if std_m > cfg.displacement_std_threshold_m {
        return Some(Renewal::Displacement { std_m });
    }
    let dr = (density_kg_m3 / at.density_kg_m3 - 1.0).abs();
    if dr > cfg.density_change {
        return Some(Renewal::Density { relative_change: dr });
    }
    let ds = (speed_m_s / at.speed_m_s - 1.0).abs();
    if ds > cfg.speed_change {
        return Some(Renewal::Speed { relative_change: ds });
    }
    None
}

#[cfg(test)]
mod tests {
    use super::*;

    fn ball() -> Vec<V3> {
        crate::geometry::hull::fibonacci_directions(500).iter().map(|d| [1.8e-3 * d[0], 1.8e-3 * d[1], 1.8e-3 * d[2]]).collect()
    }

    #[test]
    fn translation_does_not_count_and_rotation_does() {
        let cfg = Coupling::default();
        let p0 = ball();
        let at = AtSolution { positions_m: p0.clone(), density_kg_m3: 1e-8, speed_m_s: 2e4 };
        let moved: Vec<V3> = p0.iter().map(|p| [p[0] + 1e-3, p[1], p[2]]).collect();
        assert!(displacement_std(&p0, &moved) < 1e-15);
        assert_eq!(renewal(&cfg, &at, &moved, 1e-8, 2e4), None);
        // rotation by θ about z: the spread is 0.23 θ R, 50 µm near 7° for R = 1.8 mm
        let rot = |deg: f64| -> Vec<V3> {
            let (s, c) = deg.to_radians().sin_cos();
            p0.iter().map(|p| [c * p[0] - s * p[1], s * p[0] + c * p[1], p[2]]).collect()
        };
        assert_eq!(renewal(&cfg, &at, &rot(2.0), 1e-8, 2e4), None);
        assert!(matches!(renewal(&cfg, &at, &rot(8.0), 1e-8, 2e4), Some(Renewal::Displacement { .. })));
    }

    #[test]
    fn density_and_speed_changes_trigger_at_their_thresholds() {
        let cfg = Coupling::default();
        let p0 = ball();
        let at = AtSolution { positions_m: p0.clone(), density_kg_m3: 1e-8, speed_m_s: 2e4 };
        assert_eq!(renewal(&cfg, &at, &p0, 1.049e-8, 2e4), None);
        assert!(matches!(renewal(&cfg, &at, &p0, 1.051e-8, 2e4), Some(Renewal::Density { .. })));
        assert_eq!(renewal(&cfg, &at, &p0, 1e-8, 0.951 * 2e4), None);
        assert!(matches!(renewal(&cfg, &at, &p0, 1e-8, 0.949 * 2e4), Some(Renewal::Speed { .. })));
    }
}
