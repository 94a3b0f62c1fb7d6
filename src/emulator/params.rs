//! An autopilot's parameter table: real names, real defaults, the MAVLink
//! type each travels as (PARAM_VALUE / PARAM_SET / PARAM_REQUEST_*).
//!
//! Each personality declares its table once with [`param_table!`]: the
//! rows (name, type, firmware default) and, for each row, a typed handle
//! [`Key`] named like the parameter. Code reads a parameter through its
//! key (`params.get(WPNAV_SPEED)`), so a name the table lacks does not
//! compile, and a key of one autopilot's table cannot read another's.
//! Names from the wire (PARAM_SET, PARAM_REQUEST_READ, `--param`) are
//! looked up with [`Params::find`], which says when a name is unknown.

use std::marker::PhantomData;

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

/// The MAVLink types of the tables' rows, by the names the tables use.
pub mod kind {
    use mavlink::dialects::ardupilotmega::MavParamType;
    /// ArduPilot's AP_Int8.
    pub const INT8: MavParamType = MavParamType::MAV_PARAM_TYPE_INT8;
    /// ArduPilot's AP_Int16.
    pub const INT16: MavParamType = MavParamType::MAV_PARAM_TYPE_INT16;
    /// ArduPilot's AP_Int32, PX4's int32 parameters.
    pub const INT32: MavParamType = MavParamType::MAV_PARAM_TYPE_INT32;
    /// ArduPilot's AP_Float, PX4's float parameters.
    pub const FLOAT: MavParamType = MavParamType::MAV_PARAM_TYPE_REAL32;
}

/// One row of a parameter table.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Def {
    /// Name, at most 16 characters.
    pub name: &'static str,
    /// The firmware's default.
    pub default: f32,
    /// MAVLink type.
    pub kind: MavParamType,
}

/// One autopilot's parameter table, as [`param_table!`] declares it.
pub trait Table: Sized + 'static {
    /// The rows, in index order.
    fn defs() -> &'static [Def];
    /// The rows' name keys, sorted, each with its row.
    fn sorted() -> &'static [(u128, u16)];
}

/// The parameter at row `index` of table `T`: made only by
/// [`param_table!`], so a key always names a row of its table.
pub struct Key<T> {
    index: u16,
    table: PhantomData<fn() -> T>,
}

impl<T> Key<T> {
    #[doc(hidden)]
    pub const fn at(index: u16) -> Key<T> {
        Key {
            index,
            table: PhantomData,
        }
    }

    /// The row.
    pub fn index(self) -> usize {
        self.index as usize
    }
}

impl<T> Clone for Key<T> {
    fn clone(&self) -> Self {
        *self
    }
}

impl<T> Copy for Key<T> {}

impl<T> PartialEq for Key<T> {
    fn eq(&self, other: &Self) -> bool {
        self.index == other.index
    }
}

impl<T> std::fmt::Debug for Key<T> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "Key({})", self.index)
    }
}

/// Declare a parameter table: the unit struct `$table` implementing
/// [`Table`], and one [`Key`] constant per row, named like the parameter:
///
/// ```ignore
/// param_table! {
///     /// ArduCopter's parameters.
///     Copter {
///         WPNAV_SPEED: FLOAT = 1000.0,
///         RTL_ALT: INT32 = 1500,
///     }
/// }
/// ```
///
/// A name given twice does not compile. Use it once per module.
macro_rules! param_table {
    ($(#[$meta:meta])* $table:ident { $($name:ident : $kind:ident = $default:expr),* $(,)? }) => {
        $(#[$meta])*
        #[derive(Debug, Clone, Copy, PartialEq, Eq)]
        pub struct $table;

        #[allow(non_camel_case_types, clippy::upper_case_acronyms)]
        #[repr(u16)]
        enum Row { $($name),* }

        impl $crate::emulator::params::Table for $table {
            fn defs() -> &'static [$crate::emulator::params::Def] {
                const DEFS: &[$crate::emulator::params::Def] = &[$(
                    $crate::emulator::params::Def {
                        name: stringify!($name),
                        default: $default as f32,
                        kind: $crate::emulator::params::kind::$kind,
                    }
                ),*];
                DEFS
            }
            fn sorted() -> &'static [(u128, u16)] {
                static SORTED: std::sync::OnceLock<Vec<(u128, u16)>> = std::sync::OnceLock::new();
                SORTED.get_or_init(|| $crate::emulator::params::sorted_keys(Self::defs()))
            }
        }

        $(
            #[doc = concat!("`", stringify!($name), "`.")]
            pub const $name: $crate::emulator::params::Key<$table> =
                $crate::emulator::params::Key::at(Row::$name as u16);
        )*
    };
}

