//! The coverage timeline: one row per place (a coalition's sector, named
//! as mission.png names it), time across; grey before the place's first
//! holder, green while an orbiting follower held it, red whenever it was
//! empty after its first holder, a black mark at its first coverage and a
//! dashed line at the first full coverage.

use std::path::Path;

use plotters::coord::Shift;
use plotters::element::DashedPathElement;
use plotters::prelude::*;

use super::fig3::place_name;
use super::{register_fonts, DrawError};
use crate::fleet::coverage::CoverageReport;

/// Colour of a gap.
pub const GAP: RGBColor = RED;
/// Colour of a place held.
pub const HELD: RGBColor = RGBColor(60, 160, 80);
/// Colour of a place before its first holder.
pub const NOT_YET: RGBColor = RGBColor(210, 210, 210);

/// Draw `c` to `<base>.png` and `<base>.svg`.
pub fn draw_timeline(c: &CoverageReport, base: &Path) -> Result<(), DrawError> {
    register_fonts();
    let rows = c.held.len().max(1) as u32;
    let size = (900, 90 + 26 * rows);
    png_and_svg!(base, size, |root| render(root, c))
}

/// The row labels, top to bottom: each place's name as mission.png gives it.
pub fn row_labels(c: &CoverageReport) -> Vec<String> {
    c.held
        .iter()
        .map(|p| place_name(p.coalition, p.sector))
        .collect()
}

type DrawResult<DB> = Result<(), DrawingAreaErrorKind<<DB as DrawingBackend>::ErrorType>>;

