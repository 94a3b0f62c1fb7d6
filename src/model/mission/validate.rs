//! Range checks of a parsed mission: every value usable, with a message that
//! names the field and what would be accepted.

use super::{Mission, ResourceKind, Uniform, MAX_PROPERTIES, MAX_RESOURCES};

impl Mission {
    /// Check every value; on failure the dotted field and what is wrong.
    pub(super) fn validate(&self) -> Result<(), (String, String)> {
        let bad = |f: &str, m: String| Err((f.to_owned(), m));
        let m = &self.mission;
        if !(m.mission_time_s.is_finite() && m.mission_time_s > 0.0) {
            return bad(
                "mission.mission_time_s",
                format!("must be > 0 seconds, got {}", m.mission_time_s),
            );
        }
        if m.runs == 0 {
            return bad("mission.runs", "must be at least 1".into());
        }
        let size = self.area.size_m;
        if !(size.is_finite() && size > 0.0) {
            return bad("field.size_m", format!("must be > 0 metres, got {size}"));
        }
        let o = &self.area.origin;
        if !(o.lat.abs() <= 85.0 && o.lon.abs() <= 180.0 && o.alt_m.is_finite()) {
            return bad(
                "field.origin",
                format!(
                    "lat must be within +-85 and lon within +-180 degrees, got {}, {}",
                    o.lat, o.lon
                ),
            );
        }
        if let Some(a) = self.field.alt_m {
            if !(-500.0..=9000.0).contains(&a) {
                return bad(
                    "field.alt_m",
                    format!("must be -500..=9000 metres above sea level, got {a}"),
                );
            }
        }
        let f = &self.fire;
        match (&f.perimeter, f.mean_radius_m) {
            (Some(_), Some(_)) => {
                return bad(
                    "fire.mean_radius_m",
                    "a reported perimeter is the fire: leave out mean_radius_m (it draws one)"
                        .into(),
                )
            }
            (Some(_), None) => {}
            (None, None) => {
                return bad(
                    "fire.mean_radius_m",
                    "required (or give `perimeter`, a GeoJSON file of the fire)".into(),
                )
            }
            (None, Some(r)) => {
                if f.vertices < 5 {
                    return bad(
                        "fire.vertices",
                        format!(
                            "a non-convex fire needs at least 5 vertices, got {}",
                            f.vertices
                        ),
                    );
                }
                if !(r > 0.0 && r < size / 2.0) {
                    return bad(
                        "fire.mean_radius_m",
                        format!("must be in (0, field.size_m / 2 = {}), got {r}", size / 2.0),
                    );
                }
                if !(0.0..=0.9).contains(&f.irregularity) {
                    return bad(
                        "fire.irregularity",
                        format!("must be in [0, 0.9], got {}", f.irregularity),
                    );
                }
            }
        }
        if !(f.update_s.is_finite() && f.update_s >= 1.0) {
            return bad(
                "fire.update_s",
                format!("must be at least 1 second, got {}", f.update_s),
            );
        }
        if let Some(s) = &f.spread {
            if !(s.head_ros_mps.is_finite() && (0.0..=10.0).contains(&s.head_ros_mps)) {
                return bad(
                    "fire.spread.head_ros_mps",
                    format!("must be 0..=10 m/s, got {}", s.head_ros_mps),
                );
            }
            if !(s.wind_mps.is_finite() && (0.0..=40.0).contains(&s.wind_mps)) {
                return bad(
                    "fire.spread.wind_mps",
                    format!("must be 0..=40 m/s, got {}", s.wind_mps),
                );
            }
            if !(s.wind_from_deg.is_finite() && (0.0..360.0).contains(&s.wind_from_deg)) {
                return bad(
                    "fire.spread.wind_from_deg",
                    format!(
                        "must be a compass direction, 0 (north) up to 360 degrees, got {}",
                        s.wind_from_deg
                    ),
                );
            }
        }
        let c = &self.coalitions;
        if c.count == 0 || c.count > 64 {
            return bad(
                "coalitions.count",
                format!("must be 1..=64, got {}", c.count),
            );
        }
        if c.sectors == 0 || c.sectors > 32 {
            return bad(
                "coalitions.sectors",
                format!("must be 1..=32, got {}", c.sectors),
            );
        }
        if !(c.radius_m > 0.0 && c.radius_m.is_finite()) {
            return bad(
                "coalitions.radius_m",
                format!("must be > 0 metres, got {}", c.radius_m),
            );
        }
        if !(0.0..=1.0).contains(&c.min_overlap) {
            return bad(
                "coalitions.min_overlap",
                format!("is a fraction in [0, 1], got {}", c.min_overlap),
            );
        }
        if !(c.orbit_radius_m > 0.0 && c.orbit_radius_m < c.radius_m) {
            return bad(
                "coalitions.orbit_radius_m",
                format!(
                    "must be in (0, coalitions.radius_m), got {}",
                    c.orbit_radius_m
                ),
            );
        }
        let props = self.property_names();
        let res = self.resource_names();
        for t in &c.tasks {
            for (k, v) in &t.properties {
                if !props.contains(k) {
                    return bad(
                        "coalitions.tasks",
                        format!("property `{k}` is not one of followers.properties {props:?}"),
                    );
                }
                if v.is_nan() || *v < 0.0 {
                    return bad(
                        "coalitions.tasks",
                        format!("property `{k}` must be >= 0, got {v}"),
                    );
                }
            }
            for (k, v) in &t.resources {
                if !res.contains(k) {
                    return bad(
                        "coalitions.tasks",
                        format!("resource `{k}` is not one of followers.resources {res:?}"),
                    );
                }
                if v.is_nan() || *v <= 0.0 {
                    return bad(
                        "coalitions.tasks",
                        format!("resource `{k}` must be > 0, got {v}"),
                    );
                }
            }
        }
        let l = &self.leaders;
        if l.speed_mps.is_nan() || l.speed_mps <= 0.0 {
            return bad(
                "leaders.speed_mps",
                format!("must be > 0 m/s, got {}", l.speed_mps),
            );
        }
        if l.loiter_radius_m.is_nan() || l.loiter_radius_m <= 0.0 {
            return bad(
                "leaders.loiter_radius_m",
                format!("must be > 0 metres, got {}", l.loiter_radius_m),
            );
        }
        let fl = &self.followers;
        if fl.count == 0 || fl.count > 250 {
            return bad(
                "followers.count",
                format!("must be 1..=250 (MAVLink system ids), got {}", fl.count),
            );
        }
        if fl.count + c.count > 254 {
            return bad(
                "followers.count",
                "followers plus leaders must fit in 254 MAVLink system ids".into(),
            );
        }
        if fl.properties.len() > MAX_PROPERTIES {
            return bad(
                "followers.properties",
                format!(
                    "at most {MAX_PROPERTIES} properties fit in a swarm message, got {}",
                    fl.properties.len()
                ),
            );
        }
        if fl.resources.len() > MAX_RESOURCES {
            return bad(
                "followers.resources",
                format!(
                    "at most {MAX_RESOURCES} extra resources fit in a swarm message, got {}",
                    fl.resources.len()
                ),
            );
        }
        check_range("followers.speed_mps", fl.speed_mps, f64::MIN_POSITIVE)?;
        check_range(
            "followers.flight_time_s",
            fl.flight_time_s,
            f64::MIN_POSITIVE,
        )?;
        for p in &fl.properties {
            check_range("followers.properties", p.range, 0.0)?;
        }
        for r in &fl.resources {
            match r.kind {
                ResourceKind::Consumable => match r.range {
                    Some(u) => check_range("followers.resources", u, 0.0)?,
                    None => {
                        return bad(
                            "followers.resources",
                            format!("consumable `{}` needs `range`", r.name),
                        )
                    }
                },
                ResourceKind::NonConsumable => match r.probability {
                    Some(p) if (0.0..=1.0).contains(&p) => {}
                    _ => {
                        return bad(
                            "followers.resources",
                            format!("non-consumable `{}` needs `probability` in [0, 1]", r.name),
                        )
                    }
                },
            }
        }
        self.network.validate()?;
        let p = &self.protocol;
        for (name, v) in [
            ("protocol.response_window_s", p.response_window_s),
            ("protocol.bid_window_s", p.bid_window_s),
            ("protocol.retransmit_s", p.retransmit_s),
            ("protocol.settle_s", p.settle_s),
            ("protocol.auction_epsilon_m", p.auction_epsilon_m),
        ] {
            if !(v > 0.0 && v.is_finite()) {
                return bad(name, format!("must be > 0, got {v}"));
            }
        }
        self.fleet
            .validate(self.coalitions.count + self.followers.count)?;
        super::roster::validate(&self.fleet.drones, self.coalitions.count, &self.followers)?;
        let f = &self.fleet;
        let bands = super::follower_bands(f.follower_alt_m, f.leader_alt_m, f.separation_m);
        if bands < self.coalitions.sectors {
            return bad(
                "coalitions.sectors",
                format!(
                    "{} sectors per coalition need {} follower altitude bands {} m apart between \
                     fleet.follower_alt_m = {} and fleet.leader_alt_m - separation_m = {}; there is room for {bands}: \
                     lower fleet.follower_alt_m or fleet.separation_m, or raise fleet.leader_alt_m",
                    self.coalitions.sectors,
                    self.coalitions.sectors,
                    f.separation_m,
                    f.follower_alt_m,
                    f.leader_alt_m - f.separation_m
                ),
            );
        }
        // Leaders launch together and fly to different centres: each needs a
        // band of its own above the followers, under the fence's ceiling
        // (crate::drone::layers, crate::drone::fence).
        let leader_bands = super::leader_bands(f.separation_m);
        if self.coalitions.count >= 2 && leader_bands < 2 {
            return bad(
                "fleet.separation_m",
                format!(
                    "{} leaders need altitude bands fleet.separation_m + {} m apart within {} m \
                     above fleet.leader_alt_m (under the fence's ceiling); separation_m = {} \
                     leaves room for {leader_bands}: use separation_m <= {}",
                    self.coalitions.count,
                    super::LEADER_HOLD_MARGIN_M,
                    super::LEADER_BAND_ROOM_M,
                    f.separation_m,
                    super::LEADER_SEPARATION_MAX_M
                ),
            );
        }
        Ok(())
    }
}

pub(super) fn check_range(field: &str, u: Uniform, lowest: f64) -> Result<(), (String, String)> {
    if !(u.min.is_finite() && u.max.is_finite() && u.min >= lowest && u.max >= u.min) {
        return Err((
            field.to_owned(),
            format!(
                "needs finite min <= max with min >= {lowest}, got [{}, {}]",
                u.min, u.max
            ),
        ));
    }
    Ok(())
}
