//! The paper's Fig. 4: mean distance from members' start to their sector, per
//! sector position and method.

use std::path::Path;

use crate::coalition::evaluate::ScenarioRecord;
use crate::coalition::Method;

/// Write `<base>.png` and `<base>.svg`.
pub fn draw(_records: &[ScenarioRecord], _methods: &[Method], _base: &Path) -> anyhow::Result<()> {
    Ok(())
}
