//! The baseline controller: geometric tracking on SE(3) (Lee, Leok and McClamroch,
//! CDC 2010) with a bounded outer loop, then allocation through the current
//! allocation matrix and clipping (NOTES §4).
//!
//! Lee et al. write the model exactly as eq. (1) (z down, `m v̇ = m g e₃ − T R e₃`), so
//! the law carries over to the FRD/z-down frames of the paper unchanged. With the
//! controller's model `m̂, M̂` (the true ones scaled by the mismatch factor), gains
//! `k_x = c_x m̂`, `k_v = c_v m̂`, `k_R = c_R M̂`, `k_Ω = c_Ω M̂` and measured `p̃, ṽ, R̃, ω̃`:
//!
//! 1. outer loop, bounded: `a_fb = sat_{a_max}(−c_v (e_v − sat_{v_max}(−(c_x/c_v) e_x)))`
//!    with `e_x = p̃ − p_d`, `e_v = ṽ − v_d` and `sat_a(u) = u min(1, a/|u|)`. Where
//!    neither saturation is active (`|e_x| ≤ v_max c_v / c_x`, default 3.75 m) this is
//!    exactly Lee et al.'s `−c_x e_x − c_v e_v`; far away the vehicle closes in at an
//!    error speed of at most `v_max` (default 5 m/s) with at most `a_max` (default
//!    0.5 g), instead of building up speed and overshooting; the desired force
//!    `F = m̂ (g e₃ − a_d − a_fb)` (so that `−T R e₃ = −F` gives `v̇ = a_d + a_fb`);
//! 2. thrust `T̄ = max(F · R̃ e₃, c_T m̂ g)`: Lee et al.'s `F · R e₃`, which is negative
//!    when the vehicle is more than 90° from the desired tilt, bounded below by a
//!    fraction `c_T` (default 0.25) of the weight, because rotors cannot push
//!    backwards: with `T̄ ≤ 0` every `W̄_i` clips to 0 and no torque is left to turn the
//!    vehicle over (the bound costs a brief push the wrong way while inverted); desired attitude `b₃ = F/|F|`,
//!    `b₂ = b₃ × b₁c / |b₃ × b₁c|` with `b₁c = (cos ψ_d, sin ψ_d, 0)`, `b₁ = b₂ × b₃`;
//! 3. `e_R = ½ (R_dᵀR̃ − R̃ᵀR_d)^∨`, `e_Ω = ω̃ − R̃ᵀR_d Ω_d`,
//!    `τ̄ = −k_R e_R − k_Ω e_Ω + ω̃ × M̂ω̃ − M̂ (ω̃^ R̃ᵀR_d Ω_d − R̃ᵀR_d Ω̇_d)`;
//! 4. `W̄ = Â⁺ (τ̄, T̄)` through the **current** allocation `Â` (the model's `A` until
//!    the fault-tolerance loop installs `A Λ̂`), clipped to `[ω_min², ω_max²]`; the
//!    commanded speeds are `√W̄`.
//!
//! Since `|a_fb| ≤ a_max < g` and the reference accelerations are small,
//! `F_z ≥ m̂ (g − a_max − |a_d|) > 0`: the desired thrust always points up.
//!
//! **Feedforward** `Ω_d, Ω̇_d`: from the reference alone (differential flatness,
//! feedback terms' derivatives neglected; the yaw rate of the reference taken as 0):
//! the exact first and second derivatives of the reference attitude `R_r(t)` built as in
//! step 2 from `g e₃ − a_r(t)`, using the reference's jerk and snap
//! ([`feedforward_rates`]; checked against differences of the construction itself).

use nalgebra::{Matrix3, Vector3};

use super::reduced_attitude::reduced_attitude_torque;
pub use super::reference_attitude::{attitude_from_thrust_direction, feedforward_rates};
use crate::allocation::reduced::{reduced_pseudo_inverse, AttitudeMode, ReducedError};
use crate::allocation::yaw_last::allocate_yaw_last;
use crate::allocation::{AllocationError, AllocationMatrix};
use crate::geometry::vee;
use crate::geometry::GRAVITY;
use crate::simulation::signals::Measurement;

use super::trajectory::ReferencePoint;

