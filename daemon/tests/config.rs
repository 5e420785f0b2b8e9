//! The daemon's config: a preset or `[controller]` (never both), the daemon-level keys over
//! the controller's, and validation into the ValidDaemonConfig the loop runs on.
#![allow(clippy::unwrap_used, clippy::expect_used)] // test helpers: a panic is the failure report

use lightseek_control::{ControllerConfig, DriveConfig, presets};
use lightseek_core::Design;
use lightseek_daemon::{Cli, ControllerSource, DaemonConfig, DaemonConfigError, StartMode, ValidDaemonConfig};
use lightseek_tb3::{DiffDriveGeometry, DriveLimits};

fn parse(text: &str) -> DaemonConfig {
    toml::from_str(text).unwrap()
}

fn valid(text: &str) -> ValidDaemonConfig {
    parse(text).validate().unwrap_or_else(|e| panic!("{text}: {e}"))
}

fn error(text: &str) -> DaemonConfigError {
    parse(text).validate().expect_err(text)
}

/// The tb3 preset's `[controller]`, as a daemon file would carry it inline, after `extra`.
fn inline_tb3(extra: &str) -> String {
    inline(extra, presets::load_controller("tb3").unwrap())
}

fn inline(extra: &str, controller: ControllerConfig) -> String {
    #[derive(serde::Serialize)]
    struct File {
        controller: ControllerConfig,
    }
    format!("{extra}\n{}", toml::to_string(&File { controller }).unwrap())
}

#[test]
fn no_file_means_the_tb3_preset_at_100_hz() {
    let v = DaemonConfig::default().validate().unwrap();
    assert_eq!(v.source(), &ControllerSource::Preset("tb3".into()));
    assert_eq!(v.rate_hz(), 100.0);
    assert_eq!(v.period_ns(), 10_000_000);
    assert_eq!(v.prefix().as_str(), "lightseek");
    assert_eq!(v.log_level(), "info");
    assert_eq!(v.start_mode(), StartMode::Paused, "the shipped default never drives off at boot");
    let c = v.controller();
    assert_eq!(c.dt_s(), 0.01);
    assert_eq!(c.sample_timeout_ns(), 60_000_000, "3 periods of the 50 Hz sensor the tb3 preset expects");
    assert_eq!(c.frozen_timeout_ns(), 1_000_000_000);
    assert_eq!(*c.drive(), DriveConfig::TB3_BURGER);
    let tb3 = presets::load_controller("tb3").unwrap();
    assert_eq!(c.config().esc, tb3.esc);
    assert_eq!(c.config().gekf, tb3.gekf);
}

#[test]
fn a_named_preset_and_an_inline_controller_give_the_same_controller() {
    let named = valid("preset = \"tb3\"\n");
    let inline = valid(&inline_tb3(""));
    assert_eq!(inline.source(), &ControllerSource::Inline);
    assert_eq!(named.controller().config(), inline.controller().config());
    assert_eq!(named.controller().sample_timeout_ns(), inline.controller().sample_timeout_ns());
}

#[test]
fn preset_and_controller_together_are_refused() {
    let e = error(&inline_tb3("preset = \"tb3\""));
    assert!(matches!(e, DaemonConfigError::BothControllerSources { .. }), "{e}");
    assert_eq!(e.key(), "preset");
    assert!(e.to_string().contains("[controller]") && e.to_string().contains("preset"), "{e}");
}

#[test]
fn the_command_line_preset_replaces_the_files_controller() {
    let mut cfg = parse(&inline_tb3(""));
    let cli = <Cli as clap::Parser>::parse_from(["lightseekd", "--preset", "tb3-moving", "--rate-hz", "50"]);
    cfg.apply_cli(&cli);
    let v = cfg.validate().unwrap();
    assert_eq!(v.source(), &ControllerSource::Preset("tb3-moving".into()));
    assert_eq!(v.rate_hz(), 50.0);
}

