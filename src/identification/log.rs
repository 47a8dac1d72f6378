//! Flight logs in, wrench estimates out (see [`crate::identification`]).