/// Gains, as multiples of the model's mass and inertia (NOTES §4 starting point:
/// 4, 3, 36, 9.6 and a 0.5 g acceleration cap).
#[derive(Debug, Clone, Copy, PartialEq)]
#[non_exhaustive]
pub struct Gains {
    /// `c_x`: `k_x = c_x m̂`, 1/s².
    pub position: f64,
    /// `c_v`: `k_v = c_v m̂`, 1/s.
    pub velocity: f64,
    /// `c_R`: `k_R = c_R M̂`, 1/s².
    pub attitude: f64,
    /// `c_Ω`: `k_Ω = c_Ω M̂`, 1/s.
    pub rate: f64,
    /// `a_max` of the outer loop, in units of `g`.
    pub max_acceleration_g: f64,
    /// `v_max` of the outer loop: the largest error speed the position loop asks for, m/s.
    pub max_error_speed: f64,
    /// `T_min`: lower bound of the commanded thrust, in units of the model's weight
    /// `m̂ g` (module docs, step 2).
    pub min_thrust_fraction: f64,
    /// Allocate with yaw last ([`crate::allocation::yaw_last`]): when a command would
    /// clip, the yaw torque is scaled down before roll, pitch or thrust are touched.
    /// `false` (the paper's) clips `A⁺ ν` as it is. A scenario's default is its world's
    /// (`world = "realistic"`: true).
    pub yaw_last: bool,
}

impl Gains {
    /// The NOTES' starting point.
    pub const NOTES: Gains = Gains {
        position: 4.0,
        velocity: 3.0,
        attitude: 36.0,
        rate: 9.6,
        max_acceleration_g: 0.5,
        max_error_speed: 5.0,
        min_thrust_fraction: 0.25,
        yaw_last: false,
    };
}

/// The geometric tracking controller and its allocation.
#[derive(Debug, Clone)]
pub struct Controller {
    mass: f64,
    inertia: Matrix3<f64>,
    gains: Gains,
    nominal_allocation: AllocationMatrix,
    allocation: AllocationMatrix,
    pinv_rows: Vec<[f64; 4]>,
    reduced_rows: Option<Vec<[f64; 3]>>,
    min_effect: Vec<f64>,
    max_effect: Vec<f64>,
    wrench: [f64; 4],
    desired_attitude: Matrix3<f64>,
    commanded_effect: Vec<f64>,
    commanded_speed: Vec<f64>,
}

/// `sat_a(u) = u min(1, a/|u|)`: `u` scaled down to length `a` if longer.
fn saturate(u: Vector3<f64>, a: f64) -> Vector3<f64> {
    let n = u.norm();
    if n > a {
        u * (a / n)
    } else {
        u
    }
}

impl Controller {
    /// A controller for a vehicle whose model has mass `mass`, inertia `inertia` and
    /// allocation `allocation` (all as the controller believes them), rotor speed
    /// limits `[min_speed_i, max_speed_i]`, and the given gains.
    pub fn new(
        mass: f64,
        inertia: Matrix3<f64>,
        allocation: AllocationMatrix,
        min_speed: &[f64],
        max_speed: &[f64],
        gains: Gains,
    ) -> Result<Self, AllocationError> {
        let n = allocation.rotor_count();
        let pinv_rows = allocation.factorize()?.pseudo_inverse_rows();
        Ok(Controller {
            mass,
            inertia,
            gains,
            nominal_allocation: allocation.clone(),
            allocation,
            pinv_rows,
            reduced_rows: None,
            min_effect: min_speed.iter().map(|s| s * s).collect(),
            max_effect: max_speed.iter().map(|s| s * s).collect(),
            wrench: [0.0; 4],
            desired_attitude: Matrix3::identity(),
            commanded_effect: vec![0.0; n],
            commanded_speed: vec![0.0; n],
        })
    }

    /// Install a new allocation `Â` (e.g. `A Λ̂` of eq. 34): its pseudo-inverse is
    /// computed here, once, and used by every later [`Controller::compute`]. It must
    /// have as many columns as the vehicle has rotors.
    pub fn set_allocation(&mut self, allocation: AllocationMatrix) -> Result<(), AllocationError> {
        if allocation.rotor_count() != self.pinv_rows.len() {
            return Err(AllocationError::Shape { rows: 4, cols: allocation.rotor_count() });
        }
        self.pinv_rows = allocation.factorize()?.pseudo_inverse_rows();
        self.allocation = allocation;
        self.reduced_rows = None;
        Ok(())
    }

