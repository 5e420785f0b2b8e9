//! `lightseek` is the ops tool on every machine: its help lists the operations commands and
//! nothing else, and a laptop command named to it points at `lightseek-lab`, by construction
//! (cli/ does not link the lab) rather than by a feature or a list of names.

#![allow(clippy::expect_used)] // A test crate: a failure to run the binary fails the test.

use std::process::{Command, Output};

/// The operations commands, as `lightseek --help` lists them.
const OPS: [&str; 6] = ["check-config", "record", "recover", "replay", "seek", "status"];

fn lightseek(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_lightseek")).args(args).output().expect("lightseek runs")
}

fn text(out: &Output) -> String {
    format!("{}{}", String::from_utf8_lossy(&out.stdout), String::from_utf8_lossy(&out.stderr))
}

/// The command names of a clap help's "Commands:" section.
fn listed_commands(help: &str) -> Vec<String> {
    help.lines()
        .skip_while(|l| !l.starts_with("Commands:"))
        .skip(1)
        .take_while(|l| l.starts_with("  "))
        .filter_map(|l| l.split_whitespace().next().map(str::to_owned))
        .collect()
}

#[test]
fn help_lists_the_ops_commands_only() {
    let out = lightseek(&["--help"]);
    assert!(out.status.success(), "{}", text(&out));
    let help = text(&out);
    let mut expected: Vec<String> = OPS.iter().map(|c| (*c).to_owned()).collect();
    expected.push("help".to_owned());
    assert_eq!(listed_commands(&help), expected, "{help}");
    assert!(help.contains("lightseek-lab"), "the help names where the laptop's tools are: {help}");
    for command in OPS {
        let out = lightseek(&[command, "--help"]);
        assert!(out.status.success(), "{command}: {}", text(&out));
    }
}

#[test]
fn a_laptop_command_points_at_the_lab() {
    for command in ["demo", "simulate", "matrix", "bench", "soak"] {
        let out = lightseek(&[command, "--duration", "5"]);
        assert_eq!(out.status.code(), Some(2), "{command}: {}", text(&out));
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert!(stderr.contains(&format!("unrecognized subcommand '{command}'")), "{stderr}");
        assert!(stderr.contains("the laptop's `lightseek-lab`"), "{stderr}");
    }
}

#[test]
fn a_bad_prefix_is_refused_by_the_flag_before_the_bus_is_touched() {
    for args in [["status", "--prefix", "a b"], ["seek", "--prefix", "x//y"]] {
        let mut argv = args.to_vec();
        if args[0] == "seek" {
            argv.insert(1, "start");
        }
        let out = lightseek(&argv);
        let text = text(&out);
        assert_eq!(out.status.code(), Some(2), "{args:?}: {text}");
        assert!(text.contains("'--prefix <PREFIX>'") && text.contains("service prefix"), "{args:?}: {text}");
    }
}
