//! Reference trajectories for the tracking controller (paper §4): hover, the circle of
//! case 2 and the minimum-snap path through waypoints of case 1 (Figure 3).
//!
//! Every trajectory is sampled as a [`ReferencePoint`]: the flat output of the
//! multirotor (position and yaw) with the derivatives of position up to snap, which is
//! what a geometric tracking controller on SE(3) needs for its feed-forward terms.
//! All quantities are in the world frame of eq. (1): **z points down**, SI units.
//!
//! # Minimum snap
//!
//! Through waypoints `w_0, …, w_m` with segment times `T_0, …, T_{m−1}`, each axis is a
//! piecewise polynomial of degree 7 that minimises the snap cost
//!
//! ```text
//! J = Σ_axes ∫_0^T ( d⁴p/dt⁴ )² dt
//! ```
//!
//! subject to passing every waypoint and starting and ending at rest (velocity,
//! acceleration and jerk zero). Its optimality conditions (proof in
//! `proofs/minimum_snap.md`) are: degree 7 on each segment, continuity of derivatives
//! 1 to 6 at every interior waypoint, interpolation and the rest conditions: `8m`
//! linear equations in the `8m` coefficients of each axis, a nonsingular square system
//! solved by LU with partial pivoting (faer). Each segment is written in normalised time
//! `τ = (t − t_j)/T_j ∈ [0, 1]`; raw monomials in `t` are badly conditioned.
//!
//! # Time allocation
//!
//! The paper does not give the segment times of case 1, and they matter: times
//! proportional to distance make the path of case 1 swing out by more than 100 m from
//! the waypoints. [`TimeAllocation::MinimumSnapCost`] splits a fixed total time so
//! that the snap cost is smallest (a short descent in the logarithms of the times);
//! [`paper_case1`] uses it with 40 s.

use faer::linalg::solvers::Solve;
use faer::Mat;
use nalgebra::Vector3;
use thiserror::Error;

/// The most waypoints of a minimum-snap path: its system has `8 (n − 1)` unknowns per
/// axis and is solved densely (100 waypoints: a 792 × 792 LU, a few milliseconds).
pub const MAX_WAYPOINTS: usize = 100;

/// The most waypoints for [`TimeAllocation::MinimumSnapCost`]: its descent solves the
/// system up to `2 (n − 1)` times per iteration for 200 iterations, a cost growing as
/// `n⁴` (25 waypoints took 5.7 s, 50 took 40 s on the project's 2-core machine; 12 took
/// 1.3 s and 16 took 3.4 s there under a load average of 12). Longer paths give
/// `segment_times` or the distance rule.
pub const MAX_SEARCHED_WAYPOINTS: usize = 16;

/// Number of polynomial coefficients per segment and axis (degree 7).
pub const COEFFICIENTS_PER_SEGMENT: usize = 8;

/// The coefficients of one segment: `[axis][k]` multiplies `τ^k`.
pub type SegmentCoefficients = [[f64; COEFFICIENTS_PER_SEGMENT]; 3];

/// The desired flat output at one time: what the geometric controller tracks.
///
/// World frame (z down), SI units: m, m/s, m/s², m/s³, m/s⁴, rad.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct ReferencePoint {
    /// Desired position `x_d` (m).
    pub position: Vector3<f64>,
    /// Desired velocity `ẋ_d` (m/s).
    pub velocity: Vector3<f64>,
    /// Desired acceleration `ẍ_d` (m/s²).
    pub acceleration: Vector3<f64>,
    /// Desired jerk `x_d⁽³⁾` (m/s³).
    pub jerk: Vector3<f64>,
    /// Desired snap `x_d⁽⁴⁾` (m/s⁴).
    pub snap: Vector3<f64>,
    /// Desired yaw (rad), about the world z axis (down).
    pub yaw: f64,
}

impl ReferencePoint {
    /// A point at rest: the given position and yaw, all derivatives zero.
    pub fn at_rest(position: Vector3<f64>, yaw: f64) -> Self {
        Self {
            position,
            velocity: Vector3::zeros(),
            acceleration: Vector3::zeros(),
            jerk: Vector3::zeros(),
            snap: Vector3::zeros(),
            yaw,
        }
    }
}

