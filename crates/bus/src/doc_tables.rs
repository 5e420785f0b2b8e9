//! Checks docs/bus.md against the code: every table a foreign peer relies on is parsed and
//! compared, so the documentation cannot drift from the contract.

use crate::events;
use crate::layout::PayloadLayout;
use crate::payload::ALL_LAYOUTS;
use crate::payload::{
    CommandFlags, CommandSource, EstimateFlags, HealthState, LightFlags, ModeAction, ModeCause, OperatingMode,
    PeerFlags, ProcessKind, RequestResult, TelemetryFlags, WheelStateFlags, counters, fault,
};
use crate::qos::{self, TopicQos};

fn doc() -> String {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../../docs/bus.md");
    match std::fs::read_to_string(path) {
        Ok(s) => s,
        Err(e) => panic!("cannot read {path}: {e}"),
    }
}

/// Cells of the table rows (not header or separator) that follow the line `heading` up to
/// the next heading, with surrounding backticks removed.
fn rows_after(doc: &str, heading: &str) -> Vec<Vec<String>> {
    let mut lines = doc.lines().skip_while(|l| l.trim() != heading);
    assert!(lines.next().is_some(), "docs/bus.md lacks the heading {heading:?}");
    let section = lines.take_while(|l| !l.starts_with('#'));
    let mut table: Vec<Vec<String>> = section
        .filter(|l| l.starts_with('|'))
        .map(|l| l.trim().trim_matches('|').split('|').map(|c| c.trim().trim_matches('`').to_owned()).collect())
        .collect();
    // Drop the header row and the |---| separator.
    if table.len() >= 2 && table[1].iter().all(|c| c.chars().all(|ch| matches!(ch, '-' | ':'))) {
        table.drain(..2);
    }
    table
}

/// Rows of the first table whose header row starts with `header_start`.
fn table_with_header(doc: &str, header_start: &str) -> Vec<Vec<String>> {
    let mut lines = doc.lines().skip_while(|l| !l.starts_with(header_start));
    assert!(lines.next().is_some(), "docs/bus.md lacks a table starting {header_start:?}");
    lines
        .skip(1)
        .take_while(|l| l.starts_with('|'))
        .map(|l| l.trim().trim_matches('|').split('|').map(|c| c.trim().trim_matches('`').to_owned()).collect())
        .collect()
}

fn num(cell: &str) -> usize {
    match cell.parse() {
        Ok(n) => n,
        Err(e) => panic!("not a number in docs/bus.md: {cell:?} ({e})"),
    }
}

#[test]
fn payload_field_tables_match_the_layouts() {
    let doc = doc();
    for layout in ALL_LAYOUTS {
        let heading = format!("### `{}`", layout.type_name);
        let size_line = format!("Size: {} bytes. Alignment: {} bytes.", layout.size, layout.align);
        let after: Vec<&str> = doc.lines().skip_while(|l| l.trim() != heading).take(3).collect();
        assert!(
            after.iter().any(|l| l.trim() == size_line),
            "{}: expected {size_line:?} under its heading",
            layout.type_name
        );
        let rows = rows_after(&doc, &heading);
        let documented: Vec<(usize, usize, &str, &str, &str)> =
            rows.iter().map(|r| (num(&r[0]), num(&r[1]), r[2].as_str(), r[3].as_str(), r[4].as_str())).collect();
        let code: Vec<(usize, usize, &str, &str, &str)> =
            layout.fields.iter().map(|f| (f.offset, f.size, f.name, f.c_type, f.unit)).collect();
        assert_eq!(documented, code, "{} field table", layout.type_name);
    }
}

#[test]
fn flag_tables_match_the_flag_constants() {
    let doc = doc();
    let all: [(&str, &[(&str, u32)]); 6] = [
        ("EstimateFlags", EstimateFlags::NAMES),
        ("PeerFlags", PeerFlags::NAMES),
        ("LightFlags", LightFlags::NAMES),
        ("CommandFlags", CommandFlags::NAMES),
        ("WheelStateFlags", WheelStateFlags::NAMES),
        ("TelemetryFlags", TelemetryFlags::NAMES),
    ];
    for (type_name, names) in all {
        let rows = rows_after(&doc, &format!("#### `{type_name}`"));
        let documented: Vec<(usize, String, String)> =
            rows.iter().map(|r| (num(&r[0]), r[1].clone(), r[2].clone())).collect();
        let code: Vec<(usize, String, String)> =
            names.iter().map(|(n, m)| (m.trailing_zeros() as usize, format!("{m:#x}"), (*n).to_owned())).collect();
        assert_eq!(documented, code, "{type_name} table");
    }
}

