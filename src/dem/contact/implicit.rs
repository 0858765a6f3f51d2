//! The viscous dampers of Eqs. 25, 26, 28 and 29 integrated implicitly, one
//! pair at a time (docs/model.md, "Time integration of the dampers").
//!
//! Below its cap each damper is a linear drag on one relative velocity of the
//! pair: the contact point's tangential velocity v_t (sliding, η_tang), the
//! relative spin about the normal ω_tw (twisting, η_twist) and the relative
//! spin about a tangent ω_ro (rolling, η_roll). For an isolated pair that
//! velocity obeys du/dt = −η K u, K the pair's effective inverse inertia for
//! that motion. Its rate η K is 5e8 s⁻¹ for sliding 50 µm grains: an explicit
//! update is unstable beyond ~4 ns. Here each damper's impulse over the step
//! is solved by backward Euler, u' = u / (1 + η K dt), which is stable at any
//! step, never reverses u, and — with the load added before it — gives the
//! steady creep u = F/η exactly at any step. Above its cap the damper yields as
//! in the law: the impulse is the cap times dt, and the two branches meet
//! continuously (η|u'| = cap on both sides).
//!
//! The normal viscoelastic term A v_n √δ of Eq. 25 is here as an impulse from
//! the path ([`normal_damper`], `dem.normal_dissipation = "path"`), or stays in
//! the force loop with the velocity predicted for the step's end ("predicted").
//!
//! Sign conventions are those of [`super::ringl_urbassek`]: n̂ from i to j,
//! the friction force acts on i at the contact point (a_i n̂ from i) and its
//! opposite on j (−a_j n̂ from j); the twisting and rolling moments on j are the
//! opposite of those on i. Momentum and angular momentum are conserved to
//! round-off and the kinetic energy never grows (tests below).

use super::ringl_urbassek::{ContactLaw, PairConstants};
use crate::geometry::vec3::{cross, dot, V3};

/// One grain as the damper step sees it: velocity, angular velocity and its
/// inverse mass and moment of inertia (0 for a grain held fixed).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Body {
    pub v: V3,
    pub w: V3,
    pub inv_mass: f64,
    pub inv_inertia: f64,
}

/// Which dampers were at their caps (yielding) in the step.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Yield {
    pub sliding: bool,
    pub twisting: bool,
    pub rolling: bool,
}

impl Yield {
    pub fn any(&self) -> bool {
        self.sliding || self.twisting || self.rolling
    }
}

/// The backward-Euler impulse per unit relative velocity of a damper η on a
/// motion of inverse inertia K over dt: η dt / (1 + η K dt).
#[inline(always)]
fn linear_factor(eta: f64, k: f64, dt: f64) -> f64 {
    eta * dt / (1.0 + eta * k * dt)
}

/// The backward-Euler factors of one pair, η dt / (1 + η K dt), for sliding
/// (η_tang, K = 1/m_i + 1/m_j + a_i²/I_i + a_j²/I_j) and for twisting and
/// rolling (η_roll = η_twist, K = 1/I_i + 1/I_j). They depend on the step and
/// the grains only, so the DEM computes them with its neighbour lists; the
/// levers a are taken at touching (a_i = r_i), which differs from the lever at
/// the overlap by δ/r ~ 1e-5: this changes the relaxation factor by as much,
/// and momentum and angular momentum not at all.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct DamperFactors {
    pub sliding: f64,
    pub rotation: f64,
}

impl DamperFactors {
    /// For grains of radii `r_i`, `r_j` and inverse masses and moments of inertia
    /// `(1/m, 1/I)` over the step `dt`.
    pub fn new(law: &ContactLaw, k: &PairConstants, r: (f64, f64), inv_i: (f64, f64), inv_j: (f64, f64), dt: f64) -> Self {
        let k_t = inv_i.0 + inv_j.0 + r.0 * r.0 * inv_i.1 + r.1 * r.1 * inv_j.1;
        let eta_r = law.rotational_damping(k.r_red);
        DamperFactors { sliding: linear_factor(law.tangential_damping, k_t, dt), rotation: linear_factor(eta_r, inv_i.1 + inv_j.1, dt) }
    }
}

