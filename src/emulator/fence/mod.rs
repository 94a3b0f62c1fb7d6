//! Geofences as the autopilots keep them: the stored items of the fence
//! "mission" (polygon vertices, circles, the return point), the zones they
//! make, and whether a position is outside the fence. Shared by every
//! personality; the mission protocol that fills the store is in
//! [`protocol`], the breach state and FENCE_STATUS in [`breach`].
//!
//! ArduPilot's rules (libraries/AC_Fence/AC_PolyFence_loader.cpp,
//! `breached`): a position is outside the fence when it is outside any
//! inclusion zone (polygon or circle) or inside any exclusion zone; the
//! inclusion zones intersect unless FENCE_OPTIONS bit 1 asks for their
//! union. PX4 (src/modules/navigator/geofence.cpp) applies the same
//! inclusion/exclusion rule to its polygons and circles.

use mavlink::dialects::ardupilotmega::{MavCmd, MavFrame};

use crate::model::{GeoOrigin, Vec2};

pub mod breach;
pub mod protocol;

pub use breach::{FenceAction, FenceMonitor, FenceSwitch};
pub use protocol::{FenceServer, Rules};

/// What a fence item is, from its MAV_CMD (5000-5004).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FenceKind {
    /// MAV_CMD_NAV_FENCE_RETURN_POINT (5000).
    ReturnPoint,
    /// MAV_CMD_NAV_FENCE_POLYGON_VERTEX_INCLUSION (5001).
    PolygonInclusion,
    /// MAV_CMD_NAV_FENCE_POLYGON_VERTEX_EXCLUSION (5002).
    PolygonExclusion,
    /// MAV_CMD_NAV_FENCE_CIRCLE_INCLUSION (5003).
    CircleInclusion,
    /// MAV_CMD_NAV_FENCE_CIRCLE_EXCLUSION (5004).
    CircleExclusion,
}

impl FenceKind {
    /// The kind of a fence command; `None` for any other command.
    pub fn of(cmd: MavCmd) -> Option<FenceKind> {
        use MavCmd::*;
        Some(match cmd {
            MAV_CMD_NAV_FENCE_RETURN_POINT => FenceKind::ReturnPoint,
            MAV_CMD_NAV_FENCE_POLYGON_VERTEX_INCLUSION => FenceKind::PolygonInclusion,
            MAV_CMD_NAV_FENCE_POLYGON_VERTEX_EXCLUSION => FenceKind::PolygonExclusion,
            MAV_CMD_NAV_FENCE_CIRCLE_INCLUSION => FenceKind::CircleInclusion,
            MAV_CMD_NAV_FENCE_CIRCLE_EXCLUSION => FenceKind::CircleExclusion,
            _ => return None,
        })
    }

    /// The MAV_CMD of this kind.
    pub fn command(self) -> MavCmd {
        use MavCmd::*;
        match self {
            FenceKind::ReturnPoint => MAV_CMD_NAV_FENCE_RETURN_POINT,
            FenceKind::PolygonInclusion => MAV_CMD_NAV_FENCE_POLYGON_VERTEX_INCLUSION,
            FenceKind::PolygonExclusion => MAV_CMD_NAV_FENCE_POLYGON_VERTEX_EXCLUSION,
            FenceKind::CircleInclusion => MAV_CMD_NAV_FENCE_CIRCLE_INCLUSION,
            FenceKind::CircleExclusion => MAV_CMD_NAV_FENCE_CIRCLE_EXCLUSION,
        }
    }

    fn is_polygon(self) -> bool {
        matches!(
            self,
            FenceKind::PolygonInclusion | FenceKind::PolygonExclusion
        )
    }
}

