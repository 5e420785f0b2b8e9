//! Reject counters by kind.

use lightseek_lux::{ParserStats, RejectKind};

#[test]
fn per_kind_counters_and_totals() {
    let stats = ParserStats {
        bad_checksum: 1,
        garbage: 2,
        overlong: 3,
        malformed: 4,
        non_finite: 5,
        out_of_range: 6,
        duplicate: 7,
        resets_banner: 2,
        resets_seq_restart: 3,
        ..ParserStats::default()
    };
    assert_eq!(stats.rejected(RejectKind::BadChecksum), 1);
    assert_eq!(stats.rejected(RejectKind::Garbage), 2);
    assert_eq!(stats.rejected(RejectKind::Overlong), 3);
    assert_eq!(stats.rejected(RejectKind::Malformed), 4);
    assert_eq!(stats.rejected(RejectKind::NonFinite), 5);
    assert_eq!(stats.rejected(RejectKind::OutOfRange), 6);
    assert_eq!(stats.rejected(RejectKind::Duplicate), 7);
    assert_eq!(stats.rejected_total(), 28);
    assert_eq!(stats.resets(), 5);
}

#[test]
fn totals_saturate_instead_of_overflowing() {
    let stats = ParserStats {
        garbage: u64::MAX,
        malformed: 10,
        resets_banner: u64::MAX,
        resets_seq_restart: 1,
        ..ParserStats::default()
    };
    assert_eq!(stats.rejected_total(), u64::MAX);
    assert_eq!(stats.resets(), u64::MAX);
}
