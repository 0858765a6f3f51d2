//! The frame the coupled stage simulates in (Sects. 3.4–3.4.3), made to follow
//! the meteoroid.
//!
//! The paper's moving frame keeps moving at v0 along the radiant direction. Its
//! own numbers rule that out: the drag decelerates the aggregate by ~0.1 m/s²
//! at 200 km and by several m/s² near 123 km, so relative to a frame at v0 the
//! meteoroid drifts metres downstream long before break-up — out of a 10 cm
//! domain. This frame has fixed axes (those of `moving_frame_axes`: the flow
//! along +x) and an origin that moves with the meteoroid: at each stationary
//! flow solution it is re-centred on the largest fragment's centre of mass and
//! re-based on its velocity (`rebase`), and in between it moves with the
//! acceleration it is given (the largest fragment's total force over its mass,
//! plus gravity). Grains in the frame then feel, besides their own forces, the
//! fictitious force −m_i a_frame; gravity, uniform over the meteoroid, cancels
//! against the frame's share of it (`fictitious_force`).

use crate::geometry::vec3::{mat_t_vec, mat_vec, M3, V3};

/// The following frame: Earth-fixed origin, velocity and acceleration; axes
/// rows are the frame's x, y, z in Earth-fixed components.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct FollowingFrame {
    pub origin_m: V3,
    pub velocity_m_s: V3,
    pub acceleration_m_s2: V3,
    pub axes: M3,
    pub time_s: f64,
}

// the axes' rows are the frame's unit vectors in Earth-fixed components
fn to_frame(axes: &M3, v: V3) -> V3 {
    mat_vec(axes, v)
}

fn to_earth(axes: &M3, v: V3) -> V3 {
    mat_t_vec(axes, v)
}

impl FollowingFrame {
    /// The frame at the trajectory's start: origin at the initial position,
    /// moving at the initial velocity.
    pub fn start(t: &crate::config::Trajectory) -> Self {
        let (x, v) = super::initial_state(t);
        FollowingFrame { origin_m: x, velocity_m_s: v, acceleration_m_s2: [0.0; 3], axes: super::moving_frame_axes(t), time_s: 0.0 }
    }

    /// Earth-fixed position of a point given in the frame.
    pub fn position_to_earth(&self, x: V3) -> V3 {
        let d = to_earth(&self.axes, x);
        [self.origin_m[0] + d[0], self.origin_m[1] + d[1], self.origin_m[2] + d[2]]
    }

    /// Earth-fixed velocity of a velocity given in the frame (the frame does not rotate).
    pub fn velocity_to_earth(&self, v: V3) -> V3 {
        let d = to_earth(&self.axes, v);
        [self.velocity_m_s[0] + d[0], self.velocity_m_s[1] + d[1], self.velocity_m_s[2] + d[2]]
    }

    /// Earth-fixed vector (a force, an acceleration) in frame components.
    pub fn vector_to_frame(&self, v: V3) -> V3 {
        to_frame(&self.axes, v)
    }

    /// Moves the origin by `centre` and adds `velocity` (both in the frame) to
    /// the frame's velocity; returns the shift, to subtract from every grain's
    /// position and velocity.
    pub fn rebase(&mut self, centre: V3, velocity: V3) -> (V3, V3) {
        self.origin_m = self.position_to_earth(centre);
        self.velocity_m_s = self.velocity_to_earth(velocity);
        (centre, velocity)
    }

    /// Sets the frame's acceleration (Earth-fixed): the followed fragment's
    /// total non-gravitational force over its mass plus gravity there.
    pub fn set_acceleration(&mut self, total_force_earth_N: V3, mass_kg: f64, gravity_m_s2: V3) {
        for k in 0..3 {
            self.acceleration_m_s2[k] = total_force_earth_N[k] / mass_kg + gravity_m_s2[k];
        }
    }

    /// The fictitious force on a grain of mass m in the frame (frame components),
    /// gravity included: m (g − a_frame) — uniform, so the followed fragment's
    /// centre feels its own forces minus their mean.
    pub fn fictitious_force(&self, mass_kg: f64, gravity_m_s2: V3) -> V3 {
        let a = [
            gravity_m_s2[0] - self.acceleration_m_s2[0],
            gravity_m_s2[1] - self.acceleration_m_s2[1],
            gravity_m_s2[2] - self.acceleration_m_s2[2],
        ];
        let f = to_frame(&self.axes, a);
        [mass_kg * f[0], mass_kg * f[1], mass_kg * f[2]]
    }

    /// Advances the frame by dt at its acceleration (exact for a constant one).
    pub fn advance(&mut self, dt: f64) {
        for k in 0..3 {
            self.origin_m[k] += dt * self.velocity_m_s[k] + 0.5 * dt * dt * self.acceleration_m_s2[k];
            self.velocity_m_s[k] += dt * self.acceleration_m_s2[k];
        }
        self.time_s += dt;
    }
}
