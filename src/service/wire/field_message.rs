//! The `marcopolo.v1.Field` message, coded by hand (build.rs maps the
//! proto type here with `extern_path`; it is `proto::Field` as before).
//!
//! Why: prost's derived code moves a packed `repeated float` one value at a
//! time, a bounds check and a buffer advance per value, which at 256² cells
//! and 16 sensors cost milliseconds per reply on each side. A packed float
//! field on the wire is its length and then the values as little-endian
//! bytes, so here it goes as one block: one copy out, one copy in. The
//! bytes are exactly prost's (the tests compare with a derived twin), and
//! decoding accepts all that prost's does (unpacked values, repeated
//! occurrences, unknown fields), so no client can tell the difference.
//!
//! This is only the message's coding; which encoding a reply uses
//! (`FieldEncoding`) is `field_encoding.rs`'s.

use prost::bytes::{Buf, BufMut, Bytes};
use prost::encoding::{
    bytes, decode_varint, encode_key, encode_varint, float, skip_field, string, uint32,
    DecodeContext, WireType,
};
use prost::DecodeError;

/// A field: values row-major with the given shape (see the proto).
#[derive(Clone, PartialEq, Default, Debug)]
pub struct Field {
    /// The shape, outermost first.
    pub shape: Vec<u32>,
    /// The values (`FIELD_ENCODING_FLOATS`).
    pub values: Vec<f32>,
    /// 4 little-endian bytes per value (`FIELD_ENCODING_LITTLE_ENDIAN`).
    pub little_endian_values: Bytes,
    /// What the values stand for (`"float32"`, `"bool"`).
    pub dtype: String,
}

const SHAPE: u32 = 1;
const VALUES: u32 = 2;
const LITTLE_ENDIAN_VALUES: u32 = 3;
const DTYPE: u32 = 4;

impl prost::Message for Field {
    fn encode_raw(&self, buf: &mut impl BufMut) {
        uint32::encode_packed(SHAPE, &self.shape, buf);
        if !self.values.is_empty() {
            encode_key(VALUES, WireType::LengthDelimited, buf);
            encode_varint(4 * self.values.len() as u64, buf);
            put_little_endian(&self.values, buf);
        }
        if !self.little_endian_values.is_empty() {
            bytes::encode(LITTLE_ENDIAN_VALUES, &self.little_endian_values, buf);
        }
        if !self.dtype.is_empty() {
            string::encode(DTYPE, &self.dtype, buf);
        }
    }

    fn merge_field(
        &mut self,
        tag: u32,
        wire_type: WireType,
        buf: &mut impl Buf,
        ctx: DecodeContext,
    ) -> Result<(), DecodeError> {
        let (result, name) = match tag {
            SHAPE => (
                uint32::merge_repeated(wire_type, &mut self.shape, buf, ctx),
                "shape",
            ),
            VALUES => (
                merge_values(wire_type, &mut self.values, buf, ctx),
                "values",
            ),
            LITTLE_ENDIAN_VALUES => (
                bytes::merge(wire_type, &mut self.little_endian_values, buf, ctx),
                "little_endian_values",
            ),
            DTYPE => (string::merge(wire_type, &mut self.dtype, buf, ctx), "dtype"),
            _ => return skip_field(wire_type, tag, buf, ctx),
        };
        result.map_err(|mut e| {
            e.push("Field", name);
            e
        })
    }

    fn encoded_len(&self) -> usize {
        let bytes = match self.little_endian_values.is_empty() {
            true => 0,
            false => bytes::encoded_len(LITTLE_ENDIAN_VALUES, &self.little_endian_values),
        };
        let dtype = match self.dtype.is_empty() {
            true => 0,
            false => string::encoded_len(DTYPE, &self.dtype),
        };
        uint32::encoded_len_packed(SHAPE, &self.shape)
            + float::encoded_len_packed(VALUES, &self.values)
            + bytes
            + dtype
    }

    fn clear(&mut self) {
        self.shape.clear();
        self.values.clear();
        self.little_endian_values.clear();
        self.dtype.clear();
    }
}

/// The values as their little-endian bytes, in one block where the machine
/// is little-endian.
fn put_little_endian(values: &[f32], buf: &mut impl BufMut) {
    if cfg!(target_endian = "little") {
        buf.put_slice(bytemuck::cast_slice(values));
    } else {
        for &v in values {
            buf.put_f32_le(v);
        }
    }
}

/// Appends the little-endian f32s of `bytes` (a whole number of them) to
/// `out`. (A loop that the compiler makes a copy, faster than zero-filling
/// and copying over.)
pub(crate) fn extend_from_little_endian(out: &mut Vec<f32>, bytes: &[u8]) {
    out.reserve(bytes.len() / 4);
    out.extend((bytes.chunks_exact(4)).map(|c| f32::from_le_bytes([c[0], c[1], c[2], c[3]])));
}

/// `values` (field 2): packed as one block, or an unpacked value left to
/// prost, which also refuses a wrong wire type.
fn merge_values(
    wire_type: WireType,
    values: &mut Vec<f32>,
    buf: &mut impl Buf,
    ctx: DecodeContext,
) -> Result<(), DecodeError> {
    if wire_type != WireType::LengthDelimited {
        return float::merge_repeated(wire_type, values, buf, ctx);
    }
    let len = decode_varint(buf)?;
    if len > buf.remaining() as u64 {
        return Err(cut_short());
    }
    let len = len as usize;
    let whole = len - len % 4;
    // A slice of the received buffer where it is one (tonic's), else a copy.
    let block = buf.copy_to_bytes(whole);
    extend_from_little_endian(values, &block);
    if whole < len {
        buf.advance(len - whole);
        return Err(cut_short());
    }
    Ok(())
}

