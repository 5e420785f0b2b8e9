#!/usr/bin/env python3
"""What ros2-bridge costs the control path (issue 24: no daemon overrun, <= 1 % CPU added).

Runs the stack as deployed twice for --seconds each, seeking from the start: tb3-sim,
sensor-driver, lightseekd and motor-bridge at the units' SCHED_FIFO priorities (50/60/80/70,
as `lightseek-lab demo --sched fifo`; needs root, else it says so and runs them at the normal
scheduler), first alone, then with ros2-bridge (nice 10, teleop and services on, loopback
DDS) and a Cyclone DDS peer (scripts/ros2-peer.py's types) subscribed to every topic, so
every message is really serialised and sent. For each run it prints each process's CPU
(utime + stime over the window, % of one core), the bridge's peak RSS (VmHWM), and the
daemon's overruns: in the window (from the daemon's telemetry through `lightseek status`
just before and after it, when the bin dir has `lightseek`) and since its start (its log at
exit; that count includes the start of the bridge and the peer). The control path is
lightseekd + motor-bridge + sensor-driver.

The bridge's own CPU is also broken down by thread (/proc/<pid>/task/*/schedstat: time on
CPU in ns, and the thread's wake-ups, i.e. voluntary context switches, per second), so what
costs is named: the bridge's loop (`ros2-bridge`), RustDDS's event loop (`RustDDS Partici`),
its discovery thread (`RustDDS discove`).

  scripts/ros2-cost.py [--bin-dir target/release] [--seconds 30] [--bridge-only]
"""

import argparse
import os
import re
import signal
import subprocess
import sys
import tempfile
import time

ap = argparse.ArgumentParser()
ap.add_argument("--bin-dir", default="target/release")
ap.add_argument("--seconds", type=float, default=30.0)
ap.add_argument("--domain", type=int, default=1 + os.getpid() % 200)
ap.add_argument("--bridge-only", action="store_true", help="skip the run without the bridge (profiling the bridge)")
args = ap.parse_args()
root = os.geteuid() == 0
HZ = os.sysconf("SC_CLK_TCK")
PEER = os.path.join(os.path.dirname(os.path.abspath(__file__)), "ros2-peer.py")


def cpu_ticks(pid):
    with open(f"/proc/{pid}/stat") as f:
        fields = f.read().rsplit(")", 1)[1].split()
    return int(fields[11]) + int(fields[12])  # utime + stime


def threads(pid):
    """Per thread of `pid`: name -> (ns on CPU, voluntary context switches)."""
    out = {}
    for tid in os.listdir(f"/proc/{pid}/task"):
        try:
            with open(f"/proc/{pid}/task/{tid}/comm") as f:
                name = f"{f.read().strip()} ({tid})"
            with open(f"/proc/{pid}/task/{tid}/schedstat") as f:
                ns = int(f.read().split()[0])
            with open(f"/proc/{pid}/task/{tid}/status") as f:
                vol = next(int(line.split()[1]) for line in f if line.startswith("voluntary_ctxt_switches"))
        except (FileNotFoundError, ProcessLookupError, StopIteration):
            continue
        out[name] = (ns, vol)
    return out


def hwm_kib(pid):
    with open(f"/proc/{pid}/status") as f:
        for line in f:
            if line.startswith("VmHWM:"):
                return int(line.split()[1])
    return 0


def telemetry_overruns(prefix):
    """The daemon's overrun count now, from its telemetry (`lightseek status`); None without it."""
    exe = os.path.join(args.bin_dir, "lightseek")
    if not os.path.exists(exe):
        return None
    out = subprocess.run([exe, "status", "--prefix", prefix, "--window", "0.3"], capture_output=True, text=True,
                         timeout=10).stdout
    m = re.search(r"telemetry .*overruns (\d+)", out)
    return int(m.group(1)) if m else None


def start(cmd, log, fifo=None, nice=None):
    pre = []
    if fifo is not None and root:
        pre = ["chrt", "-f", str(fifo)]
    if nice is not None:
        pre = ["nice", "-n", str(nice)] + pre
    env = {k: v for k, v in os.environ.items() if k != "RUST_LOG"}  # each process's own filter
    return subprocess.Popen(pre + cmd, stdout=open(log, "w"), stderr=subprocess.STDOUT, env=env)