/// Why a trajectory could not be built.
#[derive(Debug, Error, Clone, PartialEq)]
#[non_exhaustive]
pub enum TrajectoryError {
    /// A minimum-snap path needs a start and an end.
    #[error("a minimum-snap path needs at least 2 waypoints, got {given}")]
    TooFewWaypoints {
        /// Number of waypoints given.
        given: usize,
    },
    /// More waypoints than the solve allows ([`MAX_WAYPOINTS`], or
    /// [`MAX_SEARCHED_WAYPOINTS`] for the split search).
    #[error("at most {max} waypoints {what}, got {given}")]
    TooManyWaypoints {
        /// Number of waypoints given.
        given: usize,
        /// The limit.
        max: usize,
        /// What the limit is for.
        what: &'static str,
    },
    /// `n` waypoints need `n − 1` segment times.
    #[error("{waypoints} waypoints need {expected} segment times, got {segment_times}")]
    SegmentCountMismatch {
        /// Number of waypoints given.
        waypoints: usize,
        /// Number of segment times expected (`waypoints − 1`).
        expected: usize,
        /// Number of segment times given.
        segment_times: usize,
    },
    /// A waypoint has a NaN or infinite coordinate.
    #[error("waypoint {index} is not finite: {value:?} m")]
    NonFiniteWaypoint {
        /// 0-based index of the waypoint.
        index: usize,
        /// Its coordinates.
        value: [f64; 3],
    },
    /// A segment time is not a finite positive number.
    #[error("segment time {index} must be finite and > 0 s, got {value}")]
    BadSegmentTime {
        /// 0-based index of the segment.
        index: usize,
        /// The value given.
        value: f64,
    },
    /// The total time for time allocation is not a finite positive number.
    #[error("total time must be finite and > 0 s, got {0}")]
    BadTotalTime(f64),
    /// Distance-based time allocation cannot give a segment of zero length any time.
    #[error("waypoints {index} and {next} coincide: distance-based time allocation gives a zero-length segment time")]
    CoincidentWaypoints {
        /// 0-based index of the first of the two waypoints.
        index: usize,
        /// `index + 1`.
        next: usize,
    },
    /// The exponent of [`TimeAllocation::DistancePower`] is not finite.
    #[error("time-allocation exponent must be finite, got {0}")]
    BadExponent(f64),
    /// The linear system gave non-finite coefficients (segment times far too disparate).
    #[error("the minimum-snap linear system is numerically singular (segment times too disparate?)")]
    SingularSystem,
    /// A circle parameter is not finite or out of range.
    #[error("circle field `{field}` must be {expected}, got {value}")]
    BadCircle {
        /// The field name.
        field: &'static str,
        /// What was expected.
        expected: &'static str,
        /// The value given.
        value: f64,
    },
    /// A hover position or yaw is not finite.
    #[error("hover position and yaw must be finite")]
    NonFiniteHover,
}

/// A reference trajectory: hover, circle (case 2) or minimum snap (case 1).
#[derive(Debug, Clone, PartialEq)]
pub enum Trajectory {
    /// Hold a position and yaw forever.
    Hover {
        /// Position to hold (m, world frame, z down).
        position: Vector3<f64>,
        /// Yaw to hold (rad).
        yaw: f64,
    },
    /// A horizontal circle at constant speed, forever (case 2).
    Circle(Circle),
    /// A minimum-snap path through waypoints, at rest at both ends (case 1).
    MinimumSnap(MinimumSnap),
}

impl Trajectory {
    /// Hover at `position` with `yaw`, checking both are finite.
    pub fn hover(position: Vector3<f64>, yaw: f64) -> Result<Self, TrajectoryError> {
        if position.iter().all(|x| x.is_finite()) && yaw.is_finite() {
            Ok(Trajectory::Hover { position, yaw })
        } else {
            Err(TrajectoryError::NonFiniteHover)
        }
    }

    /// The reference at time `t` (s). Allocation-free; O(1) for hover and circle,
    /// O(log segments) for minimum snap. Before `t = 0` and after the end a minimum-snap
    /// path rests at its first and last waypoint (see [`MinimumSnap::sample`]).
    pub fn sample(&self, t: f64) -> ReferencePoint {
        match self {
            Trajectory::Hover { position, yaw } => ReferencePoint::at_rest(*position, *yaw),
            Trajectory::Circle(circle) => circle.sample(t),
            Trajectory::MinimumSnap(path) => path.sample(t),
        }
    }

