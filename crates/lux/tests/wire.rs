//! The wire constants of docs/sensor-protocol.md.

use lightseek_lux::wire::{
    BAUD_RATE, DECIMALS, KIND_BH1750, KIND_PHOTODIODE, MAX_FRAME_LEN, MAX_LINE_LEN, TAG_BOOT, TAG_ERROR, TAG_SAMPLE,
};

#[test]
fn protocol_constants() {
    assert_eq!(BAUD_RATE, 115_200);
    assert_eq!(MAX_LINE_LEN, 82);
    assert_eq!(MAX_FRAME_LEN, 80);
    assert_eq!(DECIMALS, 2);
    assert_eq!((TAG_SAMPLE, TAG_BOOT, TAG_ERROR), ("LUX", "LUXBOOT", "LUXERR"));
    assert_eq!((KIND_BH1750, KIND_PHOTODIODE), ("BH1750", "PHOTODIODE"));
}