/// Magnitude factor of a capped backward-Euler damper: the impulse is
/// −u · `factor`, with |impulse| = min(`linear` |u|, cap dt), from the squares
/// |u|² = `u2` and cap² = `cap2` (a square root only at the cap).
/// Returns (factor, capped).
#[inline(always)]
fn impulse_factor(linear: f64, cap2: f64, dt: f64, u2: f64) -> (f64, bool) {
    if linear * linear * u2 > cap2 * dt * dt {
        (dt * (cap2 / u2).sqrt(), true)
    } else {
        (linear, false)
    }
}

/// The sliding, twisting and rolling dampers of one touching pair over one
/// step `dt`, in that order (each sees the velocities the previous one left).
/// `d_vec` = x_j − x_i with |d_vec| = `d` > 0, `overlap` = r_i + r_j − d > 0;
/// `f` the pair's factors for this `dt`.
#[inline(always)]
#[allow(clippy::too_many_arguments)]
pub fn relax_dampers(
    law: &ContactLaw,
    k: &PairConstants,
    f: &DamperFactors,
    d_vec: V3,
    d: f64,
    overlap: f64,
    dt: f64,
    bi: &mut Body,
    bj: &mut Body,
) -> Yield {
    let (y, imp) = damper_impulses(law, k, f, d_vec, d, overlap, dt, bi, bj);
    imp.apply(bi, bj);
    y
}

/// The impulses of one pair's dampers over a step: `linear` on i (−`linear`
/// on j) and the angular impulses on i and on j about their centres.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Impulses {
    pub linear: V3,
    pub angular_i: V3,
    pub angular_j: V3,
}

impl Impulses {
    /// The grains' velocities changed by the impulses.
    #[inline(always)]
    pub fn apply(&self, bi: &mut Body, bj: &mut Body) {
        for c in 0..3 {
            bi.v[c] += bi.inv_mass * self.linear[c];
            bj.v[c] -= bj.inv_mass * self.linear[c];
            bi.w[c] += bi.inv_inertia * self.angular_i[c];
            bj.w[c] += bj.inv_inertia * self.angular_j[c];
        }
    }
}

/// What [`relax_dampers`] does to a pair, as impulses, without applying them
/// (the DEM gives those on a rigid clump's grain to the clump).
#[inline(always)]
#[allow(clippy::too_many_arguments)]
pub fn damper_impulses(
    law: &ContactLaw,
    k: &PairConstants,
    f: &DamperFactors,
    d_vec: V3,
    d: f64,
    overlap: f64,
    dt: f64,
    bi: &Body,
    bj: &Body,
) -> (Yield, Impulses) {
    damper_impulses_along(law, k, f, unit_normal(d_vec, d), d, overlap, dt, bi, bj)
}

/// n̂ = `d_vec` / `d`, as the dampers take it (one division).
#[inline(always)]
pub fn unit_normal(d_vec: V3, d: f64) -> V3 {
    let inv_d = 1.0 / d;
    [d_vec[0] * inv_d, d_vec[1] * inv_d, d_vec[2] * inv_d]
}

