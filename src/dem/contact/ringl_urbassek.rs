//! The Ringl & Urbassek (2012) contact law as the paper writes it (Eqs. 24–29):
//! DMT adhesion, Hertz repulsion with viscoelastic damping, viscous sliding,
//! twisting and rolling friction, each capped. Plain functions of plain numbers.
//!
//! Conventions (docs/model.md): n̂ points from grain i to grain j; the overlap
//! is δ = r_i + r_j − |x_j − x_i|; v_n = (v_i − v_j)·n̂ = dδ/dt; forces and
//! moments returned act on grain i (grain j gets the opposite force and the
//! opposite twisting and rolling moments). The contact point divides the
//! centre distance in the ratio of the radii, so the friction force makes no
//! net moment about the pair and angular momentum is conserved.

use super::{adhesion_force, reduced_radius};

use crate::geometry::vec3::{add, cross, dot, norm, scale, sub, V3};

/// Material and damping constants of the contact law.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ContactLaw {
    /// γ (J m⁻²).
    pub surface_energy: f64,
    /// E/(1 − ν²) (Pa).
    pub effective_modulus: f64,
    /// G = E/(2(1 + ν)) (Pa).
    pub shear_modulus: f64,
    /// A of Eq. 25 (s).
    pub dissipation: f64,
    /// η_tang of Eq. 26 (kg s⁻¹).
    pub tangential_damping: f64,
    /// c of η_roll = η_twist = c r_red² η_tang (docs/model.md).
    pub roll_twist_factor: f64,
    /// Reading of the rolling and twisting damping (`dem.roll_twist_damping`).
    pub roll_twist_damping: crate::config::RollTwistDamping,
    /// ξ_yield (m).
    pub critical_rolling_displacement: f64,
    /// How the dampers are stepped (`dem.friction_integration`): the DEM and the
    /// two-grain collision follow it.
    pub friction_integration: crate::config::FrictionIntegration,
    /// How the normal dissipation is stepped with implicit friction
    /// (`dem.normal_dissipation`).
    pub normal_dissipation: crate::config::NormalDissipation,
    /// Gauss–Seidel sweeps of the implicit dampers per step (`dem.damper_sweeps`).
    pub damper_sweeps: u32,
    /// The damper sweep started from the last step's impulses (`dem.damper_warm_start`).
    pub damper_warm_start: bool,
    /// The step while nothing is fast, as a multiple of the DEM's step
    /// (`dem.quiet_step_factor`; `Dem::run_quiet`).
    pub quiet_step_factor: f64,
    /// The step while every pair creeps, as a multiple of the DEM's step
    /// (`dem.creep_step_factor`; `Dem::run_quiet`).
    pub creep_step_factor: f64,
    /// The quiet and creep steps' test leaves out pairs that cannot close
    /// their gap within the window (`dem.quiet_gap_test`; `Dem::run_quiet`).
    pub quiet_gap_test: bool,
    /// The flight time one choice of the step holds for (s; 0: the whole
    /// call; `dem.step_choice_window_s`; `Dem::run_quiet`).
    pub step_choice_window_s: f64,
    /// Most grains whose pairs' normal forces a long step takes in substeps
    /// (0: none; `dem.local_step_max_grains`; `Dem::run_quiet`).
    pub local_step_max_grains: usize,
    /// The substeps' dampers and longest substep (`dem.local_substep_friction`,
    /// `dem.local_implicit_substep_s`).
    pub local_substep_friction: crate::config::FrictionIntegration,
    pub local_implicit_substep_s: f64,
}

