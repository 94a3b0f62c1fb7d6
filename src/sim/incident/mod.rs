//! Generated incidents: each seed draws a whole incident as a real one
//! comes, a mission in the roster format and its GeoJSON perimeter
//! (docs/simulation.md, "Generated incidents"):
//!
//! - the fire ([`fire`]): grown by the fire model from a random ignition
//!   under a random, shifting wind (0 to 10 m/s) to 0.5 to 60 km2 (drawn
//!   log-uniform), its front a few hundred to a few thousand vertices,
//!   around a random origin between latitudes -60 and 65 on ground 0 to
//!   3,000 m above sea level;
//! - the defects of real feeds ([`defects`]), each kind behind a switch;
//! - the fleet ([`fleet`]): staging areas, pads, leaders, batteries,
//!   coalitions and sectors, autopilots.
//!
//! The same seed gives the same incident (ChaCha8 generators seeded from
//! it, one per part and one per defect kind, so that switching a kind off
//! leaves the rest of the incident as it was). A campaign flies it from
//! memory ([`Incident::mission`]); [`Incident::write`] writes the two
//! files, which `firewatch simulate` and `firewatch run` fly as any other
//! mission: the same mission, step for step.

pub mod defects;
pub mod fire;
pub mod fleet;
mod writer;

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use rand::{RngExt, SeedableRng};
use serde::Serialize;

pub use defects::{Defect, Defects, Draw};

use crate::model::geometry::GeoOrigin;
use crate::model::mission::{Autopilot, MissionError, Perimeters};
use crate::model::Mission;

/// One generated incident.
#[derive(Debug, Clone)]
pub struct Incident {
    /// Its seed.
    pub seed: u64,
    /// The mission file's text.
    pub mission_toml: String,
    /// The perimeter file's text (GeoJSON).
    pub perimeter_geojson: String,
    /// What was drawn.
    pub figures: Figures,
}

/// An incident's key figures, as `campaign.json` records them.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Figures {
    /// The seed that draws it again.
    pub seed: u64,
    /// The fire's origin (its ignition), degrees.
    pub lat: f64,
    /// Longitude, degrees.
    pub lon: f64,
    /// The ground's height above sea level, metres.
    pub alt_m: f64,
    /// The wind at the ignition, m/s, and where from, degrees.
    pub wind_mps: f64,
    /// Compass direction the wind blew from at the ignition, degrees.
    pub wind_from_deg: f64,
    /// The grown fire's area, km2 (before the defects).
    pub area_km2: f64,
    /// Polygons in the perimeter file (every feature).
    pub polygons: usize,
    /// Features (reports) in it.
    pub features: usize,
    /// Positions in it (rings without their closing position).
    pub vertices: usize,
    /// The defects drawn, and how many of each.
    pub defects: BTreeMap<&'static str, usize>,
    /// Staging areas.
    pub staging_areas: usize,
    /// Their distances outside the perimeter, km.
    pub staging_km: Vec<f64>,
    /// `launch site` or the staging area the leaders stand at.
    pub leaders_at: String,
    /// Coalitions.
    pub coalitions: usize,
    /// Sectors per coalition.
    pub sectors: usize,
    /// Followers.
    pub followers: usize,
    /// Drones per autopilot, leaders.
    pub leader_autopilots: BTreeMap<&'static str, usize>,
    /// Drones per autopilot, followers.
    pub follower_autopilots: BTreeMap<&'static str, usize>,
    /// The mission's time on station, seconds.
    pub mission_time_s: f64,
}

/// Why an incident could not be written.
#[derive(Debug, thiserror::Error)]
pub enum IncidentError {
    /// A file could not be written.
    #[error("cannot write {}: {source}", path.display())]
    Write {
        /// The file.
        path: PathBuf,
        /// What the system said.
        source: std::io::Error,
    },
}

/// splitmix64 of the seed and a stream number.
fn stream(seed: u64, k: u64) -> rand::rngs::ChaCha8Rng {
    let mut z = seed ^ k.wrapping_mul(0xD6E8_FEB8_6659_FD93) ^ 0x9E37_79B9_7F4A_7C15;
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    rand::rngs::ChaCha8Rng::seed_from_u64(z ^ (z >> 31))
}

fn name(a: Autopilot) -> &'static str {
    match a {
        Autopilot::Arducopter => "arducopter",
        Autopilot::Arduplane => "arduplane",
        Autopilot::Px4 => "px4",
    }
}

