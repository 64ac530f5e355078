//! A `Field`'s values on the wire, both ways: the server's f32 vectors
//! into the encoding a `ComputeFieldsRequest` asks for (`FieldEncoding`:
//! packed floats, or little-endian bytes), and a reply's `Field` back into
//! a vector on the client, whichever encoding it came in.
//!
//! Little-endian bytes exist for clients whose protobuf library hands out
//! packed floats one value at a time (Python's, where
//! `numpy.frombuffer` reads bytes without a loop); this crate's own
//! `Field` moves both as one block (`field_message.rs`). The vector moves
//! into the message without a copy of its own (a `Bytes` owning it).
//! This module does not choose what to send (server.rs) or what to ask for
//! (remote.rs).

use super::field_message::extend_from_little_endian;
use super::status::ServiceError;
use crate::service::proto;
use prost::bytes::Bytes;

/// How the values of a reply's fields travel.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Encoding {
    /// `Field.values`, packed floats.
    Floats,
    /// `Field.little_endian_values`.
    LittleEndian,
}

impl Encoding {
    /// The request's `encoding`, unset meaning packed floats.
    pub(crate) fn of(request: &proto::ComputeFieldsRequest) -> Result<Encoding, ServiceError> {
        Encoding::named(request.encoding, "encoding")
    }

    /// An encoding's wire value, unset meaning packed floats; a refusal
    /// names `field`.
    pub(crate) fn named(value: i32, field: &'static str) -> Result<Encoding, ServiceError> {
        match proto::FieldEncoding::try_from(value) {
            Ok(proto::FieldEncoding::Unspecified | proto::FieldEncoding::Floats) => {
                Ok(Encoding::Floats)
            }
            Ok(proto::FieldEncoding::LittleEndian) => Ok(Encoding::LittleEndian),
            Err(_) => Err(ServiceError::Argument {
                field,
                message: format!(
                    "unknown field encoding {value}; expected FIELD_ENCODING_FLOATS or \
                     FIELD_ENCODING_LITTLE_ENDIAN"
                ),
            }),
        }
    }

    /// `values` with `shape` as a `Field` of `dtype` in this encoding; the
    /// vector moves.
    pub(crate) fn field(self, shape: Vec<u32>, values: Vec<f32>, dtype: &str) -> proto::Field {
        let dtype = dtype.to_string();
        match self {
            Encoding::Floats => proto::Field {
                shape,
                values,
                little_endian_values: Bytes::new(),
                dtype,
            },
            Encoding::LittleEndian => proto::Field {
                shape,
                values: Vec::new(),
                little_endian_values: little_endian(values),
                dtype,
            },
        }
    }
}

/// The values as little-endian bytes, in a `Bytes` that owns the vector.
pub(crate) fn little_endian(mut values: Vec<f32>) -> Bytes {
    if cfg!(target_endian = "big") {
        for v in &mut values {
            *v = f32::from_bits(v.to_bits().swap_bytes());
        }
    }
    Bytes::from_owner(F32Bytes(values))
}

/// A vector of f32 seen as its bytes, in memory order.
struct F32Bytes(Vec<f32>);

impl AsRef<[u8]> for F32Bytes {
    fn as_ref(&self) -> &[u8] {
        bytemuck::cast_slice(&self.0)
    }
}

/// A reply's field values, from whichever of `values` and
/// `little_endian_values` is set (an older server knows only `values`);
/// `Err` says what is wrong with bytes that are not whole f32s.
pub(crate) fn values_of(field: proto::Field) -> Result<Vec<f32>, String> {
    let bytes = field.little_endian_values;
    if bytes.is_empty() {
        return Ok(field.values);
    }
    if !field.values.is_empty() {
        return Err("both values and little_endian_values are set".into());
    }
    if !bytes.len().is_multiple_of(4) {
        return Err(format!(
            "little_endian_values has {} bytes, not a whole number of 4-byte values",
            bytes.len()
        ));
    }
    let mut values = Vec::new();
    extend_from_little_endian(&mut values, &bytes);
    Ok(values)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn awkward() -> Vec<f32> {
        vec![
            0.0,
            -0.0,
            1.5,
            f32::NAN,
            f32::from_bits(0x7fc0_1234), // a NaN with a payload
            f32::INFINITY,
            f32::MIN_POSITIVE / 2.0, // subnormal
            -3.25e7,
        ]
    }

    fn bits(v: &[f32]) -> Vec<u32> {
        v.iter().map(|x| x.to_bits()).collect()
    }

    #[test]
    fn both_encodings_give_back_the_same_bits() {
        for encoding in [Encoding::Floats, Encoding::LittleEndian] {
            let field = encoding.field(vec![2, 4], awkward(), "float32");
            assert_eq!(field.dtype, "float32");
            assert_eq!(field.shape, vec![2, 4]);
            let back = values_of(field).expect("a well-formed field");
            assert_eq!(bits(&back), bits(&awkward()), "{encoding:?}");
        }
    }

    #[test]
    fn little_endian_bytes_are_least_significant_first() {
        let field = Encoding::LittleEndian.field(vec![2], vec![1.0, -2.0], "float32");
        assert!(field.values.is_empty());
        assert_eq!(
            &field.little_endian_values[..],
            &[0x00, 0x00, 0x80, 0x3f, 0x00, 0x00, 0x00, 0xc0]
        );
    }

    #[test]
    fn the_encoding_asked_for_is_read_and_an_unknown_one_refused() {
        let ask = |encoding: i32| {
            Encoding::of(&proto::ComputeFieldsRequest {
                encoding,
                ..Default::default()
            })
        };
        assert_eq!(ask(0).unwrap(), Encoding::Floats);
        assert_eq!(
            ask(proto::FieldEncoding::Floats as i32).unwrap(),
            Encoding::Floats
        );
        assert_eq!(
            ask(proto::FieldEncoding::LittleEndian as i32).unwrap(),
            Encoding::LittleEndian
        );
        match ask(7) {
            Err(ServiceError::Argument { field, message }) => {
                assert_eq!(field, "encoding");
                assert!(message.contains('7'), "{message}");
            }
            other => panic!("expected a refusal of encoding 7, got {other:?}"),
        }
    }

    #[test]
    fn bytes_that_are_not_whole_values_are_an_error() {
        let field = proto::Field {
            shape: vec![1],
            values: Vec::new(),
            little_endian_values: Bytes::from_static(&[0, 0, 128]),
            dtype: String::new(),
        };
        let error = values_of(field).unwrap_err();
        assert!(error.contains("3 bytes"), "{error}");
        let both = proto::Field {
            shape: vec![1],
            values: vec![1.0],
            little_endian_values: Bytes::from_static(&[0, 0, 128, 63]),
            dtype: String::new(),
        };
        assert!(values_of(both).unwrap_err().contains("both"));
    }
}
