//! The fleet link's receive path on arbitrary network bytes (issue 26): a peer's message on
//! any key id, through `LinkCore::receive` (decode, every rule, the peer table, the mapping
//! into this robot's frame). It must refuse with a reason or return a finite record, never
//! panic; the fleet-link config on arbitrary text likewise.
#![no_main]

use libfuzzer_sys::fuzz_target;
use lightseek_fleet::{LinkCore, LinkParams};
use lightseek_tb3::Pose;

fuzz_target!(|data: &[u8]| {
    if data.len() < 3 {
        return;
    }
    let key_id = u16::from_le_bytes([data[0], data[1]]);
    let mut link = LinkCore::new(LinkParams::new(7, Pose::new(1.0, -2.0, 0.5)), 1);
    // Receive each 64-byte chunk (and the tail) at a clock that moves with the bytes, so
    // the freshness and sequence rules see both orders.
    let mut now_ns = 1_766_534_400_000_000_000_u64;
    for chunk in data[2..].chunks(64) {
        now_ns = now_ns.wrapping_add(u64::from(chunk[0]) * 10_000_000);
        if let Ok(p) = link.receive(key_id, chunk, now_ns, 0) {
            for v in [p.x_m, p.y_m, p.heading_rad, p.pos_bound_m, p.light, p.grad_x, p.grad_y, p.p_xx, p.p_xy, p.p_yy] {
                assert!(v.is_finite(), "{p:?}");
            }
        }
    }
    if let Ok(text) = std::str::from_utf8(data)
        && let Ok(cfg) = toml::from_str::<lightseek_fleet::config::Config>(text)
    {
        let _ = cfg.validate();
    }
});
