//! The paper's Fig. 3: one scenario, one panel per method side by side: the
//! fire zone (dashed), the leaders and their coalition zones cut into sectors,
//! the sector points, eligible followers as green circles and the rest as red
//! stars, and a line from each member to its sector point. The mission a
//! `firewatch run` flew is drawn the same way beside the optimum, with each
//! drone's track and a ring on every sector point orbited at the end
//! ([`draw_flown`]).

use std::collections::BTreeMap;
use std::path::Path;

use plotters::coord::Shift;
use plotters::element::DashedPathElement;
use plotters::prelude::*;

use super::{register_fonts, DrawError};
use crate::coalition::evaluate::MethodRecord;
use crate::coalition::{Instance, Method};
use crate::model::geometry::from_bearing;
use crate::model::Vec2;

const PANEL: u32 = 640;

/// Tracks by system id, local metres.
pub type Tracks = BTreeMap<u8, Vec<Vec2>>;

/// One panel: its name, the assignment, and the tracks flown (a run).
struct Panel<'a> {
    name: &'a str,
    rec: &'a MethodRecord,
    tracks: Option<&'a Tracks>,
}

/// Write `<base>.png` and `<base>.svg`, a panel per method.
pub fn draw(
    inst: &Instance,
    panels: &[(Method, &MethodRecord)],
    base: &Path,
) -> Result<(), DrawError> {
    let panels: Vec<Panel> = panels
        .iter()
        .map(|(m, rec)| Panel {
            name: m.name(),
            rec,
            tracks: None,
        })
        .collect();
    draw_panels(inst, &panels, base)
}

/// Write `<base>.png` and `<base>.svg` of a flown mission: the centralized
/// optimum, and what was flown with the drones' `tracks`.
pub fn draw_flown(
    inst: &Instance,
    central: &MethodRecord,
    flown: &MethodRecord,
    tracks: &Tracks,
    base: &Path,
) -> Result<(), DrawError> {
    let panels = [
        Panel {
            name: Method::Centralized.name(),
            rec: central,
            tracks: None,
        },
        Panel {
            name: "flown",
            rec: flown,
            tracks: Some(tracks),
        },
    ];
    draw_panels(inst, &panels, base)
}

fn draw_panels(inst: &Instance, panels: &[Panel], base: &Path) -> Result<(), DrawError> {
    register_fonts();
    let size = (PANEL * panels.len().max(1) as u32, PANEL + 40);
    png_and_svg!(base, size, |root| render(root, inst, panels))
}

type DrawResult<DB> = Result<(), DrawingAreaErrorKind<<DB as DrawingBackend>::ErrorType>>;

