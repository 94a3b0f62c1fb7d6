//! The common operating picture: the fleet, its sectors and the fire as
//! fire crews see them. [`watch`] builds one [`picture::Picture`] from
//! what a ground station hears (and what the mission planned,
//! [`plan`]); [`event`] turns it into Cursor on Target events, written
//! as CoT XML ([`xml`]) or TAK Protocol v1 ([`proto`]) at the rates of
//! [`schedule`], sent to the endpoints of [`endpoint`] by the tokio
//! driver [`send`]. The live page of [`crate::serve`] draws the same
//! picture. Everything but [`send`] is pure.

pub mod endpoint;
pub mod event;
pub mod picture;
pub mod plan;
pub mod proto;
pub mod schedule;
pub mod send;
pub mod watch;
pub mod xml;

pub use endpoint::Endpoint;
pub use picture::Picture;
pub use plan::Plan;
pub use watch::Watch;
