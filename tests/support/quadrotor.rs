//! A small quadrotor airframe file (1.5 kg, 0.18 m arms), for the tests that need a
//! vehicle without redundancy.

/// The airframe file's text.
pub fn quad_toml() -> String {
    let mut s = String::from(
        "name = \"test quadrotor\"\nmass = 1.5\ninertia = [0.02, 0.02, 0.04]\nthrust_coefficient = 6.5e-6\n\
         torque_coefficient = 1.0e-7\nmax_speed = 1500.0\n",
    );
    for (x, y, spin) in [(0.18, 0.18, "ccw"), (-0.18, 0.18, "cw"), (-0.18, -0.18, "ccw"), (0.18, -0.18, "cw")] {
        s += &format!("[[rotor]]\nposition = [{x}, {y}, 0.0]\nspin = \"{spin}\"\n");
    }
    s
}
