//! The `Topic` trait: what the bus needs to know about a payload type to carry it.

use core::fmt::Debug;

use iceoryx2::prelude::ZeroCopySend;

use crate::payload::{
    Battery, EscTelemetry, FleetPeer, GradientEstimate, GroundTruth, Health, LightSample, ManualCommand, ModeRequest,
    ModeState, WheelCommand, WheelState,
};
use crate::qos::{self, TopicQos};

/// A payload type carried on the bus.
pub trait Topic: Debug + Copy + ZeroCopySend + 'static {
    /// The iceoryx2 type name (`#[type_name]`).
    const TYPE_NAME: &'static str;
    /// QoS of the topic's data and event services.
    const QOS: TopicQos;

    /// The `seq` field.
    fn seq(&self) -> u64;
    /// Sets the `seq` field (done by [`TopicPublisher`](crate::TopicPublisher) on send).
    fn set_seq(&mut self, seq: u64);
}

macro_rules! impl_topic {
    ($ty:ty, $qos:expr) => {
        impl Topic for $ty {
            const TYPE_NAME: &'static str = <$ty>::TYPE_NAME;
            const QOS: TopicQos = $qos;

            fn seq(&self) -> u64 {
                self.seq
            }

            fn set_seq(&mut self, seq: u64) {
                self.seq = seq;
            }
        }
    };
}

impl_topic!(LightSample, qos::LIGHT);
impl_topic!(WheelCommand, qos::WHEEL_CMD);
impl_topic!(WheelState, qos::WHEEL_STATE);
impl_topic!(EscTelemetry, qos::TELEMETRY);
impl_topic!(Health, qos::HEALTH);
impl_topic!(GroundTruth, qos::GROUND_TRUTH);
impl_topic!(ModeState, qos::MODE);
impl_topic!(ModeRequest, qos::MODE_REQUEST);
impl_topic!(ManualCommand, qos::MANUAL_CMD);
impl_topic!(Battery, qos::BATTERY);
impl_topic!(GradientEstimate, qos::ESTIMATE);
impl_topic!(FleetPeer, qos::FLEET_PEER);

#[cfg(test)]
mod tests {
    use super::*;

    fn bump<T: Topic>(mut value: T) -> u64 {
        value.set_seq(value.seq() + 41);
        value.seq()
    }

    #[test]
    fn seq_accessors_reach_the_field() {
        let mut s = LightSample::zeroed();
        s.seq = 1;
        assert_eq!(bump(s), 42);
        assert_eq!(bump(WheelCommand::zeroed()), 41);
        assert_eq!(bump(WheelState::zeroed()), 41);
        assert_eq!(bump(EscTelemetry::zeroed()), 41);
        assert_eq!(bump(Health::zeroed()), 41);
    }

    #[test]
    fn iceoryx2_type_names_equal_the_constants() {
        // SAFETY: each `type_name` call only returns a static string.
        let names = unsafe {
            [
                LightSample::type_name(),
                WheelCommand::type_name(),
                WheelState::type_name(),
                EscTelemetry::type_name(),
                Health::type_name(),
                ModeState::type_name(),
                ModeRequest::type_name(),
                ManualCommand::type_name(),
                Battery::type_name(),
                GroundTruth::type_name(),
                GradientEstimate::type_name(),
                FleetPeer::type_name(),
            ]
        };
        assert_eq!(
            names,
            [
                "lightseek::LightSample",
                "lightseek::WheelCommand",
                "lightseek::WheelState",
                "lightseek::EscTelemetry",
                "lightseek::Health",
                "lightseek::ModeState",
                "lightseek::ModeRequest",
                "lightseek::ManualCommand",
                "lightseek::Battery",
                "lightseek::GroundTruth",
                "lightseek::GradientEstimate",
                "lightseek::FleetPeer",
            ]
        );
        let constants = [
            <LightSample as Topic>::TYPE_NAME,
            <WheelCommand as Topic>::TYPE_NAME,
            <WheelState as Topic>::TYPE_NAME,
            <EscTelemetry as Topic>::TYPE_NAME,
            <Health as Topic>::TYPE_NAME,
            <ModeState as Topic>::TYPE_NAME,
            <ModeRequest as Topic>::TYPE_NAME,
            <ManualCommand as Topic>::TYPE_NAME,
            <Battery as Topic>::TYPE_NAME,
            <GroundTruth as Topic>::TYPE_NAME,
            <GradientEstimate as Topic>::TYPE_NAME,
            <FleetPeer as Topic>::TYPE_NAME,
        ];
        assert_eq!(names, constants);
    }

    #[test]
    fn topics_use_their_qos() {
        assert_eq!(<WheelCommand as Topic>::QOS, qos::WHEEL_CMD);
        assert_eq!(<Health as Topic>::QOS, qos::HEALTH);
        assert_eq!(<LightSample as Topic>::TYPE_NAME, "lightseek::LightSample");
    }
}