/// [`damper_impulses`] with the unit normal `n` = [`unit_normal`] already at
/// hand (the DEM's sweep has it from the normal damper).
#[inline(always)]
#[allow(clippy::too_many_arguments)]
pub fn damper_impulses_along(
    law: &ContactLaw,
    k: &PairConstants,
    f: &DamperFactors,
    n: V3,
    d: f64,
    overlap: f64,
    dt: f64,
    bi: &Body,
    bj: &Body,
) -> (Yield, Impulses) {
    let a_i = d * k.lever_i;
    let a_j = d - a_i;
    let mut y = Yield::default();
    // The three dampers act in turn, each on the velocities the last one left.
    // Their effects are tracked on the pair's relative motion and applied to
    // the grains once at the end: the sliding impulse P (⊥ n̂) turns the relative
    // spin by (a_i/I_i − a_j/I_j) n̂ × P, which has no twisting part; the
    // twisting impulse (∥ n̂) has no rolling part.
    let mut p = [0.0; 3];
    let mut w_rel = [bi.w[0] - bj.w[0], bi.w[1] - bj.w[1], bi.w[2] - bj.w[2]];

    // sliding, Eq. 26: the contact point's tangential velocity
    let rel = [bi.v[0] - bj.v[0], bi.v[1] - bj.v[1], bi.v[2] - bj.v[2]];
    let spin = [a_i * bi.w[0] + a_j * bj.w[0], a_i * bi.w[1] + a_j * bj.w[1], a_i * bi.w[2] + a_j * bj.w[2]];
    let sc = cross(spin, n);
    let v_c = [rel[0] + sc[0], rel[1] + sc[1], rel[2] + sc[2]];
    let vn = dot(v_c, n);
    let v_t = [v_c[0] - vn * n[0], v_c[1] - vn * n[1], v_c[2] - vn * n[2]];
    let vt2 = dot(v_t, v_t);
    let mut np = [0.0; 3];
    if vt2 > 0.0 {
        // an impulse P ⊥ n̂ at the contact changes v_t by K P
        let cap = 0.5 * law.shear_modulus * k.r_red * overlap;
        let (c, capped) = impulse_factor(f.sliding, cap * cap, dt, vt2);
        y.sliding = capped;
        p = [-c * v_t[0], -c * v_t[1], -c * v_t[2]];
        np = cross(n, p);
        let turn = a_i * bi.inv_inertia - a_j * bj.inv_inertia;
        for c in 0..3 {
            w_rel[c] += turn * np[c];
        }
    }

    // twisting and rolling, Eqs. 28–29: an angular impulse L on i, −L on j
    // changes the relative spin by (1/I_i + 1/I_j) L
    let tw = dot(w_rel, n);
    let mut l = [0.0; 3];
    if tw != 0.0 {
        // cap (G/3π) a³ with a² = δ r_red, squared: no root
        let c = law.shear_modulus / (3.0 * std::f64::consts::PI) * k.r_red * overlap;
        let (c, capped) = impulse_factor(f.rotation, c * c * k.r_red * overlap, dt, tw * tw);
        y.twisting = capped;
        l = [-c * tw * n[0], -c * tw * n[1], -c * tw * n[2]];
    }
    let w_ro = [w_rel[0] - tw * n[0], w_rel[1] - tw * n[1], w_rel[2] - tw * n[2]];
    let ro2 = dot(w_ro, w_ro);
    if ro2 > 0.0 {
        let cap = 2.0 * k.f_adh(law) * law.critical_rolling_displacement;
        let (c, capped) = impulse_factor(f.rotation, cap * cap, dt, ro2);
        y.rolling = capped;
        for c_ in 0..3 {
            l[c_] -= c * w_ro[c_];
        }
    }
    let imp = Impulses { linear: p, angular_i: [0, 1, 2].map(|c| a_i * np[c] + l[c]), angular_j: [0, 1, 2].map(|c| a_j * np[c] - l[c]) };
    (y, imp)
}

/// `NormalState::last` and `now` of a pair that did not touch.
pub const NOT_STEPPED: f64 = -1.0;

/// δ^{3/2} of an overlap, 0 apart.
#[inline(always)]
pub fn pow15(overlap: f64) -> f64 {
    if overlap > 0.0 {
        overlap * overlap.sqrt()
    } else {
        0.0
    }
}

