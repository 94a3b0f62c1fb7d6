//! The coverage timeline: one row per place (a coalition's sector), time
//! across; green while an orbiting follower held it after the first full
//! coverage, red in every gap, grey before the first full coverage.

use std::path::Path;

use plotters::coord::Shift;
use plotters::prelude::*;

use super::{register_fonts, DrawError};
use crate::fleet::coverage::CoverageReport;

/// Colour of a gap.
pub const GAP: RGBColor = RED;
/// Colour of a place held.
pub const HELD: RGBColor = RGBColor(60, 160, 80);

/// Draw `c` to `<base>.png` and `<base>.svg`.
pub fn draw_timeline(c: &CoverageReport, base: &Path) -> Result<(), DrawError> {
    register_fonts();
    let rows = c.places.len().max(1) as u32;
    let size = (900, 90 + 26 * rows);
    png_and_svg!(base, size, |root| render(root, c))
}

type DrawResult<DB> = Result<(), DrawingAreaErrorKind<<DB as DrawingBackend>::ErrorType>>;

fn render<DB: DrawingBackend>(root: &DrawingArea<DB, Shift>, c: &CoverageReport) -> DrawResult<DB> {
    root.fill(&WHITE)?;
    let title = match c.from_s {
        Some(from) => format!(
            "coverage from {from:.0} s to {:.0} s: {:.2} % time-weighted, {} gaps, longest {:.0} s",
            c.to_s,
            c.time_weighted * 100.0,
            c.gaps.len(),
            c.longest_gap_s
        ),
        None => "full coverage never reached".to_owned(),
    };
    let rows = c.places.len();
    let end = c.to_s.max(1.0);
    let mut chart = ChartBuilder::on(root)
        .caption(title, ("sans-serif", 16))
        .margin(10)
        .x_label_area_size(30)
        .y_label_area_size(60)
        .build_cartesian_2d(0.0..end, 0.0..rows.max(1) as f64)?;
    let labels: Vec<String> = c
        .places
        .iter()
        .map(|p| format!("c{} s{}", p.coalition, p.sector))
        .collect();
    chart
        .configure_mesh()
        .disable_y_mesh()
        .x_desc("simulated time, s")
        .y_labels(rows.max(1))
        .y_label_formatter(&|y| {
            let i = y.floor() as usize;
            labels.get(i).cloned().unwrap_or_default()
        })
        .draw()?;
    let Some(from) = c.from_s else {
        return Ok(());
    };
    let row = |i: usize| (i as f64 + 0.15, i as f64 + 0.85);
    let mut bars = Vec::new();
    for (i, p) in c.places.iter().enumerate() {
        let (y0, y1) = row(i);
        bars.push(Rectangle::new(
            [(0.0, y0), (from, y1)],
            RGBColor(210, 210, 210).filled(),
        ));
        bars.push(Rectangle::new([(from, y0), (c.to_s, y1)], HELD.filled()));
        for g in c
            .gaps
            .iter()
            .filter(|g| g.coalition == p.coalition && g.sector == p.sector)
        {
            bars.push(Rectangle::new([(g.from_s, y0), (g.to_s, y1)], GAP.filled()));
        }
    }
    chart.draw_series(bars)?;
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
}
