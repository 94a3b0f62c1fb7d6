//! Pictures (PNG and SVG), GeoJSON and JSON results. Everything here reads
//! results of the core and writes files; nothing feeds back into the core.

/// Render one picture to `<base>.png` and `<base>.svg` of `size` pixels:
/// `$render` is called with each backend's root drawing area.
macro_rules! png_and_svg {
    ($base:expr, $size:expr, $render:expr) => {{
        let png = $base.with_extension("png");
        {
            let root = plotters::prelude::BitMapBackend::new(&png, $size).into_drawing_area();
            $render(&root).map_err(|e| $crate::report::DrawError::at(&png, e))?;
            root.present()
                .map_err(|e| $crate::report::DrawError::at(&png, e))?;
        }
        let svg = $base.with_extension("svg");
        {
            let root = plotters::prelude::SVGBackend::new(&svg, $size).into_drawing_area();
            $render(&root).map_err(|e| $crate::report::DrawError::at(&svg, e))?;
            root.present()
                .map_err(|e| $crate::report::DrawError::at(&svg, e))?;
        }
        Ok(())
    }};
}

pub mod coverage;
pub mod fig3;
pub mod fig4;
pub mod geojson;

use std::sync::Once;

/// Register the embedded DejaVu Sans as the `sans-serif` font of the PNG
/// backend, so pictures carry text on machines without system fonts.
pub fn register_fonts() {
    static ONCE: Once = Once::new();
    ONCE.call_once(|| {
        // A font that fails to parse only costs the labels; never fatal.
        if plotters::style::register_font(
            "sans-serif",
            plotters::style::FontStyle::Normal,
            dejavu::sans::regular(),
        )
        .is_err()
        {
            tracing::warn!("embedded font did not load; pictures will have no text");
        }
    });
}

/// Why a picture could not be written.
#[derive(Debug, thiserror::Error)]
#[error("cannot draw {path}: {reason}")]
pub struct DrawError {
    /// The file.
    pub path: String,
    /// What the backend said.
    pub reason: String,
}

impl DrawError {
    fn at(path: &std::path::Path, e: impl std::fmt::Display) -> DrawError {
        DrawError {
            path: path.display().to_string(),
            reason: e.to_string(),
        }
    }
}
