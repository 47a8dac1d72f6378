//! The closed-loop simulator: plant eq. (1), motors, sensors, controller, trajectories.

pub mod plots;
pub mod trajectory;
