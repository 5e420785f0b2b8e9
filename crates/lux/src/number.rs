//! Allocation-free parsing of the numeric fields.
//!
//! The grammar is checked by hand first so that only plain decimal text reaches
//! `f64::from_str` (which is exact and allocation-free): words such as `nan`, `inf` or
//! Arduino's `ovf`, signs other than a leading `-`, spaces, hex and empty fields never do.

use core::str::FromStr;

/// Why a decimal field was refused.
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
pub enum DecimalError {
    /// Not `-?DIGITS[.DIGITS][(e|E)[+|-]DIGITS]`.
    #[error("not a decimal number")]
    Malformed,
    /// `nan`, `inf`, `infinity` or `ovf` (what Arduino's `Print` writes for such floats).
    #[error("not a finite number")]
    NonFinite,
    /// Well-formed, but its exponent puts it beyond `f64`.
    #[error("beyond the range of f64")]
    Overflow,
}

/// Parses an unsigned decimal `u32` (digits only, no sign, at most `u32::MAX`).
pub fn parse_u32(field: &[u8]) -> Option<u32> {
    if field.is_empty() {
        return None;
    }
    field.iter().try_fold(0u32, |acc, &b| {
        let digit = match b {
            b'0'..=b'9' => u32::from(b - b'0'),
            _ => return None,
        };
        acc.checked_mul(10)?.checked_add(digit)
    })
}

/// Parses a decimal number with optional `-`, fraction and exponent into a finite `f64`.
/// A negative zero comes back as `0.0`.
pub fn parse_decimal(field: &[u8]) -> Result<f64, DecimalError> {
    if is_non_finite_word(field) {
        return Err(DecimalError::NonFinite);
    }
    if !is_decimal_syntax(field) {
        return Err(DecimalError::Malformed);
    }
    let text = core::str::from_utf8(field).map_err(|_| DecimalError::Malformed)?;
    let value = f64::from_str(text).map_err(|_| DecimalError::Malformed)?;
    if !value.is_finite() {
        return Err(DecimalError::Overflow);
    }
    Ok(if value == 0.0 { 0.0 } else { value })
}

fn is_non_finite_word(field: &[u8]) -> bool {
    let word = match field.first() {
        Some(b'-' | b'+') => &field[1..],
        _ => field,
    };
    ["nan", "inf", "infinity", "ovf"].iter().any(|w| word.eq_ignore_ascii_case(w.as_bytes()))
}

fn is_decimal_syntax(field: &[u8]) -> bool {
    let rest = field.strip_prefix(b"-").unwrap_or(field);
    let Some(rest) = skip_digits(rest) else {
        return false;
    };
    let rest = match rest.strip_prefix(b".") {
        Some(fraction) => match skip_digits(fraction) {
            Some(after) => after,
            None => return false,
        },
        None => rest,
    };
    let rest = match rest.first() {
        Some(b'e' | b'E') => {
            let exponent = &rest[1..];
            let exponent = match exponent.first() {
                Some(b'+' | b'-') => &exponent[1..],
                _ => exponent,
            };
            match skip_digits(exponent) {
                Some(after) => after,
                None => return false,
            }
        }
        _ => rest,
    };
    rest.is_empty()
}

/// Skips one or more ASCII digits; `None` when there is none.
fn skip_digits(bytes: &[u8]) -> Option<&[u8]> {
    let count = bytes.iter().take_while(|b| b.is_ascii_digit()).count();
    (count > 0).then(|| &bytes[count..])
}
