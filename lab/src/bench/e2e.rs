//! Sensor-to-wheel latency through the real processes, from a `$LUX` line written into the
//! fake sensor's pty to the wheel command's bytes read out of the fake motor's pty, with each
//! hop on the way (docs/benchmarks.md has the picture).
//!
//! The two device ends come from tb3-sim's timing log; everything between from the stamps
//! the processes put on the bus: the driver's `t_read_ns`/`t_publish_ns`, the daemon's
//! `t_tick_ns`/`t_ns` on the first command computed from the sample, and the bridge's
//! `t_cmd_written_ns` for that command. All are CLOCK_MONOTONIC on one machine.

use std::collections::{BTreeMap, HashMap};
use std::time::Duration;

use anyhow::Result;
use hdrhistogram::Histogram;
use lightseek_bus::iceoryx2::node::Node;
use lightseek_bus::iceoryx2::prelude::SignalHandlingMode;
use lightseek_bus::{Ipc, LightSample, ServiceNames, TopicSubscriber, WheelCommand, WheelState, create_node};
pub(crate) use lightseek_lab_stack::latency_report::HOPS;
use lightseek_lab_stack::latency_report::{E2e, E2eTotal, Entry, Hop, Latency, SampleAge, TickToWritten};
use lightseek_tb3_sim::timing::Timing;

use super::stats::{self, Summary};

/// A device arrival is matched to the bridge's write if it lies within this window around it
/// (the two stamps race by microseconds; consecutive writes are at least 2 ms apart).
const ARRIVAL_BEFORE_NS: u64 = 1_000_000;
const ARRIVAL_AFTER_NS: u64 = 10_000_000;
/// A command superseded before the bridge wrote it is credited to the next write only if
/// that came this soon (a few command periods; not after a device outage).
const SUPERSEDED_WITHIN_NS: u64 = 50_000_000;

/// Target: tick start to command bytes written, p99.
pub(crate) const TICK_TO_WRITTEN_P99_TARGET_US: f64 = 100.0;

#[derive(Debug, Clone, Copy)]
struct Sample {
    device_seq: u32,
    t_read_ns: u64,
    t_publish_ns: u64,
}

#[derive(Debug, Clone, Copy)]
struct Command {
    seq: u64,
    t_sample_ns: u64,
    t_tick_ns: u64,
    t_ns: u64,
}

/// What the bus showed during the run.
#[derive(Debug, Default)]
pub(crate) struct Records {
    /// Light samples by `t_read_ns` (the key the daemon's commands carry); a later sample
    /// from the same read wins, as it does in the daemon.
    samples: HashMap<u64, Sample>,
    /// Commands that used a fresh sample, in publication order.
    commands: Vec<Command>,
    /// First write time per applied command seq.
    written: BTreeMap<u64, u64>,
    last_command_seq: u64,
    last_tick_ns: u64,
    /// `t_tick_ns` of consecutive commands apart (the daemon's tick periods as they ran).
    tick_periods_ns: Vec<u64>,
    /// Commands the observer missed (seq gaps): their samples are not matched.
    pub missed_commands: u64,
}

impl Records {
    fn sample(&mut self, s: &LightSample) {
        self.samples.insert(
            s.t_read_ns,
            Sample { device_seq: s.device_seq, t_read_ns: s.t_read_ns, t_publish_ns: s.t_publish_ns },
        );
    }

    fn command(&mut self, c: &WheelCommand) {
        if self.last_command_seq != 0 && c.seq > self.last_command_seq + 1 {
            self.missed_commands += c.seq - self.last_command_seq - 1;
        }
        if self.last_command_seq != 0 && c.seq == self.last_command_seq + 1 && c.t_tick_ns > self.last_tick_ns {
            self.tick_periods_ns.push(c.t_tick_ns - self.last_tick_ns);
        }
        self.last_command_seq = c.seq;
        self.last_tick_ns = c.t_tick_ns;
        if c.t_sample_ns != 0 {
            self.commands.push(Command {
                seq: c.seq,
                t_sample_ns: c.t_sample_ns,
                t_tick_ns: c.t_tick_ns,
                t_ns: c.t_ns,
            });
        }
    }

    fn state(&mut self, s: &WheelState) {
        if s.cmd_seq_applied != 0 && s.t_cmd_written_ns != 0 {
            self.written.entry(s.cmd_seq_applied).or_insert(s.t_cmd_written_ns);
        }
    }
}

/// One histogram per measured span.
pub(crate) struct Joined {
    /// `line_to_read` .. `written_to_device`, in [`HOPS`] order.
    pub hops: [Histogram<u64>; 6],
    /// Line written -> command bytes read by the device.
    pub total: Histogram<u64>,
    /// Daemon tick start -> command bytes written (the target's span).
    pub tick_to_written: Histogram<u64>,
    /// The sample's age when the daemon used it: t_tick_ns - t_read_ns.
    pub sample_age: Histogram<u64>,
    /// Consecutive ticks apart.
    pub tick_period: Histogram<u64>,
    /// Samples used by the daemon that could not be followed end to end.
    pub unmatched: u64,
}

