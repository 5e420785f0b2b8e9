//! Decoding framed records into samples, boot banners and error reports.

mod common;

use common::raw_frame;
use lightseek_lux::{ParserConfig, Record, RejectKind, SensorKind, parse_line};

fn parse(line: &[u8]) -> Result<Record<'_>, RejectKind> {
    parse_line(line, &ParserConfig::default())
}

fn body(text: &str) -> Result<Record<'static>, RejectKind> {
    let line: &'static [u8] = Box::leak(raw_frame(text.as_bytes(), b"\r\n").into_boxed_slice());
    parse(line)
}

#[test]
fn sample_line_with_any_terminator() {
    let expected = Record::Sample { seq: 1, device_ms: 301, value: 412.5 };
    assert_eq!(parse(b"$LUX,1,301,412.50*72\r\n"), Ok(expected));
    assert_eq!(parse(b"$LUX,1,301,412.50*72\n"), Ok(expected));
    assert_eq!(parse(b"$LUX,1,301,412.50*72\r"), Ok(expected));
    assert_eq!(parse(b"$LUX,1,301,412.50*72"), Ok(expected));
}

#[test]
fn lower_case_checksum_is_accepted() {
    assert_eq!(
        parse(b"$LUXBOOT,1.0.0,PHOTODIODE,100.00*5a"),
        Ok(Record::Boot { version: "1.0.0", kind: SensorKind::Photodiode, rate_hz: 100.0 })
    );
}

#[test]
fn boot_banner_fields() {
    assert_eq!(
        parse(b"$LUXBOOT,1.0.0,BH1750,8.33*55\r\n"),
        Ok(Record::Boot { version: "1.0.0", kind: SensorKind::Bh1750, rate_hz: 8.33 })
    );
    assert_eq!(
        body("LUXBOOT,2.1-dev,TSL2591,2.5"),
        Ok(Record::Boot { version: "2.1-dev", kind: SensorKind::Other("TSL2591"), rate_hz: 2.5 })
    );
}

#[test]
fn device_error_fields() {
    assert_eq!(parse(b"$LUXERR,3,541,2*19\r\n"), Ok(Record::DeviceError { seq: 3, device_ms: 541, code: 2 }));
}

#[test]
fn extreme_counters_and_value_bounds() {
    assert_eq!(
        body("LUX,4294967295,4294967295,100000"),
        Ok(Record::Sample { seq: u32::MAX, device_ms: u32::MAX, value: 100_000.0 })
    );
    assert_eq!(body("LUX,0,0,0.00"), Ok(Record::Sample { seq: 0, device_ms: 0, value: 0.0 }));
    assert_eq!(body("LUX,0,0,1.5e2"), Ok(Record::Sample { seq: 0, device_ms: 0, value: 150.0 }));
}

#[test]
fn bad_checksum() {
    assert_eq!(parse(b"$LUX,1,301,412.50*73\r\n"), Err(RejectKind::BadChecksum));
    // One flipped digit in the value.
    assert_eq!(parse(b"$LUX,1,301,412.60*72\r\n"), Err(RejectKind::BadChecksum));
}

#[test]
fn not_starting_with_dollar_is_garbage() {
    assert_eq!(parse(b"LUX,1,301,412.50*72\r\n"), Err(RejectKind::Garbage));
    assert_eq!(parse(b""), Err(RejectKind::Garbage));
}

#[test]
fn overlong_frame() {
    let mut line = raw_frame(format!("LUX,1,2,{}1.00", "0".repeat(70)).as_bytes(), b"\r\n");
    assert_eq!(parse(&line), Err(RejectKind::Overlong));
    line.truncate(40);
    assert_eq!(parse(&line), Err(RejectKind::Malformed));
}

