//! How many emulated vehicles one core holds, measured on the pure core:
//! ArduCopters flying in GUIDED with a realistic stream set (heartbeat 1 Hz,
//! GLOBAL_POSITION_INT 10 Hz, ATTITUDE 10 Hz, SYS_STATUS 2 Hz, GPS_RAW_INT
//! 2 Hz, VFR_HUD 4 Hz, BATTERY_STATUS 1 Hz, SYSTEM_TIME 1 Hz), 50 Hz physics,
//! every frame serialised to MAVLink 2 bytes. Sockets are not included: the
//! figures bound what the tokio shell can reach.
//!
//! `cargo bench --bench emulator` (figures in docs/benchmarks.md).

use std::time::Instant;

use firewatch::emulator::arducopter::{mode, ArduCopter};
use firewatch::emulator::command_long;
use firewatch::model::GeoOrigin;
use mavlink::dialects::ardupilotmega::MavCmd;
use mavlink::{MavHeader, MavlinkVersion};

const GCS: MavHeader = MavHeader {
    system_id: 255,
    component_id: 190,
    sequence: 0,
};

fn cmd(c: &mut ArduCopter, command: MavCmd, p: [f32; 7], now: f64) {
    let m = command_long(c.sysid(), command, p);
    c.handle(&GCS, &m, now);
}

/// A copter armed and flying in GUIDED with the stream set, at `now`.
fn flying(sysid: u8, now: f64) -> ArduCopter {
    let home = GeoOrigin {
        lat: 35.1,
        lon: -111.75 + sysid as f64 * 1e-4,
        alt_m: 2100.0,
    };
    let mut c = ArduCopter::new(sysid, home, 3600.0, 0.0);
    c.step(now);
    for (id, hz) in [
        (33, 10.0),
        (30, 10.0),
        (1, 2.0),
        (24, 2.0),
        (74, 4.0),
        (147, 1.0),
        (2, 1.0),
    ] {
        cmd(
            &mut c,
            MavCmd::MAV_CMD_SET_MESSAGE_INTERVAL,
            [id as f32, 1e6 / hz, 0.0, 0.0, 0.0, 0.0, 0.0],
            now,
        );
    }
    cmd(
        &mut c,
        MavCmd::MAV_CMD_DO_SET_MODE,
        [1.0, mode::GUIDED as f32, 0.0, 0.0, 0.0, 0.0, 0.0],
        now,
    );
    cmd(
        &mut c,
        MavCmd::MAV_CMD_COMPONENT_ARM_DISARM,
        [1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0],
        now,
    );
    cmd(
        &mut c,
        MavCmd::MAV_CMD_NAV_TAKEOFF,
        [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 30.0],
        now,
    );
    while c.poll_transmit().is_some() {}
    c
}

/// Step every vehicle to `until` in 20 ms ticks; returns frames and bytes.
fn run(fleet: &mut [ArduCopter], from: f64, until: f64) -> (u64, u64) {
    let (mut frames, mut bytes) = (0u64, 0u64);
    let mut buf = Vec::with_capacity(300);
    let mut now = from;
    let mut seq = 0u8;
    while now < until {
        now += 0.02;
        for c in fleet.iter_mut() {
            c.step(now);
            while let Some(m) = c.poll_transmit() {
                buf.clear();
                let h = MavHeader {
                    system_id: c.sysid() as _,
                    component_id: 1,
                    sequence: seq,
                };
                seq = seq.wrapping_add(1);
                mavlink::write_versioned_msg(&mut buf, MavlinkVersion::V2, h, &m).expect("encodes");
                frames += 1;
                bytes += buf.len() as u64;
            }
        }
    }
    (frames, bytes)
}

fn main() {
    if std::env::args().any(|a| a == "--list") {
        return;
    }
    let start_s = 5.0;
    for n in [100usize, 1000] {
        let mut fleet: Vec<ArduCopter> = (0..n)
            .map(|i| flying((i % 250 + 1) as u8, start_s))
            .collect();
        let sim = 30.0;
        let t = Instant::now();
        let (frames, bytes) = run(&mut fleet, start_s, start_s + sim);
        let wall = t.elapsed().as_secs_f64();
        let per_vehicle_cpu = wall / sim / n as f64;
        println!(
            "{n} vehicles, {sim} s simulated in {wall:.2} s on one core: {:.0} vehicles per core in real time, {:.1} µs CPU per vehicle per simulated second, {:.0} frames/s ({:.1} MB/s) at real time",
            1.0 / per_vehicle_cpu,
            per_vehicle_cpu * 1e6,
            frames as f64 / sim,
            bytes as f64 / sim / 1e6
        );
    }
    let mut one = vec![flying(1, start_s)];
    let sim = 600.0;
    let t = Instant::now();
    run(&mut one, start_s, start_s + sim);
    let wall = t.elapsed().as_secs_f64();
    println!(
        "1 vehicle: {sim} s simulated in {wall:.3} s: {:.0}x real time",
        sim / wall
    );
}