/// Follows every sample the daemon used from its line to its command's bytes at the device.
pub(crate) fn join(records: &Records, timing: &Timing) -> Result<Joined> {
    let lines: HashMap<u32, u64> = timing.lines.iter().copied().collect();
    let mut arrivals = timing.commands.clone();
    arrivals.sort_unstable();
    let mut j = Joined {
        hops: [
            stats::new_histogram()?,
            stats::new_histogram()?,
            stats::new_histogram()?,
            stats::new_histogram()?,
            stats::new_histogram()?,
            stats::new_histogram()?,
        ],
        total: stats::new_histogram()?,
        tick_to_written: stats::new_histogram()?,
        sample_age: stats::new_histogram()?,
        tick_period: stats::new_histogram()?,
        unmatched: 0,
    };
    for p in &records.tick_periods_ns {
        j.tick_period.saturating_record(*p);
    }
    for c in &records.commands {
        let Some(path) = follow(c, records, &lines, &arrivals) else {
            j.unmatched += 1;
            continue;
        };
        let [w, r, p, t, cmd, b, a] = path;
        for (h, (from, to)) in j.hops.iter_mut().zip([(w, r), (r, p), (p, t), (t, cmd), (cmd, b), (b, a)]) {
            h.saturating_record(to.saturating_sub(from));
        }
        j.total.saturating_record(a.saturating_sub(w));
        j.tick_to_written.saturating_record(b.saturating_sub(t));
        j.sample_age.saturating_record(t.saturating_sub(r));
    }
    Ok(j)
}

/// The seven stamps of one sample's path, or None where a link is missing. Stamps of two
/// processes may race by microseconds (tb3-sim stamps a line once its write returned, the
/// driver may read it before); such a hop counts as 0.
fn follow(c: &Command, records: &Records, lines: &HashMap<u32, u64>, arrivals: &[u64]) -> Option<[u64; 7]> {
    let s = records.samples.get(&c.t_sample_ns)?;
    let w = *lines.get(&s.device_seq)?;
    // The first write of this command, or of a later one that superseded it before it was
    // written, as long as no command in between was computed from a newer sample.
    let (&written_seq, &b) = records.written.range(c.seq..).next()?;
    if written_seq != c.seq {
        let i = records.commands.partition_point(|x| x.seq <= c.seq);
        if records.commands.get(i).is_some_and(|next| next.seq <= written_seq) || b > c.t_ns + SUPERSEDED_WITHIN_NS {
            return None;
        }
    }
    let from = b.saturating_sub(ARRIVAL_BEFORE_NS);
    let i = arrivals.partition_point(|t| *t < from);
    let a = *arrivals.get(i).filter(|a| **a <= b + ARRIVAL_AFTER_NS)?;
    if s.t_publish_ns == 0 {
        return None;
    }
    Some([w, s.t_read_ns, s.t_publish_ns, c.t_tick_ns, c.t_ns, b, a])
}

impl Joined {
    /// The `e2e*` entries of latency.json; `loop_period_ns + sensor_period_ns` bounds the age.
    pub(crate) fn entries(&self, what: &str, age_bound_ns: u64, missed_commands: u64) -> E2e {
        let tick = Summary::of(&self.tick_to_written);
        let age = Summary::of(&self.sample_age);
        let bound_us = age_bound_ns as f64 / 1e3;
        let mut e2e = E2e {
            total: Entry::Measured(Latency {
                summary: Summary::of(&self.total),
                info: E2eTotal { what: what.to_owned(), unmatched_samples: self.unmatched, missed_commands },
            }),
            tick_to_written: Some(Latency {
                summary: tick,
                info: TickToWritten {
                    what: "daemon tick start (t_tick_ns) -> motor-bridge wrote the command's bytes (t_cmd_written_ns)"
                        .to_owned(),
                    target_p99_us: TICK_TO_WRITTEN_P99_TARGET_US,
                    met: tick.n > 0 && tick.p99_us <= TICK_TO_WRITTEN_P99_TARGET_US,
                    wake_floor_uds_100hz_p99_us: None,
                    ratio_to_wake_floor: None,
                },
            }),
            sample_age: Some(Latency {
                summary: age,
                info: SampleAge {
                    what: "age of the sample when the daemon used it: t_tick_ns - t_read_ns".to_owned(),
                    bound_us,
                    met: !self.sample_age.is_empty() && age.max_us <= bound_us,
                },
            }),
            ..E2e::skipped("")
        };
        for ((slot, (_, what)), h) in e2e.hops_mut().into_iter().zip(HOPS).zip(&self.hops) {
            *slot = Some(Latency { summary: Summary::of(h), info: Hop { what: what.to_owned() } });
        }
        if !self.tick_period.is_empty() {
            e2e.tick_period = Some(Latency {
                summary: Summary::of(&self.tick_period),
                info: Hop {
                    what: "t_tick_ns of consecutive commands apart: the daemon's tick period as it ran".into(),
                },
            });
        }
        e2e
    }
}