impl ContactLaw {
    pub fn new(cfg: &crate::Config) -> Self {
        let m = &cfg.material;
        ContactLaw {
            surface_energy: m.surface_energy_J_m2,
            effective_modulus: m.youngs_modulus_Pa / (1.0 - m.poisson_ratio * m.poisson_ratio),
            shear_modulus: m.youngs_modulus_Pa / (2.0 * (1.0 + m.poisson_ratio)),
            dissipation: cfg.dem.dissipation_s,
            tangential_damping: cfg.dem.tangential_damping_kg_s,
            roll_twist_factor: cfg.dem.roll_twist_damping_factor,
            roll_twist_damping: cfg.dem.roll_twist_damping,
            critical_rolling_displacement: m.critical_rolling_displacement_m,
            friction_integration: cfg.dem.friction_integration,
            normal_dissipation: cfg.dem.normal_dissipation,
            damper_sweeps: cfg.dem.damper_sweeps,
            damper_warm_start: cfg.dem.damper_warm_start,
            quiet_step_factor: cfg.dem.quiet_step_factor,
            creep_step_factor: cfg.dem.creep_step_factor,
            quiet_gap_test: cfg.dem.quiet_gap_test,
            step_choice_window_s: cfg.dem.step_choice_window_s,
            local_step_max_grains: cfg.dem.local_step_max_grains,
            local_substep_friction: cfg.dem.local_substep_friction,
            local_implicit_substep_s: cfg.dem.local_implicit_substep_s,
        }
    }

    /// Net normal force of Eqs. 1 and 25 along n̂ on grain i (positive pulls i
    /// towards j): F_adh − max(0, (2/3) E/(1−ν²) √r_red (δ^{3/2} + A v_n √δ)),
    /// zero without overlap.
    #[inline]
    pub fn normal_force(&self, r_red: f64, overlap: f64, v_n: f64) -> f64 {
        if overlap <= 0.0 {
            return 0.0;
        }
        let sd = overlap.sqrt();
        let rep = (2.0 / 3.0 * self.effective_modulus * r_red.sqrt() * (overlap * sd + self.dissipation * v_n * sd)).max(0.0);
        adhesion_force(self.surface_energy, r_red) - rep
    }

    /// Cap of the sliding force, Eq. 26: (G/2π) π a² with a² = δ r_red (Eq. 5).
    #[inline]
    pub fn sliding_cap(&self, r_red: f64, overlap: f64) -> f64 {
        0.5 * self.shear_modulus * overlap.max(0.0) * r_red
    }

    /// Cap of the twisting moment, Eq. 28: (G/3π) a³.
    #[inline]
    pub fn twisting_cap(&self, r_red: f64, overlap: f64) -> f64 {
        let a = (overlap.max(0.0) * r_red).sqrt();
        self.shear_modulus / (3.0 * std::f64::consts::PI) * a * a * a
    }

    /// Cap of the rolling moment, Eq. 29: 2 F_adh ξ_yield.
    #[inline]
    pub fn rolling_cap(&self, r_red: f64) -> f64 {
        2.0 * adhesion_force(self.surface_energy, r_red) * self.critical_rolling_displacement
    }

    /// Whether the dampers are stepped implicitly ([`super::implicit`]).
    #[inline]
    pub fn implicit_friction(&self) -> bool {
        self.friction_integration == crate::config::FrictionIntegration::Implicit
    }

    /// Whether the normal dissipation is an impulse of the path in the damper
    /// sweep ([`super::implicit::normal_damper`]) rather than a force.
    #[inline]
    pub fn path_dissipation(&self) -> bool {
        self.implicit_friction() && self.normal_dissipation == crate::config::NormalDissipation::Path
    }

    /// η_roll = η_twist (kg m² s⁻¹) of a pair of reduced radius `r_red`, in the
    /// reading of `dem.roll_twist_damping`: c r_red² η_tang ("consistent"), or
    /// c (2 r_red)³ η_tang × 1 m⁻¹ ("as-printed": the paper's c r³ η_tang with r
    /// in metres; 2 r_red is the grain radius of equal grains).
    #[inline]
    pub fn rotational_damping(&self, r_red: f64) -> f64 {
        let length2 = match self.roll_twist_damping {
            crate::config::RollTwistDamping::Consistent => r_red * r_red,
            // (2 r_red)³ / (1 m)
            crate::config::RollTwistDamping::AsPrinted => 8.0 * r_red * r_red * r_red,
        };
        self.roll_twist_factor * length2 * self.tangential_damping
    }
}