#[test]
fn malformed_structure() {
    // No checksum, truncated checksum, checksum not hex, nothing but `$`.
    assert_eq!(parse(b"$LUX,1,301,412.50\r\n"), Err(RejectKind::Malformed));
    assert_eq!(parse(b"$LUX,1,301,412.50*7\r\n"), Err(RejectKind::Malformed));
    assert_eq!(parse(b"$LUX,1,301,412.50*ZZ\r\n"), Err(RejectKind::Malformed));
    assert_eq!(parse(b"$"), Err(RejectKind::Malformed));
    assert_eq!(parse(b"$*00"), Err(RejectKind::Malformed));
    // Field counts, tags, empty and non-numeric fields (all with correct checksums).
    for text in [
        "LUX,7,1234",
        "LUX,7,1234,1.00,5",
        "LUX",
        "LUXX,7,1234,1.00",
        "lux,7,1234,1.00",
        "LUX,,1234,1.00",
        "LUX,7,,1.00",
        "LUX,7,1234,",
        "LUX,-7,1234,1.00",
        "LUX,7,12.5,1.00",
        "LUX,4294967296,1234,1.00",
        "LUX,7,1234,1.0x",
        "LUX, 7,1234,1.00",
        "LUXBOOT,,BH1750,8.33",
        "LUXBOOT,1.0.0,,8.33",
        "LUXBOOT,1.0.0,BH1750",
        "LUXERR,3,541,",
        "LUXERR,3,541,-2",
    ] {
        assert_eq!(body(text), Err(RejectKind::Malformed), "{text}");
    }
}

#[test]
fn non_printable_or_reserved_bytes_with_matching_checksum_are_malformed() {
    for bad in [&b"LUX,1,2,3\x00"[..], b"LUX,1,2,\xC3\xA93", b"LUX,1,2\t,3", b"LUX,1*2,3"] {
        assert_eq!(parse(&raw_frame(bad, b"\n")), Err(RejectKind::Malformed), "{bad:?}");
    }
}

#[test]
fn non_finite_values() {
    for text in ["LUX,7,1234,nan", "LUX,7,1234,inf", "LUX,7,1234,-inf", "LUX,7,1234,ovf"] {
        assert_eq!(body(text), Err(RejectKind::NonFinite), "{text}");
    }
    assert_eq!(body("LUXBOOT,1.0.0,BH1750,NaN"), Err(RejectKind::NonFinite));
}

#[test]
fn out_of_range_values() {
    for text in [
        "LUX,7,1234,-3.00",
        "LUX,7,1234,-0.01",
        "LUX,7,1234,100000.01",
        "LUX,7,1234,1e309",
        "LUXBOOT,1.0.0,BH1750,0",
        "LUXBOOT,1.0.0,BH1750,-8.33",
    ] {
        assert_eq!(body(text), Err(RejectKind::OutOfRange), "{text}");
    }
}

#[test]
fn configured_maximum_applies() {
    let config = ParserConfig::new(1023.0).expect("valid");
    let ok = raw_frame(b"LUX,1,2,1023.00", b"\r\n");
    let over = raw_frame(b"LUX,1,2,1023.01", b"\r\n");
    assert_eq!(parse_line(&ok, &config), Ok(Record::Sample { seq: 1, device_ms: 2, value: 1023.0 }));
    assert_eq!(parse_line(&over, &config), Err(RejectKind::OutOfRange));
    // The default would have taken it.
    assert!(parse(&over).is_ok());
}

#[test]
fn sensor_kind_wire_names() {
    assert_eq!(SensorKind::from_wire("BH1750"), SensorKind::Bh1750);
    assert_eq!(SensorKind::from_wire("PHOTODIODE"), SensorKind::Photodiode);
    assert_eq!(SensorKind::from_wire("bh1750"), SensorKind::Other("bh1750"));
    assert_eq!(SensorKind::Bh1750.as_wire(), "BH1750");
    assert_eq!(SensorKind::Photodiode.as_wire(), "PHOTODIODE");
    assert_eq!(SensorKind::Other("X").as_wire(), "X");
}