/// Bus observer of one stack run.
pub(crate) struct Probe {
    light: TopicSubscriber<LightSample>,
    commands: TopicSubscriber<WheelCommand>,
    states: TopicSubscriber<WheelState>,
    records: Records,
    // Dropped last: the ports above belong to it.
    _node: Node<Ipc>,
}

impl Probe {
    /// Opens before the stack starts, so no early command is missed.
    pub(crate) fn open(names: &ServiceNames) -> Result<Self> {
        let node = create_node("lightseek-bench-e2e", SignalHandlingMode::Disabled)?;
        Ok(Self {
            light: TopicSubscriber::open(&node, names.light())?,
            commands: TopicSubscriber::open(&node, names.wheel_cmd())?,
            states: TopicSubscriber::open(&node, names.wheel_state())?,
            records: Records::default(),
            _node: node,
        })
    }

    /// Sleeps `pause`, then drains every topic. It does not wait on the command event: a
    /// probe woken with the bridge would compete with it for the CPU at the moment measured.
    /// The command buffer is only 2 deep (20 ms at 100 Hz), so `pause` must be well below.
    pub(crate) fn pump(&mut self, pause: Duration) -> Result<()> {
        std::thread::sleep(pause);
        self.commands.take_events()?;
        while let Some(s) = self.light.receive()? {
            self.records.sample(&s);
        }
        while let Some(c) = self.commands.receive()? {
            self.records.command(&c);
        }
        while let Some(s) = self.states.receive()? {
            self.records.state(&s);
        }
        Ok(())
    }

    pub(crate) fn records(&self) -> &Records {
        &self.records
    }
}

impl Records {
    /// `t_sample_ns,t_tick_ns,t_publish_ns,t_written_ns` of every command that used a fresh
    /// sample, in order (written empty if the bridge never wrote it): the raw material of
    /// `e2e.sample_age` and `e2e.tick_to_written`, for looking at single ticks and commands.
    pub(crate) fn ages_csv(&self) -> String {
        let mut out = String::from("t_sample_ns,t_tick_ns,t_publish_ns,t_written_ns\n");
        for c in &self.commands {
            let written = self.written.get(&c.seq).map_or(String::new(), u64::to_string);
            out.push_str(&format!("{},{},{},{written}\n", c.t_sample_ns, c.t_tick_ns, c.t_ns));
        }
        out
    }