#[test]
fn daemon_keys_override_the_controllers() {
    // The controller asks for its own timeouts and a classic design; the daemon's keys win.
    let mut own = presets::load_controller("tb3").unwrap();
    own.sample_timeout_s = Some(0.5);
    own.frozen_timeout_s = 2.0;
    own.dt_s = 0.005;
    let text = inline(
        "design = \"classic\"\nsample_timeout_ms = 100.0\nfrozen_timeout_ms = 0.0\nrate_hz = 200.0",
        own.clone(),
    );
    let v = valid(&text);
    let c = v.controller();
    assert_eq!(c.config().esc.design, Design::Classic);
    assert_eq!(c.sample_timeout_ns(), 100_000_000);
    assert_eq!(c.frozen_timeout_ns(), 0);
    assert_eq!(c.dt_s(), 0.005, "dt_s is the loop period");
    assert_eq!(v.period_ns(), 5_000_000);
    assert_eq!(v.tuned_dt_s(), None, "rate_hz and dt_s agree");
    // Without the daemon's keys, the controller's own values hold.
    let c = valid(&inline("", own)).controller().clone();
    assert_eq!(c.sample_timeout_ns(), 500_000_000);
    assert_eq!(c.frozen_timeout_ns(), 2_000_000_000);
}

#[test]
fn the_loop_period_has_one_source() {
    // Without rate_hz the controller's dt_s is the period: the tb3 preset's 0.01 s.
    let v = valid("preset = \"tb3\"\n");
    assert_eq!((v.rate_hz(), v.period_ns(), v.tuned_dt_s()), (100.0, 10_000_000, None));
    let mut slow = presets::load_controller("tb3").unwrap();
    slow.dt_s = 0.02;
    let v = valid(&inline("", slow.clone()));
    assert_eq!((v.rate_hz(), v.period_ns(), v.controller().dt_s()), (50.0, 20_000_000, 0.02));
    // rate_hz runs a preset at another rate than it was tuned at, and says so.
    let v = valid("preset = \"tb3\"\nrate_hz = 200.0\n");
    assert_eq!((v.rate_hz(), v.period_ns(), v.tuned_dt_s()), (200.0, 5_000_000, Some(0.01)));
    // An inline [controller] and rate_hz in the same file must agree: both keys are named.
    let e = error(&inline("rate_hz = 100.0", slow.clone()));
    assert!(matches!(e, DaemonConfigError::LoopPeriodConflict { .. }), "{e}");
    assert_eq!(e.key(), "rate_hz");
    assert_eq!(
        e.to_string(),
        "`rate_hz` = 100 and `controller.dt_s` = 0.02 both set the loop period and disagree (100 Hz is a \
         period of 0.01 s): give one of them (remove `rate_hz` to run at `controller.dt_s`, or write \
         `controller.dt_s = 0.01`)"
    );
    // The flag is the key: the same rule.
    let mut cfg = parse(&inline("", slow.clone()));
    cfg.apply_cli(&<Cli as clap::Parser>::parse_from(["lightseekd", "--rate-hz", "100"]));
    assert!(matches!(cfg.validate(), Err(DaemonConfigError::LoopPeriodConflict { .. })));
    assert_eq!(valid(&inline("rate_hz = 50.0", slow)).period_ns(), 20_000_000);
    // Without rate_hz the controller's dt_s must be a period the loop can run.
    let mut fast = presets::load_controller("tb3").unwrap();
    fast.dt_s = 0.0005;
    let e = error(&inline("", fast));
    assert_eq!(e.key(), "controller.dt_s", "{e}");
    assert!(e.to_string().contains("1..=1000 Hz"), "{e}");
}

