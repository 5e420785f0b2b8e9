//! The few OS facts the benchmarks need: per-thread CPU time, CPU count, a pinned CPU hog.

use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::thread::JoinHandle;

use lightseek_runtime::rt::{self, RtSettings};
use rustix::time::{ClockId, DynamicClockId, clock_gettime_dynamic};

/// CPU time (user + system) consumed by the calling thread, in ns. Unlike wall time it does
/// not grow while the thread is preempted by other work on this shared machine.
pub(crate) fn thread_cpu_ns() -> u64 {
    let Ok(ts) = clock_gettime_dynamic(DynamicClockId::Known(ClockId::ThreadCPUTime)) else { return 0 };
    let sec = u64::try_from(ts.tv_sec).unwrap_or(0);
    let nsec = u64::try_from(ts.tv_nsec).unwrap_or(0);
    sec.saturating_mul(1_000_000_000).saturating_add(nsec)
}

/// CPUs this process may run on.
pub(crate) fn cpu_count() -> usize {
    std::thread::available_parallelism().map_or(1, usize::from)
}

/// A thread spinning on one CPU until dropped: the "other work" of the `.loaded` variants.
pub(crate) struct CpuHog {
    stop: Arc<AtomicBool>,
    thread: Option<JoinHandle<bool>>,
}

impl CpuHog {
    /// Starts spinning, pinned to `cpu` (unpinned if the OS refuses; the returned flag of
    /// [`CpuHog::stop`] says whether the pin held).
    pub(crate) fn start(cpu: usize) -> Self {
        let stop = Arc::new(AtomicBool::new(false));
        let flag = Arc::clone(&stop);
        let thread = std::thread::spawn(move || {
            let report = rt::apply(&RtSettings { cpu: Some(cpu), ..RtSettings::default() });
            let mut x: u64 = 0;
            while !flag.load(Ordering::Relaxed) {
                x = std::hint::black_box(x.wrapping_mul(6_364_136_223_846_793_005).wrapping_add(1));
            }
            report.pinned
        });
        Self { stop, thread: Some(thread) }
    }

    /// Stops the hog; true if it was pinned as asked.
    pub(crate) fn stop(mut self) -> bool {
        self.halt()
    }

    fn halt(&mut self) -> bool {
        self.stop.store(true, Ordering::Relaxed);
        self.thread.take().is_some_and(|t| t.join().unwrap_or(false))
    }
}

impl Drop for CpuHog {
    fn drop(&mut self) {
        self.halt();
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn thread_cpu_time_grows_with_work_not_with_sleep() {
        let t0 = thread_cpu_ns();
        std::thread::sleep(std::time::Duration::from_millis(50));
        let slept = thread_cpu_ns() - t0;
        assert!(slept < 20_000_000, "sleeping cost {slept} ns of CPU");
        let t1 = thread_cpu_ns();
        let start = std::time::Instant::now();
        while start.elapsed() < std::time::Duration::from_millis(30) {}
        assert!(thread_cpu_ns() - t1 > 1_000_000);
    }

    #[test]
    fn hog_stops_on_request() {
        let hog = CpuHog::start(0);
        std::thread::sleep(std::time::Duration::from_millis(5));
        let _pinned = hog.stop(); // returning at all is the point
        assert!(cpu_count() >= 1);
    }
}
