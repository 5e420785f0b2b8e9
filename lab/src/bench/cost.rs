//! CPU cost of moving one sample when the reader polls (no wake-up): iceoryx2
//! loan/write/send + receive against a Unix SOCK_SEQPACKET socketpair's send + recv, for
//! the real payloads and fixed-size byte payloads. Writer and reader are the same thread
//! with one sample in flight, so the figure is the whole hop's CPU (user + system, per
//! thread CPU clock, unaffected by preemption) and no scheduler wake-up is involved.

use std::fmt::Debug;
use std::hint::black_box;
use std::os::fd::OwnedFd;

use anyhow::{Context, Result, anyhow, bail};
use lightseek_bus::iceoryx2::port::publisher::Publisher;
use lightseek_bus::iceoryx2::port::subscriber::Subscriber;
use lightseek_bus::iceoryx2::prelude::{Node, ServiceName, ZeroCopySend};
use lightseek_bus::{Ipc, LightSample, WheelCommand};
use rustix::net::{AddressFamily, RecvFlags, SendFlags, SocketFlags, SocketType, recv, send, socketpair};

use super::os::thread_cpu_ns;

/// A payload the cost benchmark can stamp with a sequence number.
pub(crate) trait CostPayload: Debug + Copy + ZeroCopySend + 'static {
    /// A value whose first 8 bytes carry `seq`.
    fn stamped(seq: u64) -> Self;
    fn seq(&self) -> u64;
    fn set_seq(&mut self, seq: u64);
}

