//! The declaration macros: `payload!` (one bus payload) and `flags!` (one flag word).
//!
//! A payload file says `use crate::decl::*;` and declares each payload once; everything else
//! about it (layout table, zero value, checks, serde, iceoryx2) comes from here.

pub(crate) use crate::field::Field;
pub(crate) use crate::layout::{FieldLayout, PayloadLayout};
#[cfg(feature = "iceoryx2")]
pub(crate) use iceoryx2_bb_derive_macros::ZeroCopySend;
#[cfg(feature = "iceoryx2")]
pub(crate) use iceoryx2_bb_elementary_traits::zero_copy_send::ZeroCopySend;

/// Declares one bus payload:
///
/// ```text
/// payload! {
///     /// What it is.
///     pub struct Name as "lightseek::Name", 48 bytes, derive(PartialEq) {
///         /// What the field is.
///         pub seq: u64 ["-"],
///         ...
///     }
/// }
/// ```
///
/// gives the `#[repr(C)]` struct (`Debug, Clone, Copy` and the listed derives; with feature
/// `serde` Serialize/Deserialize through [`crate::field::wire`], with feature `iceoryx2`
/// `ZeroCopySend` with the type name), `TYPE_NAME`, `LAYOUT` (each field's name, `offset_of!`,
/// size, C type from [`Field`], and the unit in brackets), `zeroed()`, `Default`, and
/// compile-time checks: the size is the stated one, the alignment 8, no implicit padding.
macro_rules! payload {
    (
        $(#[$meta:meta])*
        pub struct $name:ident as $type_name:literal, $size:literal bytes, derive($($derive:ident),* $(,)?) {
            $( $(#[$fmeta:meta])* pub $field:ident : $ty:ty [$unit:literal] ),* $(,)?
        }
    ) => {
        $(#[$meta])*
        #[repr(C)]
        #[derive(Debug, Clone, Copy $(, $derive)*)]
        #[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
        #[cfg_attr(feature = "iceoryx2", derive(ZeroCopySend), type_name($type_name))]
        pub struct $name {
            $(
                $(#[$fmeta])*
                #[cfg_attr(feature = "serde", serde(with = "crate::field::wire"))]
                pub $field: $ty,
            )*
        }

        impl $name {
            /// The iceoryx2 type name (the `#[type_name]` of feature `iceoryx2`).
            pub const TYPE_NAME: &'static str = $type_name;

            /// Byte layout contract, mirrored by docs/bus.md.
            pub const LAYOUT: PayloadLayout = PayloadLayout {
                type_name: $type_name,
                size: core::mem::size_of::<$name>(),
                align: core::mem::align_of::<$name>(),
                fields: &[$(
                    FieldLayout::new(
                        stringify!($field),
                        core::mem::offset_of!($name, $field),
                        core::mem::size_of::<$ty>(),
                        <$ty as Field>::C_TYPE,
                        $unit,
                    ),
                )*],
            };

            /// All fields zero.
            pub const fn zeroed() -> Self {
                Self { $( $field: <$ty as Field>::ZERO, )* }
            }
        }

        impl Default for $name {
            fn default() -> Self {
                Self::zeroed()
            }
        }

        const _: () = assert!(core::mem::size_of::<$name>() == $size, "payload size is not the declared one");
        const _: () = assert!(core::mem::align_of::<$name>() == 8, "payload alignment is not 8");
        const _: () = assert!($name::LAYOUT.is_dense(), "payload has implicit padding: add an explicit _pad");
    };
}

/// Declares one flag word: a `bitflags` type over `u32` (`#[repr(transparent)]`, so a
/// `uint32_t` for C/C++/Python peers; every bit pattern is valid and unknown bits from a
/// newer peer are kept, `from_bits_retain`) with the bits at the given positions, plus
/// `NONE`, `ALL`, `NAMES` (every `(name, mask)` in bit order, for the docs test) and
/// `unknown_bits`; a payload [`Field`], serde's `u32` (feature `serde`) and `ZeroCopySend`
/// (feature `iceoryx2`).
macro_rules! flags {
    (
        $(#[$meta:meta])*
        $name:ident {
            $( $(#[doc = $fdoc:literal])* $flag:ident = $bit:literal; )*
        }
    ) => {
        bitflags::bitflags! {
            $(#[$meta])*
            #[repr(transparent)]
            #[derive(Clone, Copy, PartialEq, Eq, Hash, Default)]
            pub struct $name: u32 {
                $( $(#[doc = $fdoc])* const $flag = 1 << $bit; )*
            }
        }

        impl $name {
            /// No bit set.
            pub const NONE: Self = Self::empty();
            /// Every defined bit.
            pub const ALL: Self = Self::all();
            /// `(name, mask)` of every defined bit, in bit order; used by the docs test.
            pub const NAMES: &'static [(&'static str, u32)] = &[ $( (stringify!($flag), 1 << $bit) ),* ];

            /// Bits set that this version does not define (e.g. from a newer peer).
            pub const fn unknown_bits(self) -> u32 {
                self.bits() & !Self::all().bits()
            }
        }

        /// `Name(A | B | 0x10)`, `Name(empty)`: the names of the set bits, then any unknown
        /// bits in hex (the form tests and digests of `Debug` text rely on).
        impl core::fmt::Debug for $name {
            fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
                write!(f, "{}(", stringify!($name))?;
                let mut first = true;
                for (flag_name, mask) in Self::NAMES {
                    if self.bits() & mask != 0 {
                        if !first {
                            f.write_str(" | ")?;
                        }
                        f.write_str(flag_name)?;
                        first = false;
                    }
                }
                let unknown = self.unknown_bits();
                if unknown != 0 {
                    if !first {
                        f.write_str(" | ")?;
                    }
                    write!(f, "{unknown:#x}")?;
                    first = false;
                }
                if first {
                    f.write_str("empty")?;
                }
                f.write_str(")")
            }
        }

        impl Field for $name {
            const ZERO: Self = Self::empty();
            const C_TYPE: &'static str = "uint32_t";
        }

        #[cfg(feature = "serde")]
        impl crate::field::wire::WireJson for $name {
            fn ser<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
                s.serialize_u32(self.bits())
            }
            fn de<'de, D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
                <u32 as serde::Deserialize>::deserialize(d).map(Self::from_bits_retain)
            }
        }

        // SAFETY: a `#[repr(transparent)]` `u32` with no pointers; every bit pattern is valid.
        #[cfg(feature = "iceoryx2")]
        unsafe impl ZeroCopySend for $name {}

        const _: () = assert!(core::mem::size_of::<$name>() == 4 && core::mem::align_of::<$name>() == 4);
    };
}

pub(crate) use {flags, payload};
