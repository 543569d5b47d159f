//! JSON whose every number is finite. `serde_json` writes NaN and ±∞ as `null`, which a reader
//! cannot tell from a missing value; [`to_string`] and [`to_string_pretty`] refuse them instead
//! and name the field (`xdot[36]`, `worst_stances[0].slip_mm`).
use serde::ser::{self, Serialize};
use std::fmt::{self, Display};

/// A number that is not finite, and where it is.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("`{field}` is {value}, not a finite number")]
pub struct NonFinite {
    /// Path of the field: keys joined by `.`, indices in brackets (`feet[2][0]`); empty for a
    /// bare number.
    pub field: String,
    /// The value (NaN or ±∞).
    pub value: f64,
}

/// Why a value was not written as JSON.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// A number is NaN or infinite.
    #[error(transparent)]
    NonFinite(#[from] NonFinite),
    /// `serde_json` refused the value (e.g. a map with non-string keys).
    #[error("cannot encode JSON: {0}")]
    Encode(#[from] serde_json::Error),
}

/// The first non-finite number in `value`, in serialisation order.
pub fn check<T: Serialize + ?Sized>(value: &T) -> Result<(), NonFinite> {
    let mut path = String::new();
    match value.serialize(&mut Walker { path: &mut path }) {
        Ok(()) | Err(WalkError::Other(_)) => Ok(()),
        Err(WalkError::NonFinite(e)) => Err(e),
    }
}

/// `value` as compact JSON, if every number in it is finite.
///
/// # Errors
/// [`Error::NonFinite`] naming the first field that is NaN or ±∞; [`Error::Encode`] as
/// `serde_json::to_string`.
pub fn to_string<T: Serialize + ?Sized>(value: &T) -> Result<String, Error> {
    check(value)?;
    Ok(serde_json::to_string(value)?)
}

/// `value` as indented JSON, if every number in it is finite.
///
/// # Errors
/// As [`to_string`].
pub fn to_string_pretty<T: Serialize + ?Sized>(value: &T) -> Result<String, Error> {
    check(value)?;
    Ok(serde_json::to_string_pretty(value)?)
}

#[derive(Debug)]
enum WalkError {
    NonFinite(NonFinite),
    /// A `Serialize` impl's own error: not ours to judge (`serde_json` reports it).
    Other(String),
}

impl Display for WalkError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            WalkError::NonFinite(e) => e.fmt(f),
            WalkError::Other(m) => f.write_str(m),
        }
    }
}

impl std::error::Error for WalkError {}

impl ser::Error for WalkError {
    fn custom<T: Display>(msg: T) -> Self {
        WalkError::Other(msg.to_string())
    }
}

/// Walks a value, keeping the path of the field it is in.
struct Walker<'a> {
    path: &'a mut String,
}

impl Walker<'_> {
    fn number(&mut self, v: f64) -> Result<(), WalkError> {
        if v.is_finite() {
            Ok(())
        } else {
            Err(WalkError::NonFinite(NonFinite { field: self.path.clone(), value: v }))
        }
    }

    /// Serialises `v` at `self.path` + `segment`.
    fn at<T: Serialize + ?Sized>(&mut self, segment: fmt::Arguments, v: &T) -> Result<(), WalkError> {
        let len = self.path.len();
        fmt::write(self.path, segment).map_err(|e| WalkError::Other(e.to_string()))?;
        let r = v.serialize(&mut Walker { path: self.path });
        self.path.truncate(len);
        r
    }

    fn field<T: Serialize + ?Sized>(&mut self, key: &str, v: &T) -> Result<(), WalkError> {
        if self.path.is_empty() {
            self.at(format_args!("{key}"), v)
        } else {
            self.at(format_args!(".{key}"), v)
        }
    }
}

/// A sequence, tuple or struct being walked (`index` counts elements).
struct Compound<'a, 'p> {
    walker: &'a mut Walker<'p>,
    index: usize,
    key: String,
}

impl<'a, 'p> ser::Serializer for &'a mut Walker<'p> {
    type Ok = ();
    type Error = WalkError;
    type SerializeSeq = Compound<'a, 'p>;
    type SerializeTuple = Compound<'a, 'p>;
    type SerializeTupleStruct = Compound<'a, 'p>;
    type SerializeTupleVariant = Compound<'a, 'p>;
    type SerializeMap = Compound<'a, 'p>;
    type SerializeStruct = Compound<'a, 'p>;
    type SerializeStructVariant = Compound<'a, 'p>;

