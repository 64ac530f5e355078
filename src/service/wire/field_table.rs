//! The fields of `ComputeFields` on the wire: for each field of
//! [`FIELDS`](crate::fields::FIELDS), its request flag and its reply field,
//! named by the proto as the table names it. One list of names (the
//! proto's field names are Rust fields, so a macro makes the accessors); a
//! test holds it to the table, so a field on one side and not the other
//! cannot build past the tests.

use crate::service::proto::{ComputeFieldsRequest, ComputeFieldsResponse, Field};

/// One field's place on the wire.
pub(crate) struct WireField {
    /// The field's name (the table's and the proto's).
    pub(crate) name: &'static str,
    /// Whether a request asks for it.
    pub(crate) asked: fn(&ComputeFieldsRequest) -> bool,
    /// Asks for it, or not, in a request.
    pub(crate) ask: fn(&mut ComputeFieldsRequest, bool),
    /// Puts it in a reply.
    pub(crate) put: fn(&mut ComputeFieldsResponse, Field),
    /// Takes it out of a reply, if there.
    pub(crate) take: fn(&mut ComputeFieldsResponse) -> Option<Field>,
}

macro_rules! wire_fields {
    ($($name:ident),+ $(,)?) => {
        /// Every field, in the table's order.
        pub(crate) const WIRE_FIELDS: &[WireField] = &[$(WireField {
            name: stringify!($name),
            asked: |r| r.$name,
            ask: |r, on| r.$name = on,
            put: |reply, f| reply.$name = Some(f),
            take: |reply| reply.$name.take(),
        }),+];
    };
}

wire_fields!(gain, p_r, observation, ctarget);

#[cfg(test)]
mod tests {
    use super::*;
    use crate::fields::FIELDS;

    #[test]
    fn the_wire_carries_every_field_of_the_table_and_no_other() {
        let wire: Vec<&str> = WIRE_FIELDS.iter().map(|w| w.name).collect();
        let table: Vec<&str> = FIELDS.iter().map(|f| f.name).collect();
        assert_eq!(wire, table);
    }
}