/// Prost's own error for a value cut short, which it has no public way to
/// make: the one it gives for a float read from nothing.
fn cut_short() -> DecodeError {
    let empty: &mut &[u8] = &mut &[][..];
    match float::merge(
        WireType::ThirtyTwoBit,
        &mut 0.0,
        empty,
        DecodeContext::default(),
    ) {
        Err(e) => e,
        Ok(()) => unreachable!("an empty buffer holds no float"),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use prost::Message;

    /// What prost derives for the proto's `Field`: the reference.
    #[derive(Clone, PartialEq, prost::Message)]
    struct Derived {
        #[prost(uint32, repeated, tag = "1")]
        shape: Vec<u32>,
        #[prost(float, repeated, tag = "2")]
        values: Vec<f32>,
        #[prost(bytes = "bytes", tag = "3")]
        little_endian_values: Bytes,
        #[prost(string, tag = "4")]
        dtype: String,
    }

    fn awkward() -> Vec<f32> {
        let mut v: Vec<f32> = (0..1000).map(|i| i as f32 * 0.37 - 100.0).collect();
        v.extend([f32::NAN, f32::from_bits(0x7fc0_1234), -0.0, f32::INFINITY]);
        v
    }

    fn bits(v: &[f32]) -> Vec<u32> {
        v.iter().map(|x| x.to_bits()).collect()
    }

    fn pairs() -> Vec<(Field, Derived)> {
        let le = Bytes::from_static(&[0, 0, 0x80, 0x3f]);
        [
            (vec![3, 5000, 7], awkward(), Bytes::new(), "float32"),
            (vec![1], Vec::new(), le, "bool"),
            (Vec::new(), Vec::new(), Bytes::new(), ""),
            (
                vec![2],
                vec![1.0, 2.0],
                Bytes::from_static(&[1, 2, 3, 4]),
                "",
            ),
        ]
        .into_iter()
        .map(|(shape, values, little_endian_values, dtype)| {
            (
                Field {
                    shape: shape.clone(),
                    values: values.clone(),
                    little_endian_values: little_endian_values.clone(),
                    dtype: dtype.into(),
                },
                Derived {
                    shape,
                    values,
                    little_endian_values,
                    dtype: dtype.into(),
                },
            )
        })
        .collect()
    }

    #[test]
    fn the_bytes_are_what_prost_derives() {
        for (field, derived) in pairs() {
            assert_eq!(field.encode_to_vec(), derived.encode_to_vec());
            assert_eq!(field.encoded_len(), derived.encoded_len());
        }
    }

    #[test]
    fn what_prost_encodes_decodes_to_the_same_values() {
        for (_, derived) in pairs() {
            let field = Field::decode(&derived.encode_to_vec()[..]).expect("decodes");
            assert_eq!(field.shape, derived.shape);
            assert_eq!(bits(&field.values), bits(&derived.values));
            assert_eq!(field.little_endian_values, derived.little_endian_values);
            assert_eq!(field.dtype, derived.dtype);
        }
    }

    #[test]
    fn unpacked_values_repeats_and_unknown_fields_decode_as_prost_does() {
        let mut wire = Vec::new();
        // An unpacked value, then a packed block, then another unpacked
        // one: they concatenate. Field 9 is unknown and skipped.
        float::encode(VALUES, &1.5, &mut wire);
        float::encode_packed(VALUES, &[2.5, 3.5], &mut wire);
        uint32::encode(9, &77, &mut wire);
        float::encode(VALUES, &4.5, &mut wire);
        let field = Field::decode(&wire[..]).expect("decodes");
        let derived = Derived::decode(&wire[..]).expect("decodes");
        assert_eq!(field.values, vec![1.5, 2.5, 3.5, 4.5]);
        assert_eq!(field.values, derived.values);
    }

    #[test]
    fn a_block_cut_short_or_not_of_whole_values_is_an_error_like_prosts() {
        let mut whole = Vec::new();
        float::encode_packed(VALUES, &[1.0, 2.0], &mut whole);
        // The length says 8 bytes; only 6 follow.
        let cut = &whole[..whole.len() - 2];
        assert!(Field::decode(cut).is_err() && Derived::decode(cut).is_err());
        // The length says 7: not whole values.
        let mut odd = vec![whole[0], 7];
        odd.extend_from_slice(&whole[2..9]);
        assert!(Field::decode(&odd[..]).is_err() && Derived::decode(&odd[..]).is_err());
        let error = Field::decode(&odd[..]).unwrap_err().to_string();
        assert!(error.contains("Field.values"), "{error}");
        // A wrong wire type for the values.
        let mut varint = Vec::new();
        uint32::encode(VALUES, &3, &mut varint);
        assert!(Field::decode(&varint[..]).is_err() && Derived::decode(&varint[..]).is_err());
    }

    #[test]
    fn clear_empties_every_member() {
        let mut field = pairs().remove(3).0;
        field.clear();
        assert_eq!(field, Field::default());
    }
}
