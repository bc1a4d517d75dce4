//! SPEC 4.7: the body's attitude. Ground hugging turns the body to follow
//! the ground under the feet (a dog pitches on a slope, a spider also
//! rolls); leaning tilts it into acceleration and into climbs, on the axes
//! that are not hugged.

pub mod hug;
pub mod lean;

pub use hug::{ground_normal, hug_rotation};
pub use lean::{lean_rotation, Lean};
