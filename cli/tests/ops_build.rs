//! The robot's build (`--no-default-features`) has the operations commands only and names a
//! developer command as such; the laptop's build (default features) has them all. Run both:
//! `cargo test -p lightseek --test ops_build` and the same with `--no-default-features`.

#![allow(clippy::expect_used)] // A test crate: a failure to run the binary fails the test.

use std::process::{Command, Output};

fn lightseek(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_lightseek")).args(args).output().expect("lightseek runs")
}

fn text(out: &Output) -> String {
    format!("{}{}", String::from_utf8_lossy(&out.stdout), String::from_utf8_lossy(&out.stderr))
}

#[test]
fn the_ops_commands_are_in_every_build() {
    for command in ["status", "check-config"] {
        let out = lightseek(&[command, "--help"]);
        assert!(out.status.success(), "{command}: {}", text(&out));
    }
}

#[cfg(not(feature = "dev"))]
#[test]
fn the_robot_build_refuses_demo_as_a_laptop_command() {
    let out = lightseek(&["demo", "--duration", "5"]);
    assert_eq!(out.status.code(), Some(2), "{}", text(&out));
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(
        stderr.contains(
            "lightseek demo is a developer command, not in this build: install lightseek on a laptop with the \
             default features"
        ),
        "{stderr}"
    );
    assert!(!stderr.contains("unrecognized subcommand"), "{stderr}");
    for command in ["simulate", "sweep", "bench", "soak"] {
        let out = lightseek(&[command]);
        assert!(text(&out).contains(&format!("lightseek {command} is a developer command")), "{}", text(&out));
    }
    let help = text(&lightseek(&["--help"]));
    assert!(help.contains("check-config") && !help.contains("  demo "), "{help}");
}

#[cfg(feature = "dev")]
#[test]
fn the_laptop_build_has_the_developer_commands() {
    for command in ["simulate", "sweep", "demo", "bench", "soak"] {
        let out = lightseek(&[command, "--help"]);
        assert!(out.status.success(), "{command}: {}", text(&out));
    }
}
