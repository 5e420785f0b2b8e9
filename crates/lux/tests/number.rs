//! The decimal and integer field parsers: accepted forms, rejected forms, overflow.

use lightseek_lux::number::{DecimalError, parse_decimal, parse_u32};

#[test]
fn u32_accepts_plain_digits_up_to_max() {
    assert_eq!(parse_u32(b"0"), Some(0));
    assert_eq!(parse_u32(b"181"), Some(181));
    assert_eq!(parse_u32(b"0007"), Some(7));
    assert_eq!(parse_u32(b"4294967295"), Some(u32::MAX));
}

#[test]
fn u32_refuses_overflow_signs_and_non_digits() {
    assert_eq!(parse_u32(b"4294967296"), None);
    assert_eq!(parse_u32(b"99999999999"), None);
    assert_eq!(parse_u32(b""), None);
    assert_eq!(parse_u32(b"-1"), None);
    assert_eq!(parse_u32(b"+1"), None);
    assert_eq!(parse_u32(b"1.0"), None);
    assert_eq!(parse_u32(b" 1"), None);
    assert_eq!(parse_u32(b"0x10"), None);
}

#[test]
fn decimal_accepts_integers_fractions_and_exponents() {
    assert_eq!(parse_decimal(b"0"), Ok(0.0));
    assert_eq!(parse_decimal(b"412.50"), Ok(412.5));
    assert_eq!(parse_decimal(b"0.83"), Ok(0.83));
    assert_eq!(parse_decimal(b"54612.50"), Ok(54612.5));
    assert_eq!(parse_decimal(b"-3.25"), Ok(-3.25));
    assert_eq!(parse_decimal(b"1e3"), Ok(1000.0));
    assert_eq!(parse_decimal(b"2.5E-1"), Ok(0.25));
    assert_eq!(parse_decimal(b"1e+2"), Ok(100.0));
    assert_eq!(parse_decimal(b"000123.45"), Ok(123.45));
}

#[test]
fn negative_zero_becomes_zero() {
    let zero = parse_decimal(b"-0.00").expect("parses");
    assert_eq!(zero, 0.0);
    assert!(zero.is_sign_positive());
}

#[test]
fn decimal_refuses_non_finite_words_in_any_case() {
    for word in ["nan", "NaN", "NAN", "-nan", "inf", "INF", "-inf", "+inf", "infinity", "Infinity", "ovf", "OVF"] {
        assert_eq!(parse_decimal(word.as_bytes()), Err(DecimalError::NonFinite), "{word}");
    }
}

#[test]
fn decimal_refuses_exponents_beyond_f64() {
    assert_eq!(parse_decimal(b"1e309"), Err(DecimalError::Overflow));
    assert_eq!(parse_decimal(b"-1e400"), Err(DecimalError::Overflow));
    assert_eq!(parse_decimal(b"1e-400"), Ok(0.0));
}

#[test]
fn decimal_refuses_loose_syntax() {
    for text in [
        "", "-", ".", ".5", "5.", "+5", "--5", "5-", "1.2.3", "1e", "1e+", "e5", " 5", "5 ", "0x10", "1,5", "12a",
        "nana", "in", "1_000",
    ] {
        assert_eq!(parse_decimal(text.as_bytes()), Err(DecimalError::Malformed), "{text:?}");
    }
}

#[test]
fn decimal_refuses_non_ascii() {
    assert_eq!(parse_decimal(&[b'1', 0xFF]), Err(DecimalError::Malformed));
    assert_eq!(parse_decimal("１".as_bytes()), Err(DecimalError::Malformed));
}
