//! The bus's service-name prefix rule: ours, stricter than iceoryx2's, so it is checked here
//! without the transport (the bus derives its names from a prefix this accepts).

use serde::{Deserialize, Serialize};

/// The production prefix.
pub const DEFAULT_PREFIX: &str = "lightseek";
/// Longest accepted prefix, leaving room for the longest suffix within iceoryx2's 255 bytes.
pub const MAX_PREFIX_LEN: usize = 128;

/// Why a prefix was rejected.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum PrefixError {
    /// The prefix is empty.
    #[error("service prefix is empty")]
    Empty,
    /// The prefix is longer than [`MAX_PREFIX_LEN`].
    #[error("service prefix {prefix:?} is {len} bytes long, at most {max} are allowed")]
    TooLong {
        /// The rejected prefix.
        prefix: String,
        /// Its length in bytes.
        len: usize,
        /// The limit.
        max: usize,
    },
    /// The prefix contains a character outside `[A-Za-z0-9_.-/]`.
    #[error(
        "service prefix {prefix:?} has invalid character {ch:?} at byte {index} \
         (allowed: ASCII letters, digits, '-', '_', '.', and '/' between segments)"
    )]
    InvalidChar {
        /// The rejected prefix.
        prefix: String,
        /// The offending character.
        ch: char,
        /// Its byte index.
        index: usize,
    },
    /// The prefix has a leading, trailing or doubled '/'.
    #[error("service prefix {prefix:?} has an empty segment at byte {index} (leading, trailing or doubled '/')")]
    EmptySegment {
        /// The rejected prefix.
        prefix: String,
        /// Byte index where the empty segment starts.
        index: usize,
    },
}

/// Checks a prefix: non-empty, at most [`MAX_PREFIX_LEN`] bytes, segments of
/// `[A-Za-z0-9_.-]` separated by single '/'.
pub fn validate_prefix(prefix: &str) -> Result<(), PrefixError> {
    if prefix.is_empty() {
        return Err(PrefixError::Empty);
    }
    if prefix.len() > MAX_PREFIX_LEN {
        return Err(PrefixError::TooLong { prefix: prefix.to_owned(), len: prefix.len(), max: MAX_PREFIX_LEN });
    }
    let mut segment_start = 0;
    for (index, ch) in prefix.char_indices() {
        if ch == '/' {
            if index == segment_start {
                return Err(PrefixError::EmptySegment { prefix: prefix.to_owned(), index });
            }
            segment_start = index + 1;
        } else if !(ch.is_ascii_alphanumeric() || matches!(ch, '-' | '_' | '.')) {
            return Err(PrefixError::InvalidChar { prefix: prefix.to_owned(), ch, index });
        }
    }
    if segment_start == prefix.len() {
        return Err(PrefixError::EmptySegment { prefix: prefix.to_owned(), index: segment_start });
    }
    Ok(())
}

/// A prefix [`validate_prefix`] accepted: what every config holds (`bus.prefix`, a `--prefix`
/// flag), so opening the bus later cannot fail on its rule. Deserializes and parses
/// (`FromStr`) with the rule.
#[derive(Debug, Clone, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(try_from = "String", into = "String")]
pub struct BusPrefix(String);

impl BusPrefix {
    /// Checks `prefix`.
    pub fn new(prefix: &str) -> Result<BusPrefix, PrefixError> {
        validate_prefix(prefix).map(|()| BusPrefix(prefix.to_owned()))
    }

    /// The prefix.
    pub fn as_str(&self) -> &str {
        &self.0
    }
}

impl Default for BusPrefix {
    fn default() -> Self {
        BusPrefix(DEFAULT_PREFIX.to_owned())
    }
}

impl std::fmt::Display for BusPrefix {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.0)
    }
}

impl TryFrom<String> for BusPrefix {
    type Error = PrefixError;
    fn try_from(prefix: String) -> Result<Self, PrefixError> {
        validate_prefix(&prefix).map(|()| BusPrefix(prefix))
    }
}

impl From<BusPrefix> for String {
    fn from(prefix: BusPrefix) -> String {
        prefix.0
    }
}

/// A `--prefix` flag: clap shows the rule's words after the flag's name.
impl std::str::FromStr for BusPrefix {
    type Err = PrefixError;
    fn from_str(prefix: &str) -> Result<Self, PrefixError> {
        BusPrefix::new(prefix)
    }
}

impl AsRef<str> for BusPrefix {
    fn as_ref(&self) -> &str {
        &self.0
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bad_prefixes_are_named() {
        assert_eq!(validate_prefix(""), Err(PrefixError::Empty));
        assert_eq!(
            validate_prefix("light seek"),
            Err(PrefixError::InvalidChar { prefix: "light seek".into(), ch: ' ', index: 5 })
        );
        assert_eq!(
            validate_prefix("lightseek/"),
            Err(PrefixError::EmptySegment { prefix: "lightseek/".into(), index: 10 })
        );
        assert_eq!(
            validate_prefix("/lightseek"),
            Err(PrefixError::EmptySegment { prefix: "/lightseek".into(), index: 0 })
        );
        assert_eq!(validate_prefix("a//b"), Err(PrefixError::EmptySegment { prefix: "a//b".into(), index: 2 }));
        assert!(matches!(validate_prefix("lüx"), Err(PrefixError::InvalidChar { ch: 'ü', index: 1, .. })));
        let long = "x".repeat(MAX_PREFIX_LEN + 1);
        assert!(matches!(validate_prefix(&long), Err(PrefixError::TooLong { len: 129, max: 128, .. })));
        assert!(validate_prefix(&"x".repeat(MAX_PREFIX_LEN)).is_ok());
        let msg = PrefixError::InvalidChar { prefix: "a b".into(), ch: ' ', index: 1 }.to_string();
        assert!(msg.contains("\"a b\"") && msg.contains("' '") && msg.contains("byte 1"), "{msg}");
    }

    #[test]
    fn bus_prefix_holds_only_what_the_rule_accepts() {
        assert_eq!(BusPrefix::default().as_str(), DEFAULT_PREFIX);
        assert_eq!(
            BusPrefix::new("robot-7/lightseek.v1_test").map(String::from),
            Ok("robot-7/lightseek.v1_test".into())
        );
        assert_eq!(BusPrefix::new("a//b"), Err(PrefixError::EmptySegment { prefix: "a//b".into(), index: 2 }));
        assert_eq!(BusPrefix::try_from(String::new()), Err(PrefixError::Empty));
        assert_eq!("a/b".parse::<BusPrefix>().map(String::from), Ok("a/b".into()));
        assert!(matches!("a b".parse::<BusPrefix>(), Err(PrefixError::InvalidChar { ch: ' ', index: 1, .. })));
    }
}
