//! The physical plant: a Furuta pendulum driven by a DC motor through an H-bridge, read by sensors.

pub mod params;

pub use params::*;