/// One stored fence item, as MISSION_ITEM_INT carries it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FenceItem {
    /// What it is.
    pub kind: FenceKind,
    /// Vertex count (polygons) or radius in metres (circles).
    pub param1: f32,
    /// Latitude, degrees * 1e7.
    pub lat: i32,
    /// Longitude, degrees * 1e7.
    pub lon: i32,
    /// Altitude field (PX4 keeps it; ArduPilot stores none).
    pub z: f32,
    /// The frame it came in.
    pub frame: MavFrame,
}

impl FenceItem {
    fn local(&self, home: &GeoOrigin) -> Vec2 {
        home.to_local(self.lat as f64 / 1e7, self.lon as f64 / 1e7)
    }
}

/// Why a list of fence items does not make a fence (ArduPilot's
/// `AC_PolyFence_loader::validate_fence`, whose STATUSTEXT each variant
/// words).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum FenceError {
    /// A polygon item gives fewer than three vertices.
    #[error("Invalid vertex count ({0})")]
    TooFewVertices(u32),
    /// A polygon vertex names another vertex count than its polygon's first.
    #[error("Unexpected vertex count want={want} got={got}")]
    VertexCountMismatch {
        /// The count the polygon's first vertex gave.
        want: u32,
        /// The count this vertex gives.
        got: u32,
    },
    /// Another item kind inside a polygon.
    #[error("Received incorrect type")]
    IncorrectType,
    /// A circle with a radius of zero or less.
    #[error("Non-positive circle radius")]
    BadRadius,
    /// More than one return point.
    #[error("Multiple return points")]
    MultipleReturnPoints,
    /// Latitude or longitude outside ±90 / ±180 degrees.
    #[error("Bad lat or lon")]
    BadLatLon,
    /// The items end inside a polygon.
    #[error("Incorrect item count")]
    IncorrectItemCount,
}

/// A zone of the fence in the local frame of home (east, north metres).
#[derive(Debug, Clone, PartialEq)]
pub enum Zone {
    /// Polygon, inclusion (true) or exclusion.
    Polygon(Vec<Vec2>, bool),
    /// Circle centre and radius, inclusion (true) or exclusion.
    Circle(Vec2, f64, bool),
}

/// Check a list of items as ArduPilot's `validate_fence` does.
pub fn validate(items: &[FenceItem]) -> Result<(), FenceError> {
    let mut left = 0u32;
    let mut want = 0u32;
    let mut kind = None;
    let mut return_point = false;
    for it in items {
        if it.kind.is_polygon() {
            let n = it.param1.max(0.0) as u32;
            if n < 3 {
                return Err(FenceError::TooFewVertices(n));
            }
            if left == 0 {
                left = n;
                want = n;
                kind = Some(it.kind);
            } else if Some(it.kind) != kind {
                return Err(FenceError::IncorrectType);
            } else if n != want {
                return Err(FenceError::VertexCountMismatch { want, got: n });
            }
            left -= 1;
        } else {
            if left != 0 {
                return Err(FenceError::IncorrectType);
            }
            let circle = matches!(
                it.kind,
                FenceKind::CircleInclusion | FenceKind::CircleExclusion
            );
            // A NaN radius is not positive either.
            if circle && it.param1.partial_cmp(&0.0) != Some(std::cmp::Ordering::Greater) {
                return Err(FenceError::BadRadius);
            }
            if it.kind == FenceKind::ReturnPoint {
                if return_point {
                    return Err(FenceError::MultipleReturnPoints);
                }
                return_point = true;
            }
        }
        if !(-900_000_000..=900_000_000).contains(&it.lat)
            || !(-1_800_000_000..=1_800_000_000).contains(&it.lon)
        {
            return Err(FenceError::BadLatLon);
        }
    }
    if left != 0 {
        return Err(FenceError::IncorrectItemCount);
    }
    Ok(())
}

