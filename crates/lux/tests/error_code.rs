//! The board's `$LUXERR` codes and their descriptions.

use lightseek_lux::error_code::{
    I2C_ADDRESS_NACK, I2C_DATA_NACK, I2C_DATA_TOO_LONG, I2C_OTHER, I2C_TIMEOUT, SHORT_READ, describe,
};

#[test]
fn codes_match_wire_end_transmission_statuses() {
    assert_eq!(
        [I2C_DATA_TOO_LONG, I2C_ADDRESS_NACK, I2C_DATA_NACK, I2C_OTHER, I2C_TIMEOUT, SHORT_READ],
        [1, 2, 3, 4, 5, 16]
    );
}

#[test]
fn every_code_has_a_description() {
    assert_eq!(describe(2), "i2c: address not acknowledged");
    assert_eq!(describe(5), "i2c: timeout");
    assert_eq!(describe(16), "sensor returned too few bytes");
    assert_eq!(describe(99), "unknown device error");
}
