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

/// The table, in index order.
#[derive(Debug, Clone, Default)]
pub struct Params(Vec<Param>);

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
        Params(
            rows.iter()
                .map(|(name, value, kind)| Param {
                    name,
                    value: *value,
                    kind: *kind,
                })
                .collect(),
        )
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
        self.0.iter().position(|p| p.name == name)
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
