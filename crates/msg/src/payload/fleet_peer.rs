//! `FleetPeer`: what the fleet link accepted from another robot, mapped into this robot's
//! controller frame (docs/fleet.md). Published by the link only; nothing in it reaches a
//! motor topic.

use crate::decl::*;

flags! {
    /// The peer's condition bits, as its fleet message carried them (docs/fleet.md, the v1
    /// message's `flags`).
    PeerFlags {
        /// The peer reports the source found.
        SOURCE_FOUND = 0;
        /// The peer's light input is stale.
        STALE_INPUT = 1;
        /// The peer's position is in the shared frame (cleared after its daemon restarted).
        POSITION_VALID = 2;
        /// The peer's gradient and covariance may be used.
        ESTIMATE_VALID = 3;
    }
}

payload! {
    /// One accepted fleet message of another robot, on `<prefix>/fleet_peer`, published by
    /// the fleet link as it receives them. Positions and vectors are in this robot's
    /// controller frame (the odometry's), mapped by the link through both robots' shared
    /// frames, so the daemon needs no fleet configuration.
    pub struct FleetPeer as "lightseek::FleetPeer", 128 bytes, derive(PartialEq) {
        /// Publisher sequence number, +1 per record, starting at 1.
        pub seq: u64 ["-"],
        /// CLOCK_MONOTONIC when the link accepted the message.
        pub t_ns: u64 ["ns"],
        /// CLOCK_MONOTONIC (this host's) of the peer's light sample: its CLOCK_REALTIME stamp
        /// moved by this host's realtime-to-monotonic offset.
        pub t_sample_ns: u64 ["ns"],
        /// How old the peer's sample was when accepted (this host's realtime minus its stamp;
        /// 0 if the stamp is ahead).
        pub age_ns: u64 ["ns"],
        /// The peer's robot id.
        pub robot_id: u32 ["-"],
        /// The peer's operating mode code (`OperatingMode`).
        pub mode: u32 ["code"],
        /// [`PeerFlags`].
        pub flags: PeerFlags ["bits"],
        /// The peer's message sequence number.
        pub peer_seq: u32 ["-"],
        /// The peer's sensor point, x.
        pub x_m: f64 ["m"],
        /// The peer's sensor point, y.
        pub y_m: f64 ["m"],
        /// The peer's heading.
        pub heading_rad: f64 ["rad"],
        /// How far the peer's position may be off (its drift bound plus this robot's own).
        pub pos_bound_m: f64 ["m"],
        /// The peer's raw light reading at (`x_m`, `y_m`).
        pub light: f64 ["lx"],
        /// The peer's gradient estimate, x.
        pub grad_x: f64 ["obj/m"],
        /// The peer's gradient estimate, y.
        pub grad_y: f64 ["obj/m"],
        /// Its covariance, xx.
        pub p_xx: f64 ["obj^2/m^2"],
        /// Its covariance, xy.
        pub p_xy: f64 ["obj^2/m^2"],
        /// Its covariance, yy.
        pub p_yy: f64 ["obj^2/m^2"],
    }
}