#[test]
fn a_slow_loop_raises_the_sample_period_but_not_the_default_timeout() {
    // At 20 Hz the loop is slower than the 50 Hz sensor: one sample per tick is used, and the
    // stale timeout still counts periods of the sensor the controller expects.
    let v = valid("rate_hz = 20.0\n");
    assert_eq!(v.controller().dt_s(), 0.05);
    assert_eq!(v.controller().sample_period_s(), 0.05);
    assert_eq!(v.controller().sample_timeout_ns(), 60_000_000);
}

#[test]
fn every_error_names_its_key() {
    for (text, key) in [
        ("rate_hz = 5000.0\n", "rate_hz"),
        ("rate_hz = 0.5\n", "rate_hz"),
        // 1 Hz is far too slow for the tb3 preset's 3.1 s dither period: rate_hz is the key to change.
        ("rate_hz = 1.0\n", "rate_hz"),
        ("preset = \"\"\n", "preset"),
        ("preset = \"nope\"\n", "preset"),
        ("preset = \"seed-sim\"\n", "controller.drive.kind"),
    ] {
        let e = error(text);
        assert_eq!(e.key(), key, "{text}: {e}");
        assert!(e.to_string().contains(key.rsplit('.').next().unwrap()), "{text}: {e}");
    }
    let e = error("preset = \"seed-sim\"\n");
    assert!(e.to_string().contains("TB3"), "{e}");
    let e = error("rate_hz = 1.0\n");
    assert!(e.to_string().contains("dither period"), "{e}");
}

#[test]
fn a_value_refused_as_it_is_read_is_named_by_its_dotted_key() {
    // rt.fifo_priority, log_level and bus.prefix are validating types: the file does not even parse.
    for (text, key, rule) in [
        ("[bus]\nprefix = \"bad prefix/\"\n", "bus.prefix", "service prefix \"bad prefix/\" has invalid character ' '"),
        ("[rt]\nfifo_priority = 0\n", "rt.fifo_priority", "0: must be within 1..=99"),
        ("log_level = \"loud\"\n", "log_level", "log filter \"loud\" must be a level"),
        ("sample_timeout_ms = -5.0\n", "sample_timeout_ms", "-5: must be finite and > 0"),
        ("sample_timeout_ms = nan\n", "sample_timeout_ms", "NaN: must be finite and > 0"),
        ("frozen_timeout_ms = -1.0\n", "frozen_timeout_ms", "-1: must be finite and >= 0"),
    ] {
        let e = lightseek_runtime::config::parse_config::<DaemonConfig>("d.toml", text).unwrap_err();
        assert_eq!(e.key(), Some(key), "{text}: {e}");
        assert!(e.to_string().starts_with(&format!("config file d.toml: `{key}`: TOML parse error")), "{e}");
        assert!(e.to_string().contains(rule), "{text}: {e}");
    }
    // A flag is checked by the same rules.
    let mut cfg = parse("");
    cfg.apply_cli(&<Cli as clap::Parser>::parse_from(["lightseekd", "--fifo-priority", "0"]));
    assert_eq!(cfg.validate().unwrap_err().key(), "rt.fifo_priority");
    let e = <Cli as clap::Parser>::try_parse_from(["lightseekd", "--log-level", "loud"]).unwrap_err();
    assert!(
        e.to_string().contains("invalid value 'loud' for '--log-level <LOG_LEVEL>': log filter \"loud\" must be"),
        "{e}"
    );
    let e = <Cli as clap::Parser>::try_parse_from(["lightseekd", "--prefix", "bad prefix/"]).unwrap_err();
    assert!(e.to_string().contains("invalid value 'bad prefix/' for '--prefix <PREFIX>': service prefix"), "{e}");
    assert_eq!(valid("log_level = \"WARN\"\n").log_level(), "warn");
    let e = <Cli as clap::Parser>::try_parse_from(["lightseekd", "--sample-timeout-ms", "0"]).unwrap_err();
    assert!(e.to_string().contains("0: must be finite and > 0"), "{e}");
    // An integer is a number too.
    assert_eq!(valid("sample_timeout_ms = 100\n").controller().sample_timeout_ns(), 100_000_000);
}