    /// Duration of the motion (s): `Some` for a minimum-snap path, `None` for hover and
    /// circle, which go on forever.
    pub fn duration(&self) -> Option<f64> {
        match self {
            Trajectory::Hover { .. } | Trajectory::Circle(_) => None,
            Trajectory::MinimumSnap(path) => Some(path.duration()),
        }
    }
}

/// A horizontal circle at constant angular rate (paper §4.2, case 2):
///
/// ```text
/// p(t) = center + radius · (cos(ω t + φ), sin(ω t + φ), 0)
/// ```
///
/// The speed is `radius · |ω|`; the yaw is held constant.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Circle {
    /// Center (m, world frame, z down).
    pub center: Vector3<f64>,
    /// Radius (m), ≥ 0.
    pub radius: f64,
    /// Angular rate ω (rad/s); positive turns from +x towards +y.
    pub angular_rate: f64,
    /// Phase φ at `t = 0` (rad).
    pub phase: f64,
    /// Constant yaw (rad).
    pub yaw: f64,
}

impl Circle {
    /// A circle with checked parameters (all finite, radius ≥ 0).
    pub fn new(
        center: Vector3<f64>,
        radius: f64,
        angular_rate: f64,
        phase: f64,
        yaw: f64,
    ) -> Result<Self, TrajectoryError> {
        let bad = |field, expected, value| TrajectoryError::BadCircle { field, expected, value };
        for (i, c) in center.iter().enumerate() {
            if !c.is_finite() {
                return Err(bad(["center.x", "center.y", "center.z"][i], "finite", *c));
            }
        }
        if !(radius.is_finite() && radius >= 0.0) {
            return Err(bad("radius", "finite and >= 0 m", radius));
        }
        if !angular_rate.is_finite() {
            return Err(bad("angular_rate", "finite", angular_rate));
        }
        if !phase.is_finite() {
            return Err(bad("phase", "finite", phase));
        }
        if !yaw.is_finite() {
            return Err(bad("yaw", "finite", yaw));
        }
        Ok(Self { center, radius, angular_rate, phase, yaw })
    }

    /// The reference at time `t` (s), derivatives in closed form.
    pub fn sample(&self, t: f64) -> ReferencePoint {
        let w = self.angular_rate;
        let (s, c) = (w * t + self.phase).sin_cos();
        let r = self.radius;
        let (w2, w3, w4) = (w * w, w * w * w, w * w * w * w);
        ReferencePoint {
            position: self.center + Vector3::new(r * c, r * s, 0.0),
            velocity: Vector3::new(-r * w * s, r * w * c, 0.0),
            acceleration: Vector3::new(-r * w2 * c, -r * w2 * s, 0.0),
            jerk: Vector3::new(r * w3 * s, -r * w3 * c, 0.0),
            snap: Vector3::new(r * w4 * c, r * w4 * s, 0.0),
            yaw: self.yaw,
        }
    }

    /// Speed along the circle (m/s): `radius · |ω|`.
    pub fn speed(&self) -> f64 {
        self.radius * self.angular_rate.abs()
    }
}

/// How [`MinimumSnap::with_time_allocation`] splits a total time among segments.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum TimeAllocation {
    /// `T_j ∝ ‖w_{j+1} − w_j‖`. Simple, but makes case 1 swing out by > 100 m.
    ProportionalToDistance,
    /// `T_j ∝ ‖w_{j+1} − w_j‖^exponent` (0 gives equal times, 1 the rule above).
    DistancePower {
        /// The exponent `p`.
        exponent: f64,
    },
    /// The split with the smallest snap cost `J` at the given total time, found by a
    /// descent on `ln J` over the logarithms of the segment times (softmax-normalised
    /// to keep the total), started from equal times.
    MinimumSnapCost,
}

/// A minimum-snap path: degree-7 polynomial segments per axis through waypoints, at
/// rest at both ends, continuous to the 6th derivative at interior waypoints.
///
/// Build it with [`MinimumSnap::new`] (segment times given) or
/// [`MinimumSnap::with_time_allocation`]; sample it with [`MinimumSnap::sample`].
#[derive(Debug, Clone, PartialEq)]
pub struct MinimumSnap {
    waypoints: Vec<Vector3<f64>>,
    segment_times: Vec<f64>,
    /// `start_times[j]` is the time segment `j` starts; one more entry, the end time.
    start_times: Vec<f64>,
    /// `coefficients[j][axis][k]` multiplies `τ^k` on segment `j`, `τ ∈ [0, 1]`.
    coefficients: Vec<SegmentCoefficients>,
    snap_cost: f64,
    yaw: f64,
}