impl Incident {
    /// The incident of `seed`, with the defects `defects` draws.
    pub fn generate(seed: u64, defects: &Defects) -> Incident {
        let mut rng = stream(seed, 0);
        let origin = GeoOrigin {
            lat: rng.random_range(-60.0..65.0),
            lon: rng.random_range(-179.0..179.0),
            alt_m: rng.random_range(0..=3000) as f64,
        };
        let area_m2 = rng.random_range(0.5e6f64.ln()..60e6f64.ln()).exp();
        // Log-uniform: most perimeters have several hundred vertices.
        let vertices = rng.random_range(300f64.ln()..2500f64.ln()).exp() as usize;
        let grown = fire::grow(&mut rng, area_m2, vertices);
        let mut fleet_rng = stream(seed, 1);
        let fleet = fleet::draw(&mut fleet_rng, &grown.zone.area, grown.zone.area_m2());
        let report = defects::apply(&grown.zone.area.0, &grown.earlier.area.0, defects, |k| {
            stream(seed, 100 + k as u64)
        });
        let perimeter_name = format!("incident-{seed}.geojson");
        let perimeter_geojson = writer::geojson(&report, &origin, seed);
        let count = |leader: bool| {
            let mut m = BTreeMap::new();
            for e in fleet.entries.iter().filter(|e| e.leader == leader) {
                *m.entry(name(e.autopilot)).or_insert(0) += 1;
            }
            m
        };
        let letter = |k: usize| (b'A' + k as u8) as char;
        let figures = Figures {
            seed,
            lat: origin.lat,
            lon: origin.lon,
            alt_m: origin.alt_m,
            wind_mps: grown.wind_mps,
            wind_from_deg: grown.wind_from_deg,
            area_km2: grown.zone.area_m2() / 1e6,
            polygons: report.features.iter().map(Vec::len).sum(),
            features: report.features.len(),
            vertices: report
                .features
                .iter()
                .flatten()
                .flat_map(|p| std::iter::once(p.exterior()).chain(p.interiors()))
                .map(|r| r.0.len().saturating_sub(1))
                .sum(),
            defects: report.applied.clone(),
            staging_areas: fleet.staging.len(),
            staging_km: fleet
                .staging
                .iter()
                .map(|s| (s.outside_m / 100.0).round() / 10.0)
                .collect(),
            leaders_at: match fleet.leader_site {
                fleet::LeaderSite::Own { .. } => "launch site".into(),
                fleet::LeaderSite::Staging(k) => format!("staging area {}", letter(k)),
            },
            coalitions: fleet.coalitions,
            sectors: fleet.sectors,
            followers: fleet.followers(),
            leader_autopilots: count(true),
            follower_autopilots: count(false),
            mission_time_s: fleet.mission_time_s,
        };
        let defects_text = if figures.defects.is_empty() {
            "none".to_owned()
        } else {
            figures
                .defects
                .iter()
                .map(|(k, n)| format!("{k} ({n})"))
                .collect::<Vec<_>>()
                .join(", ")
        };
        let mut header = format!(
            "A generated incident (seed {seed}): `firewatch simulate --write-incident {seed} DIR` writes it\n\
             again. The fire ({perimeter_name}): {:.2} km2 grown by the fire model in {} steps ({:.1} h)\n\
             from an ignition at {:.5}, {:.5} under a wind of {:.1} m/s from {:.0} degrees; {} polygons\n\
             in {} features, {} positions. Defects: {defects_text}.\n",
            figures.area_km2,
            grown.steps,
            grown.hours,
            origin.lat,
            origin.lon,
            grown.wind_mps,
            grown.wind_from_deg,
            figures.polygons,
            figures.features,
            figures.vertices,
        );
        for (k, s) in fleet.staging.iter().enumerate() {
            let (lat, lon) = origin.to_wgs84(s.at);
            header += &format!(
                "Staging area {}: {lat:.6}, {lon:.6}, {:.1} km outside the perimeter, pads {} m apart, {} a row.\n",
                letter(k),
                s.outside_m / 1000.0,
                s.spacing_m,
                s.per_row
            );
        }
        header += &format!(
            "Leaders: {} at {}; {} coalitions of {} sectors; {} followers.",
            figures
                .leader_autopilots
                .iter()
                .map(|(k, n)| format!("{n} {k}"))
                .collect::<Vec<_>>()
                .join(", "),
            figures.leaders_at,
            fleet.coalitions,
            fleet.sectors,
            figures.followers
        );
        let mission_toml = writer::mission(seed, &header, &perimeter_name, &fleet, &origin);
        Incident {
            seed,
            mission_toml,
            perimeter_geojson,
            figures,
        }
    }

    /// The mission file's name, `incident-SEED.toml`.
    pub fn file_name(&self) -> String {
        format!("incident-{}.toml", self.seed)
    }

    /// The perimeter file's name, `incident-SEED.geojson`.
    pub fn perimeter_name(&self) -> String {
        format!("incident-{}.geojson", self.seed)
    }

    /// The mission, its perimeter read from memory (errors name the
    /// files as [`Incident::write`] would write them).
    pub fn mission(&self) -> Result<Mission, MissionError> {
        Mission::parse_with(
            &self.mission_toml,
            Path::new(&self.file_name()),
            Perimeters::Given(&self.perimeter_geojson),
        )
    }

    /// Write `DIR/incident-SEED.toml` and its perimeter; the mission
    /// file's path.
    pub fn write(&self, dir: &Path) -> Result<PathBuf, IncidentError> {
        let put = |name: String, text: &str| {
            let path = dir.join(name);
            std::fs::create_dir_all(dir)
                .and_then(|_| std::fs::write(&path, text))
                .map_err(|source| IncidentError::Write {
                    path: path.clone(),
                    source,
                })?;
            Ok(path)
        };
        put(self.perimeter_name(), &self.perimeter_geojson)?;
        put(self.file_name(), &self.mission_toml)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_same_seed_draws_the_same_incident() {
        let a = Incident::generate(3, &Defects::all());
        let b = Incident::generate(3, &Defects::all());
        assert_eq!(a.mission_toml, b.mission_toml);
        assert_eq!(a.perimeter_geojson, b.perimeter_geojson);
        assert_ne!(
            a.mission_toml,
            Incident::generate(4, &Defects::all()).mission_toml
        );
    }
}
