//! A code-enum generator for the bus's `u32` code fields (mode, cause, action, source, result).

/// Defines a `u32` code enum with `code`, `from_code`, `name` and `ALL`, for the bus's code
/// fields (0 is always "unset" and decodes to `None`).
macro_rules! bus_code {
    (
        $(#[$meta:meta])*
        $name:ident { $( $(#[$vmeta:meta])* $variant:ident = $code:literal, $text:literal; )* }
    ) => {
        $(#[$meta])*
        #[repr(u32)]
        #[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
        pub enum $name {
            $( $(#[$vmeta])* $variant = $code, )*
        }

        impl $name {
            /// Every value, in code order.
            pub const ALL: &'static [$name] = &[$( $name::$variant ),*];

            /// The raw code stored on the bus.
            pub const fn code(self) -> u32 {
                self as u32
            }

            /// Decodes a raw code; `None` for 0 (unset) and codes this version lacks.
            pub const fn from_code(code: u32) -> Option<Self> {
                match code {
                    $( $code => Some(Self::$variant), )*
                    _ => None,
                }
            }

            /// The lower-case name used by the tools and docs/bus.md.
            pub const fn name(self) -> &'static str {
                match self {
                    $( Self::$variant => $text, )*
                }
            }

            /// The name of a raw code: `"unset"` for 0, `"unknown"` for codes this version lacks.
            pub const fn name_of(code: u32) -> &'static str {
                match Self::from_code(code) {
                    Some(v) => v.name(),
                    None if code == 0 => "unset",
                    None => "unknown",
                }
            }
        }
    };
}

pub(crate) use bus_code;