/// The zones of a validated item list, in the local frame of `home`.
pub fn zones(items: &[FenceItem], home: &GeoOrigin) -> Vec<Zone> {
    let mut out = Vec::new();
    let mut i = 0;
    while i < items.len() {
        let it = &items[i];
        match it.kind {
            FenceKind::PolygonInclusion | FenceKind::PolygonExclusion => {
                let n = (it.param1.max(0.0) as usize).min(items.len() - i).max(1);
                let pts = items[i..i + n].iter().map(|v| v.local(home)).collect();
                out.push(Zone::Polygon(pts, it.kind == FenceKind::PolygonInclusion));
                i += n;
                continue;
            }
            FenceKind::CircleInclusion | FenceKind::CircleExclusion => out.push(Zone::Circle(
                it.local(home),
                it.param1 as f64,
                it.kind == FenceKind::CircleInclusion,
            )),
            FenceKind::ReturnPoint => {}
        }
        i += 1;
    }
    out
}

/// True when `p` is inside `poly` (even-odd rule).
pub fn inside_polygon(poly: &[Vec2], p: Vec2) -> bool {
    let mut inside = false;
    let n = poly.len();
    for i in 0..n {
        let (a, b) = (poly[i], poly[(i + n - 1) % n]);
        if (a.y > p.y) != (b.y > p.y) && p.x < (b.x - a.x) * (p.y - a.y) / (b.y - a.y) + a.x {
            inside = !inside;
        }
    }
    inside
}

/// Distance from `p` to the nearest edge of `poly`, metres.
fn edge_distance(poly: &[Vec2], p: Vec2) -> f64 {
    let n = poly.len();
    (0..n)
        .map(|i| {
            let (a, b) = (poly[i], poly[(i + 1) % n]);
            let ab = b - a;
            let t = if ab.norm_squared() > 0.0 {
                ((p - a).dot(&ab) / ab.norm_squared()).clamp(0.0, 1.0)
            } else {
                0.0
            };
            (a + ab * t - p).norm()
        })
        .fold(f64::INFINITY, f64::min)
}

/// How far outside the fence `p` is, metres, when it is outside (ArduPilot's
/// `breached` with its `distance_outside_fence`); `None` inside. `union`:
/// FENCE_OPTIONS bit 1, inclusion zones unite instead of intersecting.
pub fn outside(zones: &[Zone], p: Vec2, union: bool) -> Option<f64> {
    let mut inclusions = 0;
    let mut outside_of = Vec::new();
    for z in zones {
        match z {
            Zone::Polygon(poly, true) => {
                inclusions += 1;
                if !inside_polygon(poly, p) {
                    outside_of.push(edge_distance(poly, p));
                }
            }
            Zone::Polygon(poly, false) => {
                if inside_polygon(poly, p) {
                    return Some(edge_distance(poly, p));
                }
            }
            Zone::Circle(c, r, true) => {
                inclusions += 1;
                let d = (p - *c).norm();
                if d > *r {
                    outside_of.push(d - r);
                }
            }
            Zone::Circle(c, r, false) => {
                let d = (p - *c).norm();
                if d < *r {
                    return Some(r - d);
                }
            }
        }
    }
    let breached = if union {
        inclusions > 0 && outside_of.len() == inclusions
    } else {
        !outside_of.is_empty()
    };
    breached.then(|| outside_of.iter().copied().fold(f64::INFINITY, f64::min))
}