    /// Commands seen that used a fresh sample.
    pub(crate) fn commands_with_samples(&self) -> usize {
        self.commands.len()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn light(device_seq: u32, t_read_ns: u64, t_publish_ns: u64) -> LightSample {
        LightSample { device_seq, t_read_ns, t_publish_ns, ..LightSample::zeroed() }
    }

    fn command(seq: u64, t_sample_ns: u64, t_tick_ns: u64, t_ns: u64) -> WheelCommand {
        WheelCommand { seq, t_sample_ns, t_tick_ns, t_ns, ..WheelCommand::zeroed() }
    }

    fn state(cmd_seq_applied: u64, t_cmd_written_ns: u64) -> WheelState {
        WheelState { cmd_seq_applied, t_cmd_written_ns, ..WheelState::zeroed() }
    }

    /// Microseconds in ns.
    const US: u64 = 1_000;

    fn close(h: &Histogram<u64>, want_ns: u64) -> bool {
        let got = h.max();
        got.abs_diff(want_ns) <= want_ns / 500 + 1
    }

    #[test]
    fn each_hop_is_the_difference_of_its_two_stamps() -> Result<()> {
        let mut r = Records::default();
        // Line 7 written at 100 ms, read 50 us later, published 10 us after that; the daemon's
        // tick 3.95 ms later uses it and publishes after 10 us; the bridge writes 70 us
        // later and the device reads the bytes 20 us after that.
        let t0 = 100_000 * US;
        r.sample(&light(7, t0 + 50 * US, t0 + 60 * US));
        r.command(&command(1, 0, t0 - 6_000 * US, t0 - 5_990 * US));
        r.command(&command(2, t0 + 50 * US, t0 + 4_000 * US, t0 + 4_010 * US));
        r.command(&command(3, 0, t0 + 14_000 * US, t0 + 14_010 * US));
        r.state(&state(2, t0 + 4_080 * US));
        r.state(&state(2, t0 + 24_000 * US)); // a re-send: the first write counts
        let timing =
            Timing { lines: vec![(7, t0)], commands: vec![t0 - 5_900 * US, t0 + 4_100 * US, t0 + 14_100 * US] };
        let j = join(&r, &timing)?;
        for (h, want_us) in j.hops.iter().zip([50, 10, 3_940, 10, 70, 20]) {
            assert!(close(h, want_us * US), "{} vs {want_us} us", h.max());
        }
        assert!(close(&j.total, 4_100 * US));
        assert!(close(&j.tick_to_written, 80 * US));
        assert!(close(&j.sample_age, 3_950 * US));
        assert_eq!(j.unmatched, 0);
        Ok(())
    }

    #[test]
    fn a_superseded_command_counts_at_the_next_write_and_missing_links_are_counted() -> Result<()> {
        let mut r = Records::default();
        let ms = 1_000 * US;
        r.sample(&light(1, 100 * ms, 100 * ms + 10 * US));
        r.sample(&light(2, 200 * ms, 200 * ms + 10 * US));
        r.command(&command(10, 100 * ms, 101 * ms, 101 * ms + 10 * US)); // never written itself:
        r.command(&command(11, 0, 111 * ms, 111 * ms + 10 * US)); // 11 superseded it
        r.command(&command(12, 200 * ms, 201 * ms, 201 * ms + 10 * US)); // written, never seen by the device
        r.command(&command(13, 999 * ms, 211 * ms, 211 * ms + 10 * US)); // a sample the observer missed
        r.state(&state(11, 111 * ms + 50 * US));
        r.state(&state(12, 201 * ms + 50 * US));
        // The device's read of 11 raced ahead of the bridge's write stamp by 10 us.
        let timing = Timing { lines: vec![(1, 99 * ms), (2, 199 * ms)], commands: vec![111 * ms + 40 * US] };
        let j = join(&r, &timing)?;
        assert_eq!(j.total.len(), 1);
        assert!(close(&j.total, 12 * ms + 40 * US));
        assert_eq!(j.hops[5].max(), 0);
        assert_eq!(j.unmatched, 2);
        Ok(())
    }

    #[test]
    fn a_later_write_is_not_credited_across_a_newer_sample_or_an_outage_and_races_count_as_zero() -> Result<()> {
        let ms = 1_000 * US;
        let mut r = Records::default();
        r.sample(&light(1, 100 * ms, 100 * ms + 10 * US));
        r.sample(&light(2, 110 * ms, 110 * ms + 10 * US));
        r.sample(&light(3, 300 * ms, 300 * ms + 10 * US));
        r.command(&command(10, 100 * ms, 101 * ms, 101 * ms + 10 * US)); // never written,
        r.command(&command(11, 110 * ms, 111 * ms, 111 * ms + 10 * US)); // 11 has a newer sample
        r.command(&command(20, 300 * ms, 301 * ms, 301 * ms + 10 * US)); // never written,
        r.state(&state(11, 111 * ms + 50 * US));
        r.state(&state(21, 900 * ms)); // and the next write came after an outage
        // Line 2's write stamp is 5 us after the driver's read (the two raced).
        let timing = Timing {
            lines: vec![(1, 99 * ms), (2, 110 * ms + 5 * US), (3, 299 * ms)],
            commands: vec![111 * ms + 60 * US, 900 * ms + 20 * US],
        };
        let j = join(&r, &timing)?;
        assert_eq!(j.total.len(), 1, "only sample 2 is followed");
        assert_eq!(j.hops[0].max(), 0, "a raced hop counts as 0");
        assert_eq!(j.unmatched, 2);
        Ok(())
    }

    #[test]
    fn gaps_in_the_observed_commands_are_counted() {
        let mut r = Records::default();
        r.command(&command(1, 0, 0, 0));
        r.command(&command(4, 0, 0, 0));
        assert_eq!(r.missed_commands, 2);
    }

    #[test]
    fn entries_carry_the_targets() -> Result<()> {
        let mut r = Records::default();
        r.sample(&light(1, 1_000, 1_010));
        r.command(&command(1, 1_000, 2_000, 2_010));
        r.state(&state(1, 2_050));
        let j = join(&r, &Timing { lines: vec![(1, 900)], commands: vec![2_060] })?;
        let e = j.entries("test", 30_000_000, 0);
        assert_eq!(e.hops().iter().filter(|(_, _, h)| h.is_some()).count(), 6);
        assert!(e.tick_to_written.as_ref().is_some_and(|t| t.info.met));
        assert_eq!(e.sample_age.as_ref().map(|a| a.info.bound_us), Some(30_000.0));
        assert_eq!(e.total.measured().map(|t| t.summary.n), Some(1));
        assert!(e.written_to_device.is_some());
        Ok(())
    }
}
