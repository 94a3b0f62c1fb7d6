//! A follower back on a full battery rejoins as a spare: after its flight
//! it landed (relieved, replaced, or home on a failsafe), a ground crew
//! swapped its battery (`fleet.turnaround_s`, the emulator's battery swap),
//! and the vehicle stands disarmed on the ground at [`REJOIN_CHARGE`] or
//! more. Its drone forgets the sector it held and negotiates again with a
//! fresh follower machine announcing its identity as the vehicle reports
//! it now (its pad, a full battery): leaders recruit it for an empty
//! sector or a relief as any spare. Its leader dropped it when it left.

use super::{Drone, Machinery, Phase, Role};
use crate::autopilot::VehicleState;
use crate::coalition::protocol::auction_follower::AuctionFollower;
use crate::coalition::protocol::Time;

/// The battery charge, percent, at which a landed follower counts as
/// recharged.
pub const REJOIN_CHARGE: f64 = 95.0;

impl Drone {
    /// Rejoin as a spare when landed and recharged (see the module).
    /// True when it did.
    pub(super) fn rejoin_if_recharged(&mut self, vehicle: &VehicleState, now: Time) -> bool {
        let (Role::Follower(_), Phase::Landed, None, Some(full)) =
            (self.role, self.phase, self.leads, self.endurance_s)
        else {
            return false;
        };
        if !vehicle.landed_and_disarmed() || vehicle.battery_pct.is_none_or(|p| p < REJOIN_CHARGE) {
            return false;
        }
        let (Some((lat, lon)), Some(left), Machinery::Follower(m)) = (
            vehicle.where_now(now.secs()),
            vehicle.flight_time_left_s(full),
            &self.machine,
        ) else {
            return false;
        };
        tracing::info!(
            follower = ?self.role,
            flight_time_s = left,
            t = now.secs(),
            "recharged on the ground; rejoining as a spare"
        );
        let mut fresh = AuctionFollower::announcing(m.me().clone(), self.timing);
        fresh.update_identity(self.origin.to_local(lat, lon), left);
        self.machine = Machinery::Follower(Box::new(fresh));
        self.phase = Phase::Negotiating;
        self.station = None;
        self.offered = None;
        self.watch = None;
        self.airborne = false;
        self.before_lost = None;
        self.launching_to_m = None;
        self.relieves = None;
        self.clearing_orbit = false;
        self.in_relief_band = false;
        true
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::autopilot::telemetry::Home;
    use mavlink::dialects::ardupilotmega::MavLandedState;

    const S: u64 = 1_000_000;

    /// Follower 3, landed after holding sector 1 of coalition 0.
    fn landed() -> Drone {
        Drone::follower_at_station(Phase::Landed, false)
    }

    fn on_pad(battery_pct: f64) -> VehicleState {
        VehicleState {
            battery_pct: Some(battery_pct),
            landed: Some(MavLandedState::MAV_LANDED_STATE_ON_GROUND),
            home: Some(Home {
                lat: 35.1,
                lon: -111.75,
                alt_amsl_m: 2100.0,
            }),
            ..Default::default()
        }
    }

    #[test]
    fn a_landed_follower_rejoins_as_a_spare_only_on_a_full_battery() {
        let mut d = landed();
        assert!(!d.refresh_identity(&on_pad(40.0), Time(600 * S)));
        assert_eq!(d.phase(), Phase::Landed, "a used battery keeps it down");
        assert!(d.refresh_identity(&on_pad(100.0), Time(900 * S)));
        assert_eq!(d.phase(), Phase::Negotiating);
        assert_eq!(d.station(), None, "its old sector forgotten");
        let Machinery::Follower(m) = &d.machine else {
            panic!("a follower");
        };
        let full = d.endurance_s.unwrap();
        assert_eq!(m.me().flight_time_s, full as f32 as f64);
        // Negotiating, it does not rejoin again.
        assert!(!d.rejoin_if_recharged(&on_pad(100.0), Time(901 * S)));
    }
}