def run(with_bridge):
    d = tempfile.mkdtemp(prefix="ros2-cost-")
    b = args.bin_dir
    prefix = f"ros2cost-{os.getpid()}-{int(with_bridge)}"
    procs = {}
    procs["tb3-sim"] = start([f"{b}/tb3-sim", "--prefix", prefix, "--light-port", f"{d}/light", "--motor-port", f"{d}/motor",
                              "--motor", "opencr", "--preset", "tb3", "--seed", "1"], f"{d}/sim.log", fifo=50)
    for _ in range(100):
        if os.path.exists(f"{d}/light") and os.path.exists(f"{d}/motor"):
            break
        time.sleep(0.05)
    procs["motor-bridge"] = start([f"{b}/motor-bridge", "--prefix", prefix, "--port", f"{d}/motor", "--mode", "opencr"],
                                  f"{d}/mb.log", fifo=70)
    procs["sensor-driver"] = start([f"{b}/sensor-driver", "--prefix", prefix, "--port", f"{d}/light"], f"{d}/sd.log", fifo=60)
    procs["lightseekd"] = start([f"{b}/lightseekd", "--prefix", prefix, "--preset", "tb3", "--start-mode", "seeking"],
                                f"{d}/d.log", fifo=80)
    peer = None
    if with_bridge:
        with open(f"{d}/ros2.toml", "w") as f:
            f.write(f'[bus]\nprefix = "{prefix}"\n[ros]\ndomain_id = {args.domain}\ninterfaces = ["127.0.0.1"]\n'
                    '[cmd_vel]\nenabled = true\n[services]\nenabled = true\n')
        procs["ros2-bridge"] = start([f"{b}/ros2-bridge", "--config", f"{d}/ros2.toml"], f"{d}/r.log", nice=10)
        # The peer only listens (its --listen-s covers the window; it is stopped after it).
        peer = subprocess.Popen([sys.executable, PEER, "--domain", str(args.domain), "--loopback",
                                 "--listen-s", str(args.seconds + 30)], stdout=open(f"{d}/peer.log", "w"),
                                stderr=subprocess.STDOUT)
    time.sleep(5.0)  # settle: discovery, phase lock
    ov0 = telemetry_overruns(prefix)
    t0 = time.monotonic()
    c0 = {n: cpu_ticks(p.pid) for n, p in procs.items()}
    if peer:
        c0["peer (python)"] = cpu_ticks(peer.pid)
    th0 = threads(procs["ros2-bridge"].pid) if with_bridge else {}
    time.sleep(args.seconds)
    dt = time.monotonic() - t0
    c1 = {n: cpu_ticks(p.pid) for n, p in procs.items()}
    if peer:
        c1["peer (python)"] = cpu_ticks(peer.pid)
    th1 = threads(procs["ros2-bridge"].pid) if with_bridge else {}
    ov1 = telemetry_overruns(prefix)
    window_overruns = ov1 - ov0 if ov0 is not None and ov1 is not None else None
    per_thread = {n: (100.0 * (th1[n][0] - th0[n][0]) / 1e9 / dt, (th1[n][1] - th0[n][1]) / dt)
                  for n in th1 if n in th0}
    rss = hwm_kib(procs["ros2-bridge"].pid) if with_bridge else None
    exited = [n for n, p in procs.items() if p.poll() is not None]
    if peer:
        peer.send_signal(signal.SIGTERM)
        peer.wait(10)
    for n in ["ros2-bridge", "lightseekd", "sensor-driver", "motor-bridge", "tb3-sim"]:
        if n in procs:
            procs[n].send_signal(signal.SIGTERM)
            procs[n].wait(10)
    log = open(f"{d}/d.log").read()
    m = re.findall(r"overruns=(\d+)", log)
    overruns = int(m[-1]) if m else None
    cpu = {n: 100.0 * (c1[n] - c0[n]) / HZ / dt for n in c1}
    return cpu, rss, (window_overruns, overruns), exited, d, per_thread


print(f"ros2-cost: {args.seconds:.0f} s windows, binaries {args.bin_dir}, "
      f"{'SCHED_FIFO as deployed' if root else 'normal scheduler (not root)'}, {os.cpu_count()} CPUs")
results = {}
for with_bridge in ((True,) if args.bridge_only else (False, True)):
    cpu, rss, overruns, exited, d, per_thread = run(with_bridge)
    label = "with ros2-bridge + peer" if with_bridge else "stack alone"
    results[with_bridge] = (cpu, overruns)
    print(f"\n{label} (logs {d}):")
    for n, v in cpu.items():
        print(f"  {n:16s} {v:6.2f} % CPU")
    control = sum(cpu[n] for n in ("lightseekd", "motor-bridge", "sensor-driver"))
    print(f"  {'control path':16s} {control:6.2f} % CPU (lightseekd + motor-bridge + sensor-driver)")
    print(f"  daemon overruns  {overruns[0]} in the window, {overruns[1]} since it started")
    if rss is not None:
        print(f"  ros2-bridge peak RSS {rss / 1024:.1f} MiB")
    for n, (c, w) in sorted(per_thread.items(), key=lambda kv: -kv[1][0]):
        print(f"    thread {n:24s} {c:6.3f} % CPU, {w:6.1f} wake-ups/s")
    if exited:
        print(f"  EXITED EARLY: {exited}")
if args.bridge_only:
    sys.exit(0)
ctl = lambda c: sum(c[n] for n in ("lightseekd", "motor-bridge", "sensor-driver"))
a, b = results[False][0], results[True][0]
print(f"\ncontrol path CPU added by the bridge: {ctl(b) - ctl(a):+.2f} % of one core "
      f"({ctl(a):.2f} -> {ctl(b):.2f}); the bridge itself {b['ros2-bridge']:.2f} %; "
      f"daemon overruns in the window {results[False][1][0]} -> {results[True][1][0]} "
      f"(since start {results[False][1][1]} -> {results[True][1][1]})")
