//! Formatting sample, boot and error lines as the sketches do, within the line limit.
#![allow(clippy::expect_used)]

use lightseek_lux::{
    FormatError, MAX_FORMATTED_LEN, MAX_LINE_LEN, SensorKind, format_boot, format_error, format_frame, format_sample,
};

fn sample(seq: u32, device_ms: u32, value: f64) -> String {
    let mut buf = [0u8; MAX_FORMATTED_LEN];
    let n = format_sample(seq, device_ms, value, &mut buf).expect("fits");
    String::from_utf8(buf[..n].to_vec()).expect("ascii")
}

#[test]
fn sample_lines_are_exact() {
    assert_eq!(sample(0, 181, 0.83), "$LUX,0,181,0.83*70\r\n");
    assert_eq!(sample(1, 301, 412.5), "$LUX,1,301,412.50*72\r\n");
    assert_eq!(sample(2, 421, 413.333_333), "$LUX,2,421,413.33*70\r\n");
    assert_eq!(sample(7, 1234, -3.0), "$LUX,7,1234,-3.00*6E\r\n");
}

#[test]
fn value_is_written_with_two_decimals() {
    assert!(sample(0, 0, 0.0).contains(",0.00*"));
    assert!(sample(0, 0, 54612.5).contains(",54612.50*"));
    assert!(sample(0, 0, 0.004).contains(",0.00*"));
    assert!(sample(0, 0, 0.006).contains(",0.01*"));
}

#[test]
fn widest_sample_fits_with_room() {
    let line = sample(u32::MAX, u32::MAX, 100_000.0);
    assert_eq!(line, "$LUX,4294967295,4294967295,100000.00*42\r\n");
    assert_eq!(line.len(), 41);
}

#[test]
fn banner_and_error_lines_are_exact() {
    let mut buf = [0u8; MAX_FORMATTED_LEN];
    let n = format_boot("1.0.0", SensorKind::Bh1750, 1000.0 / 120.0, &mut buf).expect("fits");
    assert_eq!(&buf[..n], b"$LUXBOOT,1.0.0,BH1750,8.33*55\r\n");
    let n = format_boot("1.0.0", SensorKind::Photodiode, 100.0, &mut buf).expect("fits");
    assert_eq!(&buf[..n], b"$LUXBOOT,1.0.0,PHOTODIODE,100.00*5A\r\n");
    let n = format_error(3, 541, 2, &mut buf).expect("fits");
    assert_eq!(&buf[..n], b"$LUXERR,3,541,2*19\r\n");
}

#[test]
fn frame_wraps_any_printable_body() {
    let mut buf = [0u8; MAX_FORMATTED_LEN];
    let n = format_frame(b"LUX,7,1234,nan", &mut buf).expect("fits");
    assert_eq!(&buf[..n], b"$LUX,7,1234,nan*3F\r\n");
    let n = format_frame(b"", &mut buf).expect("fits");
    assert_eq!(&buf[..n], b"$*00\r\n");
}

#[test]
fn frame_of_exactly_82_bytes_is_allowed_and_83_is_not() {
    let mut buf = [0u8; 100];
    let body = vec![b'A'; MAX_LINE_LEN - 6];
    assert_eq!(format_frame(&body, &mut buf), Ok(82));
    let body = vec![b'A'; MAX_LINE_LEN - 5];
    assert_eq!(format_frame(&body, &mut buf), Err(FormatError::TooLong { len: 83 }));
}

#[test]
fn non_finite_numbers_are_refused() {
    let mut buf = [0u8; MAX_FORMATTED_LEN];
    assert_eq!(format_sample(0, 0, f64::NAN, &mut buf), Err(FormatError::NonFinite));
    assert_eq!(format_sample(0, 0, f64::INFINITY, &mut buf), Err(FormatError::NonFinite));
    assert_eq!(format_boot("1", SensorKind::Bh1750, f64::NAN, &mut buf), Err(FormatError::NonFinite));
}

#[test]
fn huge_values_report_the_length_they_would_need() {
    let mut buf = [0u8; MAX_FORMATTED_LEN];
    // 1e70 prints as 71 digits + ".00": body "LUX,0,0," (8) + 74 = 82, line 88.
    assert_eq!(format_sample(0, 0, 1e70, &mut buf), Err(FormatError::TooLong { len: 88 }));
    assert!(matches!(
        format_sample(0, 0, f64::MAX, &mut buf),
        Err(FormatError::TooLong { len }) if len > 300
    ));
}

#[test]
fn reserved_bytes_in_text_fields_are_refused() {
    let mut buf = [0u8; MAX_FORMATTED_LEN];
    for version in ["", "1,0", "1*0", "1$0", "1\r0", "é"] {
        assert_eq!(
            format_boot(version, SensorKind::Bh1750, 8.0, &mut buf),
            Err(FormatError::InvalidField),
            "{version:?}"
        );
    }
    assert_eq!(format_boot("1.0.0", SensorKind::Other("A,B"), 8.0, &mut buf), Err(FormatError::InvalidField));
    assert_eq!(format_frame(b"LUX*1", &mut buf), Err(FormatError::InvalidField));
    assert_eq!(format_frame(b"LUX\n", &mut buf), Err(FormatError::InvalidField));
}

#[test]
fn short_output_buffer_is_reported_and_left_alone() {
    let mut buf = [0u8; 10];
    assert_eq!(format_sample(0, 181, 0.83, &mut buf), Err(FormatError::BufferTooSmall { needed: 20, available: 10 }));
    assert_eq!(buf, [0u8; 10]);
    let mut exact = [0u8; 20];
    assert_eq!(format_sample(0, 181, 0.83, &mut exact), Ok(20));
}
