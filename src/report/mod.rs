//! Pictures (PNG and SVG), GeoJSON and JSON results. Everything here reads
//! results of the core and writes files; nothing feeds back into the core.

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
