//! Property tests: formatted lines parse back, arbitrary bytes never panic the parser.

mod common;

use common::{Ev, feed, sample_line};
use lightseek_lux::{LineParser, MAX_FORMATTED_LEN, ParserConfig, Record, format_sample, parse_line};
use proptest::prelude::*;

proptest! {
    #![proptest_config(ProptestConfig::with_cases(512))]

    /// Any bytes, in any chunking: no panic, the same events as a one-shot feed, and
    /// every byte counted.
    #[test]
    fn arbitrary_bytes_never_panic(
        bytes in proptest::collection::vec(any::<u8>(), 0..600),
        cuts in proptest::collection::vec(any::<usize>(), 0..8),
    ) {
        let mut whole = LineParser::default();
        let expected = feed(&mut whole, &bytes);

        let mut cuts: Vec<usize> = cuts.into_iter().map(|c| c % (bytes.len() + 1)).collect();
        cuts.sort_unstable();
        let mut chunked = LineParser::default();
        let mut got = Vec::new();
        let mut start = 0;
        for cut in cuts.into_iter().chain([bytes.len()]) {
            got.extend(feed(&mut chunked, &bytes[start..cut]));
            start = cut;
        }
        prop_assert_eq!(got, expected);
        prop_assert_eq!(chunked.stats(), whole.stats());
        prop_assert_eq!(whole.stats().bytes, bytes.len() as u64);
    }

    /// Bytes biased towards protocol characters, so deep parser paths are exercised.
    #[test]
    fn protocol_like_bytes_never_panic(
        bytes in proptest::collection::vec(
            prop_oneof![
                Just(b'$'), Just(b'*'), Just(b','), Just(b'\r'), Just(b'\n'), Just(b'.'),
                Just(b'-'), Just(b'e'), b'0'..=b'9', b'A'..=b'Z', any::<u8>(),
            ],
            0..400,
        ),
        prefix in prop_oneof![Just(&b"$LUX,"[..]), Just(&b"$LUXBOOT,"[..]), Just(&b"$LUXERR,"[..])],
    ) {
        let mut p = LineParser::default();
        let mut input = prefix.to_vec();
        input.extend_from_slice(&bytes);
        // Only that nothing panics matters here.
        std::hint::black_box(feed(&mut p, &input));
        if let Ok(parsed) = parse_line(&input, &ParserConfig::default()) {
            std::hint::black_box(parsed);
        }
    }

    /// format -> parse returns the same counters and the value rounded to 2 decimals.
    #[test]
    fn format_then_parse_round_trips(
        seq in any::<u32>(),
        device_ms in any::<u32>(),
        value in 0.0f64..=100_000.0,
    ) {
        let mut buf = [0u8; MAX_FORMATTED_LEN];
        let n = format_sample(seq, device_ms, value, &mut buf).expect("always fits");
        let parsed = parse_line(&buf[..n], &ParserConfig::default());
        let rounded: f64 = format!("{value:.2}").parse().expect("decimal");
        prop_assert_eq!(parsed, Ok(Record::Sample { seq, device_ms, value: rounded }));
        prop_assert!((rounded - value).abs() <= 0.005 + 1e-9);
    }

    /// Garbage before every line never costs a line: each `$` resynchronises.
    #[test]
    fn garbage_before_lines_never_loses_a_sample(
        start in any::<u32>(),
        junk in proptest::collection::vec(proptest::collection::vec(any::<u8>(), 0..40), 1..20),
    ) {
        let mut bytes = Vec::new();
        let mut expected = Vec::new();
        for (i, junk) in junk.iter().enumerate() {
            let seq = start.wrapping_add(i as u32);
            let device_ms = 1_000u32.wrapping_add(10 * i as u32);
            let value = i as f64 * 1.25;
            bytes.extend_from_slice(junk);
            bytes.extend(sample_line(seq, device_ms, value));
            expected.push(Ev::Sample { seq, device_ms, value });
        }
        let mut p = LineParser::default();
        let samples: Vec<Ev> = feed(&mut p, &bytes)
            .into_iter()
            .filter(|e| matches!(e, Ev::Sample { .. }))
            .collect();
        prop_assert_eq!(samples, expected);
        prop_assert_eq!(p.stats().gaps, 0);
    }
}
