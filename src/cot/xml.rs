//! CoT XML, "TAK Protocol version 0": one `<event>` per UDP datagram, or
//! events back to back on a TCP stream, each after its XML declaration
//! (the framing TAK servers expect: no newline after `</event>`).

use super::event::{escape, Event};

/// The XML of `e`, declaration first.
pub fn encode(e: &Event) -> String {
    let mut x = String::with_capacity(512 + e.detail.xml.len());
    x.push_str("<?xml version=\"1.0\" encoding=\"UTF-8\" standalone=\"yes\"?>\n");
    x.push_str(&format!(
        "<event version=\"2.0\" uid=\"{}\" type=\"{}\" how=\"{}\" time=\"{}\" start=\"{}\" stale=\"{}\">",
        escape(&e.uid),
        escape(&e.kind),
        e.how,
        iso8601(e.time_ms),
        iso8601(e.start_ms),
        iso8601(e.stale_ms)
    ));
    x.push_str(&format!(
        "<point lat=\"{:.7}\" lon=\"{:.7}\" hae=\"{:.1}\" ce=\"{:.1}\" le=\"{:.1}\"/>",
        e.lat, e.lon, e.hae, e.ce, e.le
    ));
    x.push_str("<detail>");
    if let Some(c) = &e.detail.callsign {
        x.push_str(&format!("<contact callsign=\"{}\"/>", escape(c)));
    }
    if let Some((speed, course)) = e.detail.track {
        x.push_str(&format!(
            "<track course=\"{course:.1}\" speed=\"{speed:.2}\"/>"
        ));
    }
    if let Some(b) = e.detail.battery {
        x.push_str(&format!("<status battery=\"{b}\"/>"));
    }
    x.push_str(&e.detail.xml);
    x.push_str("</detail></event>");
    x
}

/// Unix milliseconds as CoT writes a time: `2026-06-01T12:00:00.000Z`.
pub fn iso8601(ms: u64) -> String {
    let secs = ms / 1000;
    let (days, rem) = (secs / 86_400, secs % 86_400);
    let (y, m, d) = civil(days as i64);
    format!(
        "{y:04}-{m:02}-{d:02}T{:02}:{:02}:{:02}.{:03}Z",
        rem / 3600,
        rem / 60 % 60,
        rem % 60,
        ms % 1000
    )
}

/// The proleptic Gregorian date of `days` since 1970-01-01 (H. Hinnant's
/// `civil_from_days`).
fn civil(days: i64) -> (i64, u32, u32) {
    let z = days + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z.rem_euclid(146_097);
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let d = (doy - (153 * mp + 2) / 5 + 1) as u32;
    let m = if mp < 10 { mp + 3 } else { mp - 9 } as u32;
    let y = yoe + era * 400 + i64::from(m <= 2);
    (y, m, d)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::cot::event::Detail;

    #[test]
    fn times_are_iso8601_utc_with_milliseconds() {
        assert_eq!(iso8601(0), "1970-01-01T00:00:00.000Z");
        // 2024-02-29 (a leap day) 23:59:59.999.
        assert_eq!(iso8601(1_709_251_199_999), "2024-02-29T23:59:59.999Z");
        assert_eq!(iso8601(1_798_761_600_000), "2027-01-01T00:00:00.000Z");
    }

    #[test]
    fn an_event_is_one_declaration_and_one_escaped_element() {
        let e = Event {
            uid: "a\"b".into(),
            kind: "a-f-A-M-H-Q".into(),
            how: "m-g",
            time_ms: 1000,
            start_ms: 1000,
            stale_ms: 6000,
            lat: 35.1,
            lon: -111.75,
            hae: 2200.0,
            ce: 6.0,
            le: 10.0,
            detail: Detail {
                callsign: Some("OBS-A1 (4) <x>".into()),
                track: Some((12.5, 270.0)),
                battery: Some(80),
                xml: "<remarks>r</remarks>".into(),
            },
        };
        let x = encode(&e);
        assert!(x.starts_with("<?xml"), "{x}");
        assert!(x.ends_with("</event>"), "{x}");
        assert_eq!(x.matches("<event ").count(), 1);
        assert!(x.contains("uid=\"a&quot;b\""), "{x}");
        assert!(x.contains("callsign=\"OBS-A1 (4) &lt;x&gt;\""), "{x}");
        assert!(x.contains("stale=\"1970-01-01T00:00:06.000Z\""), "{x}");
        assert!(
            x.contains("<track course=\"270.0\" speed=\"12.50\"/>"),
            "{x}"
        );
        assert!(x.contains("<status battery=\"80\"/>"), "{x}");
        assert!(x.contains("lat=\"35.1000000\" lon=\"-111.7500000\""), "{x}");
    }
}