#[test]
fn inline_controller_errors_name_the_controller_key() {
    let mut c = presets::load_controller("tb3").unwrap();
    c.esc.c = -3.0;
    let e = error(&inline("", c));
    assert_eq!(e.key(), "controller.esc.c");
    assert!(e.to_string().contains("[controller]"), "{e}");
    let mut c = presets::load_controller("tb3").unwrap();
    c.drive = DriveConfig::DiffDrive {
        geometry: DiffDriveGeometry::TB3_BURGER,
        limits: DriveLimits { max_linear_mps: 0.5, ..DriveLimits::TB3_BURGER },
        ticks_per_rev: 4096,
    };
    let e = error(&inline("", c));
    assert_eq!(e.key(), "controller.drive.limits.max_linear_mps", "{e}");
    let text = inline_tb3("").replace("[controller.esc]", "[controller.esc]\nkc = 1.0");
    let e = toml::from_str::<DaemonConfig>(&text).unwrap_err();
    assert!(e.to_string().contains("kc"), "{e}");
}

#[test]
fn a_preset_file_path_works() {
    let dir = std::env::temp_dir().join(format!("lightseekd-config-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    // A file with only [controller] is a preset for the daemon.
    let path = dir.join("gains.toml");
    std::fs::write(&path, inline_tb3("")).unwrap();
    let v = valid(&format!("preset = {:?}\n", path.to_str().unwrap()));
    assert_eq!(v.source(), &ControllerSource::Preset(path.to_str().unwrap().into()));
    let e = error(&format!("preset = {:?}\n", dir.join("missing.toml").to_str().unwrap()));
    assert_eq!(e.key(), "preset");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn the_deployed_example_is_valid_with_its_preset_and_with_its_inline_controller() {
    let text =
        std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/../deploy/config/lightseekd.toml")).unwrap();
    let v = valid(&text);
    assert_eq!(v.source(), &ControllerSource::Preset("tb3".into()));
    assert_eq!(v.rate_hz(), 100.0);
    assert_eq!(v.start_mode(), StartMode::Paused, "the shipped robot does not drive off at boot");
    // Uncomment the example [controller] and drop the preset line: the same controller.
    let start = text.find("# [controller]").unwrap();
    let inline: String = text[start..].lines().map(|l| format!("{}\n", l.strip_prefix("# ").unwrap_or(l))).collect();
    let head = text[..start].replace("preset = \"tb3\"", "");
    let w = valid(&format!("{head}{inline}"));
    assert_eq!(w.source(), &ControllerSource::Inline);
    let tb3 = presets::load_controller("tb3").unwrap();
    assert_eq!(w.controller().config().esc, tb3.esc);
    assert_eq!(w.controller().config().gekf, tb3.gekf);
    assert_eq!(w.controller().sample_timeout_ns(), v.controller().sample_timeout_ns());
}

#[test]
fn the_start_mode_comes_from_the_file_or_the_flag() {
    assert_eq!(valid("start_mode = \"seeking\"\n").start_mode(), StartMode::Seeking);
    assert_eq!(valid("start_mode = \"paused\"\n").start_mode(), StartMode::Paused);
    let e = toml::from_str::<DaemonConfig>("start_mode = \"manual\"\n").expect_err("manual is no start mode");
    assert!(e.to_string().contains("paused") && e.to_string().contains("seeking"), "{e}");
    let mut cfg = parse("start_mode = \"paused\"\n");
    cfg.apply_cli(&<Cli as clap::Parser>::parse_from(["lightseekd", "--start-mode", "seeking"]));
    assert_eq!(cfg.validate().unwrap().start_mode(), StartMode::Seeking);
    let v = valid("").with_start_mode(StartMode::Seeking);
    assert_eq!(v.start_mode(), StartMode::Seeking);
}
