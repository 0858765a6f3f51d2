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

use super::lanes::{cross, dot, select3, Real, R3};
use super::ringl_urbassek::{ContactLaw, PairConstants};
use crate::geometry::vec3::V3;

/// One grain as the damper step sees it: velocity, angular velocity and its
/// inverse mass and moment of inertia (0 for a grain held fixed); with `R` =
/// [`Lanes`], one grain per lane.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Body<R = f64> {
    pub v: R3<R>,
    pub w: R3<R>,
    pub inv_mass: R,
    pub inv_inertia: R,
}

/// Which dampers were at their caps (yielding) in the step (a [`LaneMask`]
/// each for pairs side by side).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Yield<M = bool> {
    pub sliding: M,
    pub twisting: M,
    pub rolling: M,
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
fn impulse_factor<R: Real>(linear: R, cap2: R, dt: f64, u2: R) -> (R, R::Mask) {
    let dt_r = R::splat(dt);
    let capped = (linear * linear * u2).gt(cap2 * dt_r * dt_r);
    (R::select(capped, dt_r * (cap2 / u2).sqrt(), linear), capped)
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
pub struct Impulses<R = f64> {
    pub linear: R3<R>,
    pub angular_i: R3<R>,
    pub angular_j: R3<R>,
}

impl<R: Real> Impulses<R> {
    /// The grains' velocities changed by the impulses.
    #[inline(always)]
    pub fn apply(&self, bi: &mut Body<R>, bj: &mut Body<R>) {
        for c in 0..3 {
            bi.v[c] = bi.v[c] + bi.inv_mass * self.linear[c];
            bj.v[c] = bj.v[c] - bj.inv_mass * self.linear[c];
            bi.w[c] = bi.w[c] + bi.inv_inertia * self.angular_i[c];
            bj.w[c] = bj.w[c] + bj.inv_inertia * self.angular_j[c];
        }
    }

    /// The impulses with the opposite sign.
    #[inline(always)]
    pub fn negated(&self) -> Self {
        Impulses { linear: self.linear.map(|c| -c), angular_i: self.angular_i.map(|c| -c), angular_j: self.angular_j.map(|c| -c) }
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
pub fn unit_normal<R: Real>(d_vec: R3<R>, d: R) -> R3<R> {
    let inv_d = R::splat(1.0) / d;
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
    let pair = DamperPair { r_red: k.r_red, lever_i: k.lever_i, sliding: f.sliding, rotation: f.rotation };
    dampers_of(law, &pair, n, d, overlap, dt, bi, bj)
}

/// What the dampers of a pair need of its constants and factors
/// ([`PairConstants`], [`DamperFactors`]), one pair per lane.
#[derive(Debug, Clone, Copy, Default)]
pub struct DamperPair<R> {
    pub r_red: R,
    pub lever_i: R,
    pub sliding: R,
    pub rotation: R,
}

/// [`damper_impulses_along`] for one pair (`R` = `f64`) or several side by side
/// (`R` = [`Lanes`]: each lane the scalar result to the bit).
#[inline(always)]
#[allow(clippy::too_many_arguments)]
pub fn dampers_of<R: Real>(
    law: &ContactLaw,
    k: &DamperPair<R>,
    n: R3<R>,
    d: R,
    overlap: R,
    dt: f64,
    bi: &Body<R>,
    bj: &Body<R>,
) -> (Yield<R::Mask>, Impulses<R>) {
    let zero = R::splat(0.0);
    let a_i = d * k.lever_i;
    let a_j = d - a_i;
    // The three dampers act in turn, each on the velocities the last one left.
    // Their effects are tracked on the pair's relative motion and applied to
    // the grains once at the end: the sliding impulse P (⊥ n̂) turns the relative
    // spin by (a_i/I_i − a_j/I_j) n̂ × P, which has no twisting part; the
    // twisting impulse (∥ n̂) has no rolling part.
    let w_rel = [bi.w[0] - bj.w[0], bi.w[1] - bj.w[1], bi.w[2] - bj.w[2]];

    // sliding, Eq. 26: the contact point's tangential velocity
    let rel = [bi.v[0] - bj.v[0], bi.v[1] - bj.v[1], bi.v[2] - bj.v[2]];
    let spin = [a_i * bi.w[0] + a_j * bj.w[0], a_i * bi.w[1] + a_j * bj.w[1], a_i * bi.w[2] + a_j * bj.w[2]];
    let sc = cross(spin, n);
    let v_c = [rel[0] + sc[0], rel[1] + sc[1], rel[2] + sc[2]];
    let vn = dot(v_c, n);
    let v_t = [v_c[0] - vn * n[0], v_c[1] - vn * n[1], v_c[2] - vn * n[2]];
    let vt2 = dot(v_t, v_t);
    // (where v_t = 0 nothing slides: the impulse stays 0)
    let slides = vt2.gt(zero);
    // an impulse P ⊥ n̂ at the contact changes v_t by K P
    let cap = R::splat(0.5 * law.shear_modulus) * k.r_red * overlap;
    let (c, capped) = impulse_factor(k.sliding, cap * cap, dt, vt2);
    let sliding = slides & capped;
    let p = select3(slides, [-c * v_t[0], -c * v_t[1], -c * v_t[2]], [zero; 3]);
    let np = select3(slides, cross(n, p), [zero; 3]);
    let turn = a_i * bi.inv_inertia - a_j * bj.inv_inertia;
    let w_rel = select3(slides, [w_rel[0] + turn * np[0], w_rel[1] + turn * np[1], w_rel[2] + turn * np[2]], w_rel);

    // twisting and rolling, Eqs. 28–29: an angular impulse L on i, −L on j
    // changes the relative spin by (1/I_i + 1/I_j) L
    let tw = dot(w_rel, n);
    let twists = tw.ne(zero);
    // cap (G/3π) a³ with a² = δ r_red, squared: no root
    let c = R::splat(law.shear_modulus / (3.0 * std::f64::consts::PI)) * k.r_red * overlap;
    let (c, capped) = impulse_factor(k.rotation, c * c * k.r_red * overlap, dt, tw * tw);
    let twisting = twists & capped;
    let l = select3(twists, [-c * tw * n[0], -c * tw * n[1], -c * tw * n[2]], [zero; 3]);
    let w_ro = [w_rel[0] - tw * n[0], w_rel[1] - tw * n[1], w_rel[2] - tw * n[2]];
    let ro2 = dot(w_ro, w_ro);
    let rolls = ro2.gt(zero);
    // 2 F_adh ξ, F_adh = 4π γ r_red (Eq. 1)
    let cap =
        R::splat(2.0) * (R::splat(4.0 * std::f64::consts::PI * law.surface_energy) * k.r_red) * R::splat(law.critical_rolling_displacement);
    let (c, capped) = impulse_factor(k.rotation, cap * cap, dt, ro2);
    let rolling = rolls & capped;
    let l = select3(rolls, [l[0] - c * w_ro[0], l[1] - c * w_ro[1], l[2] - c * w_ro[2]], l);
    let y = Yield { sliding, twisting, rolling };
    let imp = Impulses {
        linear: p,
        angular_i: [a_i * np[0] + l[0], a_i * np[1] + l[1], a_i * np[2] + l[2]],
        angular_j: [a_j * np[0] - l[0], a_j * np[1] - l[1], a_j * np[2] - l[2]],
    };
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
pub struct NormalState<R = f64> {
    pub last: R,
    pub now: R,
    pub slope: R,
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
fn second_half<R: Real>(c: R, k_h: R, s: &NormalState<R>, dt: f64) -> R {
    let zero = R::splat(0.0);
    let now = s.now.max(zero);
    let stepped = (R::splat(0.5) * c * (now - s.last)).max(R::splat(-0.25 * dt) * k_h * (s.last + now));
    R::select(s.last.ge(zero), stepped, R::select(s.now.gt(zero), c * now, zero))
}

/// [`second_half`] for one pair: the impulse of the normal dissipation
/// still due from its last step (`c` = (2/3) k_h A with A = `a`), which a
/// pair that leaves the sweep takes at once (the local stepping).
pub fn normal_impulse_due(a: f64, k_h: f64, s: &NormalState, dt: f64) -> f64 {
    second_half(2.0 / 3.0 * k_h * a, k_h, s, dt)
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
    normal_state_of(a, k_h, overlap, prev, shift, u_end, f, k_n, dt)
}

/// [`pow15`] for one pair or several side by side.
#[inline(always)]
pub fn pow15_of<R: Real>(overlap: R) -> R {
    let zero = R::splat(0.0);
    R::select(overlap.gt(zero), overlap * overlap.sqrt(), zero)
}

/// [`normal_state`] for one pair (`R` = `f64`) or several side by side (`R` =
/// [`Lanes`]: each lane the scalar result to the bit).
#[inline(always)]
#[allow(clippy::too_many_arguments)]
pub fn normal_state_of<R: Real>(
    a: f64,
    k_h: R,
    overlap: R,
    prev: &NormalState<R>,
    shift: bool,
    u_end: R,
    f: R,
    k_n: R,
    dt: f64,
) -> NormalState<R> {
    let zero = R::splat(0.0);
    let last = if shift { prev.now } else { prev.last };
    let sd = overlap.sqrt();
    let mut s = NormalState { last, now: overlap * sd, slope: R::splat(1.5) * sd };
    let c = R::splat(2.0 / 3.0) * k_h * R::splat(a);
    let du = R::splat(dt) * (u_end + k_n * (R::splat(0.5 * dt) * f - second_half(c, k_h, &s, dt)));
    s.slope = R::select(du.abs().gt(R::splat(1e-12) * overlap), (pow15_of(overlap + du) - s.now) / du, s.slope);
    // (apart: not stepped)
    let apart = overlap.le(zero);
    NormalState { last, now: R::select(apart, R::splat(NOT_STEPPED), s.now), slope: R::select(apart, zero, s.slope) }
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
    normal_damper_of(a, k_h, s, u, k_n, dt)
}

/// [`normal_damper`] for one pair (`R` = `f64`) or several side by side (`R` =
/// [`Lanes`]: each lane the scalar result to the bit).
#[inline(always)]
pub fn normal_damper_of<R: Real>(a: f64, k_h: R, s: &NormalState<R>, u: R, k_n: R, dt: f64) -> R {
    let zero = R::splat(0.0);
    let c = R::splat(2.0 / 3.0) * k_h * R::splat(a);
    let j = second_half(c, k_h, s, dt);
    let j = R::select(s.last.lt(zero), j.min(u.max(zero) / k_n), j);
    // the first half of this step (the factor does not depend on u: off the chain)
    let g = R::splat(0.5) * c * s.slope * R::splat(dt);
    let u1 = (u - k_n * j) * (R::splat(1.0) / (R::splat(1.0) + g * k_n));
    // the floor, with the secant's δ^{3/2} at the drift's end
    let p1 = s.now + s.slope * R::splat(dt) * u1;
    let first = j + (g * u1).max(R::splat(-0.25 * dt) * k_h * (s.now + p1.max(zero)));
    R::select(s.now.le(zero), j, first)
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

    /// Pairs side by side give each pair's scalar result to the bit: the dampers
    /// below and at their caps, without sliding or twisting (exact zeros), and
    /// the normal dissipation of a new, a stepped and a just-separated pair.
    #[test]
    fn the_dampers_side_by_side_give_the_scalar_results_to_the_bit() {
        use super::super::lanes::{lane3, Lanes, LANES};
        let l = law();
        let dt = 1e-8;
        let mut seed = 12345u64;
        let mut rnd = || {
            seed = seed.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            (seed >> 11) as f64 / (1u64 << 53) as f64 - 0.5
        };
        let mut checked = [0usize; 4];
        for round in 0..200 {
            let mut cases = vec![];
            for lane in 0..LANES {
                let (ri, rj) = (20e-6 * (1.0 + rnd()), 30e-6 * (1.0 + rnd()));
                let ov = 1e-8 * (1.0 + rnd());
                let n = {
                    let v = [rnd(), rnd(), rnd()];
                    let d = dot(v, v).sqrt();
                    v.map(|c| c / d)
                };
                let (mi, ii) = grain(ri);
                let (mj, ij) = grain(rj);
                // speeds from creep (below the caps) to fast (at them); some exactly at rest
                let scale = 10f64.powf(-6.0 + 8.0 * (rnd() + 0.5));
                let at_rest = (round + lane) % 5 == 0;
                let spin = (round + lane) % 7 == 0;
                let v = |r: &mut dyn FnMut() -> f64| if at_rest { [0.0; 3] } else { [scale * r(), scale * r(), scale * r()] };
                let bi =
                    Body { v: v(&mut rnd), w: if spin { [0.0; 3] } else { v(&mut rnd).map(|c| c / ri) }, inv_mass: mi, inv_inertia: ii };
                let bj =
                    Body { v: v(&mut rnd), w: if spin { [0.0; 3] } else { v(&mut rnd).map(|c| c / rj) }, inv_mass: mj, inv_inertia: ij };
                let k = PairConstants::new(ri, rj);
                let f = DamperFactors::new(&l, &k, (ri, rj), (mi, ii), (mj, ij), dt);
                let p15 = |o: f64| pow15(o);
                let s = match (round + lane) % 4 {
                    0 => NormalState::default(),
                    1 => NormalState { last: NOT_STEPPED, now: p15(ov), slope: 1.5 * ov.sqrt() },
                    2 => NormalState { last: p15(ov * (1.0 + 0.1 * rnd())), now: NOT_STEPPED, slope: 0.0 },
                    _ => NormalState { last: p15(ov * (1.0 + 0.1 * rnd())), now: p15(ov), slope: 1.5 * ov.sqrt() },
                };
                let u = scale * rnd();
                cases.push((k, f, n, ri + rj - ov, ov, bi, bj, s, u));
            }
            let g = |get: &dyn Fn(usize) -> f64| Lanes(std::array::from_fn(get));
            let g3 = |get: &dyn Fn(usize) -> V3| [0, 1, 2].map(|c| g(&|q| get(q)[c]));
            let body = |get: &dyn Fn(usize) -> Body| Body {
                v: g3(&|q| get(q).v),
                w: g3(&|q| get(q).w),
                inv_mass: g(&|q| get(q).inv_mass),
                inv_inertia: g(&|q| get(q).inv_inertia),
            };
            let pair = DamperPair {
                r_red: g(&|q| cases[q].0.r_red),
                lever_i: g(&|q| cases[q].0.lever_i),
                sliding: g(&|q| cases[q].1.sliding),
                rotation: g(&|q| cases[q].1.rotation),
            };
            let (bi, bj) = (body(&|q| cases[q].5), body(&|q| cases[q].6));
            let (y, imp) = dampers_of(&l, &pair, g3(&|q| cases[q].2), g(&|q| cases[q].3), g(&|q| cases[q].4), dt, &bi, &bj);
            let ns = NormalState { last: g(&|q| cases[q].7.last), now: g(&|q| cases[q].7.now), slope: g(&|q| cases[q].7.slope) };
            let k_h = g(&|q| cases[q].0.k_hertz(&l));
            let k_n = g(&|q| cases[q].5.inv_mass + cases[q].6.inv_mass);
            let jn = normal_damper_of(l.dissipation, k_h, &ns, g(&|q| cases[q].8), k_n, dt);
            for (q, (k, f, n, d, ov, bi, bj, s, u)) in cases.iter().enumerate() {
                let (ys, is) = damper_impulses_along(&l, k, f, *n, *d, *ov, dt, bi, bj);
                let bits = |v: V3| v.map(f64::to_bits);
                assert_eq!(bits(lane3(&imp.linear, q)), bits(is.linear), "round {round} lane {q}");
                assert_eq!(bits(lane3(&imp.angular_i, q)), bits(is.angular_i), "round {round} lane {q}");
                assert_eq!(bits(lane3(&imp.angular_j, q)), bits(is.angular_j), "round {round} lane {q}");
                assert_eq!((y.sliding.lane(q), y.twisting.lane(q), y.rolling.lane(q)), (ys.sliding, ys.twisting, ys.rolling));
                let js = normal_damper(l.dissipation, k.k_hertz(&l), s, *u, bi.inv_mass + bj.inv_mass, dt);
                assert_eq!(jn.0[q].to_bits(), js.to_bits(), "round {round} lane {q}");
                checked[0] += ys.sliding as usize;
                checked[1] += (!ys.sliding && is.linear != [0.0; 3]) as usize;
                checked[2] += ys.rolling as usize;
                checked[3] += (is.linear == [0.0; 3]) as usize;
            }
        }
        // every branch was taken: sliding at and below its cap, rolling at its cap, nothing sliding
        assert!(checked.iter().all(|&c| c > 10), "{checked:?}");
    }
}
