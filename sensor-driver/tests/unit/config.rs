use lightseek_runtime::config::parse_config;
use lightseek_sensor_driver::cli::Cli;
use lightseek_sensor_driver::config::{FileConfig, Settings};

fn validate(config: &FileConfig) -> Result<Settings, String> {
    Settings::validate(config, false).map_err(|e| e.to_string())
}

fn parse(text: &str) -> Result<FileConfig, String> {
    parse_config::<FileConfig>("test.toml", text).map_err(|e| e.to_string())
}

fn err_of(config: &FileConfig) -> String {
    match validate(config) {
        Ok(s) => panic!("expected an error, got {s:?}"),
        Err(e) => e,
    }
}

#[test]
fn defaults_match_the_documented_values() {
    let s = match validate(&FileConfig::default()) {
        Ok(s) => s,
        Err(e) => panic!("{e}"),
    };
    assert_eq!(s.port(), "/dev/lightsensor");
    assert_eq!(s.baud(), 115_200);
    assert_eq!(s.read_timeout_ms(), 20);
    assert_eq!((s.reconnect_min_ms(), s.reconnect_max_ms()), (100, 500));
    assert_eq!(s.names().prefix(), "lightseek");
    assert_eq!(s.parser().max_value(), 100_000.0);
    assert_eq!(s.health_period_ms(), 1_000);
    assert_eq!(s.log_level(), "info");
    assert!(!s.wait_for_port());
}

#[test]
fn empty_file_is_the_defaults() {
    assert_eq!(parse(""), Ok(FileConfig::default()));
}

#[test]
fn file_values_are_read() {
    let text = r#"
log_level = "debug"
[serial]
port = "/dev/ttyACM0"
baud = 57600
read_timeout_ms = 5
reconnect_min_ms = 10
reconnect_max_ms = 10
[bus]
prefix = "robot1/lightseek"
[parser]
max_value = 1023.0
[health]
period_ms = 250
"#;
    let s = match parse(text).and_then(|c| validate(&c)) {
        Ok(s) => s,
        Err(e) => panic!("{e}"),
    };
    assert_eq!(s.port(), "/dev/ttyACM0");
    assert_eq!(s.baud(), 57_600);
    assert_eq!(s.read_timeout_ms(), 5);
    assert_eq!((s.reconnect_min_ms(), s.reconnect_max_ms()), (10, 10));
    assert_eq!(s.names().prefix(), "robot1/lightseek");
    assert_eq!(s.parser().max_value(), 1023.0);
    assert_eq!(s.health_period_ms(), 250);
    assert_eq!(s.log_level(), "debug");
}

#[test]
fn flags_override_the_file() {
    let mut c = match parse("[serial]\nport = \"/dev/a\"\nbaud = 9600\n[bus]\nprefix = \"p\"\n") {
        Ok(c) => c,
        Err(e) => panic!("{e}"),
    };
    let cli = Cli {
        port: Some("/dev/b".into()),
        baud: Some(230_400),
        prefix: Some("q".parse().unwrap()),
        max_value: Some(5.0),
        log_level: Some("WARN".parse().unwrap()),
        ..Cli::default()
    };
    c.apply_cli(&cli);
    let s = match validate(&c) {
        Ok(s) => s,
        Err(e) => panic!("{e}"),
    };
    assert_eq!((s.port(), s.baud(), s.names().prefix()), ("/dev/b", 230_400, "q"));
    assert_eq!(s.parser().max_value(), 5.0);
    assert_eq!(s.log_level(), "warn");
}

#[test]
fn unknown_keys_are_refused_by_name() {
    let e = parse("[serial]\nbaudrate = 9600\n").err().unwrap_or_default();
    assert!(e.contains("baudrate"), "{e}");
    let e = parse("[serail]\nbaud = 9600\n").err().unwrap_or_default();
    assert!(e.contains("serail"), "{e}");
    let e = parse("[serial]\nbaud = \"fast\"\n").err().unwrap_or_default();
    assert!(e.contains("baud"), "{e}");
}

/// Breaks one value of a config.
type Mutation = Box<dyn Fn(&mut FileConfig)>;

#[test]
fn every_bad_value_names_its_key() {
    let cases: Vec<(&str, Mutation)> = vec![
        ("serial.port", Box::new(|c| c.serial.port = " ".into())),
        ("serial.baud", Box::new(|c| c.serial.baud = 0)),
        ("serial.read_timeout_ms", Box::new(|c| c.serial.read_timeout_ms = 0)),
        ("serial.read_timeout_ms", Box::new(|c| c.serial.read_timeout_ms = 1_001)),
        ("serial.reconnect_min_ms", Box::new(|c| c.serial.reconnect_min_ms = 0)),
        ("serial.reconnect_min_ms", Box::new(|c| c.serial.reconnect_min_ms = 3_000)),
        ("parser.max_value", Box::new(|c| c.parser.max_value = -1.0)),
        ("parser.max_value", Box::new(|c| c.parser.max_value = f64::NAN)),
        ("health.period_ms", Box::new(|c| c.health.period_ms = 0)),
    ];
    for (key, mutate) in cases {
        let mut c = FileConfig::default();
        mutate(&mut c);
        let e = err_of(&c);
        assert!(e.contains(&format!("`{key}`")), "{key}: {e}");
    }
}

#[test]
fn the_shared_keys_are_refused_as_read_by_name() {
    let cases = [
        ("[bus]\nprefix = \"bad prefix\"\n", "bus.prefix"),
        ("[bus]\nprefix = \"\"\n", "bus.prefix"),
        ("log_level = \"loud\"\n", "log_level"),
    ];
    for (text, key) in cases {
        let e = parse(text).err().unwrap_or_default();
        assert!(e.starts_with(&format!("config file test.toml: `{key}`: ")), "{text}: {e}");
    }
}

#[test]
fn min_equal_to_max_is_fine() {
    let mut c = FileConfig::default();
    c.serial.reconnect_min_ms = 500;
    c.serial.reconnect_max_ms = 500;
    assert!(validate(&c).is_ok());
}
