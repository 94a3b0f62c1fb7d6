//! Cursor on Target events of a [`Picture`]: one per drone (a friendly
//! unmanned air track), the fire perimeter as drawn polygons, each zone
//! as a circle and each sector point as a spot marker coloured by its
//! coverage. Pure: the wall-clock time (Unix milliseconds, what TAK
//! clients compare stale times with) is a parameter.
//!
//! Types, as TAK clients draw them (MIL-STD-2525 by way of the CoT type
//! tree, `a-` atoms, `f` friendly, `A` air, `M` military, `F` fixed wing or
//! `H` rotary wing, `Q` unmanned; ATAK's drawing tool for the rest):
//! [`FIXED_WING_UAV`], [`ROTARY_UAV`], [`POLYGON`], [`CIRCLE`],
//! [`SPOT`].

use super::picture::{
    coalition_name, sector_name, Airframe, Drone, Duty, Picture, UNKNOWN_ERROR_M,
};

/// A friendly unmanned fixed-wing air track (2525 air / military / fixed
/// wing / drone).
pub const FIXED_WING_UAV: &str = "a-f-A-M-F-Q";
/// A friendly unmanned rotary-wing air track.
pub const ROTARY_UAV: &str = "a-f-A-M-H-Q";
/// A friendly air track of unknown airframe (no HEARTBEAT heard yet).
pub const AIR: &str = "a-f-A";
/// A drawn freehand shape (ATAK's polygon and polyline).
pub const POLYGON: &str = "u-d-f";
/// A drawn circle.
pub const CIRCLE: &str = "u-d-c-c";
/// A spot map marker.
pub const SPOT: &str = "b-m-p-s-m";

/// Seconds after its time that a drone's event goes stale (TAK greys the
/// track out): five missed updates at 1 Hz.
pub const DRONE_STALE_S: u64 = 5;
/// Seconds after its time that a shape goes stale: three missed
/// 30-second repeats.
pub const SHAPE_STALE_S: u64 = 90;

/// ARGB colours (as TAK writes them: a signed 32-bit integer).
mod colour {
    pub const FIRE: u32 = 0xffff_4000;
    pub const FIRE_FILL: u32 = 0x40ff_4000;
    pub const ZONE: u32 = 0xff00_c0ff;
    pub const ZONE_GAP: u32 = 0xffff_0000;
    pub const ZONE_FILL: u32 = 0x2000_c0ff;
    pub const COVERED: u32 = 0xff00_ff00;
    pub const UNCOVERED: u32 = 0xffff_0000;
}

fn argb(c: u32) -> i32 {
    c as i32
}

/// One CoT event, fields as the CoT schema and TAK Protocol v1 name them.
#[derive(Debug, Clone, PartialEq)]
pub struct Event {
    /// Unique id, stable across updates of the same thing.
    pub uid: String,
    /// CoT type.
    pub kind: String,
    /// How it was made: `m-g` machine, GPS; `h-g-i-g-o` drawn.
    pub how: &'static str,
    /// Unix milliseconds it was sent.
    pub time_ms: u64,
    /// Unix milliseconds it is valid from.
    pub start_ms: u64,
    /// Unix milliseconds it goes stale.
    pub stale_ms: u64,
    /// Latitude, degrees.
    pub lat: f64,
    /// Longitude, degrees.
    pub lon: f64,
    /// Height above the ellipsoid, metres.
    pub hae: f64,
    /// Circular error, metres.
    pub ce: f64,
    /// Linear error, metres.
    pub le: f64,
    /// What goes in `<detail>`.
    pub detail: Detail,
}

/// The `<detail>` of an event: the elements TAK Protocol v1 carries as
/// fields, and the rest as XML.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Detail {
    /// `<contact callsign>`.
    pub callsign: Option<String>,
    /// `<track speed course>`: m/s, degrees.
    pub track: Option<(f64, f64)>,
    /// `<status battery>`, percent.
    pub battery: Option<u32>,
    /// Every other element, escaped XML.
    pub xml: String,
}

