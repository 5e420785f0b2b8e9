//! NMEA-style XOR checksum: one byte, sent as two hex digits after `*`.

/// XOR of every byte of `body` (the bytes strictly between `$` and `*`).
pub fn checksum(body: &[u8]) -> u8 {
    body.iter().fold(0u8, |acc, &b| acc ^ b)
}

/// Upper-case hex digits of `value`, high nibble first, as the formatter writes them.
pub fn checksum_hex(value: u8) -> [u8; 2] {
    const DIGITS: &[u8; 16] = b"0123456789ABCDEF";
    [DIGITS[usize::from(value >> 4)], DIGITS[usize::from(value & 0x0F)]]
}

/// Decodes two hex digits (either case, as receivers of NMEA-style lines accept both).
pub fn parse_checksum_hex(digits: [u8; 2]) -> Option<u8> {
    let hi = hex_nibble(digits[0])?;
    let lo = hex_nibble(digits[1])?;
    Some((hi << 4) | lo)
}

fn hex_nibble(digit: u8) -> Option<u8> {
    match digit {
        b'0'..=b'9' => Some(digit - b'0'),
        b'A'..=b'F' => Some(digit - b'A' + 10),
        b'a'..=b'f' => Some(digit - b'a' + 10),
        _ => None,
    }
}
