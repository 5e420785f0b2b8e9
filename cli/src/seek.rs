//! `lightseek seek start|pause|resume`: asks the daemon to change its operating mode
//! (docs/operating.md) over its request topic, and waits for the daemon's answer: the first
//! `ModeState` that echoes this request's id. The publisher stays open until then, since
//! iceoryx2 loses what a publisher sent if it leaves before the subscriber's next receive.

use std::time::{Duration, Instant};

use anyhow::{Result, bail};
use lightseek_bus::iceoryx2::prelude::SignalHandlingMode;
use lightseek_bus::{
    CommandSource, ModeAction, ModeCause, ModeRequest, ModeState, OperatingMode, RequestResult, ServiceNames,
    TopicPublisher, TopicSubscriber, create_node,
};
use lightseek_runtime::clock::monotonic_ns;

#[derive(clap::Args)]
pub(crate) struct Args {
    /// What to ask the daemon.
    #[arg(value_enum)]
    action: Action,
    /// Bus prefix of the stack [default: lightseek].
    #[arg(long)]
    prefix: Option<lightseek_bus::BusPrefix>,
    /// How long to wait for the daemon's answer [s].
    #[arg(long, default_value_t = 2.0)]
    timeout: f64,
}

/// The actions, as typed.
#[derive(Debug, Clone, Copy, clap::ValueEnum)]
enum Action {
    /// Seek with a fresh estimator, from any mode (while seeking: restart the seek).
    Start,
    /// Wheels zero and hold, from any mode.
    Pause,
    /// Seek again after a pause or a manual drive; nothing changes while seeking.
    Resume,
}

impl Action {
    fn bus(self) -> ModeAction {
        match self {
            Action::Start => ModeAction::Start,
            Action::Pause => ModeAction::Pause,
            Action::Resume => ModeAction::Resume,
        }
    }
}

/// One line for a mode record: the mode, since when and why, the last request and the
/// manual path's counters.
pub(crate) fn mode_line(m: &ModeState, now_ns: u64) -> String {
    let mode = OperatingMode::name_of(m.mode);
    let since_s = now_ns.saturating_sub(m.t_mode_ns) as f64 * 1e-9;
    let mut line = format!("{mode} for {since_s:.1} s ({})", ModeCause::name_of(m.cause));
    if m.mode == OperatingMode::Manual.code() {
        line.push_str(&format!(
            ", {} drives v {:+.3} m/s w {:+.3} rad/s",
            CommandSource::name_of(m.manual_source),
            m.manual_linear_mps,
            m.manual_angular_radps
        ));
    }
    if m.request_id != 0 {
        line.push_str(&format!(
            "; last request {} from {}: {}",
            ModeAction::name_of(m.request_action),
            CommandSource::name_of(m.request_source),
            RequestResult::name_of(m.request_result)
        ));
    }
    line.push_str(&format!(
        "; manual accepted {} refused {} clamped {}, deadman stops {}",
        m.manual_accepted, m.manual_refused, m.manual_clamped, m.deadman_stops
    ));
    line
}

/// Waits until `sub` yields a record that `done` accepts, or `until`.
fn wait_for(
    sub: &TopicSubscriber<ModeState>,
    until: Instant,
    mut done: impl FnMut(&ModeState) -> bool,
) -> Result<Option<ModeState>> {
    while Instant::now() < until {
        while let Some(m) = sub.receive()? {
            if done(&m) {
                return Ok(Some(m));
            }
        }
        std::thread::sleep(Duration::from_millis(2));
    }
    Ok(None)
}

pub(crate) fn run(args: &Args) -> Result<()> {
    anyhow::ensure!(args.timeout.is_finite() && args.timeout > 0.0, "--timeout must be > 0 s");
    let names = match &args.prefix {
        Some(prefix) => ServiceNames::from_prefix(prefix)?,
        None => ServiceNames::with_default_prefix()?,
    };
    let prefix = names.prefix();
    let node = create_node("lightseek-seek", SignalHandlingMode::HandleTerminationRequests)
        .map_err(crate::bus_owner::node_error)?;
    let modes = TopicSubscriber::open(&node, names.mode())?;
    let requests = TopicPublisher::open(&node, names.mode_request())?;
    let until = Instant::now() + Duration::from_secs_f64(args.timeout);
    // The daemon publishes its mode ten times a second: no record, no daemon to ask.
    let Some(before) = wait_for(&modes, until, |_| true)? else {
        bail!(
            "no lightseekd answered under prefix `{prefix}` within {:.1} s (is it running, as this user? \
             `lightseek status` shows the live stacks)",
            args.timeout
        );
    };
    let id = (u64::from(std::process::id()) << 32) | (monotonic_ns() & 0xffff_ffff) | 1;
    requests.send(ModeRequest::new(args.action.bus(), CommandSource::Cli, id, monotonic_ns()))?;
    let Some(answer) = wait_for(&modes, until, |m| m.request_id == id)? else {
        bail!(
            "lightseekd under `{prefix}` did not answer the {} request within {:.1} s (it was {})",
            args.action.bus().name(),
            args.timeout,
            OperatingMode::name_of(before.mode)
        );
    };
    let (from, to) = (OperatingMode::name_of(before.mode), OperatingMode::name_of(answer.mode));
    let action = args.action.bus().name();
    match RequestResult::from_code(answer.request_result) {
        Some(RequestResult::Accepted) => println!("{action}: accepted, {from} -> {to}"),
        Some(RequestResult::Unchanged) => println!("{action}: unchanged, already {to}"),
        _ => bail!("{action}: refused by lightseekd (still {to})"),
    }
    Ok(())
}
