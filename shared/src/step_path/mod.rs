//! SPEC 4.3: the foot's path through the air from one footprint to the
//! next, shaped like the animator's step and bent over what lies between.

pub mod arc;
pub mod clearance;
pub mod descent;

pub use arc::{flight_point, obstacle_lift, sample_trajectory, FlightEnds};
pub use clearance::{bounded_reach, clearance, FootInFlight};
pub use descent::descent_drop;