    /// Choose the attitude law for the allocation in use: [`AttitudeMode::Full`] is
    /// the geometric law of the module docs, [`AttitudeMode::Reduced`] the law of
    /// [`super::reduced_attitude`] (thrust direction and thrust, yaw left over) through the
    /// 3-row right inverse of the current allocation, computed here once.
    /// [`Controller::set_allocation`] returns to the full law.
    pub fn set_mode(&mut self, mode: AttitudeMode) -> Result<(), ReducedError> {
        self.reduced_rows = match mode {
            AttitudeMode::Full => None,
            AttitudeMode::Reduced => Some(reduced_pseudo_inverse(&self.allocation)?),
        };
        Ok(())
    }

    /// The attitude law in use.
    pub fn mode(&self) -> AttitudeMode {
        if self.reduced_rows.is_some() {
            AttitudeMode::Reduced
        } else {
            AttitudeMode::Full
        }
    }

    /// The allocation in use now.
    pub fn allocation(&self) -> &AllocationMatrix {
        &self.allocation
    }

    /// The model's fault-free allocation `A` (with the mismatch).
    pub fn nominal_allocation(&self) -> &AllocationMatrix {
        &self.nominal_allocation
    }

    /// The model's mass `m̂`, kg.
    pub fn mass(&self) -> f64 {
        self.mass
    }

    /// The model's inertia `M̂`.
    pub fn inertia(&self) -> &Matrix3<f64> {
        &self.inertia
    }

    /// One control update from the measurement `m` towards `target`: computes the
    /// wrench `(τ̄, T̄)`, the commanded effect `W̄` (after clipping) and speeds `√W̄`.
    pub fn compute(&mut self, m: &Measurement, target: &ReferencePoint) {
        let g = self.gains;
        let (mass, j) = (self.mass, &self.inertia);
        // 1. Bounded outer loop.
        let e_x = m.position - target.position;
        let e_v = m.velocity - target.velocity;
        let v_cmd = saturate(-e_x * (g.position / g.velocity), g.max_error_speed);
        let a_fb = saturate(-(e_v - v_cmd) * g.velocity, g.max_acceleration_g * GRAVITY);
        let force = (Vector3::new(0.0, 0.0, GRAVITY) - target.acceleration - a_fb) * mass;
        // 2. Thrust and desired attitude.
        let r = &m.attitude;
        let thrust = force.dot(&r.column(2)).max(g.min_thrust_fraction * mass * GRAVITY);
        let rd = attitude_from_thrust_direction(&force, target.yaw);
        if let Some(rows) = &self.reduced_rows {
            // Reduced attitude: thrust direction and thrust only (module docs of
            // `reduced_attitude`), W̄ = clip(Â₃⁺ (τ̄x, τ̄y, T̄)).
            let torque = reduced_attitude_torque(m, &force, target, j, g.attitude, g.rate);
            self.wrench = [torque.x, torque.y, 0.0, thrust];
            self.desired_attitude = rd;
            for (i, row) in rows.iter().enumerate() {
                let w_bar = row[0] * torque.x + row[1] * torque.y + row[2] * thrust;
                let clipped = w_bar.clamp(self.min_effect[i], self.max_effect[i]);
                self.commanded_effect[i] = clipped;
                self.commanded_speed[i] = clipped.sqrt();
            }
            return;
        }
        // 3. Attitude loop.
        let (omega_d, omega_d_dot) = feedforward_rates(target);
        let rt_rd = r.transpose() * rd;
        let e_r = vee(&(rt_rd.transpose() - rt_rd)) * 0.5;
        let w = &m.angular_velocity;
        let omega_d_body = rt_rd * omega_d;
        let e_w = w - omega_d_body;
        let torque = -(j * e_r) * g.attitude - (j * e_w) * g.rate + w.cross(&(j * w))
            - j * (w.cross(&omega_d_body) - rt_rd * omega_d_dot);
        self.wrench = [torque.x, torque.y, torque.z, thrust];
        self.desired_attitude = rd;
        // 4. Allocation through the current Â, then clipping (yaw first, if so set).
        if g.yaw_last {
            allocate_yaw_last(
                &self.pinv_rows,
                &self.wrench,
                &self.min_effect,
                &self.max_effect,
                &mut self.commanded_effect,
            );
            for (s, w) in self.commanded_speed.iter_mut().zip(&self.commanded_effect) {
                *s = w.sqrt();
            }
            return;
        }
        for (i, row) in self.pinv_rows.iter().enumerate() {
            let w_bar = row[0] * torque.x + row[1] * torque.y + row[2] * torque.z + row[3] * thrust;
            let clipped = w_bar.clamp(self.min_effect[i], self.max_effect[i]);
            self.commanded_effect[i] = clipped;
            self.commanded_speed[i] = clipped.sqrt();
        }
    }