/// `k (k−1) ⋯ (k−r+1)`: the factor of `τ^{k−r}` in the `r`-th derivative of `τ^k`.
fn falling_factorial(k: usize, r: usize) -> f64 {
    if r > k {
        return 0.0;
    }
    ((k - r + 1)..=k).map(|i| i as f64).product()
}

fn check_waypoints(waypoints: &[Vector3<f64>]) -> Result<(), TrajectoryError> {
    if waypoints.len() < 2 {
        return Err(TrajectoryError::TooFewWaypoints { given: waypoints.len() });
    }
    if waypoints.len() > MAX_WAYPOINTS {
        return Err(TrajectoryError::TooManyWaypoints {
            given: waypoints.len(),
            max: MAX_WAYPOINTS,
            what: "on a minimum-snap path (its linear system is solved densely)",
        });
    }
    for (index, w) in waypoints.iter().enumerate() {
        if !w.iter().all(|x| x.is_finite()) {
            return Err(TrajectoryError::NonFiniteWaypoint { index, value: [w.x, w.y, w.z] });
        }
    }
    Ok(())
}

/// The checks of [`MinimumSnap::with_time_allocation`] that come before any solve (a
/// scenario's load runs them before validating the rest, and solves last).
pub(crate) fn check_allocation_input(
    waypoints: &[Vector3<f64>],
    total_time: f64,
    rule: TimeAllocation,
) -> Result<(), TrajectoryError> {
    check_waypoints(waypoints)?;
    if rule == TimeAllocation::MinimumSnapCost && waypoints.len() > MAX_SEARCHED_WAYPOINTS {
        return Err(TrajectoryError::TooManyWaypoints {
            given: waypoints.len(),
            max: MAX_SEARCHED_WAYPOINTS,
            what: "for the minimum-snap-cost split (its search solves the path hundreds of times; give `segment_times` for up to 100)",
        });
    }
    if !(total_time.is_finite() && total_time > 0.0) {
        return Err(TrajectoryError::BadTotalTime(total_time));
    }
    Ok(())
}

fn check_segment_times(waypoints: usize, segment_times: &[f64]) -> Result<(), TrajectoryError> {
    if segment_times.len() + 1 != waypoints {
        return Err(TrajectoryError::SegmentCountMismatch {
            waypoints,
            expected: waypoints.saturating_sub(1),
            segment_times: segment_times.len(),
        });
    }
    for (index, &value) in segment_times.iter().enumerate() {
        if !(value.is_finite() && value > 0.0) {
            return Err(TrajectoryError::BadSegmentTime { index, value });
        }
    }
    Ok(())
}

