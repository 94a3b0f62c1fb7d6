//! Pictures (PNG and SVG), GeoJSON and JSON results.

pub mod fig4;
