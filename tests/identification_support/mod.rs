//! Shared by the identification tests: a synthetic plant that integrates model (6)
//! (rigid body of eq. 1) for a known wrench, independently of the identifier.
#![allow(dead_code)]

use nalgebra::{Matrix3, Vector3, Vector4};
use rotor_ftc::airframe::presets;
use rotor_ftc::identification::{RigidBodyModel, GRAVITY};

/// The paper's hexarotor body.
pub fn hexarotor_model() -> RigidBodyModel {
    RigidBodyModel::from_airframe(&presets::paper_hexarotor()).unwrap()
}

/// Plant state: body rate, world velocity (z down), attitude body → world.
#[derive(Debug, Clone, Copy)]
pub struct Plant {
    pub omega: Vector3<f64>,
    pub velocity: Vector3<f64>,
    pub rotation: Matrix3<f64>,
    mass: f64,
    inertia: Matrix3<f64>,
    inertia_inv: Matrix3<f64>,
}

type State = (Vector3<f64>, Vector3<f64>, Matrix3<f64>);

impl Plant {
    pub fn new(mass: f64, inertia: Matrix3<f64>) -> Self {
        Plant {
            omega: Vector3::zeros(),
            velocity: Vector3::zeros(),
            rotation: Matrix3::identity(),
            mass,
            inertia,
            inertia_inv: inertia.try_inverse().unwrap(),
        }
    }

    pub fn hexarotor() -> Self {
        let m = hexarotor_model();
        Plant::new(m.mass(), *m.inertia())
    }

    /// Euler's and Newton's equations of model (1), written out here from scratch:
    /// M ω̇ = τ − ω × Mω, m v̇ = m g e₃ − T R e₃, Ṙ = R ω̂.
    fn derivative(&self, s: &State, chi: &Vector4<f64>) -> State {
        let (w, _v, r) = s;
        let tau = Vector3::new(chi[0], chi[1], chi[2]);
        let wdot = self.inertia_inv * (tau - w.cross(&(self.inertia * w)));
        let vdot = Vector3::new(0.0, 0.0, GRAVITY) - r.column(2) * (chi[3] / self.mass);
        let what = Matrix3::new(0.0, -w.z, w.y, w.z, 0.0, -w.x, -w.y, w.x, 0.0);
        (wdot, vdot, r * what)
    }

    /// Advance by `dt` under the constant wrench `chi`, with RK4 on `substeps` sub-steps.
    pub fn advance(&mut self, dt: f64, chi: &Vector4<f64>, substeps: usize) {
        let h = dt / substeps as f64;
        for _ in 0..substeps {
            let s0: State = (self.omega, self.velocity, self.rotation);
            let add = |s: &State, k: &State, c: f64| (s.0 + k.0 * c, s.1 + k.1 * c, s.2 + k.2 * c);
            let k1 = self.derivative(&s0, chi);
            let k2 = self.derivative(&add(&s0, &k1, 0.5 * h), chi);
            let k3 = self.derivative(&add(&s0, &k2, 0.5 * h), chi);
            let k4 = self.derivative(&add(&s0, &k3, h), chi);
            self.omega += (k1.0 + (k2.0 + k3.0) * 2.0 + k4.0) * (h / 6.0);
            self.velocity += (k1.1 + (k2.1 + k3.1) * 2.0 + k4.1) * (h / 6.0);
            self.rotation += (k1.2 + (k2.2 + k3.2) * 2.0 + k4.2) * (h / 6.0);
        }
    }
}