fn render<DB: DrawingBackend>(root: &DrawingArea<DB, Shift>, c: &CoverageReport) -> DrawResult<DB> {
    root.fill(&WHITE)?;
    let first = c.held.iter().filter(|p| p.first_s.is_some()).count();
    let title = match c.from_s {
        Some(from) => format!(
            "full coverage from {from:.0} s to {:.0} s: {:.2} % time-weighted, {}, longest {:.0} s",
            c.to_s,
            c.time_weighted * 100.0,
            crate::fleet::report::count(c.gaps.len(), "gap"),
            c.longest_gap_s
        ),
        None => format!(
            "full coverage never reached: {first} of {} places held at some time",
            c.held.len()
        ),
    };
    let labels = row_labels(c);
    let rows = labels.len();
    // Row i (top to bottom) is centred on y = rows - 1 - i, so that the
    // whole numbers of the axis are the rows' centres: one label each.
    let y_of = |i: usize| (rows - 1 - i) as f64;
    let end = c.to_s.max(1.0);
    let mut chart = ChartBuilder::on(root)
        .caption(title, ("sans-serif", 16))
        .margin(10)
        .x_label_area_size(30)
        .y_label_area_size(60)
        .build_cartesian_2d(0.0..end, -0.5..rows.max(1) as f64 - 0.5)?;
    chart
        .configure_mesh()
        .disable_y_mesh()
        .x_desc("simulated time, s (grey: not yet held, black: first held, green: held, red: empty, dashed: full coverage)")
        .y_labels(rows.max(1))
        .y_label_formatter(&|y| {
            let k = y.round();
            if (y - k).abs() > 1e-6 || k < 0.0 || k >= rows as f64 {
                return String::new();
            }
            labels[rows - 1 - k as usize].clone()
        })
        .draw()?;
    let mut bars = Vec::new();
    let mut marks = Vec::new();
    for (i, p) in c.held.iter().enumerate() {
        let (y0, y1) = (y_of(i) - 0.35, y_of(i) + 0.35);
        let Some(first) = p.first_s else {
            bars.push(Rectangle::new([(0.0, y0), (c.to_s, y1)], NOT_YET.filled()));
            continue;
        };
        bars.push(Rectangle::new([(0.0, y0), (first, y1)], NOT_YET.filled()));
        // Held intervals green, what lies between and after them red.
        let mut cursor = first;
        for &(a, b) in &p.intervals {
            if a > cursor {
                bars.push(Rectangle::new([(cursor, y0), (a, y1)], GAP.filled()));
            }
            bars.push(Rectangle::new([(a, y0), (b, y1)], HELD.filled()));
            cursor = cursor.max(b);
        }
        if cursor < c.to_s {
            bars.push(Rectangle::new([(cursor, y0), (c.to_s, y1)], GAP.filled()));
        }
        marks.push(PathElement::new(
            vec![(first, y0 - 0.1), (first, y1 + 0.1)],
            BLACK.stroke_width(3),
        ));
    }
    chart.draw_series(bars)?;
    chart.draw_series(marks)?;
    if let Some(from) = c.from_s {
        chart.draw_series(std::iter::once(DashedPathElement::new(
            vec![(from, -0.5), (from, rows as f64 - 0.5)],
            5,
            4,
            BLUE.stroke_width(1),
        )))?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::fleet::coverage::GapCause;
    use crate::fleet::coverage::Timeline;

    #[test]
    fn every_gap_is_a_red_bar() {
        let places = vec![(0, 0), (0, 1), (1, 0)];
        let mut t = Timeline::new(places.clone());
        t.update(10.0, &places, |_| (GapCause::NoSpare, 0));
        t.update(40.0, &[(0, 0), (1, 0)], |_| (GapCause::NoSpare, 0));
        t.update(70.0, &places, |_| (GapCause::NoSpare, 0));
        t.update(90.0, &[(0, 1), (1, 0)], |_| (GapCause::NoSpare, 0));
        t.update(95.0, &places, |_| (GapCause::NoSpare, 0));
        let c = t.report(120.0, vec![]);
        assert_eq!(c.gaps.len(), 2);
        let dir = std::env::temp_dir().join(format!("fw-timeline-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let base = dir.join("coverage");
        draw_timeline(&c, &base).unwrap();
        let svg = std::fs::read_to_string(base.with_extension("svg")).unwrap();
        let red = svg.matches(r##"fill="#FF0000""##).count();
        assert_eq!(red, 2, "one red bar per gap");
        assert!(base.with_extension("png").exists());
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn every_row_is_labelled_with_mission_pngs_names_and_marks_its_first_holder() {
        // Nine places, never all held at once: every row still drawn.
        let places: Vec<(usize, usize)> =
            (0..3).flat_map(|c| (0..3).map(move |s| (c, s))).collect();
        let mut t = Timeline::new(places.clone());
        t.update(10.0, &places[..4], |_| (GapCause::NoSpare, 0));
        t.update(50.0, &places[1..6], |_| (GapCause::NoSpare, 0));
        let c = t.report(100.0, vec![]);
        let labels = row_labels(&c);
        let names: Vec<String> = places.iter().map(|&(c, s)| place_name(c, s)).collect();
        assert_eq!(labels, names);
        assert_eq!(labels[0], "S11");
        assert_eq!(labels[5], "S23");
        assert_eq!(place_name(0, 9), "S1.10");
        assert_eq!(c.held[0].first_s, Some(10.0));
        assert_eq!(c.held[4].first_s, Some(50.0));
        assert_eq!(c.held[8].first_s, None);
        let dir = std::env::temp_dir().join(format!("fw-labels-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let base = dir.join("coverage");
        draw_timeline(&c, &base).unwrap();
        let svg = std::fs::read_to_string(base.with_extension("svg")).unwrap();
        for n in &names {
            assert_eq!(
                svg.matches(&format!(">\n{n}\n<")).count(),
                1,
                "{n} labelled once"
            );
        }
        // S11 was held from 10 s to 50 s, then empty: one red bar; S23
        // (held from 50 s to the end) none; S33 never held: grey only.
        assert_eq!(svg.matches(r##"fill="#FF0000""##).count(), 1);
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
