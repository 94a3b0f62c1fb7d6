//! An autopilot's parameter table: real names, real units, the MAVLink type
//! each travels as (PARAM_VALUE / PARAM_SET / PARAM_REQUEST_*).

use mavlink::dialects::ardupilotmega::{self as apm, MavMessage, MavParamType};

/// How an integer parameter travels in PARAM_VALUE's float field.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Encoding {
    /// As a float with the integer's value (ArduPilot).
    CCast,
    /// The integer's bytes in the float's bytes (PX4, PARAM_ENCODE_BYTEWISE).
    Bytewise,
}

/// A parameter name from its fixed-size, NUL-padded MAVLink field.
pub fn param_name(id: &mavlink::types::CharArray<16>) -> String {
    id.to_str().unwrap_or("").trim_end_matches('\0').to_owned()
}

/// One parameter.
#[derive(Debug, Clone, PartialEq)]
pub struct Param {
    /// Name, at most 16 characters.
    pub name: &'static str,
    /// Value.
    pub value: f32,
    /// MAVLink type.
    pub kind: MavParamType,
}

/// The table, in index order, and its names' keys ([`key`]) sorted, each
/// with its index: a lookup is a binary search over integers (the vehicles
/// look up their fence and speed parameters at every physics tick).
#[derive(Debug, Clone, Default)]
pub struct Params(Vec<Param>, Vec<(u128, usize)>);

/// A parameter name of at most 16 bytes as one integer, zero-padded (as
/// PARAM_VALUE's `param_id`); longer names have none.
fn key(name: &str) -> Option<u128> {
    let b = name.as_bytes();
    (b.len() <= 16).then(|| {
        let mut k = [0u8; 16];
        k[..b.len()].copy_from_slice(b);
        u128::from_le_bytes(k)
    })
}

/// Why PARAM_SET was refused.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ParamError {
    /// No such parameter.
    #[error("unknown parameter {0}")]
    Unknown(String),
    /// NaN or infinite value.
    #[error("parameter {0} cannot be set to a non-finite value")]
    NotFinite(String),
}