impl Event {
    /// The event with its times zeroed: what it says, to tell a change
    /// from a repeat.
    pub fn content(&self) -> Event {
        Event {
            time_ms: 0,
            start_ms: 0,
            stale_ms: 0,
            ..self.clone()
        }
    }
}

/// A drone's callsign: its duty, coalition and sector, and its system
/// id: `LEAD-A (1)`, `OBS-B2 (14)` (coalition B's second sector),
/// `OBS-B (14)` (a member on its way, sector not yet known), `SPARE (20)`,
/// `UAV (9)` before its companion reported.
pub fn callsign(d: &Drone) -> String {
    let id = d.system_id;
    match (d.duty, d.coalition, d.sector) {
        (Some(Duty::Leader), Some(k), _) => format!("LEAD-{} ({id})", coalition_name(k)),
        (Some(Duty::Follower), Some(k), Some(s)) => format!("OBS-{} ({id})", sector_name(k, s)),
        (Some(Duty::Follower), Some(k), None) => format!("OBS-{} ({id})", coalition_name(k)),
        (Some(Duty::Spare), _, _) | (Some(Duty::Follower), None, _) => format!("SPARE ({id})"),
        _ => format!("UAV ({id})"),
    }
}

/// The uid of drone `system_id`.
pub fn drone_uid(system_id: u8) -> String {
    format!("firewatch.uav.{system_id}")
}

/// The event of one drone at `now_ms`.
pub fn drone(d: &Drone, now_ms: u64) -> Event {
    let kind = match d.airframe {
        Airframe::FixedWing => FIXED_WING_UAV,
        Airframe::Rotary => ROTARY_UAV,
        Airframe::Unknown => AIR,
    };
    let phase = d
        .phase
        .map_or("unknown".to_owned(), |p| format!("{p:?}").to_lowercase());
    let mut remarks = format!("phase {phase}");
    if let Some(b) = d.battery_pct {
        remarks += &format!(", battery {b:.0} %");
    }
    if let Some(s) = d.battery_s {
        remarks += &format!(", {:.0} min of flight left", s / 60.0);
    }
    let attr =
        |name: &str, v: Option<String>| v.map_or(String::new(), |v| format!(" {name}=\"{v}\""));
    let xml = format!(
        "<remarks>{}</remarks><firewatch system=\"{}\" duty=\"{}\"{}{} phase=\"{phase}\"{}{}/>",
        escape(&remarks),
        d.system_id,
        d.duty.map_or("unknown", |r| match r {
            Duty::Leader => "leader",
            Duty::Follower => "follower",
            Duty::Spare => "spare",
        }),
        attr("coalition", d.coalition.map(|k| k.to_string())),
        attr("sector", d.sector.map(|s| s.to_string())),
        attr("battery_pct", d.battery_pct.map(|b| format!("{b:.0}"))),
        attr("battery_s", d.battery_s.map(|s| format!("{s:.0}"))),
    );
    Event {
        uid: drone_uid(d.system_id),
        kind: kind.to_owned(),
        how: "m-g",
        time_ms: now_ms,
        start_ms: now_ms,
        stale_ms: now_ms + DRONE_STALE_S * 1000,
        lat: d.lat,
        lon: d.lon,
        hae: d.hae_m,
        ce: d.ce_m,
        le: d.le_m,
        detail: Detail {
            callsign: Some(if d.callsign.is_empty() {
                callsign(d)
            } else {
                d.callsign.clone()
            }),
            track: Some((d.speed_mps, d.course_deg)),
            battery: d.battery_pct.map(|b| b.clamp(0.0, 100.0).round() as u32),
            xml,
        },
    }
}

/// A drawn shape's event at (lat, lon).
fn shape(uid: String, kind: &str, (lat, lon): (f64, f64), now_ms: u64, detail: Detail) -> Event {
    Event {
        uid,
        kind: kind.to_owned(),
        how: "h-g-i-g-o",
        time_ms: now_ms,
        start_ms: now_ms,
        stale_ms: now_ms + SHAPE_STALE_S * 1000,
        lat,
        lon,
        hae: 0.0,
        ce: UNKNOWN_ERROR_M,
        le: UNKNOWN_ERROR_M,
        detail,
    }
}

