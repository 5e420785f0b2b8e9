//! Parser settings.

/// Largest sample value accepted by default: well above direct sunlight on a BH1750
/// (54 612 lx at full scale) and above any 10- to 16-bit ADC count.
pub const DEFAULT_MAX_VALUE: f64 = 100_000.0;

/// Refused settings.
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
pub enum ConfigError {
    /// The maximum must be a finite number not below 0.
    #[error("max_value must be finite and >= 0, got {0}")]
    InvalidMaxValue(f64),
}

/// Settings of a [`LineParser`](crate::LineParser) and of [`parse_line`](crate::parse_line).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ParserConfig {
    max_value: f64,
}

impl ParserConfig {
    /// Accepts sample values in `0.0..=max_value` (lux, or ADC counts for a photodiode).
    pub fn new(max_value: f64) -> Result<Self, ConfigError> {
        if max_value.is_finite() && max_value >= 0.0 {
            Ok(Self { max_value })
        } else {
            Err(ConfigError::InvalidMaxValue(max_value))
        }
    }

    /// Largest accepted sample value.
    pub fn max_value(&self) -> f64 {
        self.max_value
    }
}

impl Default for ParserConfig {
    fn default() -> Self {
        Self { max_value: DEFAULT_MAX_VALUE }
    }
}
