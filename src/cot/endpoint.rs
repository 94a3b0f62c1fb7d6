//! Where the Cursor on Target feed goes, as written on the command line:
//! `udp:HOST:PORT` (unicast, or a multicast group such as TAK's SA mesh
//! `udp:239.2.3.1:6969`) or `tcp:HOST:PORT` (a TAK server's plain input),
//! each in CoT XML unless it ends in `?proto=1`: then TAK Protocol
//! version 1 (mesh framing on UDP, stream framing on TCP). The format
//! belongs to the endpoint, so one run can feed an XML server and a
//! protobuf mesh at once (`--cot` repeats).

use std::net::{SocketAddr, ToSocketAddrs};

/// UDP or TCP.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Transport {
    /// One event per datagram.
    Udp,
    /// Events back to back on one connection.
    Tcp,
}

/// One parsed endpoint.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Endpoint {
    /// UDP or TCP.
    pub transport: Transport,
    /// The address, resolved.
    pub addr: SocketAddr,
    /// TAK Protocol v1 (protobuf) instead of XML.
    pub proto: bool,
    /// As written.
    pub text: String,
}

/// Why an endpoint is refused.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("--cot {text}: {why}; expected udp:HOST:PORT or tcp:HOST:PORT, optionally followed by ?proto=1 (TAK Protocol v1)")]
pub struct EndpointError {
    /// As written.
    pub text: String,
    /// What is wrong.
    pub why: String,
}

impl std::str::FromStr for Endpoint {
    type Err = EndpointError;

    fn from_str(text: &str) -> Result<Endpoint, EndpointError> {
        let bad = |why: String| EndpointError {
            text: text.to_owned(),
            why,
        };
        let (body, query) = match text.split_once('?') {
            Some((b, q)) => (b, Some(q)),
            None => (text, None),
        };
        let proto = match query {
            None | Some("proto=0") => false,
            Some("proto=1") => true,
            Some(q) => return Err(bad(format!("unknown option {q:?}"))),
        };
        let (scheme, rest) = body
            .split_once(':')
            .ok_or_else(|| bad("no scheme".into()))?;
        let transport = match scheme {
            "udp" => Transport::Udp,
            "tcp" => Transport::Tcp,
            s => return Err(bad(format!("unknown scheme {s:?}"))),
        };
        let (host, port) = rest
            .rsplit_once(':')
            .ok_or_else(|| bad("no port (HOST:PORT)".into()))?;
        let port: u16 = port
            .parse()
            .ok()
            .filter(|&p| p > 0)
            .ok_or_else(|| bad(format!("port {port:?} is not a number 1..65535")))?;
        let host = host
            .strip_prefix('[')
            .and_then(|h| h.strip_suffix(']'))
            .unwrap_or(host);
        if host.is_empty() {
            return Err(bad("no host (HOST:PORT)".into()));
        }
        let addr = (host, port)
            .to_socket_addrs()
            .map_err(|e| bad(format!("cannot resolve {host}: {e}")))?
            .next()
            .ok_or_else(|| bad(format!("{host} has no address")))?;
        Ok(Endpoint {
            transport,
            addr,
            proto,
            text: text.to_owned(),
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn udp_tcp_multicast_and_proto_parse_and_bad_forms_say_what_is_wrong() {
        let e: Endpoint = "udp:127.0.0.1:6969".parse().unwrap();
        assert_eq!(
            (e.transport, e.addr.to_string(), e.proto),
            (Transport::Udp, "127.0.0.1:6969".into(), false)
        );
        let e: Endpoint = "udp:239.2.3.1:6969?proto=1".parse().unwrap();
        assert!(e.proto && e.addr.ip().is_multicast());
        let e: Endpoint = "tcp:[::1]:8087".parse().unwrap();
        assert_eq!(e.transport, Transport::Tcp);
        for (bad, says) in [
            ("udpout:127.0.0.1:6969", "unknown scheme"),
            ("udp:127.0.0.1", "no port"),
            ("udp:127.0.0.1:0", "not a number"),
            ("udp::6969", "no host"),
            ("tcp:127.0.0.1:8087?tls=1", "unknown option"),
        ] {
            let e = bad.parse::<Endpoint>().unwrap_err().to_string();
            assert!(
                e.starts_with(&format!("--cot {bad}:"))
                    && e.contains(says)
                    && e.contains("udp:HOST:PORT"),
                "{e}"
            );
        }
    }
}