/// Solve the minimum-snap system for the given (already checked) input: the
/// coefficients per segment and axis, and the snap cost.
fn solve_coefficients(
    waypoints: &[Vector3<f64>],
    times: &[f64],
) -> Result<(Vec<SegmentCoefficients>, f64), TrajectoryError> {
    const N: usize = COEFFICIENTS_PER_SEGMENT;
    let m = times.len();
    let size = N * m;
    let mut a = Mat::<f64>::zeros(size, size);
    let mut b = Mat::<f64>::zeros(size, 3);
    let mut row = 0;
    // Interpolation: p_j(0) = w_j, p_j(1) = w_{j+1}.
    for j in 0..m {
        a[(row, N * j)] = 1.0;
        for axis in 0..3 {
            b[(row, axis)] = waypoints[j][axis];
        }
        row += 1;
        for k in 0..N {
            a[(row, N * j + k)] = 1.0;
        }
        for axis in 0..3 {
            b[(row, axis)] = waypoints[j + 1][axis];
        }
        row += 1;
    }
    // Rest at both ends: derivatives 1..3 vanish (in τ units; zero is zero in any unit).
    for r in 1..=3 {
        a[(row, r)] = falling_factorial(r, r);
        row += 1;
        for k in r..N {
            a[(row, N * (m - 1) + k)] = falling_factorial(k, r);
        }
        row += 1;
    }
    // Interior continuity of derivatives 1..6 in physical time:
    // p_{j}^{(r)}(1) / T_j^r = p_{j+1}^{(r)}(0) / T_{j+1}^r, multiplied by (T_j T_{j+1})^{r/2}.
    for j in 0..m.saturating_sub(1) {
        let ratio = times[j + 1] / times[j];
        for r in 1..=6 {
            let left = ratio.powf(r as f64 / 2.0);
            for k in r..N {
                a[(row, N * j + k)] = falling_factorial(k, r) * left;
            }
            a[(row, N * (j + 1) + r)] = -falling_factorial(r, r) / left;
            row += 1;
        }
    }
    debug_assert_eq!(row, size, "8m equations for 8m unknowns");
    // Equilibrate rows (max-abs 1) so partial pivoting sees comparable rows.
    for i in 0..size {
        let scale = (0..size).map(|k| a[(i, k)].abs()).fold(0.0, f64::max);
        if scale > 0.0 {
            for k in 0..size {
                a[(i, k)] /= scale;
            }
            for axis in 0..3 {
                b[(i, axis)] /= scale;
            }
        }
    }
    let lu = a.partial_piv_lu();
    lu.solve_in_place(b.as_mut());
    let mut coefficients = vec![[[0.0; N]; 3]; m];
    for (j, seg) in coefficients.iter_mut().enumerate() {
        for (axis, c) in seg.iter_mut().enumerate() {
            for (k, ck) in c.iter_mut().enumerate() {
                *ck = b[(N * j + k, axis)];
            }
        }
    }
    if !coefficients.iter().flatten().flatten().all(|c| c.is_finite()) {
        return Err(TrajectoryError::SingularSystem);
    }
    let cost = snap_cost_of(&coefficients, times);
    if !cost.is_finite() {
        return Err(TrajectoryError::SingularSystem);
    }
    Ok((coefficients, cost))
}

/// Exact `Σ_axes ∫ (d⁴p/dt⁴)² dt` of piecewise polynomials in normalised time:
/// on a segment of length `T`, `∫_0^T (p⁽⁴⁾)² dt = T^{-7} Σ_{k,l ≥ 4} c_k c_l
/// k!/(k−4)! l!/(l−4)! / (k + l − 7)`.
fn snap_cost_of(coefficients: &[SegmentCoefficients], times: &[f64]) -> f64 {
    let mut total = 0.0;
    for (seg, &t) in coefficients.iter().zip(times) {
        let mut seg_cost = 0.0;
        for c in seg {
            for k in 4..COEFFICIENTS_PER_SEGMENT {
                for l in 4..COEFFICIENTS_PER_SEGMENT {
                    seg_cost += c[k] * c[l] * falling_factorial(k, 4) * falling_factorial(l, 4) / (k + l - 7) as f64;
                }
            }
        }
        total += seg_cost / t.powi(7);
    }
    total
}

impl MinimumSnap {
    /// The minimum-snap path through `waypoints` (m, world frame) with the given
    /// segment times (s, one fewer than waypoints), at rest at both ends, yaw 0.
    pub fn new(waypoints: &[Vector3<f64>], segment_times: &[f64]) -> Result<Self, TrajectoryError> {
        check_waypoints(waypoints)?;
        check_segment_times(waypoints.len(), segment_times)?;
        let (coefficients, snap_cost) = solve_coefficients(waypoints, segment_times)?;
        let mut start_times = Vec::with_capacity(segment_times.len() + 1);
        let mut t = 0.0;
        start_times.push(t);
        for &dt in segment_times {
            t += dt;
            start_times.push(t);
        }
        Ok(Self {
            waypoints: waypoints.to_vec(),
            segment_times: segment_times.to_vec(),
            start_times,
            coefficients,
            snap_cost,
            yaw: 0.0,
        })
    }

    /// The minimum-snap path through `waypoints` lasting `total_time` (s), with the
    /// segment times chosen by `rule`.
    pub fn with_time_allocation(
        waypoints: &[Vector3<f64>],
        total_time: f64,
        rule: TimeAllocation,
    ) -> Result<Self, TrajectoryError> {
        check_allocation_input(waypoints, total_time, rule)?;
        let times = allocate_times(waypoints, total_time, rule)?;
        Self::new(waypoints, &times)
    }

    /// Set a constant yaw (rad) for the whole path. The caller checks that it is
    /// finite (a NaN yaw would reach the controller as is).
    pub fn with_yaw(mut self, yaw: f64) -> Self {
        self.yaw = yaw;
        self
    }

