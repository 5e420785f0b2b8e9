//! The runtime's OS-facing pieces.

use lightseek_runtime::config::{parse_config, positive};
use lightseek_runtime::rt::{RtSettings, apply, set_fifo};
use lightseek_runtime::{ConfigError, Shutdown, load_config, monotonic_ns, sleep_until_ns};
use serde::Deserialize;

#[derive(Debug, Default, Deserialize, PartialEq)]
#[serde(default, deny_unknown_fields)]
struct Cfg {
    port: String,
    rate_hz: f64,
}

#[test]
fn sleep_until_never_returns_early() {
    let start = monotonic_ns();
    let deadline = start + 5_000_000;
    sleep_until_ns(deadline);
    assert!(monotonic_ns() >= deadline);
    // A deadline in the past returns at once.
    sleep_until_ns(start);
}

#[test]
fn config_errors_name_the_key() {
    let ok: Cfg = parse_config("t", "port = '/dev/ttyACM0'\nrate_hz = 50.0").unwrap();
    assert_eq!(ok.port, "/dev/ttyACM0");
    let e = parse_config::<Cfg>("t.toml", "prot = 'x'").unwrap_err().to_string();
    assert!(e.contains("prot") && e.contains("t.toml"), "{e}");
    let e = parse_config::<Cfg>("t.toml", "rate_hz = 'fast'").unwrap_err();
    assert_eq!(e.key(), Some("rate_hz"));
    assert!(e.to_string().starts_with("config file t.toml: `rate_hz`: TOML parse error at line 1, column 11"), "{e}");
    // The dotted path of a nested value, and of an unknown key.
    #[derive(Debug, Default, Deserialize)]
    #[serde(default, deny_unknown_fields)]
    struct Outer {
        #[allow(dead_code)] // read to be checked
        serial: Cfg,
    }
    let e = parse_config::<Outer>("t.toml", "[serial]\nrate_hz = true").unwrap_err();
    assert_eq!(e.key(), Some("serial.rate_hz"), "{e}");
    let e = parse_config::<Outer>("t.toml", "[serial]\nrate = 1.0").unwrap_err();
    assert_eq!(e.key(), Some("serial.rate"), "{e}");
    assert!(e.to_string().contains("unknown field `rate`"), "{e}");
    // A syntax error has no key, only its line.
    let e = parse_config::<Outer>("t.toml", "[serial\n").unwrap_err();
    assert_eq!(e.key(), None, "{e}");
    assert!(e.to_string().starts_with("config file t.toml: TOML parse error at line 1"), "{e}");
    assert_eq!(load_config::<Cfg>(None).unwrap(), Cfg::default());
    let e = load_config::<Cfg>(Some(std::path::Path::new("/nonexistent/x.toml"))).unwrap_err();
    assert!(matches!(e, ConfigError::Read { .. }) && e.to_string().contains("/nonexistent/x.toml"));
    let e = positive("rate_hz", -1.0).unwrap_err().to_string();
    assert!(e.contains("rate_hz") && e.contains("> 0"), "{e}");
}

#[test]
fn refused_rt_settings_are_warnings_not_errors() {
    let r = apply(&RtSettings { fifo_priority: None, mlockall: false, cpu: Some(100_000) });
    assert!(!r.pinned && r.warnings.len() == 1, "{r:?}");
    let r = apply(&RtSettings { cpu: Some(0), ..RtSettings::default() });
    assert!(r.pinned || !r.warnings.is_empty());
}

#[test]
fn fifo_priority_zero_is_refused_by_the_kernel() {
    // SCHED_FIFO's priorities are 1..=99: 0 is EINVAL whatever the process may do.
    assert_eq!(set_fifo(0).unwrap_err().raw_os_error(), Some(22));
}

#[test]
fn manual_shutdown_flag() {
    let s = Shutdown::manual();
    assert!(!s.requested());
    s.clone().request();
    assert!(s.requested());
}

#[test]
fn log_level_has_one_rule_for_every_process() {
    use lightseek_runtime::config::LogLevel;
    for (given, kept) in [
        ("info", "info"),
        ("WARN", "warn"),
        (" debug ", "debug"),
        ("info,rustdds=error", "info,rustdds=error"),
        ("motor_bridge=trace", "motor_bridge=trace"),
        ("off", "off"),
    ] {
        assert_eq!(LogLevel::new(given).unwrap().as_str(), kept, "{given}");
    }
    for bad in ["", " ", "loud", "infoo", "[[[", "info,lightseekd", "lightseekd=loud"] {
        let e = LogLevel::new(bad).unwrap_err();
        assert_eq!(e.key(), Some("log_level"), "{bad}");
        assert_eq!(
            e.to_string(),
            format!(
                "invalid config: `log_level` = {bad:?}: must be a level (off, error, warn, info, debug, trace) or a \
                 tracing filter whose directives end in one, such as info,rustdds=error or motor_bridge=trace"
            )
        );
    }
    // On deserialize too: a field of this type is checked as it is read.
    #[derive(Debug, Deserialize)]
    struct File {
        #[allow(dead_code)] // read to be checked
        log_level: LogLevel,
    }
    let e = toml::from_str::<File>("log_level = \"loud\"").unwrap_err().to_string();
    assert!(e.contains("log filter \"loud\" must be a level (off, error,"), "{e}");
    let e = lightseek_runtime::config::parse_config::<File>("f.toml", "log_level = \"loud\"").unwrap_err();
    assert_eq!(e.key(), Some("log_level"), "{e}");
    assert_eq!(LogLevel::default().as_str(), "info");
}

#[test]
fn every_log_level_the_config_accepts_tracing_accepts() {
    use lightseek_runtime::config::LogLevel;
    // lightseek-config checks log_level without tracing: what it accepts, EnvFilter must too.
    let accepted = [
        "info",
        "OFF",
        "trace",
        "info,rustdds=error",
        "motor_bridge=trace",
        "lightseekd=debug,iceoryx2=warn",
        "lightseek_bus::port=trace",
        "ros2-bridge=info",
        "a.b=warn",
        "warn,,info",
        " debug , x=error ",
    ];
    for given in accepted {
        let level = LogLevel::new(given).unwrap_or_else(|e| panic!("{given:?}: {e}"));
        assert!(tracing_subscriber::EnvFilter::try_new(level.as_str()).is_ok(), "{given:?} -> {level}");
    }
    for refused in
        ["", ",", "loud", "infoo", "[[[", "info,lightseekd", "lightseekd=loud", "=info", "a b=info", "x=info=debug"]
    {
        assert!(LogLevel::new(refused).is_err(), "{refused:?} accepted");
    }
}