impl Params {
    /// From `(name, value, type)` rows.
    pub fn new(rows: &[(&'static str, f32, MavParamType)]) -> Params {
        let mut keys: Vec<(u128, usize)> = rows
            .iter()
            .enumerate()
            .map(|(i, (name, ..))| {
                let k = key(name).expect("parameter names have at most 16 characters");
                (k, i)
            })
            .collect();
        keys.sort_unstable();
        // A name given twice is found at its first row.
        keys.dedup_by_key(|e| e.0);
        let params = rows
            .iter()
            .map(|(name, value, kind)| Param {
                name,
                value: *value,
                kind: *kind,
            })
            .collect();
        Params(params, keys)
    }

    /// Number of parameters.
    pub fn len(&self) -> usize {
        self.0.len()
    }

    /// True when empty.
    pub fn is_empty(&self) -> bool {
        self.0.is_empty()
    }

    /// Value of `name` (0 when unknown).
    pub fn get(&self, name: &str) -> f32 {
        self.find(name).map(|i| self.0[i].value).unwrap_or(0.0)
    }

    /// Index of `name`.
    pub fn find(&self, name: &str) -> Option<usize> {
        let k = key(name)?;
        let at = self.1.binary_search_by_key(&k, |&(x, _)| x).ok()?;
        Some(self.1[at].1)
    }

    /// Parameter at `index`.
    pub fn at(&self, index: usize) -> Option<&Param> {
        self.0.get(index)
    }

    /// PARAM_VALUE for the parameter at `index`.
    pub fn value_msg(&self, index: usize, enc: Encoding) -> Option<MavMessage> {
        let p = self.0.get(index)?;
        let param_value = match (enc, p.kind) {
            (Encoding::CCast, _) | (_, MavParamType::MAV_PARAM_TYPE_REAL32) => p.value,
            (Encoding::Bytewise, _) => f32::from_bits(p.value as i32 as u32),
        };
        Some(MavMessage::PARAM_VALUE(apm::PARAM_VALUE_DATA {
            param_value,
            param_count: self.0.len() as u16,
            param_index: index as u16,
            param_id: p.name.into(),
            param_type: p.kind,
        }))
    }

    /// The value a PARAM_SET carries for `name`, decoded per `enc`.
    pub fn decode(&self, name: &str, wire: f32, enc: Encoding) -> f32 {
        match (enc, self.find(name).map(|i| self.0[i].kind)) {
            (Encoding::Bytewise, Some(k)) if k != MavParamType::MAV_PARAM_TYPE_REAL32 => {
                wire.to_bits() as i32 as f32
            }
            _ => wire,
        }
    }

    /// Set `name`; integer types are rounded as the autopilot stores them.
    pub fn set(&mut self, name: &str, value: f32) -> Result<usize, ParamError> {
        if !value.is_finite() {
            return Err(ParamError::NotFinite(name.to_owned()));
        }
        let i = self
            .find(name)
            .ok_or_else(|| ParamError::Unknown(name.to_owned()))?;
        let p = &mut self.0[i];
        p.value = match p.kind {
            MavParamType::MAV_PARAM_TYPE_REAL32 => value,
            _ => value.round(),
        };
        Ok(i)
    }
}

/// What a message of the parameter protocol asks of the table.
#[derive(Debug, Clone, PartialEq)]
pub enum ParamRequest {
    /// PARAM_REQUEST_LIST: every parameter.
    List,
    /// PARAM_REQUEST_READ of an existing parameter, by index.
    Read(usize),
    /// PARAM_SET, its value decoded.
    Set {
        /// Parameter name.
        name: String,
        /// Value as the autopilot stores it.
        value: f32,
    },
}

impl Params {
    /// The parameter request in `msg` for system `sysid` (or every system),
    /// values decoded per `enc`; `None` for any other message or system,
    /// and for a read of a parameter that does not exist (the autopilots
    /// answer nothing then).
    pub fn request(&self, msg: &MavMessage, sysid: u8, enc: Encoding) -> Option<ParamRequest> {
        let mine = |t: u8| t == sysid || t == 0;
        match msg {
            MavMessage::PARAM_REQUEST_LIST(p) if mine(p.target_system) => Some(ParamRequest::List),
            MavMessage::PARAM_REQUEST_READ(p) if mine(p.target_system) => {
                let i = if p.param_index >= 0 {
                    Some(p.param_index as usize)
                } else {
                    self.find(&param_name(&p.param_id))
                };
                i.filter(|i| *i < self.len()).map(ParamRequest::Read)
            }
            MavMessage::PARAM_SET(p) if mine(p.target_system) => {
                let name = param_name(&p.param_id);
                let value = self.decode(&name, p.param_value, enc);
                Some(ParamRequest::Set { name, value })
            }
            _ => None,
        }
    }
}

impl ParamRequest {
    /// Carry it out: `set` applies a PARAM_SET as the autopilot does (its
    /// side effects included) and gives the parameter's index, or `None`
    /// when refused (no answer then). The indices to answer with PARAM_VALUE.
    pub fn serve(self, params: usize, set: impl FnOnce(&str, f32) -> Option<usize>) -> Vec<usize> {
        match self {
            ParamRequest::List => (0..params).collect(),
            ParamRequest::Read(i) => vec![i],
            ParamRequest::Set { name, value } => set(&name, value).into_iter().collect(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_are_found_whole_and_only_whole() {
        let t = MavParamType::MAV_PARAM_TYPE_REAL32;
        let p = Params::new(&[
            ("FENCE", 1.0, t),
            ("FENCE_ALT_MAX", 2.0, t),
            ("ABCDEFGHIJKLMNOP", 3.0, t),
        ]);
        assert_eq!(p.find("FENCE_ALT_MAX"), Some(1));
        assert_eq!(p.get("ABCDEFGHIJKLMNOP"), 3.0);
        assert_eq!(p.get("FENCE"), 1.0);
        assert_eq!(p.find("FENCE_ALT"), None);
        assert_eq!(p.find("ABCDEFGHIJKLMNOPQ"), None);
        assert_eq!(p.find(""), None);
    }
}
