//! The world the algorithms reason about: geometry, the mission file, the fire
//! zone (drawn, or a reported GeoJSON perimeter) and its growth, the fleet,
//! faults to inject, the random scenario drawn from a mission and a seed, the
//! standard atmosphere, and the separation between airborne vehicles.

pub mod atmosphere;
pub mod fault;
pub mod fire;
pub mod fleet;
pub mod geometry;
pub mod growth;
pub mod mission;
pub mod perimeter;
pub mod scenario;
pub mod separation;

pub use fire::FireZone;
pub use fleet::{Follower, Identity};
pub use geometry::{GeoOrigin, Vec2};
pub use mission::{Mission, MissionError};
pub use scenario::Scenario;
