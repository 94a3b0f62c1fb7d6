//! The field as flown: the square of `[field]`, or for an incident the
//! square a reported perimeter needs.
//!
//! A drawn fire needs `[field] size_m` and `origin`. With `[fire] perimeter`
//! each of them may be left out:
//!
//! - the perimeter is measured in the tangent plane at its centroid;
//! - `size_m`: the side of the square around the perimeter's bounding box
//!   with a margin of twice the coalition radius on every side (a leader's
//!   zone may reach a radius beyond the fire, and its greedy displacement
//!   another radius);
//! - `origin`: the square's south-west corner, centred on the bounding box;
//!   its altitude is `[field] alt_m` (the ground's height above sea level,
//!   default 0 m).
//!
//! The local frame of every mission is anchored at the field's south-west
//! corner (as [`GeoOrigin`] defines it).

use geo::{Centroid, MultiPolygon};

use super::FieldSection;
use crate::model::geometry::{GeoOrigin, Vec2};
use crate::model::perimeter::{Perimeter, Repair};
use crate::model::FireZone;

/// The field of a loaded mission.
#[derive(Debug, Clone, PartialEq)]
pub struct Field {
    /// Side of the square, metres.
    pub size_m: f64,
    /// WGS84 position of its south-west corner.
    pub origin: GeoOrigin,
    /// The reported perimeter (x longitude, y latitude, degrees), if the
    /// mission names one: the repaired union of its polygons.
    pub perimeter: Option<MultiPolygon<f64>>,
    /// The repairs the perimeter needed (none for a valid one or a drawn
    /// fire), for the commands to tell.
    pub repairs: Vec<Repair>,
}

impl Default for Field {
    fn default() -> Field {
        Field {
            size_m: 0.0,
            origin: GeoOrigin {
                lat: 0.0,
                lon: 0.0,
                alt_m: 0.0,
            },
            perimeter: None,
            repairs: Vec::new(),
        }
    }
}

impl Field {
    /// The field `[field]` gives, for a drawn fire: both values required.
    pub(super) fn given(f: &FieldSection) -> Result<Field, (String, String)> {
        let need = |k: &str| {
            (
                format!("field.{k}"),
                "required (or give `fire.perimeter`, from which it is derived)".to_owned(),
            )
        };
        Ok(Field {
            size_m: f.size_m.ok_or_else(|| need("size_m"))?,
            origin: f.origin.ok_or_else(|| need("origin"))?,
            perimeter: None,
            repairs: Vec::new(),
        })
    }

    /// The field of a reported perimeter, with what `[field]` fixes.
    pub(super) fn of_perimeter(
        f: &FieldSection,
        perimeter: Perimeter,
        coalition_radius_m: f64,
    ) -> Field {
        let Perimeter {
            area: perimeter,
            repairs,
        } = perimeter;
        let c = perimeter.centroid().map(|p| p.0).unwrap_or_default();
        let alt_m = f.origin.map(|o| o.alt_m).or(f.alt_m).unwrap_or(0.0);
        let plane = GeoOrigin {
            lat: c.y,
            lon: c.x,
            alt_m,
        };
        let (lo, hi) = FireZone::from_perimeter(&perimeter, &plane).bounds();
        let margin = 2.0 * coalition_radius_m.max(0.0);
        let side = (hi - lo).max() + 2.0 * margin;
        let size_m = f.size_m.unwrap_or(side.ceil());
        let origin = f.origin.unwrap_or_else(|| {
            let sw = (lo + hi) / 2.0 - Vec2::new(size_m, size_m) / 2.0;
            let (lat, lon) = plane.to_wgs84(sw);
            // A perimeter across the antimeridian continues past 180.
            let lon = crate::model::geometry::wrap_lon(lon);
            GeoOrigin { lat, lon, alt_m }
        });
        Field {
            size_m,
            origin,
            perimeter: Some(perimeter),
            repairs,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use geo::{LineString, Polygon};

    fn square(lon: f64, lat: f64, d: f64) -> MultiPolygon<f64> {
        MultiPolygon::new(vec![Polygon::new(
            LineString::from(vec![
                (lon, lat),
                (lon + d, lat),
                (lon + d, lat + d),
                (lon, lat + d),
                (lon, lat),
            ]),
            vec![],
        )])
    }

    fn whole(area: MultiPolygon<f64>) -> Perimeter {
        Perimeter {
            area,
            repairs: Vec::new(),
        }
    }

    #[test]
    fn a_perimeter_lies_inside_its_derived_field_with_the_margin() {
        let p = square(-120.0, 39.0, 0.02);
        let f = Field::of_perimeter(&FieldSection::default(), whole(p.clone()), 500.0);
        let zone = FireZone::from_perimeter(&p, &f.origin);
        let (lo, hi) = zone.bounds();
        // 0.02 degrees of latitude is about 2,220 m; the margin 1,000 m a side.
        assert!((f.size_m - 4221.0).abs() < 5.0, "{}", f.size_m);
        for v in [lo.x, lo.y, f.size_m - hi.x] {
            assert!(v > 990.0 && v < 1300.0, "{v}");
        }
    }

    #[test]
    fn what_the_mission_fixes_is_kept() {
        let given = FieldSection {
            size_m: Some(20_000.0),
            origin: Some(GeoOrigin {
                lat: 38.9,
                lon: -120.1,
                alt_m: 1500.0,
            }),
            alt_m: None,
        };
        let f = Field::of_perimeter(&given, whole(square(-120.0, 39.0, 0.02)), 500.0);
        assert_eq!(f.size_m, 20_000.0);
        assert_eq!(Some(f.origin), given.origin);
    }
}
