//! A tiny bit-flag newtype generator (no external crate), used by every payload's `flags` field.
//!
//! The generated type is `#[repr(C)]` around one `u32`, so its layout is exactly a `uint32_t`
//! for C/C++/Python peers, and every bit pattern is valid (unknown bits from a newer peer are
//! kept and shown, not rejected).

/// Defines a `#[repr(C)]` `u32` flag newtype with named single-bit constants.
///
/// The invoking module must have `iceoryx2::prelude::ZeroCopySend` in scope (the derive
/// refers to the trait by its bare name). The type and its items are `pub`; `@vis pub(crate),`
/// before the name gives them that visibility instead (a type in a private module, e.g. a test's).
macro_rules! bus_flags {
    (
        $(#[$meta:meta])*
        $name:ident {
            $( $(#[$fmeta:meta])* $flag:ident = $bit:expr; )*
        }
    ) => {
        $crate::flags::bus_flags! {
            @vis pub,
            $(#[$meta])*
            $name {
                $( $(#[$fmeta])* $flag = $bit; )*
            }
        }
    };
    (
        @vis $vis:vis,
        $(#[$meta:meta])*
        $name:ident {
            $( $(#[$fmeta:meta])* $flag:ident = $bit:expr; )*
        }
    ) => {
        $(#[$meta])*
        #[repr(C)]
        #[derive(Clone, Copy, PartialEq, Eq, Hash, Default, ZeroCopySend)]
        $vis struct $name($vis u32);

        impl $name {
            /// No bit set.
            $vis const NONE: Self = Self(0);
            $( $(#[$fmeta])* $vis const $flag: Self = Self(1 << $bit); )*
            /// Every defined bit.
            $vis const ALL: Self = Self(0 $( | (1 << $bit) )*);
            /// `(name, mask)` of every defined bit, in bit order; used for Debug and the docs test.
            $vis const NAMES: &'static [(&'static str, u32)] = &[ $( (stringify!($flag), 1 << $bit) ),* ];

            /// Raw bits as stored on the bus.
            $vis const fn bits(self) -> u32 {
                self.0
            }

            /// Wraps raw bits; unknown bits are kept.
            $vis const fn from_bits(bits: u32) -> Self {
                Self(bits)
            }

            /// True if every bit of `other` is set.
            $vis const fn contains(self, other: Self) -> bool {
                self.0 & other.0 == other.0
            }

            /// True if any bit of `other` is set.
            $vis const fn intersects(self, other: Self) -> bool {
                self.0 & other.0 != 0
            }

            /// True if no bit is set.
            $vis const fn is_empty(self) -> bool {
                self.0 == 0
            }

            /// Bits of `self` or `other`.
            $vis const fn union(self, other: Self) -> Self {
                Self(self.0 | other.0)
            }

            /// Bits set that this version does not define (e.g. from a newer peer).
            $vis const fn unknown_bits(self) -> u32 {
                self.0 & !Self::ALL.0
            }

            /// Sets the bits of `other`.
            $vis fn insert(&mut self, other: Self) {
                self.0 |= other.0;
            }

            /// Clears the bits of `other`.
            $vis fn remove(&mut self, other: Self) {
                self.0 &= !other.0;
            }

            /// Sets or clears the bits of `other`.
            $vis fn set(&mut self, other: Self, on: bool) {
                if on {
                    self.insert(other);
                } else {
                    self.remove(other);
                }
            }
        }

        impl core::ops::BitOr for $name {
            type Output = Self;
            fn bitor(self, rhs: Self) -> Self {
                self.union(rhs)
            }
        }

        impl core::ops::BitOrAssign for $name {
            fn bitor_assign(&mut self, rhs: Self) {
                self.insert(rhs);
            }
        }

        impl core::ops::BitAnd for $name {
            type Output = Self;
            fn bitand(self, rhs: Self) -> Self {
                Self(self.0 & rhs.0)
            }
        }

        impl core::fmt::Debug for $name {
            fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
                write!(f, "{}(", stringify!($name))?;
                let mut first = true;
                for (flag_name, mask) in Self::NAMES {
                    if self.0 & mask != 0 {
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
    };
}

pub(crate) use bus_flags;

#[cfg(test)]
mod tests {
    use iceoryx2::prelude::ZeroCopySend;

    bus_flags! {
        @vis pub(crate),
        /// Test flags.
        DemoFlags {
            /// Bit 0.
            A = 0;
            /// Bit 3.
            B = 3;
        }
    }

    #[test]
    fn constants_and_set_operations() {
        assert_eq!(DemoFlags::A.bits(), 1);
        assert_eq!(DemoFlags::B.bits(), 8);
        assert_eq!(DemoFlags::ALL.bits(), 9);
        let mut f = DemoFlags::NONE;
        assert!(f.is_empty());
        f.insert(DemoFlags::B);
        assert!(f.contains(DemoFlags::B));
        assert!(!f.contains(DemoFlags::A | DemoFlags::B));
        assert!(f.intersects(DemoFlags::A | DemoFlags::B));
        f |= DemoFlags::A;
        assert_eq!(f.bits(), 9);
        f.set(DemoFlags::A, false);
        assert_eq!(f, DemoFlags::B);
        f.remove(DemoFlags::B);
        assert_eq!(f, DemoFlags::default());
        assert_eq!((DemoFlags::ALL & DemoFlags::A).bits(), 1);
    }

    #[test]
    fn unknown_bits_are_kept_and_shown() {
        let f = DemoFlags::from_bits(0b1_0001);
        assert_eq!(f.unknown_bits(), 0b1_0000);
        assert!(f.contains(DemoFlags::A));
        assert_eq!(format!("{f:?}"), "DemoFlags(A | 0x10)");
        assert_eq!(format!("{:?}", DemoFlags::NONE), "DemoFlags(empty)");
        assert_eq!(format!("{:?}", DemoFlags::ALL), "DemoFlags(A | B)");
    }
}
