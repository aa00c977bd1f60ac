use super::*;
use crate::physics::quaternion::AttitudeQuaternion;
use nalgebra::Vector3;
use proptest::prelude::*;

fn scd1_inertia() -> PrincipalInertia {
    // Seed 000 Table 01, SCD1.
    PrincipalInertia::new(11.06, 10.67, 13.00).unwrap()
}

#[test]
fn euler_equations_match_eq06_and_gyroscopic_term_is_omega_cross_h() {
    let i = scd1_inertia();
    let w = Vector3::new(0.1, -0.2, 8.9);
    let m = Vector3::new(1e-6, -2e-6, 3e-6);
    let d = euler_derivative(&i, &w, &m);
    // I ω̇ = M − ω × (I ω).
    let expected = i.matrix().try_inverse().unwrap() * (m - w.cross(&(i.matrix() * w)));
    assert!((d - expected).norm() < 1e-14 * expected.norm());
    assert!((d.x - (m.x / 11.06 + (10.67 - 13.0) / 11.06 * w.y * w.z)).abs() < 1e-15);
}

#[test]
fn inertia_validation() {
    assert!(PrincipalInertia::new(1.0, 1.0, 2.5).is_err());
    assert!(PrincipalInertia::new(-1.0, 1.0, 1.0).is_err());
    assert!(PrincipalInertia::new(1.0, 1.0, 2.0).is_ok());
}

#[test]
fn pure_spin_about_z_is_a_rotation_about_the_body_axis() {
    // Torque-free spin about a principal axis: ω constant, the quaternion turns at r/2 in
    // the (q1, q2) and (q3, q4) planes; compare with the exact solution over 100 s.
    let i = scd1_inertia();
    let s0 = RigidBodyState::from_spin_axis(1.2, 0.7, 8.93992).unwrap();
    let dyn_free = AttitudeDynamics {
        inertia: i,
        torque: TorqueFree,
    };
    let times = [0.0, 10.0, 55.5, 100.0];
    let tr = propagate(
        &dyn_free,
        &s0,
        &times,
        &IntegratorSettings::default(),
        &crate::work::Work::new(),
    )
    .unwrap();
    assert_eq!(tr.samples.len(), 4);
    for s in &tr.samples {
        let phi = 8.93992 * s.t_s / 2.0;
        let (sn, c) = phi.sin_cos();
        let q0 = s0.attitude;
        let exact = [
            q0.q1 * c + q0.q2 * sn,
            q0.q2 * c - q0.q1 * sn,
            q0.q3 * c + q0.q4 * sn,
            q0.q4 * c - q0.q3 * sn,
        ];
        let got = s.state.attitude.to_array();
        for k in 0..4 {
            assert!(
                (got[k] - exact[k]).abs() < 1e-10,
                "t={} k={k}: {} vs {}",
                s.t_s,
                got[k],
                exact[k]
            );
        }
        assert_eq!(s.state.omega_body_rad_s, Vector3::new(0.0, 0.0, 8.93992));
        assert!((s.spin_axis_delta_rad - 0.7).abs() < 1e-12);
    }
    assert!(tr.stats.rhs_evaluations > 0 && tr.stats.accepted_steps > 0);
    // Output exactly at the requested times.
    assert_eq!(
        tr.samples.iter().map(|s| s.t_s).collect::<Vec<_>>(),
        times.to_vec()
    );
}

#[test]
fn initial_state_and_validation() {
    let s =
        RigidBodyState::from_spin_axis(278.34_f64.to_radians(), 63.70_f64.to_radians(), 8.93992)
            .unwrap();
    let (a, d) = s.spin_axis_ra_dec_rad();
    assert!((a.to_degrees() - 278.34).abs() < 1e-12 && (d.to_degrees() - 63.70).abs() < 1e-12);
    assert!(RigidBodyState::from_spin_axis(0.0, 2.0, 1.0).is_err());
    let q = AttitudeQuaternion::new(0.0, 0.0, 1.0, 0.0);
    let s2 = RigidBodyState::from_quaternion_and_rates(q, Vector3::new(0.0, 0.1, 3.0)).unwrap();
    assert_eq!(s2.to_vector()[2], 1.0);
    assert!(
        RigidBodyState::from_quaternion_and_rates(
            AttitudeQuaternion::new(0.0, 0.0, 0.5, 0.0),
            Vector3::zeros()
        )
        .is_err()
    );
    let dyn_free = AttitudeDynamics {
        inertia: scd1_inertia(),
        torque: TorqueFree,
    };
    let bad = IntegratorSettings {
        rtol: 0.0,
        ..IntegratorSettings::default()
    };
    assert!(propagate(&dyn_free, &s, &[0.0, 1.0], &bad, &crate::work::Work::new()).is_err());
    assert!(
        propagate(
            &dyn_free,
            &s,
            &[1.0, 0.5],
            &IntegratorSettings::default(),
            &crate::work::Work::new()
        )
        .is_err()
    );
    assert!(
        propagate(
            &dyn_free,
            &s,
            &[],
            &IntegratorSettings::default(),
            &crate::work::Work::new()
        )
        .is_err()
    );
}

