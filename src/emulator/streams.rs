//! Telemetry stream scheduling: per-message intervals set by
//! SET_MESSAGE_INTERVAL or by REQUEST_DATA_STREAM groups, as ArduPilot
//! defines them (GCS_MAVLINK stream groups).

use std::collections::BTreeMap;

/// Message ids the emulator can stream.
pub mod ids {
    /// HEARTBEAT.
    pub const HEARTBEAT: u32 = 0;
    /// SYS_STATUS.
    pub const SYS_STATUS: u32 = 1;
    /// SYSTEM_TIME.
    pub const SYSTEM_TIME: u32 = 2;
    /// GPS_RAW_INT.
    pub const GPS_RAW_INT: u32 = 24;
    /// ATTITUDE.
    pub const ATTITUDE: u32 = 30;
    /// GLOBAL_POSITION_INT.
    pub const GLOBAL_POSITION_INT: u32 = 33;
    /// VFR_HUD.
    pub const VFR_HUD: u32 = 74;
    /// POSITION_TARGET_GLOBAL_INT.
    pub const POSITION_TARGET_GLOBAL_INT: u32 = 87;
    /// BATTERY_STATUS.
    pub const BATTERY_STATUS: u32 = 147;
    /// AUTOPILOT_VERSION.
    pub const AUTOPILOT_VERSION: u32 = 148;
    /// EXTENDED_SYS_STATE.
    pub const EXTENDED_SYS_STATE: u32 = 245;
    /// HOME_POSITION.
    pub const HOME_POSITION: u32 = 242;
    /// FENCE_STATUS (built by the personality from its fence, not the
    /// snapshot).
    pub const FENCE_STATUS: u32 = 162;
}

/// The messages of an ArduPilot stream group (MAV_DATA_STREAM id), limited
/// to those the emulator produces.
pub fn ardupilot_group(stream: u8) -> &'static [u32] {
    use ids::*;
    match stream {
        // EXTENDED_STATUS
        2 => &[
            SYS_STATUS,
            GPS_RAW_INT,
            POSITION_TARGET_GLOBAL_INT,
            EXTENDED_SYS_STATE,
            FENCE_STATUS,
        ],
        // POSITION
        6 => &[GLOBAL_POSITION_INT],
        // EXTRA1
        10 => &[ATTITUDE],
        // EXTRA2
        11 => &[VFR_HUD],
        // EXTRA3
        12 => &[SYSTEM_TIME, BATTERY_STATUS],
        _ => &[],
    }
}

/// Stream groups that MAV_DATA_STREAM_ALL (0) covers.
pub const ALL_GROUPS: [u8; 5] = [2, 6, 10, 11, 12];

/// ArduPilot's SERIAL0 stream-rate parameters and the stream group each
/// sets.
pub const SR0_PARAMS: [(&str, u8); 5] = [
    ("SR0_EXT_STAT", 2),
    ("SR0_POSITION", 6),
    ("SR0_EXTRA1", 10),
    ("SR0_EXTRA2", 11),
    ("SR0_EXTRA3", 12),
];

/// The stream group an SR0_ parameter sets.
pub fn stream_group_of(param: &str) -> Option<u8> {
    SR0_PARAMS
        .iter()
        .find(|(n, _)| *n == param)
        .map(|(_, g)| *g)
}

/// The SR0_ parameter that holds a stream group's rate.
pub fn sr0_param_of(group: u8) -> Option<&'static str> {
    SR0_PARAMS
        .iter()
        .find(|(_, g)| *g == group)
        .map(|(n, _)| *n)
}

/// The (group, rate in Hz) pairs a REQUEST_DATA_STREAM asks for: stream 0
/// is every group, start_stop 0 stops them. (Deprecated in MAVLink since
/// 2015, still sent by pymavlink and MAVProxy, and answered by ArduPilot.)
#[allow(deprecated)]
pub fn data_stream_request(
    r: &mavlink::dialects::ardupilotmega::REQUEST_DATA_STREAM_DATA,
) -> Vec<(u8, f32)> {
    let rate = if r.start_stop == 0 {
        0.0
    } else {
        r.req_message_rate as f32
    };
    match r.req_stream_id as u8 {
        0 => ALL_GROUPS.iter().map(|g| (*g, rate)).collect(),
        id => vec![(id, rate)],
    }
}

/// Due times of the streamed messages.
#[derive(Debug, Clone, Default)]
pub struct Streams {
    /// message id -> (interval s, next due s)
    active: BTreeMap<u32, (f64, f64)>,
}

impl Streams {
    /// Stream `id` every `interval` seconds from `now`; `None` stops it.
    pub fn set(&mut self, id: u32, interval: Option<f64>, now: f64) {
        match interval {
            Some(i) if i > 0.0 && i.is_finite() => {
                self.active.insert(id, (i, now));
            }
            _ => {
                self.active.remove(&id);
            }
        }
    }

    /// Stream every message of ArduPilot stream group `group` at `hz`
    /// (0: stop them) from `now`.
    pub fn set_group(&mut self, group: u8, hz: f32, now: f64) {
        let interval = (hz > 0.0).then(|| 1.0 / hz as f64);
        for m in ardupilot_group(group) {
            self.set(*m, interval, now);
        }
    }

    /// MAV_CMD_SET_MESSAGE_INTERVAL: message `id` every `interval_us`
    /// microseconds (-1 stops it, 0 asks for the default rate, 1 Hz here)
    /// from `now`; false when a parameter is not a number (DENIED).
    pub fn set_message_interval(&mut self, id: f32, interval_us: f32, now: f64) -> bool {
        if !id.is_finite() || !interval_us.is_finite() {
            return false;
        }
        let interval = if interval_us < 0.0 {
            None
        } else if interval_us == 0.0 {
            Some(1.0)
        } else {
            Some(interval_us as f64 / 1e6)
        };
        self.set(id as u32, interval, now);
        true
    }

    /// Interval of `id`, if streamed.
    pub fn interval(&self, id: u32) -> Option<f64> {
        self.active.get(&id).map(|(i, _)| *i)
    }

    /// Ids due at `now`, rescheduled.
    pub fn due(&mut self, now: f64) -> Vec<u32> {
        let mut out = Vec::new();
        for (id, (interval, next)) in self.active.iter_mut() {
            if *next <= now + 1e-9 {
                out.push(*id);
                *next += *interval;
                if *next < now {
                    *next = now + *interval;
                }
            }
        }
        out
    }
}
