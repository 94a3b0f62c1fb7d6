//! Shared pieces of the interop tests: the emulator as a child process on a
//! free loopback port, and the Python clients from the venv tests/run makes.

#![allow(dead_code)]

use std::io::{BufRead, BufReader};
use std::path::Path;
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

/// A child process killed when dropped.
pub struct Kill(pub Child);

impl Drop for Kill {
    fn drop(&mut self) {
        let _ = self.0.kill();
        let _ = self.0.wait();
    }
}

/// The venv's Python; panics (the test fails) when tests/run did not set it.
pub fn python() -> String {
    std::env::var("FIREWATCH_PYTHON").expect(
        "FIREWATCH_PYTHON is not set: run the tests with tests/run, which installs pymavlink and MAVSDK in target/test-venv",
    )
}

/// A TCP port free on loopback right now.
pub fn free_port() -> u16 {
    std::net::TcpListener::bind("127.0.0.1:0")
        .unwrap()
        .local_addr()
        .unwrap()
        .port()
}

/// A UDP port free on loopback right now.
pub fn free_udp_port() -> u16 {
    std::net::UdpSocket::bind("127.0.0.1:0")
        .unwrap()
        .local_addr()
        .unwrap()
        .port()
}

/// Wait for the runner to write where its swarm medium listens
/// (`OUT/swarm.endpoint`), at most a minute.
pub fn wait_for_swarm_endpoint(out: &std::path::Path) -> std::path::PathBuf {
    let endpoint = out.join("swarm.endpoint");
    let start = Instant::now();
    while !endpoint.exists() {
        assert!(
            start.elapsed() < Duration::from_secs(60),
            "no swarm.endpoint"
        );
        std::thread::sleep(Duration::from_millis(50));
    }
    endpoint
}

/// A port `p` such that the UDP ports a PX4 instance 0 uses (p, p + 10,
/// p + 40, p + 4030) are free on loopback right now.
pub fn free_udp_port_block() -> u16 {
    loop {
        let p = std::net::UdpSocket::bind("127.0.0.1:0")
            .unwrap()
            .local_addr()
            .unwrap()
            .port();
        if p > 60_000 {
            continue;
        }
        let free = [0u16, 10, 40, 4030]
            .iter()
            .all(|o| std::net::UdpSocket::bind(("127.0.0.1", p + o)).is_ok());
        if free {
            return p;
        }
    }
}

/// Start `firewatch emulate` with one vehicle on `port`; returns once it listens.
pub fn emulator(profile: &str, port: u16, speedup: f64) -> Kill {
    emulator_with(profile, port, speedup, &["--vehicles", "1"])
}

/// Start `firewatch emulate` on `port` with more arguments; returns once the
/// first vehicle listens.
pub fn emulator_with(profile: &str, port: u16, speedup: f64, args: &[&str]) -> Kill {
    let mut emu = Kill(
        Command::new(env!("CARGO_BIN_EXE_firewatch"))
            .args(["emulate", "--profile", profile, "--bind", "127.0.0.1"])
            .args([
                "--base-port",
                &port.to_string(),
                "--speedup",
                &speedup.to_string(),
            ])
            .args(args)
            .stdout(Stdio::piped())
            .spawn()
            .expect("start the emulator"),
    );
    let mut line = String::new();
    BufReader::new(emu.0.stdout.take().unwrap())
        .read_line(&mut line)
        .unwrap();
    assert!(line.contains(&port.to_string()), "emulator said: {line}");
    emu
}

/// Run a script of tests/py with `args`; returns its standard output, and
/// fails the test with everything it printed if it fails or overruns.
pub fn run_script(script: &str, args: &[String], limit: Duration) -> String {
    let py = python();
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/py")
        .join(script);
    let mut client = Kill(
        Command::new(&py)
            .arg(&path)
            .args(args)
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap_or_else(|e| panic!("cannot run {py}: {e}")),
    );
    let start = Instant::now();
    let status = loop {
        if let Some(s) = client.0.try_wait().unwrap() {
            break s;
        }
        if start.elapsed() > limit {
            // Overran: stop it (its output so far goes into the failure).
            let _ = client.0.kill();
            break client
                .0
                .wait()
                .unwrap_or_else(|_| panic!("{script} did not finish"));
        }
        std::thread::sleep(Duration::from_millis(200));
    };
    let mut out = String::new();
    std::io::Read::read_to_string(client.0.stdout.as_mut().unwrap(), &mut out).unwrap();
    let mut err = String::new();
    std::io::Read::read_to_string(client.0.stderr.as_mut().unwrap(), &mut err).unwrap();
    assert!(
        start.elapsed() <= limit,
        "{script} overran {limit:?}:\n{out}\n{err}"
    );
    assert!(status.success(), "{script} failed:\n{out}\n{err}");
    out
}

/// Flip `mask` in byte `at` of a signed MAVLink 2 swarm frame after
/// signing, and make its checksum good again, as a forger would: the frame
/// then fails its signature. A bad checksum alone leaves the deframer to
/// resynchronise inside the frame, and what it finds in the rest depends
/// on the signature's bytes, which change with the time.
pub fn tamper_keeping_crc(frame: &mut [u8], at: usize, mask: u8) {
    frame[at] ^= mask;
    let len = frame[1] as usize;
    let id = u32::from_le_bytes([frame[7], frame[8], frame[9], 0]);
    let crc = firewatch::link::deframe::crc16(
        &frame[1..10 + len],
        <firewatch::link::dialect::SwarmMessage as mavlink::Message>::extra_crc(id),
    );
    frame[10 + len..12 + len].copy_from_slice(&crc.to_le_bytes());
}

/// A fresh, empty scratch directory `name` under the test target's
/// temporary directory.
pub fn scratch(name: &str) -> std::path::PathBuf {
    let d = std::path::Path::new(env!("CARGO_TARGET_TMPDIR")).join(name);
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// The incident example (mission_configs/incident_example.toml) written
/// into `dir` with its perimeter file replaced by `fire.geojson` holding
/// `perimeter` (None: no perimeter file at all); the mission's path.
pub fn incident_example_with(dir: &std::path::Path, perimeter: Option<&str>) -> std::path::PathBuf {
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("mission_configs");
    let mission = std::fs::read_to_string(root.join("incident_example.toml")).unwrap();
    let file = dir.join("incident.toml");
    std::fs::write(
        &file,
        mission.replace("incident_example.geojson", "fire.geojson"),
    )
    .unwrap();
    if let Some(p) = perimeter {
        std::fs::write(dir.join("fire.geojson"), p).unwrap();
    }
    file
}
