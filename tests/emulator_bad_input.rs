//! Bad input never stops a vehicle: over a real loopback socket, garbage, a
//! truncated frame, a corrupt-CRC PARAM_SET, an unknown message id and an
//! undecodable COMMAND_LONG are counted and dropped (the COMMAND_LONG, a
//! command id MAV_CMD lacks, answered COMMAND_ACK UNSUPPORTED as ArduPilot
//! answers it), and the vehicle still answers the PARAM_REQUEST_READ that
//! follows, with the value the corrupt PARAM_SET did not change. `--stats`
//! reports the counts at exit.

use crate::common;

use std::io::{BufRead, BufReader, Read, Write};
use std::net::TcpStream;
use std::process::{Command, Stdio};
use std::sync::mpsc;
use std::time::{Duration, Instant};

use common::{free_port, Kill};
use firewatch::emulator::command_long;
use firewatch::link::{DeframeStats, Deframer};
use mavlink::dialects::ardupilotmega::{self as apm, MavCmd, MavMessage};
use mavlink::{MavHeader, MavlinkVersion, Message, MessageData};

/// Generous: only there to fail a hung test.
const LIMIT: Duration = Duration::from_secs(120);

const GCS: MavHeader = MavHeader {
    system_id: 255,
    component_id: 190,
    sequence: 0,
};

fn frame(seq: u8, msg: &MavMessage) -> Vec<u8> {
    let mut v = Vec::new();
    let header = MavHeader {
        sequence: seq,
        ..GCS
    };
    mavlink::write_versioned_msg(&mut v, MavlinkVersion::V2, header, msg).unwrap();
    v
}

/// A MAVLink 2 frame with a valid CRC for whatever id and payload.
fn raw_v2(seq: u8, id: u32, payload: &[u8], extra: u8) -> Vec<u8> {
    let mut f = vec![0xFD, payload.len() as u8, 0, 0, seq, 255, 190];
    f.extend_from_slice(&id.to_le_bytes()[..3]);
    f.extend_from_slice(payload);
    let crc = mavlink::calculate_crc(&f[1..], extra);
    f.extend_from_slice(&crc.to_le_bytes());
    f
}

fn param_request_read(name: &str) -> MavMessage {
    MavMessage::PARAM_REQUEST_READ(apm::PARAM_REQUEST_READ_DATA {
        param_index: -1,
        target_system: 1,
        target_component: 1,
        param_id: name.into(),
    })
}

/// The bytes a bad client sends, the last frame the only good one.
fn bad_input() -> Vec<u8> {
    let garbage = b"\x00\x01garbage from a noisy radio\r\n".to_vec();
    // Header and 4 payload bytes of a frame whose rest never comes: it reads
    // into the frame after it and fails its CRC.
    let truncated = frame(1, &param_request_read("WPNAV_SPEED"))[..14].to_vec();
    let mut corrupt = frame(
        2,
        &MavMessage::PARAM_SET(apm::PARAM_SET_DATA {
            param_value: 9999.0,
            target_system: 1,
            target_component: 1,
            param_id: "RTL_ALT".into(),
            param_type: apm::MavParamType::MAV_PARAM_TYPE_INT32,
        }),
    );
    let n = corrupt.len();
    corrupt[n - 2] ^= 0x5A;
    let unknown = raw_v2(3, 0x7A_BCDE, &[1, 2, 3, 4], 0);
    // COMMAND_LONG with a command number MAV_CMD does not define: the CRC
    // holds, the payload does not decode.
    let arm = frame(
        4,
        &command_long(1, MavCmd::MAV_CMD_COMPONENT_ARM_DISARM, [1.0; 7]),
    );
    let id = apm::COMMAND_LONG_DATA::ID;
    let mut payload = arm[10..arm.len() - 2].to_vec();
    payload.resize(33, 0);
    payload[28..30].copy_from_slice(&64_999u16.to_le_bytes());
    let undecodable = raw_v2(4, id, &payload, MavMessage::extra_crc(id));
    let good = frame(5, &param_request_read("RTL_ALT"));
    [garbage, truncated, corrupt, unknown, undecodable, good].concat()
}

/// What the deframer makes of `bytes`, offline.
fn expected(bytes: &[u8]) -> DeframeStats {
    let mut d = Deframer::<MavMessage>::new();
    d.push(bytes);
    let good: Vec<_> = d.by_ref().collect();
    assert_eq!(good.len(), 1);
    d.stats()
}

