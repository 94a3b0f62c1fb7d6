//! FW_ROSTER <-> [`RosterMsg`]: a leader's list of its members on the
//! swarm link, members by system id, with the epoch that orders rosters
//! (src/drone/succession.rs says what they are for).
//!
//! ```
//! use firewatch::drone::succession::{RosterEntry, RosterMsg};
//! use firewatch::link::roster::{from_wire, to_wire};
//! use firewatch::link::swarm::SwarmIds;
//!
//! let ids = SwarmIds::new(3);
//! let r = RosterMsg {
//!     coalition: 1,
//!     epoch: 4,
//!     members: vec![RosterEntry { follower: 6, sector: 0, battery_s: Some(812.0) }],
//! };
//! let wire = to_wire(&r, &ids);
//! assert_eq!((wire.members[0], wire.count), (10, 1)); // follower 6 is system 3 + 6 + 1
//! assert_eq!(from_wire(&wire, &ids), r);
//! ```

use super::dialect::FW_ROSTER_DATA;
use super::swarm::SwarmIds;
use crate::coalition::protocol::Addr;
use crate::drone::succession::{RosterEntry, RosterMsg};

/// Members an FW_ROSTER holds.
pub const ROSTER_CAPACITY: usize = 16;

/// The FW_ROSTER of `r` (its first [`ROSTER_CAPACITY`] members; members
/// without a system id are left out).
pub fn to_wire(r: &RosterMsg, ids: &SwarmIds) -> FW_ROSTER_DATA {
    let mut w = FW_ROSTER_DATA {
        epoch: r.epoch,
        coalition: r.coalition.min(255) as u8,
        battery_remaining: [u16::MAX; ROSTER_CAPACITY],
        sectors: [255; ROSTER_CAPACITY],
        ..Default::default()
    };
    let mut n = 0;
    for m in &r.members {
        if n == ROSTER_CAPACITY {
            break;
        }
        let Ok(sysid) = ids.system_id(Addr::Follower(m.follower as u16)) else {
            continue;
        };
        w.members[n] = sysid;
        w.sectors[n] = m.sector.min(255) as u8;
        w.battery_remaining[n] = m
            .battery_s
            .map_or(u16::MAX, |b| b.clamp(0.0, (u16::MAX - 1) as f64) as u16);
        n += 1;
    }
    w.count = n as u8;
    w
}

/// The roster an FW_ROSTER carries: entries past `count`, and those whose
/// system is not a follower of this fleet, are left out.
pub fn from_wire(w: &FW_ROSTER_DATA, ids: &SwarmIds) -> RosterMsg {
    let n = (w.count as usize).min(ROSTER_CAPACITY);
    let members = (0..n)
        .filter_map(|i| {
            // The static numbering: a member that leads elsewhere is still
            // the follower of its system id.
            let s = w.members[i] as u16;
            (s > ids.leaders).then(|| RosterEntry {
                follower: (s - ids.leaders - 1) as usize,
                sector: w.sectors[i] as usize,
                battery_s: (w.battery_remaining[i] != u16::MAX)
                    .then_some(w.battery_remaining[i] as f64),
            })
        })
        .collect();
    RosterMsg {
        coalition: w.coalition as usize,
        epoch: w.epoch,
        members,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn unknown_battery_and_foreign_systems() {
        let ids = SwarmIds::new(2);
        let r = RosterMsg {
            coalition: 0,
            epoch: 1,
            members: vec![
                RosterEntry {
                    follower: 0,
                    sector: 2,
                    battery_s: None,
                },
                RosterEntry {
                    follower: 1,
                    sector: 1,
                    battery_s: Some(1e9),
                },
            ],
        };
        let w = to_wire(&r, &ids);
        assert_eq!(w.members[..3], [3, 4, 0]);
        assert_eq!(w.battery_remaining[..2], [u16::MAX, u16::MAX - 1]);
        let mut w2 = w.clone();
        // A leader's system id in the list, and a count past the capacity.
        w2.members[1] = 2;
        w2.count = 200;
        let back = from_wire(&w2, &ids);
        assert_eq!(back.members.len(), 1);
        assert_eq!(back.members[0].battery_s, None);
        assert_eq!(from_wire(&w, &ids).members[1].battery_s, Some(65534.0));
    }

    #[test]
    fn at_most_sixteen_members() {
        let ids = SwarmIds::new(1);
        let r = RosterMsg {
            coalition: 0,
            epoch: 1,
            members: (0..20)
                .map(|j| RosterEntry {
                    follower: j,
                    sector: j,
                    battery_s: Some(j as f64),
                })
                .collect(),
        };
        let w = to_wire(&r, &ids);
        assert_eq!(w.count, 16);
        assert_eq!(from_wire(&w, &ids).members.len(), 16);
    }
}