/// Two grains: positions, velocities, angular velocities, radii.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Pair {
    pub x_i: V3,
    pub x_j: V3,
    pub v_i: V3,
    pub v_j: V3,
    pub w_i: V3,
    pub w_j: V3,
    pub r_i: f64,
    pub r_j: f64,
}

/// What a contact does to grain i (j gets −force, and −twist −roll moments).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct ContactResult {
    pub overlap: f64,
    pub force_i: V3,
    /// Total moment on i (friction lever + twisting + rolling).
    pub torque_i: V3,
    /// Total moment on j.
    pub torque_j: V3,
    /// Which friction terms were at their caps (yielding).
    pub sliding_capped: bool,
    pub twisting_capped: bool,
    pub rolling_capped: bool,
}

/// Eqs. 24–29 for one pair; `None` if the grains do not overlap.
#[inline]
pub fn contact(law: &ContactLaw, p: &Pair) -> Option<ContactResult> {
    let d_vec = sub(p.x_j, p.x_i);
    let d = norm(d_vec);
    let overlap = p.r_i + p.r_j - d;
    if overlap <= 0.0 || d == 0.0 {
        return None;
    }
    let n = scale(d_vec, 1.0 / d);
    let r_red = reduced_radius(p.r_i, p.r_j);
    // lever arms to the common contact point
    let a_i = d * p.r_i / (p.r_i + p.r_j);
    let a_j = d * p.r_j / (p.r_i + p.r_j);
    let v_rel = sub(p.v_i, p.v_j);
    let v_n = dot(v_rel, n);
    let f_n = law.normal_force(r_red, overlap, v_n);
    let mut force = scale(n, f_n);
    let mut res = ContactResult { overlap, ..Default::default() };

    // sliding, Eq. 26, along the relative tangential velocity of the contact point
    let v_c = add(v_rel, cross(add(scale(p.w_i, a_i), scale(p.w_j, a_j)), n));
    let v_t = sub(v_c, scale(n, dot(v_c, n)));
    let vt2 = dot(v_t, v_t);
    let mut torque_i = [0.0; 3];
    let mut torque_j = [0.0; 3];
    if vt2 > 0.0 {
        // compare squares: the square root is needed only at the cap
        let cap = law.sliding_cap(r_red, overlap);
        let eta = law.tangential_damping;
        res.sliding_capped = eta * eta * vt2 > cap * cap;
        let f_t = if res.sliding_capped { scale(v_t, -cap / vt2.sqrt()) } else { scale(v_t, -eta) };
        force = add(force, f_t);
        // friction acts at the contact point: a_i n̂ from i, −a_j n̂ from j (force −f_t)
        torque_i = cross(scale(n, a_i), f_t);
        torque_j = cross(scale(n, a_j), f_t);
    }
    // twisting and rolling, Eqs. 28–29, from the relative angular velocity
    let w_rel = sub(p.w_i, p.w_j);
    let w_tw = scale(n, dot(w_rel, n));
    let w_ro = sub(w_rel, w_tw);
    let eta = law.rotational_damping(r_red);
    let mut m_rot = [0.0; 3];
    let tw2 = dot(w_tw, w_tw);
    if tw2 > 0.0 {
        let cap = law.twisting_cap(r_red, overlap);
        res.twisting_capped = eta * eta * tw2 > cap * cap;
        m_rot = add(m_rot, if res.twisting_capped { scale(w_tw, -cap / tw2.sqrt()) } else { scale(w_tw, -eta) });
    }
    let ro2 = dot(w_ro, w_ro);
    if ro2 > 0.0 {
        let cap = law.rolling_cap(r_red);
        res.rolling_capped = eta * eta * ro2 > cap * cap;
        m_rot = add(m_rot, if res.rolling_capped { scale(w_ro, -cap / ro2.sqrt()) } else { scale(w_ro, -eta) });
    }
    res.force_i = force;
    res.torque_i = add(torque_i, m_rot);
    res.torque_j = sub(torque_j, m_rot);
    Some(res)
}

