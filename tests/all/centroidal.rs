//! The closed forms of §II against numerical integration of the dynamics they solve.

use super::rng::Rng;
use gaitlab::centroidal::{
    CentroidalState, flight_dcm, flight_state, project_to_takeoff, stance_com, stance_dcm,
    stance_grow, stance_state, vrp_from_cop,
};
use nalgebra::Vector3;

/// Classic RK4 on ẍ = a(x, ẋ) from `s` over `t` seconds with `n` steps.
pub(super) fn rk4(
    s: CentroidalState,
    t: f64,
    n: usize,
    acc: impl Fn(&Vector3<f64>) -> Vector3<f64>,
) -> CentroidalState {
    let h = t / n as f64;
    let (mut x, mut v) = (s.com, s.com_vel);
    for _ in 0..n {
        let (k1x, k1v) = (v, acc(&x));
        let (k2x, k2v) = (v + 0.5 * h * k1v, acc(&(x + 0.5 * h * k1x)));
        let (k3x, k3v) = (v + 0.5 * h * k2v, acc(&(x + 0.5 * h * k2x)));
        let (k4x, k4v) = (v + h * k3v, acc(&(x + h * k3x)));
        x += h / 6.0 * (k1x + 2.0 * k2x + 2.0 * k3x + k4x);
        v += h / 6.0 * (k1v + 2.0 * k2v + 2.0 * k3v + k4v);
    }
    CentroidalState::new(x, v)
}

fn random_state(rng: &mut Rng) -> CentroidalState {
    let mut r = || rng.uniform(-0.5, 0.5);
    CentroidalState::new(
        Vector3::new(r(), r(), 0.3 + r() * 0.2),
        Vector3::new(2.0 * r(), 2.0 * r(), 2.0 * r()),
    )
}

#[test]
fn stance_closed_form_matches_integration_of_the_vrp_dynamics() {
    let mut rng = Rng::new(1);
    for _ in 0..50 {
        let s0 = random_state(&mut rng);
        let omega = rng.uniform(3.0, 14.0);
        let cop = Vector3::new(
            rng.uniform(-0.2, 0.2),
            rng.uniform(-0.2, 0.2),
            rng.uniform(-0.05, 0.05),
        );
        let vrp = vrp_from_cop(&cop, omega, 9.81);
        let t = rng.uniform(0.0, 0.4);
        let reference = rk4(s0, t, 4000, |x| omega * omega * (x - vrp));
        let closed = stance_state(&s0, &vrp, omega, t);
        let scale = 1.0 + reference.com.norm() + reference.com_vel.norm();
        assert!(
            (closed.com - reference.com).norm() < 1e-9 * scale,
            "CoM {closed:?} vs {reference:?}"
        );
        assert!((closed.com_vel - reference.com_vel).norm() < 1e-9 * scale);
        // (12) and (13) on their own agree with the same integration.
        let xi = stance_dcm(&s0.dcm(omega), &vrp, omega, t);
        assert!((xi - reference.dcm(omega)).norm() < 1e-9 * scale);
        let x = stance_com(&s0.com, &s0.dcm(omega), &vrp, omega, t);
        assert!((x - reference.com).norm() < 1e-9 * scale);
    }
}

#[test]
fn the_vrp_is_the_cop_raised_by_g_over_omega_squared() {
    // With f = m·ω²(x − r_cop), ẍ = f/m + g must equal ω²(x − r_vrp) for any x (9)–(10).
    let mut rng = Rng::new(2);
    for _ in 0..20 {
        let omega = rng.uniform(2.0, 15.0);
        let cop = Vector3::new(
            rng.uniform(-1.0, 1.0),
            rng.uniform(-1.0, 1.0),
            rng.uniform(-1.0, 1.0),
        );
        let x = Vector3::new(
            rng.uniform(-1.0, 1.0),
            rng.uniform(-1.0, 1.0),
            rng.uniform(0.0, 1.0),
        );
        let acc = omega * omega * (x - cop) + Vector3::new(0.0, 0.0, -9.81);
        let vrp = vrp_from_cop(&cop, omega, 9.81);
        assert!((acc - omega * omega * (x - vrp)).norm() < 1e-12);
    }
}

#[test]
fn time_shifted_stance_form_predicts_take_off_from_any_instant() {
    // (34): from the state at t, growth G = Γ·e^{−ωt} reaches the take-off state at Ts.
    let mut rng = Rng::new(3);
    for _ in 0..50 {
        let s0 = random_state(&mut rng);
        let omega = rng.uniform(3.0, 14.0);
        let vrp = Vector3::new(0.0, 0.0, 9.81 / (omega * omega));
        let ts = rng.uniform(0.05, 0.4);
        let t = rng.uniform(0.0, ts);
        let at_t = stance_state(&s0, &vrp, omega, t);
        let gamma = (omega * ts).exp();
        let predicted = stance_grow(&at_t, &vrp, omega, gamma * (-omega * t).exp());
        let reference = rk4(s0, ts, 4000, |x| omega * omega * (x - vrp));
        let scale = 1.0 + reference.com.norm() + reference.com_vel.norm();
        assert!((predicted.com - reference.com).norm() < 1e-9 * scale);
        assert!((predicted.com_vel - reference.com_vel).norm() < 1e-9 * scale);
    }
}

#[test]
fn flight_closed_form_matches_integration_of_free_fall() {
    let mut rng = Rng::new(4);
    for _ in 0..50 {
        let s0 = random_state(&mut rng);
        let omega = rng.uniform(3.0, 14.0);
        let tau = rng.uniform(0.0, 0.4);
        let reference = rk4(s0, tau, 1000, |_| Vector3::new(0.0, 0.0, -9.81));
        let closed = flight_state(&s0, 9.81, tau);
        assert!((closed.com - reference.com).norm() < 1e-12);
        assert!((closed.com_vel - reference.com_vel).norm() < 1e-12);
        // (15): the DCM in flight is ballistic too.
        let xi = flight_dcm(&s0, omega, 9.81, tau);
        assert!((xi - reference.dcm(omega)).norm() < 1e-12);
        // (22)–(23), flight cases: projecting back recovers the take-off state.
        let back = project_to_takeoff(&closed, 9.81, tau);
        assert!((back.com - s0.com).norm() < 1e-12);
        assert!((back.com_vel - s0.com_vel).norm() < 1e-12);
    }
}
