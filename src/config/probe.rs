//! A serde `Deserializer` that walks a struct's fields, nested structs included, records the
//! path of every leaf it is asked for and hands back a neutral value (0, false, "", an empty
//! list, none, the first variant): how [`super::fields`] reads the field list off [`super::Config`].

use serde::de::{self, value::StrDeserializer, IntoDeserializer, Visitor};

pub struct Probe<'a> {
    pub path: String,
    pub out: &'a mut Vec<&'static str>,
}

#[derive(Debug)]
pub struct Stop(String);

impl std::fmt::Display for Stop {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.0)
    }
}

impl std::error::Error for Stop {}

impl de::Error for Stop {
    fn custom<T: std::fmt::Display>(t: T) -> Self {
        Stop(t.to_string())
    }
}

impl Probe<'_> {
    fn leaf(self) {
        self.out.push(Box::leak(self.path.into_boxed_str()));
    }
}

/// The fields of one struct, offered as the keys of a map.
struct Fields<'a, 'b> {
    path: &'b str,
    fields: &'static [&'static str],
    next: usize,
    out: &'a mut Vec<&'static str>,
}

impl<'de> de::MapAccess<'de> for Fields<'_, '_> {
    type Error = Stop;

    fn next_key_seed<K: de::DeserializeSeed<'de>>(
        &mut self,
        seed: K,
    ) -> Result<Option<K::Value>, Stop> {
        match self.fields.get(self.next) {
            None => Ok(None),
            Some(&f) => seed
                .deserialize(IntoDeserializer::<Stop>::into_deserializer(f))
                .map(Some),
        }
    }

    fn next_value_seed<V: de::DeserializeSeed<'de>>(&mut self, seed: V) -> Result<V::Value, Stop> {
        let f = self.fields[self.next];
        self.next += 1;
        let path = if self.path.is_empty() {
            f.to_string()
        } else {
            format!("{}.{f}", self.path)
        };
        seed.deserialize(Probe {
            path,
            out: self.out,
        })
    }
}

impl<'de> de::Deserializer<'de> for Probe<'_> {
    type Error = Stop;

    fn deserialize_any<V: Visitor<'de>>(self, _: V) -> Result<V::Value, Stop> {
        Err(Stop(format!(
            "{}: a field of an unexpected type",
            self.path
        )))
    }

    fn deserialize_struct<V: Visitor<'de>>(
        self,
        _name: &'static str,
        fields: &'static [&'static str],
        visitor: V,
    ) -> Result<V::Value, Stop> {
        visitor.visit_map(Fields {
            path: &self.path,
            fields,
            next: 0,
            out: self.out,
        })
    }

    fn deserialize_bool<V: Visitor<'de>>(self, v: V) -> Result<V::Value, Stop> {
        self.leaf();
        v.visit_bool(false)
    }

    fn deserialize_f64<V: Visitor<'de>>(self, v: V) -> Result<V::Value, Stop> {
        self.leaf();
        v.visit_f64(0.0)
    }

    fn deserialize_u64<V: Visitor<'de>>(self, v: V) -> Result<V::Value, Stop> {
        self.leaf();
        v.visit_u64(0)
    }

    fn deserialize_u32<V: Visitor<'de>>(self, v: V) -> Result<V::Value, Stop> {
        self.deserialize_u64(v)
    }

    fn deserialize_string<V: Visitor<'de>>(self, v: V) -> Result<V::Value, Stop> {
        self.leaf();
        v.visit_str("")
    }

    fn deserialize_seq<V: Visitor<'de>>(self, v: V) -> Result<V::Value, Stop> {
        self.leaf();
        v.visit_seq(de::value::SeqDeserializer::<_, Stop>::new(
            std::iter::empty::<f64>(),
        ))
    }

    fn deserialize_option<V: Visitor<'de>>(self, v: V) -> Result<V::Value, Stop> {
        self.leaf();
        v.visit_none()
    }

    fn deserialize_enum<V: Visitor<'de>>(
        self,
        _name: &'static str,
        variants: &'static [&'static str],
        v: V,
    ) -> Result<V::Value, Stop> {
        self.leaf();
        let first: StrDeserializer<Stop> = variants[0].into_deserializer();
        v.visit_enum(first)
    }

    serde::forward_to_deserialize_any! {
        i8 i16 i32 i64 i128 u8 u16 u128 f32 char str bytes
        byte_buf unit unit_struct newtype_struct tuple tuple_struct map
        identifier ignored_any
    }
}