#[test]
fn service_table_matches_types_and_sizes() {
    let doc = doc();
    let rows = table_with_header(&doc, "| service | payload type name |");
    let expected: [(&str, &PayloadLayout); 11] = [
        ("lightseek/light", ALL_LAYOUTS[0]),
        ("lightseek/wheel_cmd", ALL_LAYOUTS[1]),
        ("lightseek/wheel_state", ALL_LAYOUTS[2]),
        ("lightseek/telemetry", ALL_LAYOUTS[3]),
        ("lightseek/health/<process>", ALL_LAYOUTS[4]),
        ("lightseek/mode", ALL_LAYOUTS[5]),
        ("lightseek/mode_request", ALL_LAYOUTS[6]),
        ("lightseek/manual_cmd", ALL_LAYOUTS[7]),
        ("lightseek/battery", ALL_LAYOUTS[8]),
        ("lightseek/estimate", ALL_LAYOUTS[9]),
        ("lightseek/fleet_peer", ALL_LAYOUTS[10]),
    ];
    assert_eq!(rows.len(), expected.len());
    for (row, (name, layout)) in rows.iter().zip(expected) {
        assert_eq!(row[0], name);
        assert_eq!(row[1], layout.type_name);
        assert_eq!((num(&row[2]), num(&row[3])), (layout.size, layout.align), "{name}");
    }
    let segments: Vec<String> = ProcessKind::ALL.iter().map(|k| format!("`{}`", k.service_segment())).collect();
    let line = format!("`<process>` is one of {}.", segments.join(", "));
    assert!(doc.contains(&line), "missing {line:?}");
}

#[test]
fn qos_table_matches_qos_rs() {
    let doc = doc();
    let rows = table_with_header(&doc, "| service | history |");
    let expected: [(&str, TopicQos); 11] = [
        ("light", qos::LIGHT),
        ("wheel_cmd", qos::WHEEL_CMD),
        ("wheel_state", qos::WHEEL_STATE),
        ("telemetry", qos::TELEMETRY),
        ("health/<process>", qos::HEALTH),
        ("mode", qos::MODE),
        ("mode_request", qos::MODE_REQUEST),
        ("manual_cmd", qos::MANUAL_CMD),
        ("battery", qos::BATTERY),
        ("estimate", qos::ESTIMATE),
        ("fleet_peer", qos::FLEET_PEER),
    ];
    assert_eq!(rows.len(), expected.len());
    for (row, (name, q)) in rows.iter().zip(expected) {
        let d = q.data;
        assert_eq!(row[0], name);
        let documented: Vec<usize> = row[1..7].iter().map(|c| num(c)).collect();
        assert_eq!(
            documented,
            vec![
                d.history_size,
                d.subscriber_max_buffer_size,
                d.subscriber_buffer_size,
                d.max_publishers,
                d.max_subscribers,
                d.max_nodes
            ],
            "{name}"
        );
        assert_eq!(row[7], if d.safe_overflow { "yes" } else { "no" }, "{name}");
        assert_eq!(d.subscriber_max_borrowed_samples, 2, "{name}: doc says 2");
        assert_eq!(d.publisher_max_loaned_samples, 2, "{name}: doc says 2");
        assert_eq!(format!("{:?}", d.backpressure), "DiscardData", "{name}");
        // One notifier per publisher: the event QoS is the shared one but for that.
        assert_eq!(q.event.max_notifiers, d.max_publishers, "{name}");
        assert_eq!(qos::EventQos { max_notifiers: qos::EVENT.max_notifiers, ..q.event }, qos::EVENT, "{name}");
    }
    let e = qos::EVENT;
    let sentence = format!(
        "at most {} notifier (on the publisher's side), at most {} listeners (one per \
         subscriber), at most {} nodes, the largest event id {}, and no deadline.",
        e.max_notifiers, e.max_listeners, e.max_nodes, e.event_id_max_value
    );
    let flat = doc.split_whitespace().collect::<Vec<_>>().join(" ");
    assert!(flat.contains(&sentence), "missing {sentence:?}");
}

