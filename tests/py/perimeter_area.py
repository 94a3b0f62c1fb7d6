"""The area of a fire perimeter file as shapely makes it valid: the
reference tests/perimeter_repair.rs holds firewatch's repair to.

Usage: perimeter_area.py FILE LAT0 LON0

Reads the GeoJSON (a UTF-8 byte-order mark allowed), continues each
longitude within 180 degrees of the file's first one (so that a perimeter
across the antimeridian keeps its shape), and computes

    unary_union([make_valid(shape(geometry), method="linework")
                 for each feature's geometry])

twice: once on the longitude/latitude degrees as given, and once on the
positions first mapped into the local frame of the origin (LAT0, LON0) by
the same formula as firewatch's GeoOrigin::to_local (east and north metres:
latitude and longitude differences times the WGS84 meridian and prime
vertical radii at LAT0, the longitude difference taken within 180
degrees). That map is affine, so repairing then mapping (as
firewatch does) and mapping then repairing (as here) give the same area
up to rounding. Prints `area_deg2 A` and `area_m2 B`; only the polygonal
parts count (make_valid keeps collapsed rings as lines, of no area).
"""

import json
import math
import sys

from shapely import make_valid, unary_union
from shapely.geometry import shape

WGS84_A = 6_378_137.0
WGS84_F = 1.0 / 298.257_223_563


def radii(lat0):
    e2 = WGS84_F * (2.0 - WGS84_F)
    s = math.sin(math.radians(lat0))
    w = math.sqrt(1.0 - e2 * s * s)
    return WGS84_A * (1.0 - e2) / (w * w * w), WGS84_A / w


def geometries(doc):
    kind = doc["type"]
    if kind == "FeatureCollection":
        return [f["geometry"] for f in doc["features"] if f.get("geometry")]
    if kind == "Feature":
        return [doc["geometry"]] if doc.get("geometry") else []
    return [doc]


def rings_of(geometry):
    if geometry["type"] == "Polygon":
        return [geometry["coordinates"]]
    return geometry["coordinates"]


def mapped(geometry, f):
    polygons = [[[f(p) for p in ring] for ring in rings] for rings in rings_of(geometry)]
    if geometry["type"] == "Polygon":
        return {"type": "Polygon", "coordinates": polygons[0]}
    return {"type": "MultiPolygon", "coordinates": polygons}


def polygonal(g):
    if g.geom_type in ("Polygon", "MultiPolygon"):
        return [g]
    if g.geom_type == "GeometryCollection":
        return [p for part in g.geoms for p in polygonal(part)]
    return []


def area(geoms):
    parts = [p for g in geoms for p in polygonal(make_valid(shape(g), method="linework"))]
    return unary_union(parts).area if parts else 0.0


def main():
    path, lat0, lon0 = sys.argv[1], float(sys.argv[2]), float(sys.argv[3])
    with open(path, encoding="utf-8-sig") as f:
        doc = json.load(f)
    geoms = geometries(doc)
    first = rings_of(geoms[0])[0][0][0][0]

    def unwrap(p):
        turns = round((p[0] - first) / 360.0)
        return [p[0] - 360.0 * turns, p[1]]

    lonlat = [mapped(g, unwrap) for g in geoms]
    m, n = radii(lat0)
    k = math.cos(math.radians(lat0))

    def local(p):
        q = unwrap(p)
        east = q[0] - lon0
        east -= 360.0 * round(east / 360.0)
        return [math.radians(east) * n * k, math.radians(q[1] - lat0) * m]

    metres = [mapped(g, local) for g in geoms]
    print(f"area_deg2 {area(lonlat)!r}")
    print(f"area_m2 {area(metres)!r}")


if __name__ == "__main__":
    main()
