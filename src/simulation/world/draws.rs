//! The per-seed draws of a run: independent random streams derived from its seed
//! ([`world_rng`]) and the vehicle's manufacturing draws ([`VehicleDraws`]: each rotor's
//! thrust and torque factors, the centre-of-mass offset; `[mismatch] rotor_spread`,
//! `com_offset`, the table in [`super::truth`]).

use nalgebra::Vector3;
use rand::rngs::StdRng;
use rand::{Rng, SeedableRng};
use rand_distr::StandardNormal;

use crate::airframe::Airframe;

/// Independent random streams of one run, all derived from its seed; §4's sensor noise
/// keeps `StdRng::seed_from_u64(seed)` itself.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Stream {
    /// The vehicle's manufacturing draws (rotor spread, centre of mass).
    Vehicle = 1,
    /// Wind turbulence and gusts.
    Wind = 2,
    /// The inertial sensors' errors beyond §4 (biases, accelerometer noise, vibration phases).
    Inertial = 3,
}

/// The generator of `stream` for the run seeded with `seed`: `StdRng` (ChaCha12) seeded
/// with `seed ⊕ (stream × 0x9E37_79B9_7F4A_7C15)` (the golden-ratio constant spreads the
/// stream number over the 64 bits), so streams of the same seed and the same stream of
/// neighbouring seeds do not coincide.
pub fn world_rng(seed: u64, stream: Stream) -> StdRng {
    StdRng::seed_from_u64(seed ^ (stream as u64).wrapping_mul(0x9E37_79B9_7F4A_7C15))
}

/// A standard normal draw clipped to `[−3, 3]`.
fn clipped_normal(rng: &mut StdRng) -> f64 {
    let e: f64 = rng.sample(StandardNormal);
    e.clamp(-3.0, 3.0)
}

/// The vehicle's manufacturing draws of one seed (`[mismatch] rotor_spread`, `com_offset`).
#[derive(Debug, Clone, PartialEq)]
pub struct VehicleDraws {
    /// `1 + σ ε_i` per rotor: the true `k_t,i / k_t`.
    pub thrust_factors: Vec<f64>,
    /// `1 + σ η_i` per rotor: the true `k_d,i / k_d`.
    pub torque_factors: Vec<f64>,
    /// The true centre of mass `c` in the body frame (FRD), m.
    pub com_offset: Vector3<f64>,
}

impl VehicleDraws {
    /// Draw for `rotors` rotors: per rotor `ε_i` then `η_i`, then `c` (x, y, z), from
    /// [`Stream::Vehicle`] of `seed`. A σ of zero gives exact ones and zeros.
    pub fn draw(seed: u64, rotors: usize, rotor_spread: f64, com_offset: f64) -> Self {
        let mut rng = world_rng(seed, Stream::Vehicle);
        let mut thrust_factors = Vec::with_capacity(rotors);
        let mut torque_factors = Vec::with_capacity(rotors);
        for _ in 0..rotors {
            let (e, h) = (clipped_normal(&mut rng), clipped_normal(&mut rng));
            thrust_factors.push(if rotor_spread == 0.0 { 1.0 } else { 1.0 + rotor_spread * e });
            torque_factors.push(if rotor_spread == 0.0 { 1.0 } else { 1.0 + rotor_spread * h });
        }
        let c: [f64; 3] = std::array::from_fn(|_| rng.sample::<f64, _>(StandardNormal) * com_offset);
        VehicleDraws { thrust_factors, torque_factors, com_offset: Vector3::from(c) }
    }

    /// True when the draws change nothing (all factors 1, offset 0).
    pub fn is_identity(&self) -> bool {
        self.thrust_factors.iter().chain(&self.torque_factors).all(|&f| f == 1.0) && self.com_offset == Vector3::zeros()
    }

    /// The true airframe: `nominal` with each rotor's coefficients scaled by its factors
    /// and its hub moved to `r_i − c`; `nominal` itself (a clone) when the draws change
    /// nothing, so the paper's world is unchanged to the bit.
    pub fn apply(&self, nominal: &Airframe) -> Airframe {
        if self.is_identity() {
            return nominal.clone();
        }
        let rotors = nominal.rotors().iter().enumerate().map(|(i, r)| {
            let mut r = r.clone();
            r.thrust_coefficient *= self.thrust_factors[i];
            r.torque_coefficient *= self.torque_factors[i];
            r.position -= self.com_offset;
            r
        });
        nominal.with_rotors(rotors.collect())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::airframe::presets;

    #[test]
    fn draws_are_deterministic_per_seed_and_differ_between_seeds() {
        let a = VehicleDraws::draw(7, 6, 0.02, 0.003);
        assert_eq!(a, VehicleDraws::draw(7, 6, 0.02, 0.003));
        assert_ne!(a, VehicleDraws::draw(8, 6, 0.02, 0.003));
        assert!(a.thrust_factors.iter().all(|f| (f - 1.0).abs() <= 0.06 && *f != 1.0));
        assert!(a.com_offset.iter().all(|c| c.abs() > 0.0 && c.abs() <= 0.02));
        // The streams differ from each other and from §4's noise stream.
        let (mut v, mut w, mut s) =
            (world_rng(7, Stream::Vehicle), world_rng(7, Stream::Wind), StdRng::seed_from_u64(7));
        let (x, y, z): (u64, u64, u64) = (v.random(), w.random(), s.random());
        assert!(x != y && y != z && x != z);
    }

    #[test]
    fn no_spread_leaves_the_airframe_bit_for_bit_and_spread_moves_each_rotor() {
        let n = presets::paper_hexarotor();
        let none = VehicleDraws::draw(3, 6, 0.0, 0.0);
        assert!(none.is_identity());
        assert_eq!(none.apply(&n), n);
        let d = VehicleDraws::draw(3, 6, 0.05, 0.01);
        let t = d.apply(&n);
        for (i, (tr, nr)) in t.rotors().iter().zip(n.rotors()).enumerate() {
            assert_eq!(tr.thrust_coefficient, nr.thrust_coefficient * d.thrust_factors[i]);
            assert_eq!(tr.torque_coefficient, nr.torque_coefficient * d.torque_factors[i]);
            assert_eq!(tr.position, nr.position - d.com_offset);
        }
        assert_eq!(t.mass(), n.mass());
        assert_eq!(t.inertia(), n.inertia());
    }
}
