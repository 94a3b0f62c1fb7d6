//! Where a mission's parts come from and where a field stands in its text:
//! the fire perimeter it names, read from its file or given in memory
//! ([`Perimeters`]); line and column of a byte offset, of a dotted field,
//! and the field at a line.

use std::path::Path;

use crate::model::perimeter::{self, PerimeterError};

/// Where `[fire] perimeter` is read from.
#[derive(Debug, Clone, Copy)]
pub enum Perimeters<'a> {
    /// The file it names, relative to the mission file.
    Files,
    /// This GeoJSON text, whatever file it names (a generated incident's
    /// perimeter, never written to disk); the named file, relative to
    /// the mission file, still names it in errors.
    Given(&'a str),
}

impl Perimeters<'_> {
    /// The perimeter `file` names in the mission at `mission` (`file`
    /// relative to the mission's directory).
    pub(super) fn read(
        &self,
        mission: &Path,
        file: &Path,
    ) -> Result<perimeter::Perimeter, PerimeterError> {
        let path = mission.parent().unwrap_or(Path::new("")).join(file);
        match self {
            Perimeters::Files => perimeter::load_with_repairs(&path),
            Perimeters::Given(text) => perimeter::parse_with_repairs(text, &path),
        }
    }
}

/// 1-based line and column of a byte offset.
pub(super) fn line_col(text: &str, offset: usize) -> (usize, usize) {
    let before = &text[..offset.min(text.len())];
    let line = before.matches('\n').count() + 1;
    let column = before.len() - before.rfind('\n').map(|i| i + 1).unwrap_or(0) + 1;
    (line, column)
}

/// Line and column of a dotted field (`table.key`) in the source; the table's
/// header line (or 0) when the key is absent. `table[n].key` is the key in
/// the n-th (from 0) `[[table]]` entry of an array of tables.
pub(super) fn locate(text: &str, field: &str) -> (usize, usize) {
    if let Some((array, rest)) = field.split_once('[') {
        if let Some((n, key)) = rest.split_once(']') {
            if let Ok(n) = n.parse::<usize>() {
                return locate_entry(text, array, n, key.trim_start_matches('.'));
            }
        }
    }
    let (table, key) = field.rsplit_once('.').unwrap_or(("", field));
    let mut current = String::new();
    let mut table_line = (0, 0);
    for (i, raw) in text.lines().enumerate() {
        let line = raw.trim_start();
        let indent = raw.len() - line.len();
        if let Some(h) = line.strip_prefix('[') {
            current = header(h);
            if current == table && table_line.0 == 0 {
                table_line = (i + 1, indent + 1);
            }
            continue;
        }
        let on_table = current == table || current.starts_with(&format!("{table}."));
        if on_table && key_of(line) == Some(key) {
            return (i + 1, indent + 1);
        }
    }
    table_line
}

fn locate_entry(text: &str, array: &str, n: usize, key: &str) -> (usize, usize) {
    let mut seen = 0;
    let mut entry = None;
    for (i, raw) in text.lines().enumerate() {
        let line = raw.trim_start();
        let indent = raw.len() - line.len();
        if let Some(h) = line.strip_prefix("[[") {
            if entry.is_some() {
                break;
            }
            if header(h) == array {
                if seen == n {
                    entry = Some((i + 1, indent + 1));
                }
                seen += 1;
            }
            continue;
        }
        if line.starts_with('[') && entry.is_some() {
            break;
        }
        // `emulated.battery_pct` is on the line of `emulated = { .. }`
        // (an inline table) or of a dotted key.
        let first = key.split('.').next().unwrap_or(key);
        if entry.is_some()
            && !key.is_empty()
            && matches!(key_of(line), Some(k) if k == key || k == first)
        {
            return (i + 1, indent + 1);
        }
    }
    entry.unwrap_or((0, 0))
}

/// The dotted field whose key is on `line` (1-based), if any.
pub(super) fn field_at(text: &str, line: usize) -> Option<String> {
    let mut current = String::new();
    for (i, raw) in text.lines().enumerate() {
        let l = raw.trim_start();
        if let Some(h) = l.strip_prefix('[') {
            current = header(h);
        } else if i + 1 == line {
            let key = key_of(l)?;
            return Some(if current.is_empty() {
                key.to_owned()
            } else {
                format!("{current}.{key}")
            });
        }
        if i + 1 >= line {
            break;
        }
    }
    None
}

fn header(h: &str) -> String {
    h.trim_start_matches('[')
        .split(']')
        .next()
        .unwrap_or("")
        .trim()
        .to_owned()
}

fn key_of(line: &str) -> Option<&str> {
    let (k, _) = line.split_once('=')?;
    let k = k.trim();
    (!k.is_empty() && !k.starts_with('#')).then_some(k)
}
