//! `firewatch run`: a whole mission flown on one machine. The emulated fleet
//! ([`crate::emulate`]), the swarm's radio medium ([`radio`]) and one
//! companion per drone ([`crate::companion`]: tasks of the runner, or
//! processes of their own with [`processes`]), all speaking real MAVLink
//! over loopback sockets, in simulated time; the runner watches the
//! companions' reports and writes what was flown ([`report`]), with the
//! coverage of every place over time ([`coverage`]), and the fire as it
//! grows, published to the fleet in perimeter updates ([`fire`]), and every
//! perimeter in force, grown or pushed, with who holds it ([`perimeters`]).

pub mod coverage;
pub mod fire;
pub mod observe;
pub mod pace;
pub mod perimeters;
pub mod processes;
pub mod progress;
pub mod radio;
pub mod report;
pub mod run;
pub mod separation;
pub mod tlog;

pub use report::RunReport;
pub use run::{run, RunError, RunOptions};
