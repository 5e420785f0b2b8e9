//! The config layer's rules, each with the key its error names.
#![allow(clippy::unwrap_used, clippy::expect_used)] // tests: a panic is the failure report

use lightseek_config::{
    BusPrefix, BusSection, ConfigError, FifoPriority, InvalidValue, LogLevel, NonNegative, Positive, RtSettings,
    parse_config, positive,
};
use serde::Deserialize;

#[derive(Debug, Default, Deserialize)]
#[serde(default, deny_unknown_fields)]
struct File {
    log_level: LogLevel,
    bus: BusSection,
    rt: RtSettings,
    period_s: Option<Positive>,
    timeout_s: Option<NonNegative>,
    #[serde(rename = "prefix")]
    bare_prefix: Option<BusPrefix>,
}

fn parse_key(text: &str) -> String {
    let e = parse_config::<File>("t.toml", text).unwrap_err();
    assert!(matches!(e, ConfigError::Parse { .. }), "{e}");
    e.key().unwrap_or_default().to_owned()
}

#[test]
fn a_value_refused_as_read_is_named_by_its_dotted_key() {
    let ok: File =
        parse_config("t.toml", "log_level = 'debug'\n[bus]\nprefix = 'x/y'\n[rt]\nfifo_priority = 50").unwrap();
    assert_eq!((ok.log_level.as_str(), ok.bus.prefix.as_str(), ok.rt.fifo_priority), ("debug", "x/y", Some(50)));
    assert_eq!(parse_key("log_level = 'loud'"), "log_level");
    let e = parse_config::<File>("t.toml", "log_level = 'loud'").unwrap_err().to_string();
    assert!(
        e.starts_with("config file t.toml: `log_level`: ") && e.contains("log filter \"loud\" must be a level"),
        "{e}"
    );
    assert_eq!(parse_key("[rt]\nfifo_priority = 0"), "rt.fifo_priority");
    assert_eq!(parse_key("period_s = 0.0"), "period_s");
    assert_eq!(parse_key("timeout_s = -1.0"), "timeout_s");
    assert_eq!(parse_key("prefix = 'a//b'"), "prefix");
    assert_eq!(parse_key("[bus]\nprefix = 'a b'"), "bus.prefix");
    let e = parse_config::<File>("t.toml", "[bus]\nprefix = 'a b'").unwrap_err().to_string();
    assert!(
        e.starts_with("config file t.toml: `bus.prefix`: ") && e.contains("service prefix \"a b\" has invalid"),
        "{e}"
    );
    assert_eq!(parse_config::<File>("t.toml", "").unwrap().bus, BusSection { prefix: BusPrefix::default() });
    assert_eq!(parse_key("[bus]\nprefx = 'a'"), "bus.prefx");
    let e = parse_config::<File>("t.toml", "[bus\n").unwrap_err();
    assert_eq!(e.key(), None, "{e}");
}

#[test]
fn a_rule_broken_after_reading_names_the_key() {
    let e = RtSettings { fifo_priority: Some(100), ..RtSettings::default() }.check().unwrap_err();
    assert_eq!(e.to_string(), "invalid config: `rt.fifo_priority` = 100: must be within 1..=99");
    assert!(FifoPriority::try_from(99).is_ok() && FifoPriority::try_from(0).is_err());
    assert_eq!(positive("x.y", -1.0).unwrap_err().to_string(), "invalid config: `x.y` = -1: must be finite and > 0");
    assert_eq!(ConfigError::rule("a.b", "message").key(), Some("a.b"));
}

#[test]
fn a_flag_is_parsed_by_the_same_rules_without_the_key() {
    // clap puts the flag's name before these (`invalid value 'loud' for '--log-level <LEVEL>': ...`).
    assert_eq!("WARN".parse::<LogLevel>().unwrap().as_str(), "warn");
    let e = "loud".parse::<LogLevel>().unwrap_err().to_string();
    assert!(e.starts_with("log filter \"loud\" must be a level (off, error, warn, info, debug, trace) or"), "{e}");
    assert_eq!(LogLevel::new("loud").unwrap_err().key(), Some("log_level"));
    assert_eq!("x/y".parse::<BusPrefix>().unwrap().as_str(), "x/y");
    let e = "a b".parse::<BusPrefix>().unwrap_err().to_string();
    assert!(e.starts_with("service prefix \"a b\" has invalid character ' '"), "{e}");
}

#[test]
fn an_invalid_value_is_prefixed_with_its_table() {
    let e = InvalidValue::new("esc.c", 0.0, "must be > 0").within("controller");
    assert_eq!(e.key(), "controller.esc.c");
    assert_eq!(e.to_string(), "invalid config: `controller.esc.c` = 0: must be > 0");
    assert_eq!(ConfigError::from(e).key(), Some("controller.esc.c"));
}
