//! The sequence tracker: in order, gaps, repeats and device resets.

use lightseek_lux::{SeqVerdict, SequenceTracker};

#[test]
fn first_then_in_order() {
    let mut t = SequenceTracker::new();
    assert_eq!(t.expected_seq(), None);
    assert_eq!(t.observe(40, 4_000), SeqVerdict::First);
    assert_eq!(t.expected_seq(), Some(41));
    assert_eq!(t.observe(41, 4_010), SeqVerdict::InOrder);
    assert_eq!(t.observe(42, 4_020), SeqVerdict::InOrder);
}

#[test]
fn forward_jump_is_a_gap_with_the_missed_count() {
    let mut t = SequenceTracker::new();
    t.observe(10, 1_000);
    assert_eq!(t.observe(14, 1_040), SeqVerdict::Gap { expected_seq: 11, got_seq: 14, missed: 3 });
    assert_eq!(t.observe(15, 1_050), SeqVerdict::InOrder);
}

#[test]
fn seq_wrap_is_not_a_gap() {
    let mut t = SequenceTracker::new();
    t.observe(u32::MAX - 1, 50_000);
    assert_eq!(t.observe(u32::MAX, 50_010), SeqVerdict::InOrder);
    assert_eq!(t.observe(0, 50_020), SeqVerdict::InOrder);
    assert_eq!(t.observe(1, 50_030), SeqVerdict::InOrder);
}

#[test]
fn gap_across_the_wrap_counts_correctly() {
    let mut t = SequenceTracker::new();
    t.observe(u32::MAX - 2, 50_000);
    assert_eq!(t.observe(2, 50_060), SeqVerdict::Gap { expected_seq: u32::MAX - 1, got_seq: 2, missed: 4 });
}

#[test]
fn device_clock_wrap_is_not_a_restart() {
    let mut t = SequenceTracker::new();
    t.observe(100, u32::MAX - 5);
    assert_eq!(t.observe(101, 4), SeqVerdict::InOrder);
}

#[test]
fn same_seq_is_a_duplicate_and_keeps_the_state() {
    let mut t = SequenceTracker::new();
    t.observe(5, 500);
    assert_eq!(t.observe(5, 500), SeqVerdict::Duplicate);
    assert_eq!(t.observe(5, 510), SeqVerdict::Duplicate);
    assert_eq!(t.expected_seq(), Some(6));
    assert_eq!(t.observe(6, 510), SeqVerdict::InOrder);
}

#[test]
fn seq_going_back_is_a_restart() {
    let mut t = SequenceTracker::new();
    t.observe(500, 60_000);
    assert_eq!(t.observe(0, 15), SeqVerdict::Restart);
    assert_eq!(t.observe(1, 25), SeqVerdict::InOrder);
}

#[test]
fn clock_going_back_is_a_restart_even_if_seq_advances() {
    let mut t = SequenceTracker::new();
    t.observe(3, 60_000);
    assert_eq!(t.observe(7, 900), SeqVerdict::Restart);
    // Same seq with the clock going back: the board rebooted, not a repeated line.
    assert_eq!(t.observe(7, 100), SeqVerdict::Restart);
}

#[test]
fn banner_expects_zero_and_reports_interruption() {
    let mut t = SequenceTracker::new();
    assert!(!t.on_banner(), "nothing was tracked yet");
    assert_eq!(t.expected_seq(), Some(0));
    assert_eq!(t.observe(0, 181), SeqVerdict::InOrder);
    assert!(t.on_banner(), "a stream was interrupted");
    assert_eq!(t.observe(3, 541), SeqVerdict::Gap { expected_seq: 0, got_seq: 3, missed: 3 });
}

#[test]
fn clear_forgets_the_stream() {
    let mut t = SequenceTracker::new();
    t.observe(9, 900);
    t.clear();
    assert_eq!(t.expected_seq(), None);
    assert_eq!(t.observe(2, 100), SeqVerdict::First);
}