    /// The waypoints (m).
    pub fn waypoints(&self) -> &[Vector3<f64>] {
        &self.waypoints
    }

    /// The segment times `T_j` (s).
    pub fn segment_times(&self) -> &[f64] {
        &self.segment_times
    }

    /// The time segment `j` starts (s); `segment_start(segments) == duration()`.
    /// `None` past the end.
    pub fn segment_start(&self, segment: usize) -> Option<f64> {
        self.start_times.get(segment).copied()
    }

    /// Total duration (s).
    pub fn duration(&self) -> f64 {
        self.start_times[self.start_times.len() - 1]
    }

    /// The snap cost `J = Σ_axes ∫_0^T (d⁴p/dt⁴)² dt` (m²/s⁷), computed exactly.
    pub fn snap_cost(&self) -> f64 {
        self.snap_cost
    }

    /// Coefficients of segment `j`: `[axis][k]` multiplies `τ^k`, `τ = (t − t_j)/T_j`.
    pub fn coefficients(&self, segment: usize) -> Option<&SegmentCoefficients> {
        self.coefficients.get(segment)
    }

    /// The `order`-th time derivative of position on segment `segment` at normalised
    /// time `tau` (0 = segment start, 1 = its end), in SI units (m/s^order). Lets a
    /// caller compare left and right limits at a waypoint. `None` if the segment does
    /// not exist; zero for `order > 7`.
    pub fn segment_derivative(&self, segment: usize, tau: f64, order: usize) -> Option<Vector3<f64>> {
        let c = self.coefficients.get(segment)?;
        let scale = self.segment_times[segment].powi(-(order as i32));
        Some(
            Vector3::new(
                poly_derivative(&c[0], tau, order),
                poly_derivative(&c[1], tau, order),
                poly_derivative(&c[2], tau, order),
            ) * scale,
        )
    }

    /// The reference at time `t` (s). On `[0, duration]` the polynomial (at `t = 0` and
    /// at the end its one-sided limits: velocity, acceleration and jerk zero, snap not);
    /// before 0 (or NaN) and after the end, at rest at the first and last waypoint.
    /// Allocation-free, O(log segments).
    pub fn sample(&self, t: f64) -> ReferencePoint {
        let m = self.segment_times.len();
        if t.is_nan() || t < 0.0 {
            return ReferencePoint::at_rest(self.waypoints[0], self.yaw);
        }
        if t > self.duration() {
            return ReferencePoint::at_rest(self.waypoints[m], self.yaw);
        }
        // Segment j with start_times[j] <= t < start_times[j + 1] (the last one also
        // holds t == duration).
        let j = self.start_times[1..m].partition_point(|&s| s <= t);
        let dt = self.segment_times[j];
        let tau = ((t - self.start_times[j]) / dt).min(1.0);
        let c = &self.coefficients[j];
        let mut out = [Vector3::zeros(); 5];
        let mut scale = 1.0;
        for (order, v) in out.iter_mut().enumerate() {
            *v = Vector3::new(
                poly_derivative(&c[0], tau, order),
                poly_derivative(&c[1], tau, order),
                poly_derivative(&c[2], tau, order),
            ) * scale;
            scale /= dt;
        }
        ReferencePoint {
            position: out[0],
            velocity: out[1],
            acceleration: out[2],
            jerk: out[3],
            snap: out[4],
            yaw: self.yaw,
        }
    }

    /// Largest distance (m) of the path from the axis-aligned bounding box of its
    /// waypoints, over `samples_per_segment` evenly spaced samples of every segment
    /// (ends included). 0 if the path stays inside the box.
    pub fn bounding_box_excursion(&self, samples_per_segment: usize) -> f64 {
        let mut lo = self.waypoints[0];
        let mut hi = self.waypoints[0];
        for w in &self.waypoints {
            lo = lo.inf(w);
            hi = hi.sup(w);
        }
        let n = samples_per_segment.max(2);
        let mut worst: f64 = 0.0;
        for seg in 0..self.segment_times.len() {
            for i in 0..n {
                let tau = i as f64 / (n - 1) as f64;
                if let Some(p) = self.segment_derivative(seg, tau, 0) {
                    let outside = (lo - p).sup(&(p - hi)).sup(&Vector3::zeros());
                    worst = worst.max(outside.norm());
                }
            }
        }
        worst
    }
}