fn style(stroke: u32, fill: u32, weight: f64) -> String {
    format!(
        "<strokeColor value=\"{}\"/><strokeWeight value=\"{weight:.1}\"/><fillColor value=\"{}\"/><labels_on value=\"true\"/>",
        argb(stroke),
        argb(fill)
    )
}

/// The shapes of `p` at `now_ms`: each polygon of the perimeter, each
/// zone (red when one of its sectors has no observer), each sector point
/// (green with an observer, red without).
pub fn shapes(p: &Picture, now_ms: u64) -> Vec<Event> {
    let mut out = Vec::new();
    for (i, ring) in p.perimeter.iter().enumerate() {
        if ring.is_empty() {
            continue;
        }
        let n = ring.len() as f64;
        let centre = ring
            .iter()
            .fold((0.0, 0.0), |(a, b), &(la, lo)| (a + la / n, b + lo / n));
        let mut xml: String = ring
            .iter()
            .map(|(la, lo)| format!("<link point=\"{la:.7},{lo:.7}\"/>"))
            .collect();
        // A closed polygon repeats its first vertex.
        if ring.first() != ring.last() {
            xml += &format!("<link point=\"{:.7},{:.7}\"/>", ring[0].0, ring[0].1);
        }
        xml += &style(colour::FIRE, colour::FIRE_FILL, 3.0);
        xml += &format!(
            "<remarks>fire perimeter, update {}</remarks>",
            p.perimeter_update
        );
        out.push(shape(
            format!("firewatch.perimeter.{i}"),
            POLYGON,
            centre,
            now_ms,
            Detail {
                callsign: Some(format!("Fire perimeter {}", i + 1)),
                xml,
                ..Detail::default()
            },
        ));
    }
    for z in &p.zones {
        let gap = p
            .sectors
            .iter()
            .any(|s| s.coalition == z.coalition && s.observer.is_none());
        let stroke = if gap { colour::ZONE_GAP } else { colour::ZONE };
        let xml = format!(
            "<shape><ellipse major=\"{r:.1}\" minor=\"{r:.1}\" angle=\"360\"/></shape>{}<remarks>coalition {} zone{}</remarks>",
            style(stroke, colour::ZONE_FILL, 2.0),
            coalition_name(z.coalition),
            if gap { ", a sector without observer" } else { "" },
            r = z.radius_m,
        );
        out.push(shape(
            format!("firewatch.zone.{}", z.coalition),
            CIRCLE,
            (z.lat, z.lon),
            now_ms,
            Detail {
                callsign: Some(format!("Zone {}", coalition_name(z.coalition))),
                xml,
                ..Detail::default()
            },
        ));
    }
    for s in &p.sectors {
        let (c, state) = match s.observer {
            Some(id) => (colour::COVERED, format!("observed by {id}")),
            None => (colour::UNCOVERED, "no observer".to_owned()),
        };
        let xml = format!(
            "<color argb=\"{}\"/><usericon iconsetpath=\"COT_MAPPING_SPOTMAP/b-m-p-s-m/{}\"/><remarks>sector {}: {state}</remarks><firewatch coalition=\"{}\" sector=\"{}\" covered=\"{}\"/>",
            argb(c),
            argb(c),
            sector_name(s.coalition, s.sector),
            s.coalition,
            s.sector,
            s.observer.is_some(),
        );
        out.push(shape(
            format!("firewatch.sector.{}.{}", s.coalition, s.sector),
            SPOT,
            (s.lat, s.lon),
            now_ms,
            Detail {
                callsign: Some(format!("Sector {}", sector_name(s.coalition, s.sector))),
                xml,
                ..Detail::default()
            },
        ));
    }
    out
}

/// `s` with XML's five special characters escaped.
pub fn escape(s: &str) -> String {
    let mut o = String::with_capacity(s.len());
    for c in s.chars() {
        match c {
            '&' => o.push_str("&amp;"),
            '<' => o.push_str("&lt;"),
            '>' => o.push_str("&gt;"),
            '"' => o.push_str("&quot;"),
            '\'' => o.push_str("&apos;"),
            c => o.push(c),
        }
    }
    o
}
