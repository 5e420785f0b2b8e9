//! The shipped Foxglove layout (deploy/foxglove/lightseek-layout.json) names only channels
//! the recorder writes, and field paths its messages have.

#![allow(clippy::unwrap_used, clippy::expect_used)]

use lightseek_bus::ProcessKind;
use lightseek_record::topics;

fn strings(v: &serde_json::Value, out: &mut Vec<String>) {
    match v {
        serde_json::Value::String(s) => out.push(s.clone()),
        serde_json::Value::Array(a) => a.iter().for_each(|x| strings(x, out)),
        serde_json::Value::Object(o) => o.iter().for_each(|(k, x)| {
            out.push(k.clone());
            strings(x, out);
        }),
        _ => {}
    }
}

#[test]
fn the_layout_names_recorded_channels_and_fields() {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../../deploy/foxglove/lightseek-layout.json");
    let layout: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap();
    let mut known: Vec<String> = [
        topics::ODOM_POSE,
        topics::ODOM_PATH,
        topics::TRUTH_POSE,
        topics::TRUTH_PATH,
        topics::LAMP,
        topics::FLEET,
        topics::PLOT_LIGHT,
        topics::PLOT_ESC,
        topics::PLOT_CMD,
    ]
    .map(str::to_owned)
    .to_vec();
    known.extend(ProcessKind::ALL.map(topics::plot_health));
    let fields = [
        (topics::PLOT_LIGHT, &["value", "f"][..]),
        (topics::PLOT_ESC, &["a_x", "a_y", "j_x", "j_y", "grad_x", "grad_y", "grad_norm"][..]),
        (topics::PLOT_CMD, &["linear_mps", "angular_radps", "left_radps", "right_radps"][..]),
    ];
    let mut all = Vec::new();
    strings(&layout["configById"], &mut all);
    let mut used = 0;
    for s in all.iter().filter(|s| {
        s.starts_with("/") && !s.contains("move_base") && !s.contains("clicked") && !s.contains("initialpose")
    }) {
        let (topic, field) = s.split_once('.').map_or((s.as_str(), None), |(t, f)| (t, Some(f)));
        assert!(known.iter().any(|k| k == topic), "layout names {topic}, which the recorder does not write");
        if let Some(f) = field {
            let ok = fields.iter().any(|(t, fs)| *t == topic && fs.contains(&f));
            assert!(ok, "layout plots {topic}.{f}, which the message does not have");
        }
        used += 1;
    }
    assert!(used >= 15, "{used} channel references");
}