/// `d^r/dτ^r Σ_k c_k τ^k` at `tau`, by Horner's rule on the derivative's coefficients.
fn poly_derivative(c: &[f64; COEFFICIENTS_PER_SEGMENT], tau: f64, r: usize) -> f64 {
    let mut acc = 0.0;
    for k in (r..COEFFICIENTS_PER_SEGMENT).rev() {
        acc = acc * tau + c[k] * falling_factorial(k, r);
    }
    acc
}

/// Segment times for `rule`, summing to `total_time` (both already checked).
fn allocate_times(
    waypoints: &[Vector3<f64>],
    total_time: f64,
    rule: TimeAllocation,
) -> Result<Vec<f64>, TrajectoryError> {
    let distances: Vec<f64> = waypoints.windows(2).map(|w| (w[1] - w[0]).norm()).collect();
    let power_split = |exponent: f64| -> Result<Vec<f64>, TrajectoryError> {
        if !exponent.is_finite() {
            return Err(TrajectoryError::BadExponent(exponent));
        }
        if exponent != 0.0 {
            if let Some(index) = distances.iter().position(|&d| d <= 0.0) {
                return Err(TrajectoryError::CoincidentWaypoints { index, next: index + 1 });
            }
        }
        let weights: Vec<f64> = distances.iter().map(|d| d.powf(exponent)).collect();
        let sum: f64 = weights.iter().sum();
        Ok(weights.iter().map(|w| total_time * w / sum).collect())
    };
    match rule {
        TimeAllocation::ProportionalToDistance => power_split(1.0),
        TimeAllocation::DistancePower { exponent } => power_split(exponent),
        TimeAllocation::MinimumSnapCost => minimise_snap_cost_split(waypoints, total_time),
    }
}

/// Times `total · softmax(u)`.
fn softmax_times(u: &[f64], total_time: f64) -> Vec<f64> {
    let max = u.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    let e: Vec<f64> = u.iter().map(|x| (x - max).exp()).collect();
    let sum: f64 = e.iter().sum();
    e.iter().map(|x| total_time * x / sum).collect()
}

/// Minimise `ln J(total · softmax(u))` over `u` by gradient descent with central
/// finite differences and Armijo backtracking, from `u = 0` (equal times).
///
/// `J` is smooth in the segment times and grows without bound when a segment between
/// distinct waypoints gets vanishing time, so the search stays inside. It is a local
/// descent (not proved global, and it can stop short of the best split: 0.13 % above it
/// on a three-waypoint path in the tests); on case 1 it reproduces the split found
/// independently in NOTES, and a property test checks it never does worse than equal
/// times. A failed solve counts
/// as an infinite cost, so the search only ever steps to splits it could solve.
fn minimise_snap_cost_split(waypoints: &[Vector3<f64>], total_time: f64) -> Result<Vec<f64>, TrajectoryError> {
    // The search is a pure function of its input and the slow step of loading a
    // scenario: remember the last answer of this thread, so that loading one scenario
    // several times (`--set` overrides checked one by one, a campaign's combinations)
    // pays it once. Keyed by the exact bits, so the answer is the same either way.
    type Key = (Vec<[u64; 3]>, u64);
    thread_local! {
        static LAST: std::cell::RefCell<Option<(Key, Vec<f64>)>> = const { std::cell::RefCell::new(None) };
    }
    let key: Key =
        (waypoints.iter().map(|w| [w.x.to_bits(), w.y.to_bits(), w.z.to_bits()]).collect(), total_time.to_bits());
    if let Some(times) = LAST.with_borrow(|last| last.as_ref().filter(|(k, _)| *k == key).map(|(_, t)| t.clone())) {
        return Ok(times);
    }
    #[cfg(test)]
    SEARCHES.with(|n| n.set(n.get() + 1));
    let times = search_snap_cost_split(waypoints, total_time)?;
    LAST.set(Some((key, times.clone())));
    Ok(times)
}

#[cfg(test)]
thread_local! {
    /// How many split searches this thread ran (the memory's misses), for the tests.
    pub(crate) static SEARCHES: std::cell::Cell<usize> = const { std::cell::Cell::new(0) };
}

