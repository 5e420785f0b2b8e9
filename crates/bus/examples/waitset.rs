//! A daemon-shaped event loop on one WaitSet: wake on new light samples (with a staleness
//! deadline), tick on an interval, answer each new sample with a wheel command, and stop
//! when the light publisher goes away. A producer thread plays the sensor driver.
//!
//! Run: `cargo run -p lightseek-bus --example waitset`. It also runs under `cargo test`.

use std::error::Error;
use std::time::Duration;

use lightseek_bus::iceoryx2::prelude::{CallbackProgression, SignalHandlingMode, WaitSetAttachmentId};
use lightseek_bus::iceoryx2::waitset::WaitSetRunResult;
use lightseek_bus::time::{NS_PER_SEC, elapsed_ns};
use lightseek_bus::{
    CommandFlags, Ipc, LightSample, ServiceNames, TopicPublisher, TopicSubscriber, WheelCommand, create_node,
    create_waitset,
};
// The bus's stamps are CLOCK_MONOTONIC, read as every process reads it.
use lightseek_runtime::clock::monotonic_ns;

/// What the loop saw.
#[derive(Debug, Default)]
pub struct Report {
    /// `(seq, value)` of every light sample received, in order.
    pub samples: Vec<(u64, f64)>,
    /// Wheel commands published (one per wake-up that brought samples).
    pub commands_sent: u64,
    /// Interval ticks handled (timing-dependent; informational).
    pub ticks: u64,
    /// Staleness deadlines missed (timing-dependent; informational).
    pub missed_deadlines: u64,
    /// Whether the loop saw the light publisher leave.
    pub publisher_gone: bool,
}

/// Staleness limit: no light sample for this long means "stop the robot".
const LIGHT_DEADLINE: Duration = Duration::from_millis(500);
/// Control tick.
const TICK: Duration = Duration::from_millis(10);
/// Give up after this long (only reached if something is broken).
const RUN_LIMIT_NS: u64 = 10 * NS_PER_SEC;

/// Runs the loop against a producer thread that publishes `count` light samples.
pub fn run(names: &ServiceNames, count: u32) -> Result<Report, Box<dyn Error>> {
    let node = create_node("waitset-daemon", SignalHandlingMode::Disabled)?;
    let light = TopicSubscriber::open(&node, names.light())?;
    let commands = TopicPublisher::open(&node, names.wheel_cmd())?;

    // The sensor driver stand-in: its own thread and node (ipc ports are not Send). It stays
    // alive until the loop has everything: a subscriber connects to a publisher's memory on
    // its first receive, so samples of a publisher that is already gone by then are lost.
    let (all_received_tx, all_received_rx) = std::sync::mpsc::channel::<()>();
    let prefix = names.prefix().to_owned();
    let producer = std::thread::spawn(move || -> Result<(), String> {
        let names = ServiceNames::new(&prefix).map_err(|e| e.to_string())?;
        let node = create_node("waitset-sensor", SignalHandlingMode::Disabled).map_err(|e| e.to_string())?;
        let publisher = TopicPublisher::open(&node, names.light()).map_err(|e| e.to_string())?;
        for i in 0..count {
            let sample = LightSample {
                t_read_ns: monotonic_ns(),
                device_seq: i,
                value: 100.0 + f64::from(i),
                ..LightSample::zeroed()
            };
            publisher.send(sample).map_err(|e| e.to_string())?;
        }
        all_received_rx.recv_timeout(Duration::from_nanos(RUN_LIMIT_NS)).map_err(|e| e.to_string())?;
        Ok(()) // dropping the publisher emits PUBLISHER_DISCONNECTED
    });

    let waitset = create_waitset(SignalHandlingMode::Disabled)?;
    let light_guard = waitset.attach_deadline(&light, LIGHT_DEADLINE)?;
    let tick_guard = waitset.attach_interval(TICK)?;

    let mut report = Report::default();
    let mut failure: Option<Box<dyn Error>> = None;
    let started_ns = monotonic_ns();

    let mut on_event = |id: WaitSetAttachmentId<Ipc>| {
        let mut step = || -> Result<CallbackProgression, Box<dyn Error>> {
            if id.has_event_from(&light_guard) {
                let events = light.take_events()?; // clears the wake-up
                let mut newest: Option<LightSample> = None;
                while let Some(s) = light.receive()? {
                    report.samples.push((s.seq, s.value));
                    newest = Some(s);
                }
                if report.samples.len() == count as usize {
                    // The receiver stops listening after the first signal; a closed channel is fine.
                    all_received_tx.send(()).ok();
                }
                if let Some(s) = newest {
                    let t_ns = monotonic_ns();
                    commands.send(WheelCommand {
                        t_ns,
                        t_sample_ns: s.t_read_ns,
                        t_tick_ns: t_ns,
                        ..WheelCommand::zeroed()
                    })?;
                    report.commands_sent += 1;
                }
                if events.publisher_gone() {
                    report.publisher_gone = true;
                    return Ok(CallbackProgression::Stop);
                }
            } else if id.has_missed_deadline(&light_guard) {
                // Input stale: a real daemon publishes a zero command flagged STALE_INPUT.
                report.missed_deadlines += 1;
                commands.send(WheelCommand {
                    t_ns: monotonic_ns(),
                    flags: CommandFlags::STALE_INPUT | CommandFlags::STOPPED,
                    ..WheelCommand::zeroed()
                })?;
            } else if id.has_event_from(&tick_guard) {
                report.ticks += 1;
            }
            Ok(CallbackProgression::Continue)
        };
        match step() {
            Ok(progression) => progression,
            Err(e) => {
                failure = Some(e);
                CallbackProgression::Stop
            }
        }
    };

    loop {
        let result = waitset.wait_and_process_once_with_timeout(&mut on_event, TICK)?;
        if matches!(result, WaitSetRunResult::StopRequest) {
            break;
        }
        if elapsed_ns(started_ns, monotonic_ns()) > RUN_LIMIT_NS {
            return Err("waitset example did not finish in time".into());
        }
    }
    if let Some(e) = failure {
        return Err(e);
    }
    match producer.join() {
        Ok(Ok(())) => Ok(report),
        Ok(Err(e)) => Err(e.into()),
        Err(_) => Err("producer thread panicked".into()),
    }
}

fn main() -> Result<(), Box<dyn Error>> {
    let names = ServiceNames::unique("lightseek-example")?;
    let report = run(&names, 10)?;
    println!(
        "received {} samples, sent {} commands, {} ticks, {} missed deadlines, publisher gone: {}",
        report.samples.len(),
        report.commands_sent,
        report.ticks,
        report.missed_deadlines,
        report.publisher_gone
    );
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn waitset_loop_receives_every_sample_then_sees_the_publisher_leave() {
        let names = match ServiceNames::unique("lightseek-test-waitset") {
            Ok(n) => n,
            Err(e) => panic!("{e}"),
        };
        let report = match run(&names, 10) {
            Ok(r) => r,
            Err(e) => panic!("{e}"),
        };
        let expected: Vec<(u64, f64)> = (1..=10).map(|i| (i, 99.0 + i as f64)).collect();
        assert_eq!(report.samples, expected);
        assert!(report.publisher_gone);
        assert!(report.commands_sent >= 1 && report.commands_sent <= 10, "{report:?}");
    }
}