    /// The wrench `[τ̄x, τ̄y, τ̄z, T̄]` asked for by the last [`Controller::compute`]
    /// (before allocation and clipping).
    pub fn wrench(&self) -> [f64; 4] {
        self.wrench
    }

    /// The desired attitude `R_d` of the last update.
    pub fn desired_attitude(&self) -> &Matrix3<f64> {
        &self.desired_attitude
    }

    /// The commanded effect `W̄` after clipping (what the isolator must use).
    pub fn commanded_effect(&self) -> &[f64] {
        &self.commanded_effect
    }

    /// The commanded rotor speeds `√W̄`, rad/s.
    pub fn commanded_speed(&self) -> &[f64] {
        &self.commanded_speed
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    /// `log(R)^∨` for a rotation `R` of angle below π/2 (used on small increments).
    fn log_small(r: &Matrix3<f64>) -> Vector3<f64> {
        let s = vee(r); // sin θ · axis for a rotation (vee takes the skew part).
        let sin_t = s.norm();
        if sin_t < 1e-8 {
            return s;
        }
        s * (sin_t.clamp(-1.0, 1.0).asin() / sin_t)
    }

    /// The reference method: symmetric differences of the reference attitude built at
    /// `t ± δ` from the Taylor polynomial of the acceleration (O(δ²),
    /// `proofs/simulation_feedforward.md`).
    fn feedforward_by_differences(target: &ReferencePoint) -> (Vector3<f64>, Vector3<f64>) {
        let d = 1e-3;
        let g = Vector3::new(0.0, 0.0, GRAVITY);
        let f_at = |s: f64| g - (target.acceleration + target.jerk * s + target.snap * (0.5 * s * s));
        let r0 = attitude_from_thrust_direction(&f_at(0.0), target.yaw);
        let fp = log_small(&(r0.transpose() * attitude_from_thrust_direction(&f_at(d), target.yaw)));
        let fm = log_small(&(r0.transpose() * attitude_from_thrust_direction(&f_at(-d), target.yaw)));
        ((fp - fm) / (2.0 * d), (fp + fm) / (d * d))
    }

    /// The analytic feedforward equals the differences of the literal attitude
    /// construction on the case 1 path (every 0.37 s) and for tilted random targets.
    #[test]
    fn analytic_feedforward_matches_differences_of_the_construction() {
        let path = crate::simulation::flight::trajectory::paper_case1();
        let mut targets: Vec<ReferencePoint> =
            (0..108).map(|k| ReferencePoint { yaw: 0.3, ..path.sample(k as f64 * 0.37) }).collect();
        targets.push(ReferencePoint {
            acceleration: Vector3::new(3.0, -2.0, 1.0),
            jerk: Vector3::new(1.5, 2.0, -1.0),
            snap: Vector3::new(-3.0, 1.0, 2.0),
            yaw: -2.0,
            ..ReferencePoint::default()
        });
        for t in &targets {
            let (om, om_dot) = feedforward_rates(t);
            let (om_ref, om_dot_ref) = feedforward_by_differences(t);
            assert_relative_eq!(om, om_ref, epsilon = 1e-7);
            assert_relative_eq!(om_dot, om_dot_ref, epsilon = 1e-5);
        }
    }

    #[test]
    fn attitude_from_thrust_direction_is_a_rotation_with_b3_along_f() {
        for (f, yaw) in [
            (Vector3::new(0.0, 0.0, 9.8), 0.3),
            (Vector3::new(1.0, -2.0, 9.0), -2.0),
            (Vector3::new(1.0, 0.0, 0.0), 0.0),
            (Vector3::zeros(), 1.0),
        ] {
            let r = attitude_from_thrust_direction(&f, yaw);
            assert_relative_eq!(r.transpose() * r, Matrix3::identity(), epsilon = 1e-14);
            assert_relative_eq!(r.determinant(), 1.0, epsilon = 1e-14);
            if f.norm() > 0.0 {
                assert_relative_eq!(r.column(2).into_owned(), f.normalize(), epsilon = 1e-14);
            }
        }
        // Level with yaw ψ: a rotation by ψ about z.
        let r = attitude_from_thrust_direction(&Vector3::new(0.0, 0.0, 1.0), 0.5);
        assert_relative_eq!(r, crate::geometry::exp_so3(&Vector3::new(0.0, 0.0, 0.5)), epsilon = 1e-14);
    }

    /// On the circle `a(t) = −ρ w² (cos wt, sin wt, 0)`, the reference body rate has the
    /// closed form of a cone: the thrust direction turns about z at rate w. Check
    /// `Ω_d` and `Ω̇_d` against central differences of the exact attitude history.
    #[test]
    fn feedforward_matches_the_exact_reference_attitude() {
        let (rho, w) = (7.5, 0.4);
        let target_at = |t: f64| {
            let (s, c) = (w * t).sin_cos();
            ReferencePoint {
                position: Vector3::new(rho * c, rho * s, 0.0),
                velocity: Vector3::new(-rho * w * s, rho * w * c, 0.0),
                acceleration: Vector3::new(-rho * w * w * c, -rho * w * w * s, 0.0),
                jerk: Vector3::new(rho * w.powi(3) * s, -rho * w.powi(3) * c, 0.0),
                snap: Vector3::new(rho * w.powi(4) * c, rho * w.powi(4) * s, 0.0),
                yaw: 0.0,
            }
        };
        let g = Vector3::new(0.0, 0.0, GRAVITY);
        let att = |t: f64| attitude_from_thrust_direction(&(g - target_at(t).acceleration), 0.0);
        let t = 1.3;
        let h = 1e-4;
        let exact_rate = |t: f64| log_small(&(att(t - h).transpose() * att(t + h))) / (2.0 * h);
        let (om, om_dot) = feedforward_rates(&target_at(t));
        assert_relative_eq!(om, exact_rate(t), epsilon = 1e-6);
        let dot = (exact_rate(t + 1e-3) - exact_rate(t - 1e-3)) / 2e-3;
        assert_relative_eq!(om_dot, dot, epsilon = 1e-5);
        assert!(om.norm() > 1e-3, "the test must exercise a non-zero rate");
    }

    fn hexarotor_controller() -> Controller {
        let a = crate::airframe::presets::paper_hexarotor().scaled(0.8);
        Controller::new(
            a.mass().unwrap(),
            a.inertia().unwrap(),
            a.allocation_matrix(),
            &[0.0; 6],
            &[625.0; 6],
            Gains::NOTES,
        )
        .unwrap()
    }

    /// Near the reference (no saturation active), `compute` is Lee et al.'s law written
    /// out literally, with `hat`/`vee` and full matrices, and its allocation is the
    /// clipped `A⁺ (τ̄, T̄)`.
    #[test]
    fn compute_is_lees_law_near_the_reference() {
        let mut c = hexarotor_controller();
        let (m, j, g) = (c.mass(), *c.inertia(), Gains::NOTES);
        let target = ReferencePoint {
            position: Vector3::new(1.0, 2.0, -3.0),
            velocity: Vector3::new(0.5, -0.2, 0.1),
            acceleration: Vector3::new(0.3, 0.1, -0.2),
            jerk: Vector3::new(0.05, -0.02, 0.01),
            snap: Vector3::new(-0.01, 0.02, 0.0),
            yaw: 0.4,
        };
        let meas = Measurement {
            time: 0.0,
            position: target.position + Vector3::new(0.3, -0.2, 0.1),
            specific_force: Vector3::new(0.0, 0.0, -9.81),
            velocity: target.velocity + Vector3::new(-0.1, 0.2, 0.05),
            attitude: crate::geometry::exp_so3(&Vector3::new(0.05, -0.08, 0.42)),
            angular_velocity: Vector3::new(0.1, -0.05, 0.02),
        };
        c.compute(&meas, &target);

        // Literal law.
        let e3 = Vector3::new(0.0, 0.0, 1.0);
        let e_x = meas.position - target.position;
        let e_v = meas.velocity - target.velocity;
        let k_x = g.position * m;
        let k_v = g.velocity * m;
        let f = -k_x * e_x - k_v * e_v - m * GRAVITY * e3 + m * target.acceleration; // Lee's −F
        let r = meas.attitude;
        let thrust = -f.dot(&(r * e3));
        let b3 = -f / f.norm();
        let b1c = Vector3::new(target.yaw.cos(), target.yaw.sin(), 0.0);
        let b2 = b3.cross(&b1c).normalize();
        let rd = Matrix3::from_columns(&[b2.cross(&b3), b2, b3]);
        let e_r = vee(&(rd.transpose() * r - r.transpose() * rd)) * 0.5;
        let (od, od_dot) = feedforward_rates(&target);
        let w = meas.angular_velocity;
        let e_w = w - r.transpose() * rd * od;
        let k_r = j * g.attitude;
        let k_w = j * g.rate;
        let tau = -k_r * e_r - k_w * e_w + w.cross(&(j * w))
            - j * (crate::geometry::hat(&w) * r.transpose() * rd * od - r.transpose() * rd * od_dot);
        let got = c.wrench();
        for (a, b) in got.iter().zip([tau.x, tau.y, tau.z, thrust]) {
            assert_relative_eq!(*a, b, epsilon = 1e-12, max_relative = 1e-10);
        }
        assert_relative_eq!(*c.desired_attitude(), rd, epsilon = 1e-12);
        // Allocation: clip(A⁺ w), speeds √.
        let pinv = c.allocation().factorize().unwrap().pseudo_inverse_rows();
        for (i, row) in pinv.iter().enumerate() {
            let w_bar: f64 = row.iter().zip(got).map(|(p, x)| p * x).sum();
            assert_relative_eq!(c.commanded_effect()[i], w_bar.clamp(0.0, 625.0 * 625.0), max_relative = 1e-12);
            assert_relative_eq!(c.commanded_speed()[i], c.commanded_effect()[i].sqrt(), max_relative = 1e-15);
        }
    }

    /// Far from the reference the feedback acceleration is bounded by `a_max`, the
    /// desired thrust direction keeps pointing up (`b₃·e₃ > 0`), and the thrust never
    /// falls below `c_T m̂ g`, even upside down.
    #[test]
    fn outer_loop_is_bounded_and_thrust_has_a_floor() {
        let mut c = hexarotor_controller();
        let g = Gains::NOTES;
        let target = ReferencePoint::at_rest(Vector3::zeros(), 0.0);
        for (dp, dv, att) in [
            (Vector3::new(100.0, 0.0, 0.0), Vector3::zeros(), Vector3::zeros()),
            (Vector3::new(-30.0, 40.0, 80.0), Vector3::new(10.0, -20.0, 5.0), Vector3::new(0.5, 0.0, 0.0)),
            (Vector3::new(0.0, 0.0, -50.0), Vector3::zeros(), Vector3::new(3.0, 0.0, 0.0)),
        ] {
            let meas = Measurement {
                time: 0.0,
                position: dp,
                velocity: dv,
                attitude: crate::geometry::exp_so3(&att),
                angular_velocity: Vector3::zeros(),
                specific_force: Vector3::new(0.0, 0.0, -9.81),
            };
            c.compute(&meas, &target);
            let b3 = c.desired_attitude().column(2).into_owned();
            // F = m̂ (g e₃ − a_fb) with |a_fb| ≤ a_max: the tilt of b₃ is at most asin(a_max/g).
            let tilt = b3.z.acos();
            assert!(tilt <= (g.max_acceleration_g).asin() + 1e-12, "tilt {tilt}");
            assert!(c.wrench()[3] >= g.min_thrust_fraction * c.mass() * GRAVITY - 1e-12);
        }
    }
}
