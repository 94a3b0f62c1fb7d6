//! pymavlink flies the emulated ArduCopter over TCP on loopback, as a ground
//! station script would (tests/py/pymavlink_arducopter.py). Needs the venv
//! that tests/run installs; fails, never skips, without it.

use std::io::{BufRead, BufReader};
use std::path::Path;
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

struct Kill(Child);

impl Drop for Kill {
    fn drop(&mut self) {
        let _ = self.0.kill();
        let _ = self.0.wait();
    }
}

fn python() -> String {
    std::env::var("FIREWATCH_PYTHON").expect(
        "FIREWATCH_PYTHON is not set: run the tests with tests/run, which installs pymavlink in target/test-venv",
    )
}

fn free_port() -> u16 {
    std::net::TcpListener::bind("127.0.0.1:0")
        .unwrap()
        .local_addr()
        .unwrap()
        .port()
}

#[test]
fn pymavlink_flies_the_arducopter_profile() {
    let py = python();
    let port = free_port();
    let speedup = 5.0;
    let mut emu = Kill(
        Command::new(env!("CARGO_BIN_EXE_firewatch"))
            .args([
                "emulate",
                "--profile",
                "arducopter",
                "--vehicles",
                "1",
                "--bind",
                "127.0.0.1",
            ])
            .args([
                "--base-port",
                &port.to_string(),
                "--speedup",
                &speedup.to_string(),
            ])
            .stdout(Stdio::piped())
            .spawn()
            .expect("start the emulator"),
    );
    let mut line = String::new();
    BufReader::new(emu.0.stdout.take().unwrap())
        .read_line(&mut line)
        .unwrap();
    assert!(line.contains(&format!("tcp:127.0.0.1:{port}")), "{line}");

    let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/py/pymavlink_arducopter.py");
    let mut client = Kill(
        Command::new(&py)
            .arg(&script)
            .args([port.to_string(), speedup.to_string()])
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap_or_else(|e| panic!("cannot run {py}: {e}")),
    );
    // Bounded wait: the flight takes about 30 s of wall time at 5x.
    let start = Instant::now();
    let status = loop {
        if let Some(s) = client.0.try_wait().unwrap() {
            break s;
        }
        assert!(
            start.elapsed() < Duration::from_secs(240),
            "pymavlink flight did not finish"
        );
        std::thread::sleep(Duration::from_millis(200));
    };
    let mut out = String::new();
    std::io::Read::read_to_string(client.0.stdout.as_mut().unwrap(), &mut out).unwrap();
    let mut err = String::new();
    std::io::Read::read_to_string(client.0.stderr.as_mut().unwrap(), &mut err).unwrap();
    assert!(status.success(), "pymavlink flight failed:\n{out}\n{err}");
    for step in [
        "took off to 19 m",
        "arrived 100 m north",
        "circled clockwise",
        "RTL: landed and disarmed at home",
        "OK",
    ] {
        assert!(out.contains(step), "missing step `{step}` in:\n{out}");
    }
}
