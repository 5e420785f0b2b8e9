//! Unwrapping in tests with the error's message in the panic, instead of `unwrap`'s
//! `Debug` dump (and without tripping the workspace's `unwrap_used` lint in helper code).

use std::fmt::Display;

/// Unwraps `r`, panicking with the error's `Display` (at the caller's location).
///
/// ```
/// let n: u32 = lightseek_testkit::ok("42".parse::<u32>());
/// assert_eq!(n, 42);
/// ```
#[track_caller]
pub fn ok<T, E: Display>(r: Result<T, E>) -> T {
    match r {
        Ok(v) => v,
        Err(e) => panic!("{e}"),
    }
}

/// Unwraps a `Result` or an `Option`, naming what was attempted in the panic message
/// (`"open the pty: Permission denied"`), at the caller's location.
pub trait OrPanic<T> {
    /// The value, or a panic that says `what` failed (and why, for a `Result`).
    fn or_panic(self, what: &str) -> T;
}

impl<T, E: Display> OrPanic<T> for Result<T, E> {
    #[track_caller]
    fn or_panic(self, what: &str) -> T {
        match self {
            Ok(v) => v,
            Err(e) => panic!("{what}: {e}"),
        }
    }
}

impl<T> OrPanic<T> for Option<T> {
    #[track_caller]
    fn or_panic(self, what: &str) -> T {
        match self {
            Some(v) => v,
            None => panic!("{what}"),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn values_pass_through() {
        assert_eq!(ok::<_, String>(Ok(3)), 3);
        assert_eq!(Ok::<_, String>(4).or_panic("four"), 4);
        assert_eq!(Some(5).or_panic("five"), 5);
    }

    #[test]
    #[should_panic(expected = "parse the port: invalid digit")]
    fn a_result_error_names_what_and_why() {
        let _: u16 = "x".parse::<u16>().or_panic("parse the port");
    }

    #[test]
    #[should_panic(expected = "no such device")]
    fn a_none_names_what() {
        let _: u8 = None.or_panic("no such device");
    }

    #[test]
    #[should_panic(expected = "boom")]
    fn ok_shows_the_display() {
        let _: () = ok(Err("boom"));
    }
}