/// What the normal dissipation "path" keeps of one pair (docs/model.md): δ^{3/2}
/// at the last sweep and at the coming one (or [`NOT_STEPPED`] where the pair
/// did not touch), and the secant of δ^{3/2} over the drift the coming step is
/// expected to make. The force loop, which has the overlap anyway, writes it;
/// the sweep only reads it, so that no square root or division lies on the
/// sweep's chain of dependent velocity updates.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NormalState {
    pub last: f64,
    pub now: f64,
    pub slope: f64,
}

impl Default for NormalState {
    fn default() -> Self {
        NormalState { last: NOT_STEPPED, now: NOT_STEPPED, slope: 0.0 }
    }
}

impl NormalState {
    /// A bond as it stands: no dissipation due from before.
    pub fn at_rest(overlap: f64) -> Self {
        let p = if overlap > 0.0 { pow15(overlap) } else { NOT_STEPPED };
        NormalState { last: p, now: p, slope: 1.5 * overlap.max(0.0).sqrt() }
    }
}

/// The impulse of the normal dissipation still due from the last step (the
/// second half of its path; for a pair that touches without having been
/// stepped, its whole first step), before the approach speed `u` is known.
/// `c` = (2/3) k_h A.
#[inline(always)]
fn second_half(c: f64, k_h: f64, s: &NormalState, dt: f64) -> f64 {
    let now = s.now.max(0.0);
    if s.last >= 0.0 {
        (0.5 * c * (now - s.last)).max(-0.25 * dt * k_h * (s.last + now))
    } else if s.now > 0.0 {
        c * now
    } else {
        0.0
    }
}

/// The force loop's part of the normal dissipation "path": the state of a pair
/// at overlap `overlap` (≤ 0 apart) for the coming sweep, from its state `prev`
/// at the last one (`shift`: a step has passed since; false when the forces are
/// evaluated again at the same positions). The drift is estimated from
/// `u_end` (the approach speed predicted for the step's end), the pair's own
/// normal force `f` (N, positive pulling i to j) over the coming half kick and
/// the impulse due from the last step; `k_n` = 1/m_i + 1/m_j.
#[inline(always)]
#[allow(clippy::too_many_arguments)]
pub fn normal_state(a: f64, k_h: f64, overlap: f64, prev: &NormalState, shift: bool, u_end: f64, f: f64, k_n: f64, dt: f64) -> NormalState {
    let last = if shift { prev.now } else { prev.last };
    if overlap <= 0.0 {
        return NormalState { last, now: NOT_STEPPED, slope: 0.0 };
    }
    let sd = overlap.sqrt();
    let mut s = NormalState { last, now: overlap * sd, slope: 1.5 * sd };
    let c = 2.0 / 3.0 * k_h * a;
    let du = dt * (u_end + k_n * (0.5 * dt * f - second_half(c, k_h, &s, dt)));
    if du.abs() > 1e-12 * overlap {
        s.slope = (pow15(overlap + du) - s.now) / du;
    }
    s
}

