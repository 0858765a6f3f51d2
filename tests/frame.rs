//! The following frame (Sects. 3.4–3.4.3): a decelerating intact aggregate
//! stays in the simulation domain, where a frame at v0 would lose it.

use dustball::config::Config;
use dustball::dem::rigid::RigidBody;
use dustball::dem::system::Grains;
use dustball::flow::{shadowed::ShadowedFreeStream, FreeStream};
use dustball::geometry::grid::SphereGrid;
use dustball::trajectory::frame::FollowingFrame;
use dustball::trajectory::Earth;

fn norm(v: [f64; 3]) -> f64 {
    (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt()
}

#[test]
fn a_decelerating_aggregate_stays_in_the_domain_of_the_following_frame() {
    let mut cfg = Config::default();
    cfg.aggregate.mass_kg = 2e-7;
    cfg.aggregate.porosity_tolerance = 0.02;
    let agg = dustball::aggregate::build(&cfg, &|_, _| {}).unwrap();
    let grains = Grains::new(agg.position.clone(), agg.radius.clone(), cfg.material.grain_density_kg_m3);
    let mut body = RigidBody::from_grains(&grains);
    let earth = Earth::new(&cfg.trajectory);
    // the air at 123 km, where the paper's meteoroid starts to break up
    let air = dustball::atmosphere::nrlmsise00(&cfg.atmosphere, 123e3).unwrap();
    let fs = FreeStream::from_air(&air, cfg.trajectory.initial_speed_m_s);
    let grid = SphereGrid::new(&agg.position, &agg.radius);
    let loads = ShadowedFreeStream::from_config(&cfg.flow).solve(&grid, &fs);
    let mass = body.mass_kg;
    let mut frame = FollowingFrame::start(&cfg.trajectory);
    let v0 = frame.velocity_m_s;
    let dt = 1e-3;
    let steps = 1000;
    let mut a_mag = 0.0;
    for _ in 0..steps {
        // aerodynamic loads in the frame (flow along +x), constant over 1 s
        let (f_aero, _) = body.loads(&loads.force_N);
        let f_earth = [
            frame.axes[0][0] * f_aero[0] + frame.axes[1][0] * f_aero[1] + frame.axes[2][0] * f_aero[2],
            frame.axes[0][1] * f_aero[0] + frame.axes[1][1] * f_aero[1] + frame.axes[2][1] * f_aero[2],
            frame.axes[0][2] * f_aero[0] + frame.axes[1][2] * f_aero[1] + frame.axes[2][2] * f_aero[2],
        ];
        let (_, g) = earth.height_and_gravity(&frame.origin_m);
        frame.set_acceleration(f_earth, mass, g);
        a_mag = norm(f_aero) / mass;
        let fict = frame.fictitious_force(mass, g);
        let total = [f_aero[0] + fict[0], f_aero[1] + fict[1], f_aero[2] + fict[2]];
        body.step(total, [0.0; 3], dt);
        frame.advance(dt);
    }
    let t = dt * steps as f64;
    // relative to a frame kept at v0 the centre would drift ½ a t²
    let drift_v0 = 0.5 * a_mag * t * t;
    // the paper's domain is 10 cm: a frame at v0 loses the meteoroid within the second
    assert!(drift_v0 > 0.1, "drag at 123 km should move it metres from a v0 frame: {drift_v0} m (a = {a_mag} m/s²)");
    // the following frame keeps it at the origin
    assert!(norm(body.centre_m) < 1e-9, "centre drifted {:?} m in the following frame", body.centre_m);
    // and the frame itself decelerated by ∫ a dt along the flight (the drag opposes the motion)
    let dv = [frame.velocity_m_s[0] - v0[0], frame.velocity_m_s[1] - v0[1], frame.velocity_m_s[2] - v0[2]];
    let along = (dv[0] * v0[0] + dv[1] * v0[1] + dv[2] * v0[2]) / norm(v0);
    let g_along = -9.5 * v0[2].abs() / norm(v0); // gravity adds speed along a descending path (~g cos z)
    assert!(along < 0.0 && (along - (-a_mag * t - g_along)).abs() < 0.05 * a_mag * t, "Δv along the path {along} (drag {a_mag} m/s²)");
}

#[test]
fn rebasing_moves_the_frame_not_the_grains() {
    let cfg = Config::default();
    let mut frame = FollowingFrame::start(&cfg.trajectory);
    frame.advance(0.3);
    let x = [1e-3, -2e-3, 5e-4];
    let v = [0.2, 0.0, -0.1];
    let (xe, ve) = (frame.position_to_earth(x), frame.velocity_to_earth(v));
    let (shift, dv) = frame.rebase([4e-4, 1e-4, 0.0], [0.05, 0.0, 0.0]);
    let x2 = [x[0] - shift[0], x[1] - shift[1], x[2] - shift[2]];
    let v2 = [v[0] - dv[0], v[1] - dv[1], v[2] - dv[2]];
    let (xe2, ve2) = (frame.position_to_earth(x2), frame.velocity_to_earth(v2));
    for k in 0..3 {
        assert!((xe[k] - xe2[k]).abs() < 1e-9 && (ve[k] - ve2[k]).abs() < 1e-12);
    }
}