#[test]
fn output_grid() {
    assert_eq!(output_grid_s(3000.0, 300.0).unwrap().len(), 11);
    assert_eq!(
        *output_grid_s(3000.0, 300.0).unwrap().last().unwrap(),
        3000.0
    );
    assert_eq!(
        output_grid_s(1000.0, 300.0).unwrap(),
        vec![0.0, 300.0, 600.0, 900.0, 1000.0]
    );
    assert!(output_grid_s(0.0, 1.0).is_err());
    assert!(output_grid_s(10.0, -1.0).is_err());
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(12))]
    #[test]
    fn torque_free_invariants(p in -0.5..0.5f64, q in -0.5..0.5f64, r in -9.0..9.0f64,
                              w in -1.0..1.0f64, x in -1.0..1.0f64, y in -1.0..1.0f64, z in -1.0..1.0f64) {
        // Any torque-free motion of an asymmetric body (SCD1 inertias): |q| = 1, T and
        // H (equatorial) conserved to 1e-10 relative over 200 s at rtol 1e-12.
        let q0 = AttitudeQuaternion::from_scalar_first(w, x, y, z);
        prop_assume!(q0.norm() > 0.1);
        let i = scd1_inertia();
        let s0 = RigidBodyState::from_quaternion_and_rates(q0.normalized().unwrap(), Vector3::new(p, q, r)).unwrap();
        prop_assume!(s0.omega_body_rad_s.norm() > 1e-3);
        let tr = propagate(&AttitudeDynamics { inertia: i, torque: TorqueFree }, &s0, &[200.0], &IntegratorSettings::default(), &crate::work::Work::new()).unwrap();
        let s = tr.samples[0].state;
        let h0 = s0.angular_momentum_equatorial(&i);
        prop_assert!((s.attitude.norm() - 1.0).abs() < 1e-12);
        prop_assert!((s.kinetic_energy_j(&i) / s0.kinetic_energy_j(&i) - 1.0).abs() < 1e-10);
        prop_assert!((s.angular_momentum_equatorial(&i) - h0).norm() / h0.norm() < 1e-10);
    }
}

/// Wall-clock time within which a cancelled integration returns (s): it stops at its
/// next accepted step, a few microseconds; the margin is for a loaded machine.
const CANCEL_RESPONSE_S: f64 = 1.0;

#[test]
fn a_cancelled_handle_stops_the_integration_before_it_starts() {
    let s0 = RigidBodyState::from_spin_axis(1.2, 0.7, 8.93992).unwrap();
    let dyn_free = AttitudeDynamics {
        inertia: scd1_inertia(),
        torque: TorqueFree,
    };
    let work = crate::work::Work::new();
    work.cancel();
    assert!(matches!(
        propagate(
            &dyn_free,
            &s0,
            &[0.0, 100.0],
            &IntegratorSettings::default(),
            &work
        ),
        Err(RigidBodyError::Cancelled(_))
    ));
}

#[test]
fn a_long_integration_cancelled_from_another_thread_returns_promptly() {
    // 10⁷ s of SCD1 spin at rtol 1e-12 is minutes of CPU: it can only end early by the
    // cancellation.
    let s0 = RigidBodyState::from_spin_axis(1.2, 0.7, 8.93992).unwrap();
    let dyn_free = AttitudeDynamics {
        inertia: scd1_inertia(),
        torque: TorqueFree,
    };
    let work = crate::work::Work::new();
    let canceller = work.clone();
    let worker = std::thread::spawn(move || {
        let r = propagate(
            &dyn_free,
            &s0,
            &[0.0, 5e6, 1e7],
            &IntegratorSettings::default(),
            &work,
        );
        (r, std::time::Instant::now(), work.progress().fraction)
    });
    std::thread::sleep(std::time::Duration::from_millis(300));
    let cancelled_at = std::time::Instant::now();
    canceller.cancel();
    let (result, returned_at, fraction) = worker.join().unwrap();
    assert!(
        matches!(result, Err(RigidBodyError::Cancelled(_))),
        "{result:?}"
    );
    let response_s = returned_at.duration_since(cancelled_at).as_secs_f64();
    assert!(
        response_s < CANCEL_RESPONSE_S,
        "returned {response_s} s after the cancel"
    );
    // It reported progress before it was stopped, and was far from done.
    assert!(fraction > 0.0 && fraction < 0.5, "fraction {fraction}");
}