pub(crate) use param_table;

/// The AC_Fence parameters every ArduPilot vehicle has, for the fence code
/// ArduCopter and ArduPlane share.
pub trait ArduPilotFence: Table {
    /// FENCE_TYPE.
    const FENCE_TYPE: Key<Self>;
    /// FENCE_ALT_MAX.
    const FENCE_ALT_MAX: Key<Self>;
    /// FENCE_RADIUS.
    const FENCE_RADIUS: Key<Self>;
    /// FENCE_OPTIONS.
    const FENCE_OPTIONS: Key<Self>;
}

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

#[doc(hidden)]
pub fn sorted_keys(defs: &[Def]) -> Vec<(u128, u16)> {
    let mut keys: Vec<(u128, u16)> = defs
        .iter()
        .enumerate()
        .map(|(i, d)| {
            let k = key(d.name).expect("parameter names have at most 16 characters");
            (k, i as u16)
        })
        .collect();
    keys.sort_unstable();
    keys
}

/// One parameter as it stands.
#[derive(Debug, Clone, PartialEq)]
pub struct Param {
    /// Name, at most 16 characters.
    pub name: &'static str,
    /// Value.
    pub value: f32,
    /// MAVLink type.
    pub kind: MavParamType,
}

/// The values of table `T`'s parameters, in index order.
pub struct Params<T: Table> {
    values: Vec<f32>,
    table: PhantomData<fn() -> T>,
}

impl<T: Table> Clone for Params<T> {
    fn clone(&self) -> Self {
        Params {
            values: self.values.clone(),
            table: PhantomData,
        }
    }
}

impl<T: Table> std::fmt::Debug for Params<T> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Params")
            .field("count", &self.values.len())
            .finish()
    }
}

impl<T: Table> Default for Params<T> {
    fn default() -> Self {
        Self::new()
    }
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

impl<T: Table> Params<T> {
    /// Every parameter at its firmware default.
    pub fn new() -> Params<T> {
        Params {
            values: T::defs().iter().map(|d| d.default).collect(),
            table: PhantomData,
        }
    }

    /// Number of parameters.
    pub fn len(&self) -> usize {
        self.values.len()
    }

    /// True when empty.
    pub fn is_empty(&self) -> bool {
        self.values.is_empty()
    }

    /// Value of the parameter `k`.
    pub fn get(&self, k: Key<T>) -> f32 {
        self.values[k.index()]
    }

    /// Set the parameter `k` as the autopilot itself does (stored as its
    /// type stores it); a non-finite value is ignored.
    pub fn put(&mut self, k: Key<T>, value: f32) {
        let i = k.index();
        if value.is_finite() {
            self.values[i] = stored(T::defs()[i].kind, value);
        }
    }

    /// Index of `name`; `None` when the autopilot has no such parameter.
    pub fn find(&self, name: &str) -> Option<usize> {
        let k = key(name)?;
        let sorted = T::sorted();
        let at = sorted.binary_search_by_key(&k, |&(x, _)| x).ok()?;
        Some(sorted[at].1 as usize)
    }

    /// Value of `name`; `None` when the autopilot has no such parameter.
    pub fn value_of(&self, name: &str) -> Option<f32> {
        self.find(name).map(|i| self.values[i])
    }

    /// Parameter at `index`.
    pub fn at(&self, index: usize) -> Option<Param> {
        let d = T::defs().get(index)?;
        Some(Param {
            name: d.name,
            value: self.values[index],
            kind: d.kind,
        })
    }

