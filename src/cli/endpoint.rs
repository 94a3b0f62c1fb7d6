//! Endpoints given on the command line, checked before anything starts: a
//! bad one is an error that names the flag and the forms it takes (exit
//! 2), not a connection retried forever.

/// The forms an autopilot endpoint takes (the mavlink crate's address
/// syntax, less its file and broadcast forms).
pub(super) const AUTOPILOT_FORMS: &str =
    "udpin:HOST:PORT, udpout:HOST:PORT, tcpin:HOST:PORT, tcpout:HOST:PORT or serial:DEVICE:BAUD";

/// Check `value` of `flag` as an autopilot endpoint.
pub(super) fn autopilot(flag: &str, value: &str) -> Result<(), String> {
    let bad = |why: &str| format!("{flag} {value}: {why}; expected {AUTOPILOT_FORMS}");
    let (scheme, rest) = value.split_once(':').ok_or_else(|| bad("no scheme"))?;
    match scheme {
        "udpin" | "udpout" | "tcpin" | "tcpout" => host_port(rest).map_err(|w| bad(&w)),
        "serial" => {
            let (device, baud) = rest
                .rsplit_once(':')
                .ok_or_else(|| bad("a serial endpoint is serial:DEVICE:BAUD"))?;
            if device.is_empty() {
                return Err(bad("no serial device"));
            }
            match baud.parse::<u32>() {
                Ok(b) if b > 0 => Ok(()),
                _ => Err(bad(&format!(
                    "baud rate {baud:?} is not a whole number > 0"
                ))),
            }
        }
        other => Err(bad(&format!("unknown scheme {other:?}"))),
    }
}

/// Check `value` of `flag` as a swarm endpoint, `udpout:IP:PORT`.
pub(super) fn swarm(flag: &str, value: &str) -> Result<(), String> {
    value
        .strip_prefix("udpout:")
        .and_then(|a| a.parse::<std::net::SocketAddr>().ok())
        .map(|_| ())
        .ok_or_else(|| {
            format!(
                "{flag} {value}: expected udpout:IP:PORT (the radio medium or a MAVLink router)"
            )
        })
}

/// `HOST:PORT` with a port 1..=65535 (0 for a listener too) and a host.
fn host_port(s: &str) -> Result<(), String> {
    let (host, port) = s
        .rsplit_once(':')
        .ok_or_else(|| "no port (HOST:PORT)".to_owned())?;
    let host = host
        .strip_prefix('[')
        .and_then(|h| h.strip_suffix(']'))
        .unwrap_or(host);
    if host.is_empty() {
        return Err("no host (HOST:PORT)".into());
    }
    port.parse::<u16>()
        .map(|_| ())
        .map_err(|_| format!("port {port:?} is not a number 0..65535"))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn autopilot_endpoints_of_every_form_pass_and_bad_ones_name_flag_and_forms() {
        for ok in [
            "tcpout:127.0.0.1:5760",
            "udpin:0.0.0.0:14540",
            "udpout:localhost:14550",
            "tcpin:[::1]:5760",
            "serial:/dev/ttyAMA0:921600",
        ] {
            assert_eq!(autopilot("--autopilot", ok), Ok(()), "{ok}");
        }
        for bad in [
            "bogus",
            "tcp:127.0.0.1:5760",
            "tcpout:127.0.0.1",
            "udpin::14540",
            "tcpout:127.0.0.1:99999",
            "serial:/dev/ttyAMA0",
            "serial:/dev/ttyAMA0:fast",
        ] {
            let e = autopilot("--autopilot", bad).unwrap_err();
            assert!(
                e.starts_with(&format!("--autopilot {bad}:"))
                    && ["udpin:", "udpout:", "tcpin:", "tcpout:", "serial:"]
                        .iter()
                        .all(|f| e.contains(f)),
                "{e}"
            );
        }
    }

    #[test]
    fn a_swarm_endpoint_is_udpout_ip_port() {
        assert_eq!(swarm("--swarm", "udpout:127.0.0.1:14600"), Ok(()));
        let e = swarm("--swarm", "udpin:127.0.0.1:14600").unwrap_err();
        assert!(
            e.contains("--swarm udpin:") && e.contains("udpout:IP:PORT"),
            "{e}"
        );
    }
}