/// The search of [`minimise_snap_cost_split`], without the memory.
fn search_snap_cost_split(waypoints: &[Vector3<f64>], total_time: f64) -> Result<Vec<f64>, TrajectoryError> {
    const MAX_ITERATIONS: usize = 200;
    const FD_STEP: f64 = 1e-5;
    const GRADIENT_TOLERANCE: f64 = 1e-7;
    let m = waypoints.len() - 1;
    let cost = |u: &[f64]| -> f64 {
        let times = softmax_times(u, total_time);
        match solve_coefficients(waypoints, &times) {
            Ok((_, j)) if j > 0.0 => j.ln(),
            // J = 0 only when every waypoint coincides: any split is optimal.
            Ok(_) => f64::NEG_INFINITY,
            Err(_) => f64::INFINITY,
        }
    };
    let mut u = vec![0.0; m];
    let mut f = cost(&u);
    if !f.is_finite() {
        // Equal times failed to solve (the caller's solve reports it) or the cost is
        // identically zero (every split is optimal): keep equal times.
        return Ok(softmax_times(&u, total_time));
    }
    let mut step = 1.0;
    let mut gradient = vec![0.0; m];
    let mut trial = vec![0.0; m];
    for _ in 0..MAX_ITERATIONS {
        for i in 0..m {
            trial.copy_from_slice(&u);
            trial[i] = u[i] + FD_STEP;
            let plus = cost(&trial);
            trial[i] = u[i] - FD_STEP;
            let minus = cost(&trial);
            gradient[i] = (plus - minus) / (2.0 * FD_STEP);
        }
        let g2: f64 = gradient.iter().map(|g| g * g).sum();
        if !g2.is_finite() || g2.sqrt() < GRADIENT_TOLERANCE {
            break;
        }
        // Armijo backtracking from a step slightly larger than the last accepted one.
        step *= 2.0;
        let mut accepted = false;
        while step > 1e-12 {
            for i in 0..m {
                trial[i] = u[i] - step * gradient[i];
            }
            let f_trial = cost(&trial);
            if f_trial <= f - 1e-4 * step * g2 {
                u.copy_from_slice(&trial);
                f = f_trial;
                accepted = true;
                break;
            }
            step *= 0.5;
        }
        if !accepted {
            break;
        }
    }
    Ok(softmax_times(&u, total_time))
}

/// Case 1 waypoints as printed in the paper (§4.1, Figure 3), **z as height (up)**.
pub const PAPER_CASE1_WAYPOINTS_HEIGHT_UP: [[f64; 3]; 5] =
    [[20.0, 6.0, 0.2], [20.0, 8.0, 3.0], [39.0, 5.0, 5.0], [0.0, 0.0, 0.0], [1.0, 5.0, 6.0]];

/// Total time of the case 1 path (s). The paper does not give it; 40 s keeps the
/// speeds moderate (see the table in `docs/src/simulation.md`).
pub const PAPER_CASE1_DURATION_S: f64 = 40.0;

/// Case 1 waypoints in the world frame (z down): the paper's heights negated.
///
/// Figure 3 draws z as height, and the waypoints' z values (0.2 to 6 m) are heights
/// above the ground, so the world-frame coordinate is `z = −height`.
pub fn paper_case1_waypoints() -> Vec<Vector3<f64>> {
    PAPER_CASE1_WAYPOINTS_HEIGHT_UP.iter().map(|w| Vector3::new(w[0], w[1], -w[2])).collect()
}

/// The case 1 reference (§4.1, Figure 3): minimum snap through
/// [`paper_case1_waypoints`] (z down) in [`PAPER_CASE1_DURATION_S`], segment times by
/// [`TimeAllocation::MinimumSnapCost`], yaw 0.
pub fn paper_case1() -> Trajectory {
    let path = MinimumSnap::with_time_allocation(
        &paper_case1_waypoints(),
        PAPER_CASE1_DURATION_S,
        TimeAllocation::MinimumSnapCost,
    )
    // Invariant: the waypoints and total time are constants checked by the test
    // `paper_case1_is_tame`; this cannot fail.
    .expect("paper case 1 constants are valid");
    Trajectory::MinimumSnap(path)
}

/// The case 2 reference (§4.2): `P̄ = (7.5 cos(0.4 t), 7.5 sin(0.4 t), 0)` m, i.e.
/// 3 m/s on a 7.5 m circle about the origin, yaw 0.
pub fn paper_case2() -> Trajectory {
    Trajectory::Circle(Circle { center: Vector3::zeros(), radius: 7.5, angular_rate: 3.0 / 7.5, phase: 0.0, yaw: 0.0 })
}