    /// PARAM_VALUE for the parameter at `index`.
    pub fn value_msg(&self, index: usize, enc: Encoding) -> Option<MavMessage> {
        let p = self.at(index)?;
        let param_value = match (enc, p.kind) {
            (Encoding::CCast, _) | (_, MavParamType::MAV_PARAM_TYPE_REAL32) => p.value,
            (Encoding::Bytewise, _) => f32::from_bits(p.value as i32 as u32),
        };
        Some(MavMessage::PARAM_VALUE(apm::PARAM_VALUE_DATA {
            param_value,
            param_count: self.values.len() as u16,
            param_index: index as u16,
            param_id: p.name.into(),
            param_type: p.kind,
        }))
    }

    /// The value a PARAM_SET carries for `name`, decoded per `enc`.
    pub fn decode(&self, name: &str, wire: f32, enc: Encoding) -> f32 {
        match (enc, self.find(name).map(|i| T::defs()[i].kind)) {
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
        self.values[i] = stored(T::defs()[i].kind, value);
        Ok(i)
    }

    /// Load a SITL defaults file's text (`NAME VALUE` lines, `#` comments,
    /// commas or tabs as separators), as `--defaults` does; the names it
    /// holds that the table lacks, which the autopilot ignores too
    /// (`AP_Param::load_defaults_file` skips them).
    pub fn load_defaults(&mut self, text: &str) -> Vec<String> {
        let mut unknown = Vec::new();
        for line in text.lines() {
            let line = line.split('#').next().unwrap_or("");
            let mut f = line.split(|c: char| c.is_whitespace() || c == ',');
            let mut f = f.by_ref().filter(|s| !s.is_empty());
            let (Some(name), Some(value)) = (f.next(), f.next()) else {
                continue;
            };
            let Ok(v) = value.parse::<f32>() else {
                unknown.push(name.to_owned());
                continue;
            };
            if self.set(name, v).is_err() {
                unknown.push(name.to_owned());
            }
        }
        unknown
    }
}

/// `value` as a parameter of type `kind` holds it.
fn stored(kind: MavParamType, value: f32) -> f32 {
    match kind {
        MavParamType::MAV_PARAM_TYPE_REAL32 => value,
        _ => value.round(),
    }
}

/// What a message of the parameter protocol asks of the table.
#[derive(Debug, Clone, PartialEq)]
pub enum ParamRequest {
    /// PARAM_REQUEST_LIST: every parameter.
    List,
    /// PARAM_REQUEST_READ of an existing parameter, by index.
    Read(usize),
    /// PARAM_REQUEST_READ of a parameter that does not exist: its name, or
    /// its index when it asked by index.
    ReadUnknown(String, i16),
    /// PARAM_SET, its value decoded.
    Set {
        /// Parameter name.
        name: String,
        /// Value as the autopilot stores it.
        value: f32,
        /// The type the sender said the parameter has.
        wire_kind: MavParamType,
    },
}

impl<T: Table> Params<T> {
    /// The parameter request in `msg` for system `sysid` (or every system),
    /// values decoded per `enc`; `None` for any other message or system.
    pub fn request(&self, msg: &MavMessage, sysid: u8, enc: Encoding) -> Option<ParamRequest> {
        let mine = |t: u8| t == sysid || t == 0;
        match msg {
            MavMessage::PARAM_REQUEST_LIST(p) if mine(p.target_system) => Some(ParamRequest::List),
            MavMessage::PARAM_REQUEST_READ(p) if mine(p.target_system) => {
                let name = param_name(&p.param_id);
                let i = if p.param_index >= 0 {
                    Some(p.param_index as usize)
                } else {
                    self.find(&name)
                };
                Some(match i.filter(|i| *i < self.len()) {
                    Some(i) => ParamRequest::Read(i),
                    None => ParamRequest::ReadUnknown(name, p.param_index),
                })
            }
            MavMessage::PARAM_SET(p) if mine(p.target_system) => {
                let name = param_name(&p.param_id);
                let value = self.decode(&name, p.param_value, enc);
                Some(ParamRequest::Set {
                    name,
                    value,
                    wire_kind: p.param_type,
                })
            }
            _ => None,
        }
    }
}

impl ParamRequest {
    /// Carry it out as ArduPilot does (`GCS_MAVLINK::handle_param_set`,
    /// `param_io_timer`): `set` applies a PARAM_SET (its side effects
    /// included) and gives the parameter's index, or `None` when refused;
    /// a PARAM_SET or PARAM_REQUEST_READ of a parameter that does not
    /// exist is not answered. The indices to answer with PARAM_VALUE.
    pub fn serve(self, params: usize, set: impl FnOnce(&str, f32) -> Option<usize>) -> Vec<usize> {
        match self {
            ParamRequest::List => (0..params).collect(),
            ParamRequest::Read(i) => vec![i],
            ParamRequest::ReadUnknown(..) => Vec::new(),
            ParamRequest::Set { name, value, .. } => set(&name, value).into_iter().collect(),
        }
    }
}

/// A table's check against what its SITL loads and its scripts set: the
/// defaults file loads with no unknown name, every name of `names` is a
/// parameter, and every parameter is found under its own name of at most
/// 16 characters (MAVLink's `param_id`). The loaded parameters, for more.
#[cfg(test)]
pub(crate) fn check_table<T: Table>(defaults: &str, names: &[&str]) -> Params<T> {
    let mut p = Params::<T>::new();
    assert_eq!(p.load_defaults(defaults), Vec::<String>::new());
    for name in names {
        assert!(p.find(name).is_some(), "{name}");
    }
    for d in T::defs() {
        assert!(d.name.len() <= 16, "{}", d.name);
        assert_eq!(p.find(d.name).map(|i| T::defs()[i].name), Some(d.name));
    }
    p
}

#[cfg(test)]
mod tests {
    use super::*;

