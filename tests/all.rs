//! The integration tests, compiled into one test binary (`all`) instead of
//! one binary per file: each binary linked the whole `firewatch` library
//! and its dependencies again, and linking them took most of the test
//! build's time (docs/benchmarks.md, "CI on a fresh clone"). nextest still
//! runs each test in its own process, so the tests stay as isolated as
//! before. A test's name is prefixed with its file's module:
//! `run_mission::fig3_with_arducopter`; `cargo nextest run --test all
//! run_mission::` runs one file's tests.
//!
//! Registering a test file: Cargo.toml sets `autotests = false`, so a new
//! `tests/NAME.rs` is compiled only once it is declared below as
//! `mod NAME;` (alphabetical order). It reaches the shared helpers of
//! tests/common as `use crate::common;`, never `mod common;` (that would
//! look for tests/NAME/common.rs). If its tests must run one at a time
//! with the whole missions, add `test(/^NAME::/)` to the `missions` group's
//! filter in .config/nextest.toml.
//!
//! Every file stays where it was (the module `NAME` is tests/NAME.rs), so
//! the file names the docs give stay true. Do not rename this file to
//! `main.rs` or `lib.rs`: proptest reads its regression files
//! (tests/properties.proptest-regressions) next to the source file only
//! while no directory above that file holds a `lib.rs` or `main.rs`.

mod common;

mod autopilot_adapter;
mod cli;
mod cli_exit;
mod emulator_bad_input;
mod emulator_boot;
mod emulator_commands;
mod emulator_core;
mod emulator_fence;
mod emulator_fleet;
mod emulator_params;
mod emulator_plane;
mod emulator_px4;
mod fence_upload;
mod fuzz_swarm;
mod fuzz_vehicle;
mod gcs_listener;
mod incidents;
mod interop_mavproxy;
mod interop_mavsdk;
mod interop_pymavlink;
mod interop_pymavlink_fence;
mod interop_pymavlink_plane;
mod live_identity;
mod onboard;
mod operating_picture;
mod orphan;
mod perimeter;
mod perimeter_delivery;
mod perimeter_push;
mod perimeter_repair;
mod progress;
mod properties;
mod reboot;
mod relief;
mod replan;
mod return_band;
mod roster;
mod run_logs;
mod run_mission;
mod separation;
mod sim_regressions;
mod simulate;
mod sitl_launchers;
mod summary;
mod swarm_forged;
mod swarm_pymavlink;