/// The sweep's part of the normal dissipation A v_n √δ of Eq. 25 for one pair
/// (`dem.normal_dissipation = "path"`, docs/model.md): since k_h A √δ dδ/dt =
/// d/dt[(2/3) k_h A δ^{3/2}], its impulse over any stretch of the path is
/// (2/3) k_h A Δ(δ^{3/2}), exact for the path the grains take. Each step's
/// share is given in two halves, symmetric about the drift: the first before
/// the drift, implicit in the drift it causes (u' = u − k_n J(u'), with the
/// secant `s.slope` of δ^{3/2}), the second at the next sweep, from the
/// overlap the drift actually reached. The clamp max(0, …) of Eq. 25 becomes a
/// floor on each half: the repulsion over the half step, Hertz plus
/// dissipation, is not negative (J ≥ −¼ dt k_h (δ_0^{3/2} + δ_1^{3/2})). A
/// pair that touches without having been stepped takes its whole first step
/// late, at most what stops its approach.
///
/// `u` = (v_i − v_j)·n̂ is the pair's normal approach speed now, `k_n` =
/// 1/m_i + 1/m_j, `k_h` = (2/3) E/(1−ν²) √r_red. Returns the repulsive impulse
/// J (on i: −J n̂, on j: +J n̂; u changes by −k_n J).
#[inline(always)]
pub fn normal_damper(a: f64, k_h: f64, s: &NormalState, u: f64, k_n: f64, dt: f64) -> f64 {
    let c = 2.0 / 3.0 * k_h * a;
    let mut j = second_half(c, k_h, s, dt);
    if s.last < 0.0 {
        j = j.min(u.max(0.0) / k_n);
    }
    if s.now <= 0.0 {
        return j;
    }
    // the first half of this step (the factor does not depend on u: off the chain)
    let g = 0.5 * c * s.slope * dt;
    let u1 = (u - k_n * j) * (1.0 / (1.0 + g * k_n));
    // the floor, with the secant's δ^{3/2} at the drift's end
    let p1 = s.now + s.slope * dt * u1;
    j + (g * u1).max(-0.25 * dt * k_h * (s.now + p1.max(0.0)))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::dem::contact::reduced_radius;

    fn law() -> ContactLaw {
        ContactLaw::new(&crate::Config::default())
    }

    fn grain(r: f64) -> (f64, f64) {
        let m = 3000.0 * 4.0 / 3.0 * std::f64::consts::PI * r * r * r;
        (1.0 / m, 1.0 / (0.4 * m * r * r))
    }

    fn factors(l: &ContactLaw, k: &PairConstants, bi: &Body, bj: &Body, dt: f64) -> DamperFactors {
        DamperFactors::new(l, k, (25e-6, 30e-6), (bi.inv_mass, bi.inv_inertia), (bj.inv_mass, bj.inv_inertia), dt)
    }

    /// A pair along x at overlap `ov`, radii 25 and 30 µm.
    fn setup(ov: f64) -> (PairConstants, V3, f64, Body, Body) {
        let (ri, rj) = (25e-6, 30e-6);
        let d = ri + rj - ov;
        let (mi, ii) = grain(ri);
        let (mj, ij) = grain(rj);
        let k = PairConstants::new(ri, rj);
        (
            k,
            [d, 0.0, 0.0],
            d,
            Body { inv_mass: mi, inv_inertia: ii, ..Default::default() },
            Body { inv_mass: mj, inv_inertia: ij, ..Default::default() },
        )
    }

    fn momenta(b: &[Body; 2], x: [V3; 2]) -> (V3, V3) {
        let mut p = [0.0; 3];
        let mut l = [0.0; 3];
        for (g, xg) in b.iter().zip(x) {
            let m = 1.0 / g.inv_mass;
            let c = cross(xg, g.v);
            for k in 0..3 {
                p[k] += m * g.v[k];
                l[k] += m * c[k] + g.w[k] / g.inv_inertia;
            }
        }
        (p, l)
    }

    fn energy(b: &[Body; 2]) -> f64 {
        b.iter().map(|g| 0.5 * dot(g.v, g.v) / g.inv_mass + 0.5 * dot(g.w, g.w) / g.inv_inertia).sum()
    }

    /// (2/3) k_h A, k_h of a 25 µm / 30 µm pair.
    fn normal_constants() -> (f64, f64, f64) {
        let l = law();
        let k_h = PairConstants::new(25e-6, 30e-6).k_hertz(&l);
        (l.dissipation, k_h, 2.0 / 3.0 * k_h * l.dissipation)
    }

    #[test]
    fn the_normal_dissipation_of_a_path_is_the_change_of_two_thirds_k_h_a_delta_to_the_three_halves() {
        // infinitely heavy grains (k_n = 0): the path is the one prescribed, the
        // drift the one predicted; the impulses of consecutive sweeps must add up
        // to (2/3) k_h A Δ(δ^{3/2}) over the whole path, approach and recession
        let (a, k_h, c) = normal_constants();
        let dt = 1e-8;
        let speeds = [0.05, 0.03, 0.01, -0.001, -0.002, -0.001];
        let mut delta = 1e-9;
        let mut s = NormalState::at_rest(delta);
        let start = pow15(delta);
        let mut total = 0.0;
        for (step, &u) in speeds.iter().enumerate() {
            s = normal_state(a, k_h, delta, &s, step > 0, u, 0.0, 0.0, dt);
            total += normal_damper(a, k_h, &s, u, 0.0, dt);
            delta += dt * u;
        }
        // the last step's second half, at the next sweep
        s = normal_state(a, k_h, delta, &s, true, 0.0, 0.0, 0.0, dt);
        total += second_half(c, k_h, &s, dt);
        let expect = c * (pow15(delta) - start);
        assert!(delta > 1e-9, "{delta}");
        assert!((total - expect).abs() <= 1e-9 * c * start, "{total} vs {expect}");
    }

    #[test]
    fn each_half_is_floored_at_zero_repulsion_and_a_late_first_step_never_reverses_the_approach() {
        let (a, k_h, c) = normal_constants();
        let dt = 1e-8;
        // receding at 1 m/s from 1 nm: A|u| = 3e-7 m ≫ δ, the clamp of Eq. 25 holds
        let s = normal_state(a, k_h, 1e-9, &NormalState::at_rest(1e-9), false, -1.0, 0.0, 0.0, dt);
        let j = normal_damper(a, k_h, &s, -1.0, 0.0, dt);
        let floor = -0.25 * dt * k_h * pow15(1e-9); // δ_1 < 0: only δ_0 counts
        assert!((j - floor).abs() <= 1e-12 * floor.abs(), "{j} vs {floor}");
        // a contact 10 nm deep that was never stepped, approaching at 0.1 m/s:
        // its late first step would be c δ^{3/2}, far more than stops it
        let (m_i, m_j) = (grain(25e-6).0, grain(30e-6).0);
        let k_n = m_i + m_j;
        let s = NormalState { last: NOT_STEPPED, now: pow15(1e-8), slope: 1.5 * 1e-4 };
        assert!(c * s.now > 0.1 / k_n);
        let j = normal_damper(a, k_h, &s, 0.1, k_n, dt);
        assert!((j * k_n / 0.1 - 1.0).abs() < 1e-12, "stopped, not reversed: {}", 0.1 - k_n * j);
    }

    #[test]
    fn the_first_half_is_implicit_in_the_drift_it_causes() {
        // a bonded pair approaching slowly (δ changes by 1e-3 of itself): the first
        // half is (1/2) c s dt u', u' = u / (1 + (1/2) c s dt k_n), the trapezoidal
        // factor, stable and never reversing the motion at any step
        let (a, k_h, c) = normal_constants();
        let k_n = grain(25e-6).0 + grain(30e-6).0;
        for dt in [1e-9, 1e-8, 1e-6] {
            let delta = 1e-9;
            let u = 1e-3 * delta / dt;
            let s = NormalState { last: pow15(delta), now: pow15(delta), slope: 1.5 * delta.sqrt() };
            let j = normal_damper(a, k_h, &s, u, k_n, dt);
            let g = 0.5 * c * s.slope * dt;
            let expect = g * u / (1.0 + g * k_n);
            assert!((j / expect - 1.0).abs() < 1e-12, "{dt:e}: {j} vs {expect}");
            assert!(u - k_n * j > 0.0 && u - k_n * j < u);
        }
    }

    #[test]
    fn pure_sliding_relaxes_by_the_backward_euler_factor() {
        let l = law();
        let (k, dv, d, mut bi, mut bj) = setup(1e-9);
        // translation only (no spin possible): K = 1/m_i + 1/m_j
        bi.inv_inertia = 0.0;
        bj.inv_inertia = 0.0;
        bi.v = [0.0, 1e-4, 0.0]; // far below the cap
        let dt = 1e-8;
        let kt = bi.inv_mass + bj.inv_mass;
        let y = relax_dampers(&l, &k, &factors(&l, &k, &bi, &bj, dt), dv, d, 1e-9, dt, &mut bi, &mut bj);
        assert!(!y.any());
        let u = bi.v[1] - bj.v[1];
        let expect = 1e-4 / (1.0 + l.tangential_damping * kt * dt);
        assert!((u / expect - 1.0).abs() < 1e-12, "{u} vs {expect}");
        assert_eq!((bi.v[0], bj.v[0], bi.v[2]), (0.0, 0.0, 0.0), "no normal or out-of-plane change");
    }

    #[test]
    fn sliding_with_spin_uses_the_contact_point_inertia() {
        // rolling off: for unequal grains its impulse would move the contact point too
        let l = ContactLaw { roll_twist_factor: 0.0, ..law() };
        let (k, dv, d, mut bi, mut bj) = setup(1e-9);
        bi.v = [0.0, 0.0, 2e-4];
        let dt = 3e-9;
        let (a_i, a_j) = (d * k.lever_i, d * (1.0 - k.lever_i));
        let kt = bi.inv_mass + bj.inv_mass + a_i * a_i * bi.inv_inertia + a_j * a_j * bj.inv_inertia;
        let f = factors(&l, &k, &bi, &bj, dt);
        relax_dampers(&l, &k, &f, dv, d, 1e-9, dt, &mut bi, &mut bj);
        // the contact point's tangential velocity after the step
        let n = [1.0, 0.0, 0.0];
        let spin = [a_i * bi.w[0] + a_j * bj.w[0], a_i * bi.w[1] + a_j * bj.w[1], a_i * bi.w[2] + a_j * bj.w[2]];
        let vc = bi.v[2] - bj.v[2] + cross(spin, n)[2];
        // the impulse f.sliding v_t changes v_t by the true contact-point inertia
        let expect = 2e-4 * (1.0 - kt * f.sliding);
        assert!((vc / expect - 1.0).abs() < 1e-9, "{vc} vs {expect}");
        // which is the backward-Euler factor up to the lever taken at touching (δ/r)
        assert!((expect / (2e-4 / (1.0 + l.tangential_damping * kt * dt)) - 1.0).abs() < 1e-4);
    }

    #[test]
    fn every_damper_conserves_momentum_angular_momentum_and_never_adds_energy() {
        let l = law();
        for (case, (v, w, dt)) in [
            ([0.0, 1e-3, -2e-3], [[50.0, -30.0, 10.0], [-5.0, 20.0, 40.0]], 1e-9),
            ([0.1, 2.0, -1.0], [[5e5, -3e5, 1e5], [-5e4, 2e5, 4e5]], 1e-8), // every damper at its cap
            ([0.0, 1e-6, 0.0], [[1.0, 0.0, 0.0], [0.0, 0.0, 1.0]], 1e-6),   // far past any explicit limit
        ]
        .into_iter()
        .enumerate()
        {
            let (k, dv, d, mut bi, mut bj) = setup(2e-9);
            bi.v = v;
            bi.w = w[0];
            bj.w = w[1];
            let x = [[0.0; 3], dv];
            let (p0, l0) = momenta(&[bi, bj], x);
            let e0 = energy(&[bi, bj]);
            let y = relax_dampers(&l, &k, &factors(&l, &k, &bi, &bj, dt), dv, d, 2e-9, dt, &mut bi, &mut bj);
            let (p1, l1) = momenta(&[bi, bj], x);
            let e1 = energy(&[bi, bj]);
            let ps = 1e-12 * (dot(p0, p0).sqrt() + 1e-30);
            let ls = 1e-12 * (dot(l0, l0).sqrt() + 1e-40);
            for c in 0..3 {
                assert!((p1[c] - p0[c]).abs() <= ps, "case {case}: momentum {p0:?} -> {p1:?}");
                assert!((l1[c] - l0[c]).abs() <= ls, "case {case}: angular momentum {l0:?} -> {l1:?}");
            }
            assert!(e1 <= e0 * (1.0 + 1e-14), "case {case}: energy grew {e0} -> {e1}");
            if case == 1 {
                assert!(y.sliding && y.twisting && y.rolling, "case 1 should be at every cap: {y:?}");
            }
        }
    }

    #[test]
    fn at_its_cap_a_damper_removes_cap_times_dt_and_the_branches_meet() {
        let l = law();
        let (k, dv, d, mut bi, mut bj) = setup(1e-9);
        bi.inv_inertia = 0.0;
        bj.inv_inertia = 0.0;
        let rr = reduced_radius(25e-6, 30e-6);
        let cap = l.sliding_cap(rr, 1e-9);
        let kt = bi.inv_mass + bj.inv_mass;
        let dt = 1e-8;
        // the speed at which the backward-Euler force equals the cap
        let u_star = cap / l.tangential_damping * (1.0 + l.tangential_damping * kt * dt);
        for (u, capped) in [(2.0 * u_star, true), (0.999 * u_star, false)] {
            let (mut a, mut b) = (bi, bj);
            a.v = [0.0, u, 0.0];
            let y = relax_dampers(&l, &k, &factors(&l, &k, &a, &b, dt), dv, d, 1e-9, dt, &mut a, &mut b);
            assert_eq!(y.sliding, capped);
            let impulse = (u - a.v[1]) / a.inv_mass; // on i
            if capped {
                assert!((impulse / (cap * dt) - 1.0).abs() < 1e-12, "{impulse} vs {}", cap * dt);
            } else {
                assert!(impulse < cap * dt && impulse > 0.99 * cap * dt);
            }
        }
    }

    #[test]
    fn twisting_and_rolling_relax_by_their_own_factors() {
        let l = law();
        let (k, dv, d, mut bi, mut bj) = setup(1e-9);
        bi.inv_mass = 0.0;
        bj.inv_mass = 0.0;
        bj.inv_inertia = 0.0;
        // twist about the normal (x) and roll about z, both slow (the rolling cap
        // 2 F_adh ξ is reached at ~0.01 rad/s, the twisting cap at ~2 rad/s)
        bi.w = [1.0, 0.0, 0.0];
        let dt = 1e-8;
        let eta = l.rotational_damping(k.r_red);
        let y = relax_dampers(&l, &k, &factors(&l, &k, &bi, &bj, dt), dv, d, 1e-9, dt, &mut bi, &mut bj);
        assert!(!y.any(), "{y:?} {bi:?}");
        let expect = 1.0 / (1.0 + eta * bi.inv_inertia * dt);
        assert!((bi.w[0] / expect - 1.0).abs() < 1e-12, "{} vs {expect}", bi.w[0]);
        // rolling: grain i spins about z, pinned (no sliding response: inv_mass 0, and
        // the lever spin makes a sliding velocity that the sliding damper takes first)
        let (k, dv, d, mut bi, mut bj) = setup(1e-9);
        bi.inv_mass = 0.0;
        bj.inv_mass = 0.0;
        bj.inv_inertia = 0.0;
        bi.w = [0.0, 0.0, 1e-3];
        let f = factors(&l, &k, &bi, &bj, dt);
        let y = relax_dampers(&l, &k, &f, dv, d, 1e-9, dt, &mut bi, &mut bj);
        assert!(!y.any(), "{y:?}");
        let a_i = d * k.lever_i;
        let after_sliding = 1e-3 * (1.0 - a_i * a_i * bi.inv_inertia * f.sliding);
        let expect = after_sliding / (1.0 + eta * bi.inv_inertia * dt);
        assert!((bi.w[2] / expect - 1.0).abs() < 1e-12, "{} vs {expect}", bi.w[2]);
    }
}
