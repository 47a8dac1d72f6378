//! The symmetries of a frame: the rotations and reflections about body `z` that map the
//! rotors (position and coefficients) onto one another, and the spin classes they leave.

use nalgebra::{Matrix2, Vector2};

use crate::airframe::{Airframe, Spin};

/// One symmetry: rotor `i` goes to `perm[i]`; a reflection also reverses every spin.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Symmetry {
    /// The rotor permutation (0-based).
    pub perm: Vec<usize>,
    /// Whether it reverses orientation (a mirror), which reverses every spin.
    pub reflection: bool,
}

/// Rotors closer than this fraction of the frame's size count as coincident.
const TOLERANCE: f64 = 1e-9;

/// The symmetries of `base` (identity first): every rotation by the angle from rotor 1 to
/// some rotor, and every mirror through the bisector of rotor 1 and some rotor, that maps
/// each rotor onto a rotor with the same height, coefficients and speed limits.
pub fn symmetries(base: &Airframe) -> Vec<Symmetry> {
    let rotors = base.rotors();
    let n = rotors.len();
    let scale = rotors.iter().map(|r| r.position.norm()).fold(0.0f64, f64::max).max(f64::MIN_POSITIVE);
    let same_kind = |i: usize, j: usize| {
        let (a, b) = (&rotors[i], &rotors[j]);
        a.thrust_coefficient == b.thrust_coefficient
            && a.torque_coefficient == b.torque_coefficient
            && a.min_speed == b.min_speed
            && a.max_speed == b.max_speed
            && (a.position.z - b.position.z).abs() <= TOLERANCE * scale
    };
    let map = |t: &Matrix2<f64>, reflection: bool| -> Option<Symmetry> {
        let mut perm = vec![usize::MAX; n];
        for i in 0..n {
            let p = t * Vector2::new(rotors[i].position.x, rotors[i].position.y);
            let j = (0..n).find(|&j| {
                (Vector2::new(rotors[j].position.x, rotors[j].position.y) - p).norm() <= 1e-6 * scale
                    && same_kind(i, j)
                    && !perm.contains(&j)
            })?;
            perm[i] = j;
        }
        Some(Symmetry { perm, reflection })
    };
    let angle = |i: usize| rotors[i].position.y.atan2(rotors[i].position.x);
    let mut out: Vec<Symmetry> = Vec::new();
    let mut push = |s: Option<Symmetry>| {
        if let Some(s) = s {
            if !out.contains(&s) {
                out.push(s);
            }
        }
    };
    push(Some(Symmetry { perm: (0..n).collect(), reflection: false }));
    if rotors[0].position.xy().norm() <= 1e-9 * scale {
        return out;
    }
    for j in 0..n {
        let psi = angle(j) - angle(0);
        let (s, c) = psi.sin_cos();
        push(map(&Matrix2::new(c, -s, s, c), false));
        // Mirror through the line at angle θ: (x, y) → R(2θ) (x, −y).
        let theta = 0.5 * (angle(j) + angle(0));
        let (s2, c2) = (2.0 * theta).sin_cos();
        push(map(&Matrix2::new(c2, s2, s2, -c2), true));
    }
    out
}

/// One spin pattern per class of `2ⁿ` assignments under `syms` and the global reversal
/// (the smallest bit code in each class, bit `i` set for a ccw rotor `i`), in code order.
pub fn canonical_spin_classes(n: usize, syms: &[Symmetry]) -> Vec<Vec<Spin>> {
    let full = if n >= 32 { u32::MAX } else { (1u32 << n) - 1 };
    let image = |bits: u32, s: &Symmetry, flip: bool| {
        let mut out = 0u32;
        for i in 0..n {
            let b = (bits >> i & 1 == 1) ^ s.reflection ^ flip;
            if b {
                out |= 1 << s.perm[i];
            }
        }
        out & full
    };
    let mut classes = Vec::new();
    for bits in 0..=full {
        let canonical = syms.iter().all(|s| [false, true].iter().all(|&f| image(bits, s, f) >= bits));
        if canonical {
            classes.push((0..n).map(|i| if bits >> i & 1 == 1 { Spin::Ccw } else { Spin::Cw }).collect());
        }
        if bits == full {
            break;
        }
    }
    classes
}