/// The constants of one pair, computed once per neighbour-list build (the
/// many-grain DEM evaluates [`contact_with`] with them; [`contact`] recomputes
/// them each call and is the reference the tests compare against). Only what
/// needs a square root or a division is stored (24 bytes: the pair loop is
/// bound by memory traffic); the rest is a product with a law constant.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct PairConstants {
    pub r_red: f64,
    pub sqrt_r_red: f64,
    /// r_i/(r_i + r_j): the contact point's lever ratio from grain i.
    pub lever_i: f64,
}

impl PairConstants {
    pub fn new(r_i: f64, r_j: f64) -> Self {
        let r_red = reduced_radius(r_i, r_j);
        PairConstants { r_red, sqrt_r_red: r_red.sqrt(), lever_i: r_i / (r_i + r_j) }
    }

    /// F_adh of Eq. 1 (N).
    #[inline]
    pub fn f_adh(&self, law: &ContactLaw) -> f64 {
        4.0 * std::f64::consts::PI * law.surface_energy * self.r_red
    }

    /// (2/3) E/(1−ν²) √r_red of Eq. 25.
    #[inline]
    pub fn k_hertz(&self, law: &ContactLaw) -> f64 {
        2.0 / 3.0 * law.effective_modulus * self.sqrt_r_red
    }
}

/// The net normal force of Eqs. 1 and 25 on grain i along n̂ for a pair that
/// overlaps by `overlap` > 0 and approaches at `v_n`: F_adh − max(0, (2/3)
/// E/(1−ν²) √r_red (δ^{3/2} + A v_n √δ)), with the pair's constants.
#[inline]
pub fn normal_force_with(law: &ContactLaw, k: &PairConstants, overlap: f64, v_n: f64) -> f64 {
    normal_force_of(law, k.f_adh(law), k.k_hertz(law), overlap, v_n)
}

/// [`normal_force_with`] from F_adh and k_h = (2/3) E/(1−ν²) √r_red, for one
/// pair or several side by side (`super::lanes`).
#[inline(always)]
pub fn normal_force_of<R: super::lanes::Real>(law: &ContactLaw, f_adh: R, k_h: R, overlap: R, v_n: R) -> R {
    let sd = overlap.sqrt();
    f_adh - (k_h * (overlap * sd + R::splat(law.dissipation) * v_n * sd)).max(R::splat(0.0))
}

/// Eqs. 24–29 for a pair already known to overlap, `d_vec` = x_j − x_i with
/// |d_vec| = `d` > 0 and overlap = r_i + r_j − d > 0: the same arithmetic as
/// [`contact`] with the pair's constants precomputed.
#[inline]
#[allow(clippy::too_many_arguments)]
pub fn contact_with(law: &ContactLaw, k: &PairConstants, d_vec: V3, d: f64, overlap: f64, v_rel: V3, w_i: V3, w_j: V3) -> ContactResult {
    let n = scale(d_vec, 1.0 / d);
    let a_i = d * k.lever_i;
    let a_j = d - a_i;
    let v_n = dot(v_rel, n);
    let sd = overlap.sqrt();
    let f_adh = k.f_adh(law);
    let mut force = scale(n, normal_force_with(law, k, overlap, v_n));
    let mut res = ContactResult { overlap, ..Default::default() };
    let v_c = add(v_rel, cross(add(scale(w_i, a_i), scale(w_j, a_j)), n));
    let v_t = sub(v_c, scale(n, dot(v_c, n)));
    let vt2 = dot(v_t, v_t);
    let mut torque_i = [0.0; 3];
    let mut torque_j = [0.0; 3];
    if vt2 > 0.0 {
        let cap = 0.5 * law.shear_modulus * k.r_red * overlap;
        let eta = law.tangential_damping;
        res.sliding_capped = eta * eta * vt2 > cap * cap;
        let f_t = if res.sliding_capped { scale(v_t, -cap / vt2.sqrt()) } else { scale(v_t, -eta) };
        force = add(force, f_t);
        torque_i = cross(scale(n, a_i), f_t);
        torque_j = cross(scale(n, a_j), f_t);
    }
    let w_rel = sub(w_i, w_j);
    let w_tw = scale(n, dot(w_rel, n));
    let w_ro = sub(w_rel, w_tw);
    let eta = law.rotational_damping(k.r_red);
    let mut m_rot = [0.0; 3];
    let tw2 = dot(w_tw, w_tw);
    if tw2 > 0.0 {
        let cap = law.shear_modulus / (3.0 * std::f64::consts::PI) * k.r_red * k.sqrt_r_red * overlap * sd;
        res.twisting_capped = eta * eta * tw2 > cap * cap;
        m_rot = add(m_rot, if res.twisting_capped { scale(w_tw, -cap / tw2.sqrt()) } else { scale(w_tw, -eta) });
    }
    let ro2 = dot(w_ro, w_ro);
    if ro2 > 0.0 {
        let cap = 2.0 * f_adh * law.critical_rolling_displacement;
        res.rolling_capped = eta * eta * ro2 > cap * cap;
        m_rot = add(m_rot, if res.rolling_capped { scale(w_ro, -cap / ro2.sqrt()) } else { scale(w_ro, -eta) });
    }
    res.force_i = force;
    res.torque_i = add(torque_i, m_rot);
    res.torque_j = sub(torque_j, m_rot);
    res
}

