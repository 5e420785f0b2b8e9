//! Parser configuration limits and their validation errors.

use lightseek_lux::{ConfigError, DEFAULT_MAX_VALUE, ParserConfig};

#[test]
fn default_maximum_is_100_000() {
    assert_eq!(DEFAULT_MAX_VALUE, 100_000.0);
    assert_eq!(ParserConfig::default().max_value(), 100_000.0);
}

#[test]
fn maximum_must_be_finite_and_not_negative() {
    assert_eq!(ParserConfig::new(0.0).map(|c| c.max_value()), Ok(0.0));
    assert_eq!(ParserConfig::new(1023.0).map(|c| c.max_value()), Ok(1023.0));
    assert_eq!(ParserConfig::new(-1.0), Err(ConfigError::InvalidMaxValue(-1.0)));
    assert_eq!(ParserConfig::new(f64::INFINITY), Err(ConfigError::InvalidMaxValue(f64::INFINITY)));
    assert!(ParserConfig::new(f64::NAN).is_err());
}
