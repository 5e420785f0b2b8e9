//! Configuration: TOML file with the flags' keys, flags override, errors name the key.
#![allow(clippy::unwrap_used, clippy::expect_used)] // test helpers: a panic is the failure report

use std::path::PathBuf;

use clap::Parser;
use lightseek_tb3::MotorKind;
use lightseek_tb3_sim::config::Cli;

fn cli(args: &[&str]) -> Cli {
    Cli::try_parse_from(std::iter::once("tb3-sim").chain(args.iter().copied())).expect("parses")
}

#[test]
fn flags_alone() {
    let c = cli(&["--light-port", "/tmp/l", "--motor-port", "/tmp/m", "--motor", "xl430", "--start-heading", "-1.5"])
        .resolve()
        .expect("valid");
    assert_eq!(c.light_port, PathBuf::from("/tmp/l"));
    assert_eq!(c.motor, MotorKind::Xl430);
    assert_eq!(c.preset, "tb3");
    assert_eq!(c.prefix.as_str(), "lightseek");
    assert_eq!(c.start_heading_rad, Some(-1.5));
    assert!(c.faults.faults().is_empty());
    assert_eq!(c.duration_s, None);
}

#[test]
fn file_values_and_flag_overrides() {
    let dir = lightseek_testkit::temp_dir("tb3-sim-config");
    let path = dir.path().join("sim.toml");
    std::fs::write(
        &path,
        "light_port = \"/tmp/l\"\nmotor_port = \"/tmp/m\"\nmotor = \"xl430\"\nseed = 7\nprefix = \"a/b\"\n\
         faults = \"1:drop:1\"\nduration = 3.5\nstart_heading = 0.25\ntruth_csv = \"/tmp/t.csv\"\npreset = \"tb3-moving\"\n",
    )
    .expect("write");
    let p = path.to_string_lossy().into_owned();
    let c = cli(&["--config", &p]).resolve().expect("valid");
    assert_eq!((c.motor, c.seed, c.prefix.as_str(), c.duration_s), (MotorKind::Xl430, Some(7), "a/b", Some(3.5)));
    assert_eq!((c.start_heading_rad, c.preset.as_str()), (Some(0.25), "tb3-moving"));
    assert_eq!(c.truth_csv, Some(PathBuf::from("/tmp/t.csv")));
    assert_eq!(c.faults.faults().len(), 1);
    let c =
        cli(&["--config", &p, "--motor", "opencr", "--seed", "9", "--motor-port", "/tmp/m2"]).resolve().expect("valid");
    assert_eq!((c.motor, c.seed), (MotorKind::Opencr, Some(9)));
    assert_eq!(c.motor_port, PathBuf::from("/tmp/m2"));
}

#[test]
fn bad_values_name_their_key() {
    let dir = lightseek_testkit::temp_dir("tb3-sim-config");
    let path = dir.path().join("sim.toml");
    std::fs::write(&path, "light_port = \"/tmp/l\"\nmotro = \"xl430\"\n").expect("write");
    let p = path.to_string_lossy().into_owned();
    let e = cli(&["--config", &p]).resolve().expect_err("unknown key").to_string();
    assert!(e.contains("motro"), "{e}");

    let e = cli(&["--light-port", "/tmp/l"]).resolve().expect_err("motor port missing").to_string();
    assert!(e.contains("motor_port"), "{e}");
    let e = cli(&["--light-port", "/tmp/l", "--motor-port", "/tmp/l"]).resolve().expect_err("same").to_string();
    assert!(e.contains("motor_port"), "{e}");
    // The prefix is checked as it is read: a flag by clap (naming the flag), a file's key by
    // the parser (naming the key).
    let e = Cli::try_parse_from(["tb3-sim", "--prefix", "a b"]).expect_err("prefix").to_string();
    assert!(e.contains("invalid value 'a b' for '--prefix <PREFIX>': service prefix"), "{e}");
    std::fs::write(&path, "prefix = \"a b\"\n").expect("write");
    let e = cli(&["--config", &p]).resolve().expect_err("prefix").to_string();
    assert!(e.contains("`prefix`: ") && e.contains("service prefix \"a b\""), "{e}");
    let e = cli(&["--light-port", "/tmp/l", "--motor-port", "/tmp/m", "--duration", "0"]).resolve().expect_err("dur");
    assert!(e.to_string().contains("duration"), "{e}");
    let e =
        cli(&["--light-port", "/tmp/l", "--motor-port", "/tmp/m", "--faults", "1:nan"]).resolve().expect_err("spec");
    assert!(e.to_string().contains("faults"), "{e}");
    assert!(Cli::try_parse_from(["tb3-sim", "--motor", "dc"]).is_err());
}