    fn serialize_bool(self, _: bool) -> Result<(), WalkError> {
        Ok(())
    }
    fn serialize_i8(self, _: i8) -> Result<(), WalkError> {
        Ok(())
    }
    fn serialize_i16(self, _: i16) -> Result<(), WalkError> {
        Ok(())
    }
    fn serialize_i32(self, _: i32) -> Result<(), WalkError> {
        Ok(())
    }
    fn serialize_i64(self, _: i64) -> Result<(), WalkError> {
        Ok(())
    }
    fn serialize_u8(self, _: u8) -> Result<(), WalkError> {
        Ok(())
    }
    fn serialize_u16(self, _: u16) -> Result<(), WalkError> {
        Ok(())
    }
    fn serialize_u32(self, _: u32) -> Result<(), WalkError> {
        Ok(())
    }
    fn serialize_u64(self, _: u64) -> Result<(), WalkError> {
        Ok(())
    }
    fn serialize_f32(self, v: f32) -> Result<(), WalkError> {
        self.number(v.into())
    }
    fn serialize_f64(self, v: f64) -> Result<(), WalkError> {
        self.number(v)
    }
    fn serialize_char(self, _: char) -> Result<(), WalkError> {
        Ok(())
    }
    fn serialize_str(self, _: &str) -> Result<(), WalkError> {
        Ok(())
    }
    fn serialize_bytes(self, _: &[u8]) -> Result<(), WalkError> {
        Ok(())
    }
    fn serialize_none(self) -> Result<(), WalkError> {
        Ok(())
    }
    fn serialize_some<T: Serialize + ?Sized>(self, v: &T) -> Result<(), WalkError> {
        v.serialize(self)
    }
    fn serialize_unit(self) -> Result<(), WalkError> {
        Ok(())
    }
    fn serialize_unit_struct(self, _: &'static str) -> Result<(), WalkError> {
        Ok(())
    }
    fn serialize_unit_variant(self, _: &'static str, _: u32, _: &'static str) -> Result<(), WalkError> {
        Ok(())
    }
    fn serialize_newtype_struct<T: Serialize + ?Sized>(
        self,
        _: &'static str,
        v: &T,
    ) -> Result<(), WalkError> {
        v.serialize(self)
    }
    fn serialize_newtype_variant<T: Serialize + ?Sized>(
        self,
        _: &'static str,
        _: u32,
        variant: &'static str,
        v: &T,
    ) -> Result<(), WalkError> {
        self.field(variant, v)
    }
    fn serialize_seq(self, _: Option<usize>) -> Result<Compound<'a, 'p>, WalkError> {
        Ok(Compound { walker: self, index: 0, key: String::new() })
    }
    fn serialize_tuple(self, _: usize) -> Result<Compound<'a, 'p>, WalkError> {
        Ok(Compound { walker: self, index: 0, key: String::new() })
    }
    fn serialize_tuple_struct(self, _: &'static str, _: usize) -> Result<Compound<'a, 'p>, WalkError> {
        Ok(Compound { walker: self, index: 0, key: String::new() })
    }
    fn serialize_tuple_variant(
        self,
        _: &'static str,
        _: u32,
        variant: &'static str,
        _: usize,
    ) -> Result<Compound<'a, 'p>, WalkError> {
        Ok(Compound { walker: self, index: 0, key: variant.to_owned() })
    }
    fn serialize_map(self, _: Option<usize>) -> Result<Compound<'a, 'p>, WalkError> {
        Ok(Compound { walker: self, index: 0, key: String::new() })
    }
    fn serialize_struct(self, _: &'static str, _: usize) -> Result<Compound<'a, 'p>, WalkError> {
        Ok(Compound { walker: self, index: 0, key: String::new() })
    }
    fn serialize_struct_variant(
        self,
        _: &'static str,
        _: u32,
        variant: &'static str,
        _: usize,
    ) -> Result<Compound<'a, 'p>, WalkError> {
        Ok(Compound { walker: self, index: 0, key: variant.to_owned() })
    }
}

impl Compound<'_, '_> {
    fn element<T: Serialize + ?Sized>(&mut self, v: &T) -> Result<(), WalkError> {
        let i = self.index;
        self.index += 1;
        if self.key.is_empty() {
            self.walker.at(format_args!("[{i}]"), v)
        } else {
            let key = std::mem::take(&mut self.key);
            let r = self.walker.field(&format!("{key}[{i}]"), v);
            self.key = key;
            r
        }
    }

    fn named<T: Serialize + ?Sized>(&mut self, name: &str, v: &T) -> Result<(), WalkError> {
        if self.key.is_empty() {
            self.walker.field(name, v)
        } else {
            self.walker.field(&format!("{}.{name}", self.key), v)
        }
    }
}

impl ser::SerializeSeq for Compound<'_, '_> {
    type Ok = ();
    type Error = WalkError;
    fn serialize_element<T: Serialize + ?Sized>(&mut self, v: &T) -> Result<(), WalkError> {
        self.element(v)
    }
    fn end(self) -> Result<(), WalkError> {
        Ok(())
    }
}

impl ser::SerializeTuple for Compound<'_, '_> {
    type Ok = ();
    type Error = WalkError;
    fn serialize_element<T: Serialize + ?Sized>(&mut self, v: &T) -> Result<(), WalkError> {
        self.element(v)
    }
    fn end(self) -> Result<(), WalkError> {
        Ok(())
    }
}

