//! The byte-level layout contract of each payload, as data.
//!
//! These tables are the wire contract a C/C++/Python peer implements. Each is generated from
//! its payload's one declaration (`payload!` in `crate::decl`: offsets by `offset_of!`, sizes
//! by `size_of`, the C type from the Rust type, the unit written beside the field), and the
//! declaration's stated size, alignment and density are asserted at compile time; docs/bus.md
//! is checked against the tables by parsing them (lightseek-bus's `doc_tables` test), so
//! neither the code nor the documentation can drift without a failing build or test.

/// One field of a payload: where it is, how big it is, its C type and unit.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct FieldLayout {
    /// Field name, identical in Rust, C/C++ and Python.
    pub name: &'static str,
    /// Byte offset from the start of the payload.
    pub offset: usize,
    /// Size in bytes.
    pub size: usize,
    /// C type (`uint64_t`, `double`, `uint64_t[8]`, ...).
    pub c_type: &'static str,
    /// Unit of the value (`ns`, `rad/s`, `-` for counters and codes).
    pub unit: &'static str,
}

impl FieldLayout {
    /// Builds a table row.
    pub const fn new(name: &'static str, offset: usize, size: usize, c_type: &'static str, unit: &'static str) -> Self {
        Self { name, offset, size, c_type, unit }
    }
}

/// Layout of one payload type: its iceoryx2 type name, size, alignment and fields in order.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct PayloadLayout {
    /// The iceoryx2 type name (`#[type_name]`) a peer must register.
    pub type_name: &'static str,
    /// `sizeof` in bytes.
    pub size: usize,
    /// `alignof` in bytes.
    pub align: usize,
    /// Every field, ordered by offset.
    pub fields: &'static [FieldLayout],
}

impl PayloadLayout {
    /// True if fields are in offset order, touch each other and end exactly at `size`: the
    /// payload then has no implicit padding (padding must be an explicit `_pad` field).
    pub const fn is_dense(&self) -> bool {
        let mut next = 0;
        let mut i = 0;
        while i < self.fields.len() {
            if self.fields[i].offset != next {
                return false;
            }
            next += self.fields[i].size;
            i += 1;
        }
        next == self.size
    }

    /// The row for `name`, if any.
    pub fn field(&self, name: &str) -> Option<&FieldLayout> {
        self.fields.iter().find(|f| f.name == name)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const DENSE: PayloadLayout = PayloadLayout {
        type_name: "t",
        size: 16,
        align: 8,
        fields: &[
            FieldLayout::new("a", 0, 8, "uint64_t", "-"),
            FieldLayout::new("b", 8, 4, "uint32_t", "-"),
            FieldLayout::new("_pad", 12, 4, "uint32_t", "-"),
        ],
    };

    #[test]
    fn dense_layout_is_accepted() {
        assert!(DENSE.is_dense());
        assert_eq!(DENSE.field("b").map(|f| f.offset), Some(8));
        assert!(DENSE.field("c").is_none());
    }

    #[test]
    fn gap_or_short_tail_is_rejected() {
        const GAP: PayloadLayout = PayloadLayout {
            fields: &[FieldLayout::new("a", 0, 4, "uint32_t", "-"), FieldLayout::new("b", 8, 8, "uint64_t", "-")],
            ..DENSE
        };
        assert!(!GAP.is_dense());
        const TAIL: PayloadLayout = PayloadLayout { fields: &[FieldLayout::new("a", 0, 8, "uint64_t", "-")], ..DENSE };
        assert!(!TAIL.is_dense());
    }
}
