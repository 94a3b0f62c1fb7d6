//! Firewatch: wildfire monitoring with coalitions of autonomous UAVs.
//!
//! Fixed-wing leaders and rotary observers form coalitions by a distributed
//! leader-follower negotiation in which no leader ever talks to another leader,
//! then cover a fire zone with clockwise orbits in sectors.
//!
//! # Layout
//!
//! The crate is a pure core with thin drivers around it. Nothing in the core
//! reads a clock, a socket or a global random generator: time is a parameter
//! ([`coalition::protocol::Time`]) and randomness comes from a seeded RNG owned
//! by the caller, so every result is reproducible from its seed on any number
//! of threads.
//!
//! - [`model`]: geometry (local east/north metres with a WGS84 origin), the
//!   standard atmosphere, the mission file (with its roster of drones), the
//!   fire zone (drawn from the seed or read from a GeoJSON perimeter) and its
//!   growth, the fleet and its identity vectors `I = [p, r]`, the random
//!   scenario drawn from a mission and a seed, and the separation between
//!   airborne vehicles.
//! - [`coalition`]: leader placement, sectors, requirements and the coalition
//!   value `v(C)`, the allocation problem, the exact centralized optimum, and the
//!   two distributed methods (`paper`, `auction`) as sans-IO state machines
//!   driven over the [`medium`] in virtual time
//!   ([`coalition::protocol::network`]).
//! - [`medium`]: the swarm's radio medium, pure and generic over the frame:
//!   range, loss per receiver (independent or in Gilbert-Elliott bursts),
//!   latency, duplication, order per sender-receiver pair, and a shared
//!   channel at the radio's bit rate on which frames queue; used by the
//!   negotiation harness and by the runner's tokio medium.
//! - [`link`]: MAVLink links: the incremental deframer that turns a byte
//!   stream into frames and counts what is not one, the generated swarm
//!   dialect, the codec between negotiation messages and swarm frames, a
//!   fire perimeter in chunks (cut, reassembled, published, simplified to
//!   fit the radio, and delivered paced and confirmed by each drone's
//!   FW_PERIMETER_ACK), and MAVLink 2 signing of the swarm link.
//! - [`emulator`]: the vehicle emulator's pure core (multicopter and
//!   fixed-wing physics, battery, the boot timeline and reboots, the ArduCopter,
//!   ArduPlane and PX4 personalities: modes, arming checks, commands, acks,
//!   parameters, streams), stepped in simulated time.
//! - [`autopilot`]: the companion's autopilot adapter: intents to MAVLink for
//!   ArduCopter, ArduPlane and PX4, telemetry to a vehicle state, pure.
//! - [`drone`]: a drone's onboard logic, pure: its negotiation machine, the
//!   intents that follow from it, member replacement and relief, leader
//!   succession, the rejoin of a follower on a new battery, the takeover
//!   of a coalition nobody leads, the re-placement of the zones a moved
//!   fire left, its altitude band (and the
//!   return band below the orbits), the band of its transit, the launch
//!   hold that keeps a climb out of other drones' way, the clearance that
//!   flies no move until the air space it needs is clear of every other
//!   drone's (separation by construction, docs/separation.md), and the
//!   fence it gives its autopilot.
//! - [`onboard`]: a drone's companion as a sans-IO machine: adapter, drone,
//!   status timer and the swarm endpoint (sign, verify, deframe, decode,
//!   acknowledge perimeters, log what it rejects),
//!   frames in and out with `now` a parameter, so a simulation can step it
//!   with emulated vehicles in virtual time; and the fuzz harness of its
//!   swarm receive path.
//! - [`companion`]: its tokio driver, the onboard program: the autopilot
//!   link, the swarm socket and the clock.
//! - [`fleet`]: `firewatch run`: emulated fleet, the tokio driver of the
//!   [`medium`] and companions on loopback, the coverage tracker (with each
//!   place's coverage over time and why each gap began), the growing fire
//!   and its perimeter updates (every perimeter in force, grown or pushed,
//!   and who holds it), its progress snapshots, tlogs and the report.
//! - [`emulate`]: its IO shell: tokio tasks serving each vehicle on the ports
//!   SITL uses.
//! - [`report`]: pictures (PNG and SVG), GeoJSON and JSON results.
//! - [`cot`]: the common operating picture: the fleet, its zones, sectors
//!   and the fire as a ground station hears them, built from MAVLink frames
//!   and FW_STATUS, and sent as Cursor on Target events (XML or TAK
//!   Protocol version 1) over UDP or TCP (`firewatch run --cot`,
//!   `firewatch cot`).
//! - [`serve`]: the live page of that picture (axum, server-sent events,
//!   assets in the binary), `--serve`.
//! - [`sim`]: `firewatch simulate`: the whole fleet (emulated vehicles,
//!   companions, the medium) in one deterministic event loop in virtual
//!   time, with injected faults (perimeter pushes among them), checked
//!   invariants, seeded campaigns and generated incidents.
//! - [`clock`]: simulated time for the tokio drivers (the emulator's IO
//!   shell, the companion, the runner, the radio): wall time times the
//!   speedup.
//! - [`shutdown`]: Ctrl-C and SIGTERM for the long-running commands.
//! - [`cli`]: the `firewatch` subcommands, the only place that touches files,
//!   threads and the terminal.
//!
//! The design notes (geometry of sectors, the value function, the message set)
//! live in `docs/`.

pub mod autopilot;
pub mod cli;
pub mod clock;
pub mod coalition;
pub mod companion;
pub mod cot;
pub mod drone;
pub mod emulate;
pub mod emulator;
pub mod fleet;
pub mod link;
pub mod medium;
pub mod model;
pub mod onboard;
pub mod report;
pub mod serve;
pub mod shutdown;
pub mod sim;
