//! Hover, circle (case 2) and input validation of every trajectory.

use nalgebra::Vector3;
use rotor_ftc::simulation::flight::trajectory::{
    paper_case2, Circle, MinimumSnap, ReferencePoint, TimeAllocation, Trajectory, TrajectoryError,
};

#[test]
fn hover_is_constant_with_zero_derivatives() {
    let p = Vector3::new(1.0, -2.0, -3.0);
    let hover = Trajectory::hover(p, 0.7).unwrap();
    for t in [-5.0, 0.0, 1.0, 1e6] {
        assert_eq!(hover.sample(t), ReferencePoint::at_rest(p, 0.7));
    }
    assert_eq!(hover.duration(), None);
    assert_eq!(Trajectory::hover(Vector3::new(f64::NAN, 0.0, 0.0), 0.0), Err(TrajectoryError::NonFiniteHover));
    assert_eq!(Trajectory::hover(p, f64::INFINITY), Err(TrajectoryError::NonFiniteHover));
}

#[test]
fn circle_derivatives_match_finite_differences() {
    let circle = Circle::new(Vector3::new(1.0, 2.0, -3.0), 7.5, -0.4, 0.3, 0.1).unwrap();
    let traj = Trajectory::Circle(circle);
    let h = 1e-3;
    for t in [0.0, 1.3, 7.0, 22.2] {
        let r = traj.sample(t);
        let (m, p) = (traj.sample(t - h), traj.sample(t + h));
        // Central differences: error O(h²) times the next derivative (≤ r ω⁵ ≈ 0.08).
        let tol = 1e-6;
        assert!(((p.position - m.position) / (2.0 * h) - r.velocity).norm() < tol);
        assert!(((p.velocity - m.velocity) / (2.0 * h) - r.acceleration).norm() < tol);
        assert!(((p.acceleration - m.acceleration) / (2.0 * h) - r.jerk).norm() < tol);
        assert!(((p.jerk - m.jerk) / (2.0 * h) - r.snap).norm() < tol);
        assert!((r.position - circle.center).norm() - 7.5 < 1e-12);
        assert_eq!(r.position.z, -3.0);
        assert_eq!(r.yaw, 0.1);
    }
}

#[test]
fn paper_case2_is_the_printed_circle() {
    let traj = paper_case2();
    assert_eq!(traj.duration(), None);
    for t in [0.0, 3.0, 14.0, 30.0] {
        let r = traj.sample(t);
        let expected = Vector3::new(7.5 * (0.4 * t).cos(), 7.5 * (0.4 * t).sin(), 0.0);
        assert!((r.position - expected).norm() < 1e-12);
        assert!((r.velocity.norm() - 3.0).abs() < 1e-12, "speed 3 m/s");
        assert!((r.acceleration.norm() - 3.0 * 3.0 / 7.5).abs() < 1e-12, "centripetal v²/r");
    }
    match traj {
        Trajectory::Circle(c) => assert!((c.speed() - 3.0).abs() < 1e-12),
        _ => panic!("case 2 is a circle"),
    }
}

#[test]
fn bad_circle_parameters_are_errors() {
    let c = Vector3::zeros();
    assert!(matches!(Circle::new(c, -1.0, 0.4, 0.0, 0.0), Err(TrajectoryError::BadCircle { field: "radius", .. })));
    assert!(matches!(Circle::new(c, f64::NAN, 0.4, 0.0, 0.0), Err(TrajectoryError::BadCircle { field: "radius", .. })));
    assert!(matches!(
        Circle::new(c, 1.0, f64::INFINITY, 0.0, 0.0),
        Err(TrajectoryError::BadCircle { field: "angular_rate", .. })
    ));
    assert!(matches!(
        Circle::new(Vector3::new(0.0, f64::NAN, 0.0), 1.0, 0.4, 0.0, 0.0),
        Err(TrajectoryError::BadCircle { field: "center.y", .. })
    ));
    assert_eq!(
        Circle::new(c, -1.0, 0.4, 0.0, 0.0).unwrap_err().to_string(),
        "circle field `radius` must be finite and >= 0 m, got -1"
    );
}

#[test]
fn bad_minimum_snap_input_is_an_error_not_a_panic() {
    let a = Vector3::new(0.0, 0.0, 0.0);
    let b = Vector3::new(1.0, 0.0, 0.0);
    let c = Vector3::new(1.0, 1.0, 0.0);
    assert_eq!(MinimumSnap::new(&[], &[]), Err(TrajectoryError::TooFewWaypoints { given: 0 }));
    assert_eq!(MinimumSnap::new(&[a], &[]), Err(TrajectoryError::TooFewWaypoints { given: 1 }));
    assert_eq!(
        MinimumSnap::new(&[a, b, c], &[1.0]),
        Err(TrajectoryError::SegmentCountMismatch { waypoints: 3, expected: 2, segment_times: 1 })
    );
    assert_eq!(
        MinimumSnap::new(&[a, b], &[1.0, 2.0]).unwrap_err().to_string(),
        "2 waypoints need 1 segment times, got 2"
    );
    for bad in [0.0, -1.0, f64::NAN, f64::INFINITY] {
        assert!(matches!(
            MinimumSnap::new(&[a, b, c], &[1.0, bad]),
            Err(TrajectoryError::BadSegmentTime { index: 1, .. })
        ));
    }
    assert!(matches!(
        MinimumSnap::new(&[a, Vector3::new(0.0, f64::NAN, 0.0)], &[1.0]),
        Err(TrajectoryError::NonFiniteWaypoint { index: 1, .. })
    ));
    for bad in [0.0, -3.0, f64::NAN] {
        assert!(matches!(
            MinimumSnap::with_time_allocation(&[a, b], bad, TimeAllocation::MinimumSnapCost),
            Err(TrajectoryError::BadTotalTime(_))
        ));
    }
    assert_eq!(
        MinimumSnap::with_time_allocation(&[a, b, b], 3.0, TimeAllocation::ProportionalToDistance),
        Err(TrajectoryError::CoincidentWaypoints { index: 1, next: 2 })
    );
    assert!(matches!(
        MinimumSnap::with_time_allocation(&[a, b], 3.0, TimeAllocation::DistancePower { exponent: f64::NAN }),
        Err(TrajectoryError::BadExponent(x)) if x.is_nan()
    ));
    // Coincident waypoints with given times are fine (a stop-and-go in place).
    let path = MinimumSnap::new(&[a, b, b, c], &[1.0, 1.0, 1.0]).unwrap();
    assert!((path.sample(2.0).position - b).norm() < 1e-9);
    // Every waypoint equal: the min-snap-cost rule keeps equal times.
    let still = MinimumSnap::with_time_allocation(&[a, a, a], 2.0, TimeAllocation::MinimumSnapCost).unwrap();
    assert_eq!(still.segment_times(), &[1.0, 1.0]);
    assert_eq!(still.snap_cost(), 0.0);
}

#[test]
fn extreme_but_valid_times_do_not_panic() {
    let w = [Vector3::zeros(), Vector3::new(1.0, 0.0, 0.0), Vector3::new(2.0, 0.0, 0.0)];
    for times in [[1e-6, 1e6], [1e-300, 1.0], [1e300, 1e300]] {
        // Either a path or a SingularSystem error; never a panic or a NaN path.
        match MinimumSnap::new(&w, &times) {
            Ok(p) => assert!(
                p.snap_cost().is_finite() && p.sample(p.duration() * 0.5).position.iter().all(|x| x.is_finite())
            ),
            Err(e) => assert_eq!(e, TrajectoryError::SingularSystem),
        }
    }
}