impl ser::SerializeTupleStruct for Compound<'_, '_> {
    type Ok = ();
    type Error = WalkError;
    fn serialize_field<T: Serialize + ?Sized>(&mut self, v: &T) -> Result<(), WalkError> {
        self.element(v)
    }
    fn end(self) -> Result<(), WalkError> {
        Ok(())
    }
}

impl ser::SerializeTupleVariant for Compound<'_, '_> {
    type Ok = ();
    type Error = WalkError;
    fn serialize_field<T: Serialize + ?Sized>(&mut self, v: &T) -> Result<(), WalkError> {
        self.element(v)
    }
    fn end(self) -> Result<(), WalkError> {
        Ok(())
    }
}

impl ser::SerializeMap for Compound<'_, '_> {
    type Ok = ();
    type Error = WalkError;
    fn serialize_key<T: Serialize + ?Sized>(&mut self, k: &T) -> Result<(), WalkError> {
        // the key's JSON text, quotes off (string keys; numbers as serde_json writes them)
        self.key =
            serde_json::to_string(k).map(|s| s.trim_matches('"').to_owned()).unwrap_or_else(|_| "?".into());
        Ok(())
    }
    fn serialize_value<T: Serialize + ?Sized>(&mut self, v: &T) -> Result<(), WalkError> {
        let key = std::mem::take(&mut self.key);
        self.walker.field(&key, v)
    }
    fn end(self) -> Result<(), WalkError> {
        Ok(())
    }
}

impl ser::SerializeStruct for Compound<'_, '_> {
    type Ok = ();
    type Error = WalkError;
    fn serialize_field<T: Serialize + ?Sized>(&mut self, name: &'static str, v: &T) -> Result<(), WalkError> {
        self.named(name, v)
    }
    fn end(self) -> Result<(), WalkError> {
        Ok(())
    }
}

impl ser::SerializeStructVariant for Compound<'_, '_> {
    type Ok = ();
    type Error = WalkError;
    fn serialize_field<T: Serialize + ?Sized>(&mut self, name: &'static str, v: &T) -> Result<(), WalkError> {
        self.named(name, v)
    }
    fn end(self) -> Result<(), WalkError> {
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde::Serialize;
    use std::collections::BTreeMap;

    #[derive(Serialize)]
    struct Stance {
        leg: usize,
        slip_mm: f64,
    }

    #[derive(Serialize)]
    struct Summary {
        climbed_m: f64,
        rmse: Option<f64>,
        feet: Vec<[f64; 3]>,
        worst: Vec<Stance>,
        counts: BTreeMap<String, f64>,
        end: End,
    }

    #[derive(Serialize)]
    enum End {
        Fell { after_s: f64 },
    }

    fn summary() -> Summary {
        Summary {
            climbed_m: 2.0,
            rmse: Some(0.1),
            feet: vec![[0.0; 3]; 4],
            worst: vec![Stance { leg: 0, slip_mm: 1.0 }, Stance { leg: 2, slip_mm: 2.0 }],
            counts: [("converged".to_owned(), 3.0)].into(),
            end: End::Fell { after_s: 1.0 },
        }
    }

    #[test]
    fn finite_values_pass_and_match_serde_json() {
        let s = summary();
        assert_eq!(to_string(&s).unwrap(), serde_json::to_string(&s).unwrap());
        assert_eq!(to_string_pretty(&s).unwrap(), serde_json::to_string_pretty(&s).unwrap());
    }

    #[test]
    fn non_finite_values_are_named() {
        let field = |f: &dyn Fn(&mut Summary)| {
            let mut s = summary();
            f(&mut s);
            check(&s).unwrap_err().field
        };
        assert_eq!(field(&|s| s.climbed_m = f64::NAN), "climbed_m");
        assert_eq!(field(&|s| s.rmse = Some(f64::INFINITY)), "rmse");
        assert_eq!(field(&|s| s.feet[2][1] = f64::NEG_INFINITY), "feet[2][1]");
        assert_eq!(field(&|s| s.worst[1].slip_mm = f64::NAN), "worst[1].slip_mm");
        assert_eq!(field(&|s| *s.counts.get_mut("converged").unwrap() = f64::NAN), "counts.converged");
        assert_eq!(field(&|s| s.end = End::Fell { after_s: f64::NAN }), "end.Fell.after_s");
        let e = to_string(&vec![1.0, f64::NAN]).unwrap_err();
        assert_eq!(e.to_string(), "`[1]` is NaN, not a finite number");
        assert_eq!(
            check(&f32::INFINITY).unwrap_err(),
            NonFinite { field: String::new(), value: f64::INFINITY }
        );
        let v = serde_json::json!({"x": [1.0, 2.0]});
        check(&v).unwrap();
    }
}