/// The return point of a fence: its RETURN_POINT item, else the centre of
/// the first inclusion polygon's bounding box (`get_return_point`).
pub fn return_point(items: &[FenceItem], home: &GeoOrigin) -> Option<Vec2> {
    if let Some(r) = items.iter().find(|i| i.kind == FenceKind::ReturnPoint) {
        return Some(r.local(home));
    }
    zones(items, home).into_iter().find_map(|z| match z {
        Zone::Polygon(p, true) => {
            let (lo, hi) = p.iter().fold(
                (Vec2::new(f64::MAX, f64::MAX), Vec2::new(f64::MIN, f64::MIN)),
                |(lo, hi), v| (lo.inf(v), hi.sup(v)),
            );
            Some((lo + hi) / 2.0)
        }
        _ => None,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn square(home: &GeoOrigin, half: f64, kind: FenceKind) -> Vec<FenceItem> {
        [(-1.0, -1.0), (1.0, -1.0), (1.0, 1.0), (-1.0, 1.0)]
            .iter()
            .map(|(x, y)| {
                let (lat, lon) = home.to_wgs84(Vec2::new(x * half, y * half));
                FenceItem {
                    kind,
                    param1: 4.0,
                    lat: (lat * 1e7) as i32,
                    lon: (lon * 1e7) as i32,
                    z: 0.0,
                    frame: MavFrame::MAV_FRAME_GLOBAL,
                }
            })
            .collect()
    }

    fn home() -> GeoOrigin {
        GeoOrigin {
            lat: 45.0,
            lon: 7.0,
            alt_m: 300.0,
        }
    }

    #[test]
    fn inclusion_and_exclusion() {
        let h = home();
        let mut items = square(&h, 100.0, FenceKind::PolygonInclusion);
        items.extend(square(&h, 10.0, FenceKind::PolygonExclusion));
        validate(&items).unwrap();
        let z = zones(&items, &h);
        assert_eq!(z.len(), 2);
        assert_eq!(outside(&z, Vec2::new(50.0, 0.0), false), None);
        let d = outside(&z, Vec2::new(130.0, 0.0), false).unwrap();
        assert!((d - 30.0).abs() < 0.5, "{d}");
        assert!(outside(&z, Vec2::new(0.0, 0.0), false).is_some());
    }

    #[test]
    fn circles_and_the_return_point() {
        let h = home();
        let item = |kind, param1, east: f64, north: f64| {
            let (lat, lon) = h.to_wgs84(Vec2::new(east, north));
            FenceItem {
                kind,
                param1,
                lat: (lat * 1e7) as i32,
                lon: (lon * 1e7) as i32,
                z: 0.0,
                frame: MavFrame::MAV_FRAME_GLOBAL,
            }
        };
        let items = vec![
            item(FenceKind::CircleInclusion, 200.0, 0.0, 0.0),
            item(FenceKind::CircleExclusion, 30.0, 100.0, 0.0),
            item(FenceKind::ReturnPoint, 0.0, -50.0, 20.0),
        ];
        validate(&items).unwrap();
        let z = zones(&items, &h);
        assert_eq!(outside(&z, Vec2::new(0.0, 150.0), false), None);
        let d = outside(&z, Vec2::new(0.0, 250.0), false).unwrap();
        assert!((d - 50.0).abs() < 0.5, "{d}");
        let d = outside(&z, Vec2::new(90.0, 0.0), false).unwrap();
        assert!((d - 20.0).abs() < 0.5, "{d}");
        let r = return_point(&items, &h).unwrap();
        assert!((r - Vec2::new(-50.0, 20.0)).norm() < 0.1);
        let mut two = items.clone();
        two.push(items[2]);
        assert_eq!(validate(&two), Err(FenceError::MultipleReturnPoints));
        let mut bad = items;
        bad[0].param1 = 0.0;
        assert_eq!(validate(&bad), Err(FenceError::BadRadius));
    }

    #[test]
    fn validation_words_the_fault() {
        let h = home();
        let mut items = square(&h, 100.0, FenceKind::PolygonInclusion);
        items[2].param1 = 5.0;
        assert_eq!(
            validate(&items),
            Err(FenceError::VertexCountMismatch { want: 4, got: 5 })
        );
        let mut items = square(&h, 100.0, FenceKind::PolygonInclusion);
        items.pop();
        assert_eq!(validate(&items), Err(FenceError::IncorrectItemCount));
        let mut items = square(&h, 100.0, FenceKind::PolygonInclusion);
        items[1].lat = 910_000_000;
        assert_eq!(validate(&items), Err(FenceError::BadLatLon));
    }
}
