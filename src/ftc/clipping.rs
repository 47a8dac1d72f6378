//! Sensors at their limits: a gyro or accelerometer flat-topped at its range, recognised
//! sample by sample so that no fault is declared or refined from it.
//!
//! A sensor driven past its range reports its range, the same number sample after
//! sample, while the true rate goes on changing; a working sensor's noise never repeats a
//! value exactly. An axis is **clipped** at a sample when its value equals the previous
//! sample's (to [`CLIP_TOLERANCE`] relative), its magnitude is at least the sensor's
//! `floor` (below it a repeated value is a quiet sensor, not a limit: the gyro's
//! [`GYRO_CLIP_FLOOR`], the accelerometer's [`ACCELEROMETER_CLIP_FLOOR`]) and at least
//! the largest magnitude that axis has shown so far (to the same tolerance: the flat top
//! is at the extreme). A run of clipped samples is one [`ClipInterval`], from the first
//! sample of the flat top (the one the second repeats) to its last. The first sample of
//! a flat top is only recognised at the second: it has already been used, with an error
//! of at most one step of the true rate's change beyond the range.

use nalgebra::Vector3;

/// Relative tolerance of "the same value" and of "at the extreme".
pub const CLIP_TOLERANCE: f64 = 1e-12;

/// A gyro axis repeating a value below this (rad/s) is not taken as clipped: MEMS gyros
/// clip at 250–2000 °/s (4.4–35 rad/s).
pub const GYRO_CLIP_FLOOR: f64 = 1.0;

/// An accelerometer axis repeating a value below this (m/s², 2 g) is not taken as
/// clipped: MEMS accelerometers clip at 2–16 g.
pub const ACCELEROMETER_CLIP_FLOOR: f64 = 19.6;

/// One run of clipped samples (module docs).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ClipInterval {
    /// Time of the flat top's first sample, s.
    pub start: f64,
    /// Time of its last sample so far, s.
    pub end: f64,
    /// Samples in the run (the first included).
    pub samples: u64,
    /// The axes (x, y, z) flat at some sample of the run.
    pub axes: [bool; 3],
    /// The largest flat magnitude of the run (the sensor's range), in the sensor's unit.
    pub level: f64,
}

/// The recogniser of a flat-topped three-axis sensor (module docs).
#[derive(Debug, Clone)]
pub struct FlatTop {
    floor: f64,
    previous: Option<(f64, Vector3<f64>)>,
    peak: Vector3<f64>,
    /// True while the last sample was clipped (the last interval is open).
    open: bool,
    intervals: Vec<ClipInterval>,
}

impl FlatTop {
    /// A recogniser for a sensor whose repeated values below `floor` are not clipping.
    pub fn new(floor: f64) -> Self {
        FlatTop { floor, previous: None, peak: Vector3::zeros(), open: false, intervals: Vec::new() }
    }

    /// The gyro's recogniser ([`GYRO_CLIP_FLOOR`]).
    pub fn gyro() -> Self {
        FlatTop::new(GYRO_CLIP_FLOOR)
    }

    /// The accelerometer's recogniser ([`ACCELEROMETER_CLIP_FLOOR`]).
    pub fn accelerometer() -> Self {
        FlatTop::new(ACCELEROMETER_CLIP_FLOOR)
    }

    /// The sample `x` at time `t`: true when it is clipped on some axis (module docs).
    pub fn update(&mut self, t: f64, x: &Vector3<f64>) -> bool {
        let mut axes = [false; 3];
        let mut level = 0.0_f64;
        if let Some((_, p)) = self.previous {
            for a in 0..3 {
                let m = x[a].abs();
                let same = (x[a] - p[a]).abs() <= CLIP_TOLERANCE * m;
                let extreme = m >= self.peak[a] * (1.0 - CLIP_TOLERANCE);
                if same && extreme && m >= self.floor {
                    axes[a] = true;
                    level = level.max(m);
                }
            }
        }
        let clipped = axes.iter().any(|&c| c);
        if clipped {
            match self.intervals.last_mut() {
                Some(last) if self.open => {
                    last.end = t;
                    last.samples += 1;
                    last.level = last.level.max(level);
                    for (a, c) in last.axes.iter_mut().zip(axes) {
                        *a |= c;
                    }
                }
                _ => {
                    let start = self.previous.map_or(t, |(tp, _)| tp);
                    self.intervals.push(ClipInterval { start, end: t, samples: 2, axes, level });
                }
            }
        }
        self.open = clipped;
        self.peak = self.peak.zip_map(x, |p, v| p.max(v.abs()));
        self.previous = Some((t, *x));
        clipped
    }

    /// The clipped intervals so far, in order (the last one open while the sensor stays
    /// flat).
    pub fn intervals(&self) -> &[ClipInterval] {
        &self.intervals
    }
}

impl ClipInterval {
    /// The axes as a person reads them: `x`, `y, z`, …
    pub fn axes_label(&self) -> String {
        let names = ["x", "y", "z"];
        names.iter().zip(self.axes).filter(|(_, c)| *c).map(|(n, _)| *n).collect::<Vec<_>>().join(", ")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_flat_top_at_the_extreme_is_one_interval_and_noise_is_not() {
        let mut g = FlatTop::gyro();
        let mut clipped = Vec::new();
        // Rising through 3 rad/s, flat at 4.4 for four samples, then falling.
        let xs = [0.5, 2.0, 3.5, 4.4, 4.4, 4.4, 4.4, 4.0, 3.0, 3.0];
        for (k, x) in xs.iter().enumerate() {
            clipped.push(g.update(k as f64 * 0.01, &Vector3::new(*x, 0.1, -0.1)));
        }
        // 3.0 repeated below the peak 4.4 is not a flat top.
        assert_eq!(clipped, [false, false, false, false, true, true, true, false, false, false]);
        let i = g.intervals();
        assert_eq!(i.len(), 1);
        assert_eq!((i[0].start, i[0].end, i[0].samples, i[0].level), (0.03, 0.06, 4, 4.4));
        assert_eq!(i[0].axes_label(), "x");
        // The negative range on another axis after it is a second interval; a repeated
        // value below the floor (a quiet gyro) is not clipping.
        assert!(!g.update(0.10, &Vector3::new(0.0, -4.4, 0.0)));
        assert!(g.update(0.11, &Vector3::new(0.0, -4.4, 0.0)));
        assert!(!g.update(0.12, &Vector3::new(0.0, 0.0, 0.0)));
        assert!(!g.update(0.13, &Vector3::new(0.0, 0.0, 0.0)));
        assert_eq!(g.intervals().len(), 2);
        assert_eq!(g.intervals()[1].axes_label(), "y");
        assert_eq!((g.intervals()[1].start, g.intervals()[1].end), (0.10, 0.11));
    }
}