#[cfg(test)]
mod tests {
    #[test]
    fn precomputed_kernel_equals_the_reference_kernel() {
        use rand::{RngExt, SeedableRng};
        let l = law();
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(3);
        let mut u = |a: f64| a * (2.0 * rng.random::<f64>() - 1.0);
        for case in 0..2000 {
            let (ri, rj) = (10e-6 + u(5e-6), 30e-6 + u(20e-6));
            let dir = {
                let v = [u(1.0), u(1.0), u(1.0)];
                scale(v, 1.0 / norm(v))
            };
            let overlap = 1e-10 + (1e-8 + u(1e-8)).abs();
            let x_i = [u(1e-3), u(1e-3), u(1e-3)];
            let x_j = add(x_i, scale(dir, ri + rj - overlap));
            let speed = if case % 2 == 0 { 1e-3 } else { 10.0 };
            let p = Pair {
                x_i,
                x_j,
                v_i: [u(speed), u(speed), u(speed)],
                v_j: [u(speed), u(speed), u(speed)],
                w_i: [u(1e4), u(1e4), u(1e4)],
                w_j: [u(1e4), u(1e4), u(1e4)],
                r_i: ri,
                r_j: rj,
            };
            let a = contact(&l, &p).unwrap();
            let d_vec = sub(p.x_j, p.x_i);
            let d = norm(d_vec);
            let ov = ri + rj - d;
            let k = PairConstants::new(ri, rj);
            let b = contact_with(&l, &k, d_vec, d, ov, sub(p.v_i, p.v_j), p.w_i, p.w_j);
            let close = |x: V3, y: V3| norm(sub(x, y)) <= 1e-12 * norm(x).max(1e-300);
            assert!(close(a.force_i, b.force_i), "case {case}: {a:?} vs {b:?}");
            assert!(close(a.torque_i, b.torque_i) && close(a.torque_j, b.torque_j), "case {case}");
            assert_eq!((a.sliding_capped, a.twisting_capped, a.rolling_capped), (b.sliding_capped, b.twisting_capped, b.rolling_capped));
        }
    }

    use super::*;
    use crate::dem::contact::equilibrium_overlap;

    fn law() -> ContactLaw {
        ContactLaw::new(&crate::Config::default())
    }

    fn pair(overlap: f64) -> Pair {
        let (ri, rj) = (25e-6, 30e-6);
        Pair {
            x_i: [0.0; 3],
            x_j: [ri + rj - overlap, 0.0, 0.0],
            v_i: [0.0; 3],
            v_j: [0.0; 3],
            w_i: [0.0; 3],
            w_j: [0.0; 3],
            r_i: ri,
            r_j: rj,
        }
    }