#[test]
fn event_table_matches_event_ids() {
    let doc = doc();
    let rows = table_with_header(&doc, "| id | name | emitted |");
    let documented: Vec<(usize, &str)> = rows.iter().map(|r| (num(&r[0]), r[1].as_str())).collect();
    assert_eq!(
        documented,
        vec![
            (events::SAMPLE_SENT.as_value(), "SAMPLE_SENT"),
            (events::PUBLISHER_CONNECTED.as_value(), "PUBLISHER_CONNECTED"),
            (events::PUBLISHER_DISCONNECTED.as_value(), "PUBLISHER_DISCONNECTED"),
            (events::PUBLISHER_DEAD.as_value(), "PUBLISHER_DEAD"),
        ]
    );
}

#[test]
fn health_code_tables_match_the_enums() {
    let doc = doc();
    let process_rows = table_with_header(&doc, "| `process` | name |");
    let documented: Vec<(u32, String, String)> =
        process_rows.iter().map(|r| (num(&r[0]) as u32, r[1].clone(), r[2].clone())).collect();
    let code: Vec<(u32, String, String)> =
        ProcessKind::ALL.iter().map(|k| (k.code(), format!("{k:?}"), k.service_segment().to_owned())).collect();
    assert_eq!(documented, code, "process table");

    let state_rows = table_with_header(&doc, "| `state` | name |");
    for row in &state_rows {
        let state = HealthState::from_code(num(&row[0]) as u32);
        assert_eq!(state.map(|s| format!("{s:?}")).as_deref(), Some(row[1].as_str()));
    }
    assert_eq!(state_rows.len(), 4);

    let fault_rows = table_with_header(&doc, "| `fault` | name |");
    for row in &fault_rows {
        assert_eq!(fault::name(num(&row[0]) as u32), row[1], "fault {}", row[0]);
    }
    assert_eq!(fault_rows.len(), 8);
    assert_eq!(fault::name(fault_rows.len() as u32), "unknown", "undocumented fault code");
}

#[test]
fn counter_table_matches_the_slot_constants() {
    let doc = doc();
    let rows = table_with_header(&doc, "| slot | sensor_driver |");
    assert_eq!(rows.len(), crate::payload::HEALTH_COUNTERS);
    for (slot, row) in rows.iter().enumerate() {
        assert_eq!(num(&row[0]), slot);
        for (column, process) in ProcessKind::ALL.iter().enumerate() {
            let name = counters::names(*process)[slot].to_lowercase();
            assert_eq!(row[column + 1], name, "slot {slot} of {process:?}");
        }
    }
    let header: Vec<&str> = ProcessKind::ALL.iter().map(|k| k.service_segment()).collect();
    assert!(doc.contains(&format!("| slot | {} |", header.join(" | "))));
}

/// `(code, name)` of every row of the table whose header starts with `header_start`.
fn code_rows(doc: &str, header_start: &str) -> Vec<(u32, String)> {
    table_with_header(doc, header_start).iter().map(|r| (num(&r[0]) as u32, r[1].clone())).collect()
}

#[test]
fn mode_code_tables_match_the_enums() {
    let doc = doc();
    fn code<T: Copy>(all: &[T], code: fn(T) -> u32, name: fn(T) -> &'static str) -> Vec<(u32, String)> {
        all.iter().map(|v| (code(*v), name(*v).to_owned())).collect()
    }
    assert_eq!(
        code_rows(&doc, "| `mode` | name |"),
        code(OperatingMode::ALL, OperatingMode::code, OperatingMode::name)
    );
    assert_eq!(code_rows(&doc, "| `cause` | name |"), code(ModeCause::ALL, ModeCause::code, ModeCause::name));
    assert_eq!(
        code_rows(&doc, "| `request_result` | name |"),
        code(RequestResult::ALL, RequestResult::code, RequestResult::name)
    );
    assert_eq!(code_rows(&doc, "| `action` | name |"), code(ModeAction::ALL, ModeAction::code, ModeAction::name));
    assert_eq!(
        code_rows(&doc, "| `source` | name |"),
        code(CommandSource::ALL, CommandSource::code, CommandSource::name)
    );
}