macro_rules! byte_payload {
    ($(#[$meta:meta])* $name:ident, $bytes:literal, $type_name:literal) => {
        $(#[$meta])*
        #[repr(C)]
        #[derive(Debug, Clone, Copy, ZeroCopySend)]
        #[type_name($type_name)]
        pub(crate) struct $name {
            pub seq: u64,
            pub bytes: [u8; $bytes - 8],
        }

        const _: () = assert!(core::mem::size_of::<$name>() == $bytes);

        impl CostPayload for $name {
            fn stamped(seq: u64) -> Self {
                Self { seq, bytes: [0x5a; $bytes - 8] }
            }

            fn seq(&self) -> u64 {
                self.seq
            }

            fn set_seq(&mut self, seq: u64) {
                self.seq = seq;
            }
        }
    };
}

byte_payload!(
    /// 64-byte bench payload.
    Bytes64, 64, "lightseek-bench::Bytes64"
);
byte_payload!(
    /// 1 KiB bench payload.
    Bytes1K, 1024, "lightseek-bench::Bytes1K"
);
byte_payload!(
    /// 16 KiB bench payload.
    Bytes16K, 16384, "lightseek-bench::Bytes16K"
);
byte_payload!(
    /// 64 KiB bench payload.
    Bytes64K, 65536, "lightseek-bench::Bytes64K"
);

impl CostPayload for LightSample {
    fn stamped(seq: u64) -> Self {
        LightSample { seq, value: 1.0, ..LightSample::zeroed() }
    }

    fn seq(&self) -> u64 {
        self.seq
    }

    fn set_seq(&mut self, seq: u64) {
        self.seq = seq;
    }
}

impl CostPayload for WheelCommand {
    fn stamped(seq: u64) -> Self {
        WheelCommand { seq, left_radps: 1.0, right_radps: 1.0, ..WheelCommand::zeroed() }
    }

    fn seq(&self) -> u64 {
        self.seq
    }

    fn set_seq(&mut self, seq: u64) {
        self.seq = seq;
    }
}

/// One payload's figures.
#[derive(Debug, Clone)]
pub(crate) struct CostRow {
    pub payload: &'static str,
    pub payload_bytes: usize,
    /// Messages per transport (all rounds).
    pub n: u64,
    /// Median over rounds of CPU ns per message.
    pub iceoryx2_ns: f64,
    pub uds_ns: f64,
}

/// How much to measure.
#[derive(Debug, Clone, Copy)]
pub(crate) struct CostSettings {
    pub rounds: u32,
    pub per_round: u32,
}

struct IceLink<T: CostPayload> {
    publisher: Publisher<Ipc, T, ()>,
    subscriber: Subscriber<Ipc, T, ()>,
}

impl<T: CostPayload> IceLink<T> {
    fn open(node: &Node<Ipc>, name: &str) -> Result<Self> {
        let service_name = ServiceName::new(name).map_err(|e| anyhow!("service name {name}: {e:?}"))?;
        let service = node
            .service_builder(&service_name)
            .publish_subscribe::<T>()
            .max_publishers(1)
            .max_subscribers(1)
            .history_size(0)
            .subscriber_max_buffer_size(1)
            .enable_safe_overflow(true)
            .open_or_create()
            .with_context(|| format!("creating {name}"))?;
        let publisher = service.publisher_builder().create().with_context(|| format!("publisher on {name}"))?;
        let subscriber = service.subscriber_builder().create().with_context(|| format!("subscriber on {name}"))?;
        Ok(Self { publisher, subscriber })
    }

    /// CPU ns for `n` hops. The writer copies a prepared payload into the loaned slot (what
    /// a producer holding its data elsewhere pays) and stamps `seq` in place.
    fn round(&self, n: u32, template: &T) -> Result<u64> {
        let t0 = thread_cpu_ns();
        for i in 0..u64::from(n) {
            let mut sample = self.publisher.loan_uninit()?.write_payload(*template);
            sample.payload_mut().set_seq(i);
            sample.send()?;
            let sample = self.subscriber.receive()?.ok_or_else(|| anyhow!("sample {i} did not arrive"))?;
            if black_box(sample.payload().seq()) != i {
                bail!("iceoryx2 delivered seq {} for {i}", sample.payload().seq());
            }
        }
        Ok(thread_cpu_ns().saturating_sub(t0))
    }
}

/// A connected SOCK_SEQPACKET pair: one message in, the same message out.
struct SocketPair {
    writer: OwnedFd,
    reader: OwnedFd,
}

impl SocketPair {
    fn new() -> Result<Self> {
        let (writer, reader) = socketpair(AddressFamily::UNIX, SocketType::SEQPACKET, SocketFlags::CLOEXEC, None)
            .context("socketpair(AF_UNIX, SOCK_SEQPACKET)")?;
        Ok(Self { writer, reader })
    }

    /// CPU ns for `n` hops of `out.len()` bytes each.
    fn round(&self, n: u32, out: &mut [u8], inb: &mut [u8]) -> Result<u64> {
        let len = out.len();
        let t0 = thread_cpu_ns();
        for i in 0..u64::from(n) {
            out[..8].copy_from_slice(&i.to_le_bytes());
            let sent = send(&self.writer, out, SendFlags::empty()).context(format!("send of {len} bytes"))?;
            if sent != len {
                bail!("send of {len} bytes sent {sent}");
            }
            let (got, _) = recv(&self.reader, &mut *inb, RecvFlags::empty()).context(format!("recv of {len} bytes"))?;
            if got != len {
                bail!("recv of {len} bytes got {got}");
            }
            if black_box(inb[..8] != out[..8]) {
                bail!("socket delivered the wrong message for {i}");
            }
        }
        Ok(thread_cpu_ns().saturating_sub(t0))
    }
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    match v.len() {
        0 => 0.0,
        n if n % 2 == 1 => v[n / 2],
        n => 0.5 * (v[n / 2 - 1] + v[n / 2]),
    }
}

fn measure<T: CostPayload>(
    node: &Node<Ipc>,
    prefix: &str,
    payload: &'static str,
    settings: CostSettings,
) -> Result<CostRow> {
    let bytes = core::mem::size_of::<T>();
    let link = IceLink::<T>::open(node, &format!("{prefix}/bench/cost/{payload}"))?;
    let pair = SocketPair::new()?;
    let mut out = vec![0x5au8; bytes];
    let mut inb = vec![0u8; bytes];
    let n = settings.per_round.max(1);
    // Warm-up: fault in pages and caches on both paths.
    let template = T::stamped(0);
    link.round(n / 10 + 1, &template)?;
    pair.round(n / 10 + 1, &mut out, &mut inb)?;
    let (mut ice, mut uds) = (Vec::new(), Vec::new());
    for _ in 0..settings.rounds.max(1) {
        ice.push(link.round(n, &template)? as f64 / f64::from(n));
        uds.push(pair.round(n, &mut out, &mut inb)? as f64 / f64::from(n));
    }
    Ok(CostRow {
        payload,
        payload_bytes: bytes,
        n: u64::from(n) * u64::from(settings.rounds.max(1)),
        iceoryx2_ns: median(ice),
        uds_ns: median(uds),
    })
}

/// Every payload, smallest first.
pub(crate) fn run(node: &Node<Ipc>, prefix: &str, settings: CostSettings) -> Result<Vec<CostRow>> {
    Ok(vec![
        measure::<LightSample>(node, prefix, "LightSample", settings)?,
        measure::<Bytes64>(node, prefix, "Bytes64", settings)?,
        measure::<WheelCommand>(node, prefix, "WheelCommand", settings)?,
        measure::<Bytes1K>(node, prefix, "Bytes1K", settings)?,
        measure::<Bytes16K>(node, prefix, "Bytes16K", settings)?,
        measure::<Bytes64K>(node, prefix, "Bytes64K", settings)?,
    ])
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn median_of_odd_and_even() {
        assert_eq!(median(vec![3.0, 1.0, 2.0]), 2.0);
        assert_eq!(median(vec![4.0, 1.0, 2.0, 3.0]), 2.5);
        assert_eq!(median(vec![]), 0.0);
    }

    #[test]
    fn byte_payloads_have_their_sizes_and_carry_seq() {
        assert_eq!(core::mem::size_of::<Bytes1K>(), 1024);
        assert_eq!(Bytes64K::stamped(9).seq(), 9);
        assert_eq!(LightSample::stamped(3).seq(), 3);
    }

    #[test]
    fn socket_pair_moves_messages_of_64_kib() -> Result<()> {
        let pair = SocketPair::new()?;
        let mut out = vec![1u8; 65536];
        let mut inb = vec![0u8; 65536];
        pair.round(3, &mut out, &mut inb)?;
        assert_eq!(inb[..8], 2u64.to_le_bytes());
        assert_eq!(inb[100], 1);
        Ok(())
    }
}