    #[test]
    fn no_force_at_rest_at_the_equilibrium_overlap() {
        let l = law();
        let rr = reduced_radius(25e-6, 30e-6);
        let eq = equilibrium_overlap(l.surface_energy, l.effective_modulus, rr);
        let f = l.normal_force(rr, eq, 0.0);
        assert!(f.abs() < 1e-12 * adhesion_force(l.surface_energy, rr), "{f}");
        assert!(l.normal_force(rr, 0.5 * eq, 0.0) > 0.0 && l.normal_force(rr, 2.0 * eq, 0.0) < 0.0);
        assert_eq!(l.normal_force(rr, -1e-9, 0.0), 0.0);
        // damping opposes the overlap's rate of change
        assert!(l.normal_force(rr, eq, 1.0) < 0.0 && l.normal_force(rr, eq, -1e-3) > 0.0);
    }

    #[test]
    fn forces_and_moments_conserve_momentum_and_angular_momentum() {
        let l = law();
        let mut p = pair(2e-9);
        p.x_j = [40e-6, 30e-6, -2e-6];
        let d = norm(p.x_j);
        p.x_j = scale(p.x_j, (55e-6 - 2e-9) / d);
        p.v_i = [0.01, -0.02, 0.005];
        p.v_j = [-0.03, 0.01, 0.0];
        p.w_i = [100.0, -300.0, 50.0];
        p.w_j = [-20.0, 10.0, 400.0];
        let r = contact(&l, &p).unwrap();
        // angular momentum about the origin: x_i × F_i + x_j × (−F_i) + τ_i + τ_j = 0
        let total = add(add(cross(p.x_i, r.force_i), cross(p.x_j, scale(r.force_i, -1.0))), add(r.torque_i, r.torque_j));
        let s = norm(r.torque_i) + norm(r.force_i) * 55e-6;
        assert!(norm(total) < 1e-12 * s, "{total:?}");
    }

    #[test]
    fn friction_opposes_motion_and_is_capped() {
        let l = law();
        let mut p = pair(5e-10);
        p.v_i = [0.0, 1e-3, 0.0]; // slow sliding: viscous
        let r = contact(&l, &p).unwrap();
        assert!(r.force_i[1] < 0.0 && !r.sliding_capped);
        assert!((r.force_i[1] + l.tangential_damping * 1e-3).abs() < 1e-15);
        p.v_i = [0.0, 10.0, 0.0]; // fast: at the cap
        let r = contact(&l, &p).unwrap();
        let rr = reduced_radius(p.r_i, p.r_j);
        assert!(r.sliding_capped && (r.force_i[1] + l.sliding_cap(rr, r.overlap)).abs() < 1e-12 * l.sliding_cap(rr, r.overlap));
        // rolling: relative rotation about y, capped at 2 F_adh ξ
        // (pure rolling: the contact point does not slide, a_i ω_i + a_j ω_j = 0)
        let mut p = pair(5e-10);
        p.w_i = [0.0, 1e6, 0.0];
        p.w_j = [0.0, -1e6 * p.r_i / p.r_j, 0.0];
        let r = contact(&l, &p).unwrap();
        assert!(r.rolling_capped && !r.sliding_capped);
        assert!((r.torque_i[1] + l.rolling_cap(rr)).abs() < 1e-6 * l.rolling_cap(rr), "{:?} cap {}", r, l.rolling_cap(rr));
        assert!((r.torque_j[1] - l.rolling_cap(rr)).abs() < 1e-6 * l.rolling_cap(rr));
        // twisting: about the normal, capped at G a³ / 3π
        let mut p = pair(5e-10);
        p.w_i = [1e6, 0.0, 0.0];
        let r = contact(&l, &p).unwrap();
        assert!(r.twisting_capped);
        assert!((r.torque_i[0] + l.twisting_cap(rr, r.overlap)).abs() < 1e-12 * l.twisting_cap(rr, r.overlap));
    }
}