fn render<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    inst: &Instance,
    panels: &[Panel],
) -> DrawResult<DB> {
    root.fill(&WHITE)?;
    let areas = root.split_evenly((1, panels.len().max(1)));
    let field = inst.scenario.field_m;
    let km = |p: Vec2| (p.x / 1000.0, p.y / 1000.0);
    let best = panels
        .iter()
        .find(|p| p.name == Method::Centralized.name())
        .map(|p| p.rec.total_distance_m);
    for (area, panel) in areas.iter().zip(panels) {
        let rec = panel.rec;
        let gap = best
            .filter(|b| *b > 0.0)
            .map(|b| (rec.total_distance_m - b) / b * 100.0)
            .unwrap_or(0.0);
        let title = format!(
            "{}: {} filled, {:.1} km (+{:.2} %)",
            panel.name,
            rec.filled,
            rec.total_distance_m / 1000.0,
            gap
        );
        let mut chart = ChartBuilder::on(area)
            .caption(title, ("sans-serif", 18))
            .margin(12)
            .x_label_area_size(32)
            .y_label_area_size(40)
            .build_cartesian_2d(0.0..field / 1000.0, 0.0..field / 1000.0)?;
        chart
            .configure_mesh()
            .x_desc("east (km)")
            .y_desc("north (km)")
            .light_line_style(WHITE.mix(0.0))
            .draw()?;
        // Each polygon of the fire filled, its holes (unburnt islands) left
        // white, every ring's outline dashed.
        for rings in inst.scenario.fire.rings() {
            for (r, ring) in rings.iter().enumerate() {
                let pts: Vec<(f64, f64)> = ring.iter().map(|v| km(*v)).collect();
                let fill = if r == 0 {
                    RGBColor(255, 140, 0).mix(0.25)
                } else {
                    WHITE.mix(1.0)
                };
                chart.draw_series(std::iter::once(Polygon::new(pts.clone(), fill)))?;
                let mut outline = pts.clone();
                outline.extend(pts.first().copied());
                chart.draw_series(std::iter::once(DashedPathElement::new(
                    outline,
                    6,
                    4,
                    RGBColor(200, 60, 0).stroke_width(2),
                )))?;
            }
        }
        for c in &inst.coalitions {
            let circle: Vec<(f64, f64)> = (0..=96)
                .map(|i| {
                    km(c.centre
                        + from_bearing(i as f64 / 96.0 * std::f64::consts::TAU) * c.radius_m)
                })
                .collect();
            chart.draw_series(std::iter::once(PathElement::new(
                circle,
                BLUE.stroke_width(1),
            )))?;
            let s = c.sectors.len();
            if s > 1 {
                for k in 0..s {
                    let edge = c.centre
                        + from_bearing(k as f64 / s as f64 * std::f64::consts::TAU) * c.radius_m;
                    chart.draw_series(std::iter::once(PathElement::new(
                        vec![km(c.centre), km(edge)],
                        BLUE.mix(0.5),
                    )))?;
                }
            }
            chart.draw_series(std::iter::once(TriangleMarker::new(
                km(c.centre),
                8,
                BLACK.filled(),
            )))?;
            chart.draw_series(std::iter::once(Text::new(
                format!("L{}", c.id + 1),
                km(c.centre + Vec2::new(60.0, 60.0)),
                ("sans-serif", 14),
            )))?;
            for sp in &c.sectors {
                chart.draw_series(std::iter::once(Circle::new(km(sp.pos), 3, BLUE.filled())))?;
                chart.draw_series(std::iter::once(Text::new(
                    place_name(c.id, sp.sector),
                    km(sp.pos + Vec2::new(40.0, -120.0)),
                    ("sans-serif", 11),
                )))?;
            }
        }
        if let Some(tracks) = panel.tracks {
            // Leaders' tracks dark, followers' green; the orbits of the
            // members as rings on their sector points.
            let c = inst.coalitions.len();
            for (&id, track) in tracks {
                let colour = if (id as usize) <= c {
                    RGBColor(60, 60, 60).mix(0.6)
                } else {
                    RGBColor(0, 140, 60).mix(0.8)
                };
                chart.draw_series(std::iter::once(PathElement::new(
                    track.iter().map(|p| km(*p)).collect::<Vec<_>>(),
                    colour.stroke_width(1),
                )))?;
            }
            for a in &rec.assignment {
                let at = inst.coalitions[a.coalition].sectors[a.sector].pos;
                chart.draw_series(std::iter::once(Circle::new(
                    km(at),
                    7,
                    RGBColor(0, 140, 60).stroke_width(2),
                )))?;
            }
        } else {
            for a in &rec.assignment {
                let from = inst.followers()[a.drone].pos;
                let to = inst.coalitions[a.coalition].sectors[a.sector].pos;
                chart.draw_series(std::iter::once(PathElement::new(
                    vec![km(from), km(to)],
                    RGBColor(30, 90, 200).stroke_width(2),
                )))?;
            }
        }
        for f in inst.followers() {
            if inst.eligible_anywhere(f.id) {
                chart.draw_series(std::iter::once(Circle::new(
                    km(f.pos),
                    4,
                    RGBColor(0, 160, 0).filled(),
                )))?;
            } else {
                chart.draw_series(std::iter::once(
                    EmptyElement::at(km(f.pos)) + Polygon::new(star(6.0), RED.filled()),
                ))?;
            }
            chart.draw_series(std::iter::once(Text::new(
                format!("U{}", f.id + 1),
                km(f.pos + Vec2::new(60.0, 40.0)),
                ("sans-serif", 10),
            )))?;
        }
    }
    Ok(())
}

/// The name the pictures give a place (coalition and sector indices from
/// 0): `S` then the coalition's and the sector's numbers from 1, `S11` for
/// the first sector of the first coalition; `S2.10` with a dot once either
/// number has two digits, so that no two places share a name.
pub fn place_name(coalition: usize, sector: usize) -> String {
    if coalition < 9 && sector < 9 {
        format!("S{}{}", coalition + 1, sector + 1)
    } else {
        format!("S{}.{}", coalition + 1, sector + 1)
    }
}

/// A five-pointed star around the origin, in pixels.
fn star(r: f64) -> Vec<(i32, i32)> {
    (0..10)
        .map(|i| {
            let rad = if i % 2 == 0 { r } else { r * 0.45 };
            let a = i as f64 * std::f64::consts::PI / 5.0;
            (
                (rad * a.sin()).round() as i32,
                (-rad * a.cos()).round() as i32,
            )
        })
        .collect()
}
