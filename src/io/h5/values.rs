//! Attribute and dataset values: what a file holds, typed, with their HDF5 conversions.

use super::*;

/// An attribute value. `Bool` is stored as a `u8` 0/1 (what h5py reads as a number), and a
/// `u8` attribute holding 0 or 1 reads back as `Bool`.
#[derive(Clone, Debug, PartialEq)]
pub enum Attr {
    Str(String),
    F64(f64),
    I64(i64),
    U64(u64),
    Bool(bool),
}

impl Attr {
    /// A short name of the type, for error messages.
    pub fn type_name(&self) -> &'static str {
        match self {
            Attr::Str(_) => "string",
            Attr::F64(_) => "f64",
            Attr::I64(_) => "i64",
            Attr::U64(_) => "u64",
            Attr::Bool(_) => "bool",
        }
    }

    pub(super) fn to_h5(&self) -> AttrValue {
        match self {
            Attr::Str(s) => AttrValue::VarLenString(s.clone()),
            Attr::F64(v) => AttrValue::F64(*v),
            Attr::I64(v) => AttrValue::I64(*v),
            Attr::U64(v) => AttrValue::U64(*v),
            Attr::Bool(b) => AttrValue::U8(u8::from(*b)),
        }
    }

    pub(super) fn from_h5(v: &AttrValue) -> Option<Attr> {
        Some(match v {
            AttrValue::F64(x) => Attr::F64(*x),
            AttrValue::F32(x) => Attr::F64(f64::from(*x)),
            AttrValue::I8(x) => Attr::I64(i64::from(*x)),
            AttrValue::I16(x) => Attr::I64(i64::from(*x)),
            AttrValue::I32(x) => Attr::I64(i64::from(*x)),
            AttrValue::I64(x) => Attr::I64(*x),
            AttrValue::U8(x) if *x <= 1 => Attr::Bool(*x == 1),
            AttrValue::U8(x) => Attr::U64(u64::from(*x)),
            AttrValue::U16(x) => Attr::U64(u64::from(*x)),
            AttrValue::U32(x) => Attr::U64(u64::from(*x)),
            AttrValue::U64(x) => Attr::U64(*x),
            other => Attr::Str(other.as_str()?.to_string()),
        })
    }
}

impl From<&str> for Attr {
    fn from(s: &str) -> Self {
        Attr::Str(s.to_string())
    }
}
impl From<String> for Attr {
    fn from(s: String) -> Self {
        Attr::Str(s)
    }
}
impl From<f64> for Attr {
    fn from(v: f64) -> Self {
        Attr::F64(v)
    }
}
impl From<i64> for Attr {
    fn from(v: i64) -> Self {
        Attr::I64(v)
    }
}
impl From<u64> for Attr {
    fn from(v: u64) -> Self {
        Attr::U64(v)
    }
}
impl From<usize> for Attr {
    fn from(v: usize) -> Self {
        Attr::U64(v as u64)
    }
}
impl From<bool> for Attr {
    fn from(v: bool) -> Self {
        Attr::Bool(v)
    }
}

/// The data of one 1-D dataset. Booleans are stored as `U8` 0/1 ([`Column::from_bools`]).
#[derive(Clone, Debug, PartialEq)]
pub enum Column {
    F64(Vec<f64>),
    I64(Vec<i64>),
    U64(Vec<u64>),
    U32(Vec<u32>),
    U8(Vec<u8>),
}

impl Column {
    pub fn from_bools(v: &[bool]) -> Column {
        Column::U8(v.iter().map(|&b| u8::from(b)).collect())
    }

    pub fn len(&self) -> usize {
        match self {
            Column::F64(v) => v.len(),
            Column::I64(v) => v.len(),
            Column::U64(v) => v.len(),
            Column::U32(v) => v.len(),
            Column::U8(v) => v.len(),
        }
    }

    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// The element type's name ("f64", "i64", "u64", "u32", "u8").
    pub fn dtype_name(&self) -> &'static str {
        match self {
            Column::F64(_) => "f64",
            Column::I64(_) => "i64",
            Column::U64(_) => "u64",
            Column::U32(_) => "u32",
            Column::U8(_) => "u8",
        }
    }

    /// The elements as little-endian bytes (what the file stores and the hash covers).
    pub fn le_bytes(&self) -> Vec<u8> {
        fn cat<const N: usize, T: Copy>(v: &[T], f: impl Fn(T) -> [u8; N]) -> Vec<u8> {
            let mut out = Vec::with_capacity(v.len() * N);
            for &x in v {
                out.extend_from_slice(&f(x));
            }
            out
        }
        match self {
            Column::F64(v) => cat(v, f64::to_le_bytes),
            Column::I64(v) => cat(v, i64::to_le_bytes),
            Column::U64(v) => cat(v, u64::to_le_bytes),
            Column::U32(v) => cat(v, u32::to_le_bytes),
            Column::U8(v) => v.clone(),
        }
    }

    pub(super) fn to_builder(&self, b: &mut DatasetBuilder) {
        match self {
            Column::F64(v) => b.with_f64_data(v),
            Column::I64(v) => b.with_i64_data(v),
            Column::U64(v) => b.with_u64_data(v),
            Column::U32(v) => b.with_u32_data(v),
            Column::U8(v) => b.with_u8_data(v),
        };
    }
}

impl From<Vec<f64>> for Column {
    fn from(v: Vec<f64>) -> Self {
        Column::F64(v)
    }
}
impl From<&[f64]> for Column {
    fn from(v: &[f64]) -> Self {
        Column::F64(v.to_vec())
    }
}
impl From<Vec<i64>> for Column {
    fn from(v: Vec<i64>) -> Self {
        Column::I64(v)
    }
}
impl From<Vec<u64>> for Column {
    fn from(v: Vec<u64>) -> Self {
        Column::U64(v)
    }
}
impl From<&[u64]> for Column {
    fn from(v: &[u64]) -> Self {
        Column::U64(v.to_vec())
    }
}
impl From<Vec<u32>> for Column {
    fn from(v: Vec<u32>) -> Self {
        Column::U32(v)
    }
}
impl From<&[u32]> for Column {
    fn from(v: &[u32]) -> Self {
        Column::U32(v.to_vec())
    }
}
impl From<Vec<u8>> for Column {
    fn from(v: Vec<u8>) -> Self {
        Column::U8(v)
    }
}
impl From<&[bool]> for Column {
    fn from(v: &[bool]) -> Self {
        Column::from_bools(v)
    }
}