/// Read frames from the vehicle until `want` matches one.
fn wait_for(
    stream: &mut TcpStream,
    d: &mut Deframer<MavMessage>,
    what: &str,
    want: impl Fn(&MavMessage) -> bool,
) -> MavMessage {
    let start = Instant::now();
    let mut buf = [0u8; 4096];
    loop {
        for (_, _, m) in d.by_ref() {
            if want(&m) {
                return m;
            }
        }
        assert!(start.elapsed() < LIMIT, "no {what} from the vehicle");
        match stream.read(&mut buf) {
            Ok(0) => panic!("the vehicle closed the connection"),
            Ok(n) => d.push(&buf[..n]),
            Err(e)
                if matches!(
                    e.kind(),
                    std::io::ErrorKind::WouldBlock | std::io::ErrorKind::TimedOut
                ) => {}
            Err(e) => panic!("read: {e}"),
        }
    }
}

#[test]
fn bad_input_is_counted_and_dropped_and_the_vehicle_keeps_answering() {
    let input = bad_input();
    let want = expected(&input);
    assert_eq!(
        (
            want.bad_crc,
            want.unknown_id,
            want.undecodable,
            want.total_bad()
        ),
        (2, 1, 1, 4),
        "{want:?}"
    );

    let port = free_port();
    let mut emu = Kill(
        Command::new(env!("CARGO_BIN_EXE_firewatch"))
            .args(["emulate", "--vehicles", "1", "--bind", "127.0.0.1"])
            .args([
                "--base-port",
                &port.to_string(),
                "--speedup",
                "5",
                "--stats",
            ])
            // A safety net: the test stops it long before.
            .args(["--duration", "600"])
            .stdout(Stdio::piped())
            .spawn()
            .expect("start the emulator"),
    );
    let (tx, lines) = mpsc::channel::<String>();
    let out = BufReader::new(emu.0.stdout.take().unwrap());
    std::thread::spawn(move || {
        for line in out.lines().map_while(Result::ok) {
            if tx.send(line).is_err() {
                break;
            }
        }
    });
    let first = lines.recv_timeout(LIMIT).expect("the emulator starts");
    assert!(first.contains(&port.to_string()), "emulator said: {first}");

    let mut stream = TcpStream::connect(("127.0.0.1", port)).unwrap();
    stream
        .set_read_timeout(Some(Duration::from_millis(500)))
        .unwrap();
    stream.write_all(&input).unwrap();
    let mut d = Deframer::<MavMessage>::new();
    let reply = wait_for(
        &mut stream,
        &mut d,
        "PARAM_VALUE RTL_ALT",
        |m| matches!(m, MavMessage::PARAM_VALUE(p) if p.param_id.to_str().unwrap_or("") == "RTL_ALT"),
    );
    let MavMessage::PARAM_VALUE(p) = reply else {
        unreachable!()
    };
    assert_eq!(p.param_value, 1500.0, "the corrupt PARAM_SET was applied");
    // And it keeps running: the next heartbeat comes.
    wait_for(&mut stream, &mut d, "HEARTBEAT", |m| {
        matches!(m, MavMessage::HEARTBEAT(_))
    });
    // The vehicle's own frames are good, but for the COMMAND_ACK
    // UNSUPPORTED of command 64999, which the mavlink crate cannot decode
    // either.
    let own = d.stats();
    assert_eq!(
        (own.total_bad(), own.undecodable),
        (1, 1),
        "the vehicle's own frames: {own:?}"
    );
    drop(stream);

    // Wait for a periodic stats line with the counts (the Ctrl-C handler is
    // in place by then), then stop the emulator as Ctrl-C does and read its
    // last line.
    let start = Instant::now();
    loop {
        let line = lines
            .recv_timeout(LIMIT)
            .expect("a periodic stats line from --stats");
        if line.starts_with("stats:") && line.contains("4 bad frames dropped (bad CRC 2)") {
            break;
        }
        assert!(start.elapsed() < LIMIT, "no stats line with the counts");
    }
    let status = Command::new("kill")
        .args(["-INT", &emu.0.id().to_string()])
        .status()
        .expect("run kill");
    assert!(status.success());
    let last: Vec<String> = std::iter::from_fn(|| lines.recv_timeout(LIMIT).ok()).collect();
    let exit = emu.0.wait().unwrap();
    // Stopped before its --duration: interrupted (README.md, exit codes).
    assert_eq!(
        exit.code(),
        Some(130),
        "the emulator exited with {exit}: {last:?}"
    );
    let fin = last
        .iter()
        .find(|l| l.starts_with("final stats:"))
        .unwrap_or_else(|| panic!("no final stats line in {last:?}"));
    println!("offline: {want:?}\nemulator: {fin}");
    for part in [
        "1 frames received".to_owned(),
        "4 bad frames dropped (bad CRC 2)".to_owned(),
        format!("{} garbage bytes", want.garbage_bytes),
    ] {
        assert!(fin.contains(&part), "{part:?} not in {fin:?}");
    }
}