    mod table {
        super::super::param_table! {
            /// A test table.
            Test {
                FENCE: FLOAT = 1.0,
                FENCE_ALT_MAX: FLOAT = 2.0,
                ABCDEFGHIJKLMNOP: INT8 = 3,
            }
        }
    }
    use table::*;

    #[test]
    fn names_are_found_whole_and_only_whole() {
        let p = Params::<Test>::new();
        assert_eq!(p.find("FENCE_ALT_MAX"), Some(1));
        assert_eq!(p.get(ABCDEFGHIJKLMNOP), 3.0);
        assert_eq!(p.get(FENCE), 1.0);
        assert_eq!(p.value_of("FENCE"), Some(1.0));
        assert_eq!(p.find("FENCE_ALT"), None);
        assert_eq!(p.value_of("FENCE_ALT"), None);
        assert_eq!(p.find("ABCDEFGHIJKLMNOPQ"), None);
        assert_eq!(p.find(""), None);
    }

    #[test]
    fn integers_are_stored_rounded_and_non_finite_values_refused() {
        let mut p = Params::<Test>::new();
        assert_eq!(p.set("ABCDEFGHIJKLMNOP", 4.6), Ok(2));
        assert_eq!(p.get(ABCDEFGHIJKLMNOP), 5.0);
        assert_eq!(
            p.set("FENCE", f32::NAN),
            Err(ParamError::NotFinite("FENCE".into()))
        );
        assert_eq!(p.set("NONE", 1.0), Err(ParamError::Unknown("NONE".into())));
        p.put(FENCE_ALT_MAX, 7.5);
        assert_eq!(p.get(FENCE_ALT_MAX), 7.5);
    }

    #[test]
    fn a_defaults_file_sets_what_it_names_and_reports_the_rest() {
        let mut p = Params::<Test>::new();
        let unknown = p.load_defaults("# comment\nFENCE\t5\nNOPE 1\nFENCE_ALT_MAX,6.5 # x\n\n");
        assert_eq!(unknown, vec!["NOPE".to_owned()]);
        assert_eq!((p.get(FENCE), p.get(FENCE_ALT_MAX)), (5.0, 6.5));
    }
}
