//! The tick's inputs as the controller reads them: [`LightReading`] and [`WheelReading`], and
//! the one place the bus's payloads ([`LightSample`], [`WheelState`]) become them. The tick
//! and its stages know only these, so a caller without a bus (a test, a replay, the
//! simulator) hands the tick what it means rather than a payload filled field by field.

use lightseek_msg::{FleetPeer, LightFlags, LightSample, PeerFlags, WheelState};

/// One light-sensor reading.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct LightReading {
    /// Publisher sequence number: the same as the reading before it means a repeat, not a
    /// new measurement.
    pub seq: u64,
    /// Monotonic time the reading was taken (the driver read its line): the estimator's time
    /// stamp for it.
    pub t_read_ns: u64,
    /// The sensor's value in its own raw unit (lux for the BH1750, counts for the photodiode);
    /// the objective the controller climbs is derived from it.
    pub value_raw: f64,
    /// The device restarted just before this reading: it is not differenced against earlier
    /// ones.
    pub first_after_reset: bool,
}

/// One wheel-encoder reading.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct WheelReading {
    /// Publisher sequence number: a repeat of the last one is not a new reading.
    pub seq: u64,
    /// Monotonic time the encoders were read; 0: not stamped (the tick that gets it stands in).
    pub t_ns: u64,
    /// Left encoder position in ticks (wrapping).
    pub left_ticks: i32,
    /// Right encoder position in ticks (wrapping).
    pub right_ticks: i32,
}

/// Another robot of the fleet as the fleet link last reported it (`FleetPeer`), already in
/// this robot's controller frame (docs/derivation.md section 8 says what the tick does with it).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Neighbour {
    /// Its robot id.
    pub id: u32,
    /// Monotonic time (this host's clock) of the light sample the report describes.
    pub t_sample_ns: u64,
    /// Its sensor point, controller frame.
    pub point: [f64; 2],
    /// Its heading, controller frame.
    pub heading_rad: f64,
    /// How far `point` may be off (both robots' drift bounds), m.
    pub pos_bound_m: f64,
    /// Its raw light reading at `point`.
    pub value_raw: f64,
    /// Its gradient estimate of the objective, controller frame.
    pub grad: [f64; 2],
    /// Its covariance.
    pub cov: [[f64; 2]; 2],
    /// It reports the source found.
    pub found: bool,
    /// Its light input is stale.
    pub stale_input: bool,
    /// `point` and `heading_rad` are in the shared frame (cleared after its daemon restarted).
    pub position_valid: bool,
    /// `grad` and `cov` may be used.
    pub estimate_valid: bool,
}

impl From<&FleetPeer> for Neighbour {
    fn from(p: &FleetPeer) -> Self {
        Neighbour {
            id: p.robot_id,
            t_sample_ns: p.t_sample_ns,
            point: [p.x_m, p.y_m],
            heading_rad: p.heading_rad,
            pos_bound_m: p.pos_bound_m,
            value_raw: p.light,
            grad: [p.grad_x, p.grad_y],
            cov: [[p.p_xx, p.p_xy], [p.p_xy, p.p_yy]],
            found: p.flags.contains(PeerFlags::SOURCE_FOUND),
            stale_input: p.flags.contains(PeerFlags::STALE_INPUT),
            position_valid: p.flags.contains(PeerFlags::POSITION_VALID),
            estimate_valid: p.flags.contains(PeerFlags::ESTIMATE_VALID),
        }
    }
}

impl From<&LightSample> for LightReading {
    fn from(s: &LightSample) -> Self {
        LightReading {
            seq: s.seq,
            t_read_ns: s.t_read_ns,
            value_raw: s.value,
            first_after_reset: s.flags.contains(LightFlags::FIRST_AFTER_RESET),
        }
    }
}

impl From<&WheelState> for WheelReading {
    fn from(w: &WheelState) -> Self {
        WheelReading { seq: w.seq, t_ns: w.t_ns, left_ticks: w.left_ticks, right_ticks: w.right_ticks }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_light_sample_keeps_its_seq_time_value_bits_and_reset_flag() {
        let mut s = LightSample::zeroed();
        (s.seq, s.t_read_ns, s.value, s.device_seq, s.t_publish_ns) = (7, 123_456_789, -0.0, 9, 5);
        s.flags.insert(LightFlags::AFTER_GAP);
        let r = LightReading::from(&s);
        assert_eq!(
            (r.seq, r.t_read_ns, r.value_raw.to_bits(), r.first_after_reset),
            (7, 123_456_789, (-0.0_f64).to_bits(), false)
        );
        s.flags.insert(LightFlags::FIRST_AFTER_RESET);
        assert!(LightReading::from(&s).first_after_reset);
    }

    #[test]
    fn a_wheel_state_keeps_its_seq_time_and_ticks() {
        let mut w = WheelState::zeroed();
        (w.seq, w.t_ns, w.left_ticks, w.right_ticks, w.left_radps) = (3, 42, i32::MIN, -17, 1.5);
        assert_eq!(WheelReading::from(&w), WheelReading { seq: 3, t_ns: 42, left_ticks: i32::MIN, right_ticks: -17 });
    }
}
