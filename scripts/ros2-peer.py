#!/usr/bin/env python3
"""An independent ROS 2 peer for lightseek's ros2-bridge: Eclipse Cyclone DDS from Python
(`pip install cyclonedds`), no ROS install, no Rust. It declares the ROS 2 types under the
names ROS 2 puts on the DDS wire (`rt/odom`, `nav_msgs::msg::dds_::Odometry_`, services as
`rq/<name>Request` / `rr/<name>Reply` with rmw_cyclonedds's request header), and runs the
interop script of issue 24:

1. listen: every topic the bridge publishes, with its rate;
2. teleop: /cmd_vel at 10 Hz moves the robot (time to the first moving /odom, distance);
3. deadman: /cmd_vel stops, the wheels stop (time to the first standing /odom);
4. bad input: NaN, a 1 kHz flood and a second publisher, refused and counted;
5. services: resume starts the seek (the robot moves), pause stops it.

It prints a human transcript and, last, one line `RESULT <json>` for the test to judge.
Every socket stays on 127.0.0.1 (no multicast): the peer is told the bridge is at localhost.
"""

import argparse
import json
import math
import os
import sys
import time
from dataclasses import dataclass, field

ap = argparse.ArgumentParser()
ap.add_argument("--domain", type=int, default=0)
ap.add_argument("--namespace", default="")
ap.add_argument("--node", default="lightseek")
ap.add_argument("--listen-s", type=float, default=4.0)
ap.add_argument("--loopback", action="store_true", help="127.0.0.1 only, unicast discovery")
ap.add_argument("--stamped-only", action="store_true",
                help="only send 10 geometry_msgs/TwistStamped on /cmd_vel and report how many the bridge accepted")
args = ap.parse_args()

if args.loopback:
    os.environ["CYCLONEDDS_URI"] = (
        "<CycloneDDS><Domain id='any'><General><Interfaces><NetworkInterface address='127.0.0.1'/>"
        "</Interfaces><AllowMulticast>false</AllowMulticast></General><Discovery>"
        "<ParticipantIndex>auto</ParticipantIndex><MaxAutoParticipantIndex>30</MaxAutoParticipantIndex>"
        "<Peers><Peer address='127.0.0.1'/></Peers></Discovery></Domain></CycloneDDS>"
    )

from cyclonedds.core import Listener, Policy, Qos  # noqa: E402
from cyclonedds.domain import DomainParticipant  # noqa: E402
from cyclonedds.idl import IdlStruct  # noqa: E402
import cyclonedds.idl.types as t  # noqa: E402
from cyclonedds.pub import DataWriter  # noqa: E402
from cyclonedds.sub import DataReader  # noqa: E402
from cyclonedds.topic import Topic  # noqa: E402
from cyclonedds.util import duration  # noqa: E402


# ---- the ROS 2 types, as rosidl names and lays them out on the wire ----
@dataclass
class Time(IdlStruct, typename="builtin_interfaces::msg::dds_::Time_"):
    sec: t.int32 = 0
    nanosec: t.uint32 = 0


@dataclass
class Header(IdlStruct, typename="std_msgs::msg::dds_::Header_"):
    stamp: Time = field(default_factory=Time)
    frame_id: str = ""


@dataclass
class Vector3(IdlStruct, typename="geometry_msgs::msg::dds_::Vector3_"):
    x: t.float64 = 0.0
    y: t.float64 = 0.0
    z: t.float64 = 0.0


@dataclass
class Point(IdlStruct, typename="geometry_msgs::msg::dds_::Point_"):
    x: t.float64 = 0.0
    y: t.float64 = 0.0
    z: t.float64 = 0.0


@dataclass
class Quaternion(IdlStruct, typename="geometry_msgs::msg::dds_::Quaternion_"):
    x: t.float64 = 0.0
    y: t.float64 = 0.0
    z: t.float64 = 0.0
    w: t.float64 = 1.0


@dataclass
class Pose(IdlStruct, typename="geometry_msgs::msg::dds_::Pose_"):
    position: Point = field(default_factory=Point)
    orientation: Quaternion = field(default_factory=Quaternion)


@dataclass
class PoseWithCovariance(IdlStruct, typename="geometry_msgs::msg::dds_::PoseWithCovariance_"):
    pose: Pose = field(default_factory=Pose)
    covariance: t.array[t.float64, 36] = field(default_factory=lambda: [0.0] * 36)


@dataclass
class Twist(IdlStruct, typename="geometry_msgs::msg::dds_::Twist_"):
    linear: Vector3 = field(default_factory=Vector3)
    angular: Vector3 = field(default_factory=Vector3)


@dataclass
class TwistWithCovariance(IdlStruct, typename="geometry_msgs::msg::dds_::TwistWithCovariance_"):
    twist: Twist = field(default_factory=Twist)
    covariance: t.array[t.float64, 36] = field(default_factory=lambda: [0.0] * 36)


@dataclass
class Odometry(IdlStruct, typename="nav_msgs::msg::dds_::Odometry_"):
    header: Header = field(default_factory=Header)
    child_frame_id: str = ""
    pose: PoseWithCovariance = field(default_factory=PoseWithCovariance)
    twist: TwistWithCovariance = field(default_factory=TwistWithCovariance)


@dataclass
class Transform(IdlStruct, typename="geometry_msgs::msg::dds_::Transform_"):
    translation: Vector3 = field(default_factory=Vector3)
    rotation: Quaternion = field(default_factory=Quaternion)


@dataclass
class TransformStamped(IdlStruct, typename="geometry_msgs::msg::dds_::TransformStamped_"):
    header: Header = field(default_factory=Header)
    child_frame_id: str = ""
    transform: Transform = field(default_factory=Transform)


@dataclass
class TFMessage(IdlStruct, typename="tf2_msgs::msg::dds_::TFMessage_"):
    transforms: t.sequence[TransformStamped] = field(default_factory=list)


@dataclass
class JointState(IdlStruct, typename="sensor_msgs::msg::dds_::JointState_"):
    header: Header = field(default_factory=Header)
    name: t.sequence[str] = field(default_factory=list)
    position: t.sequence[t.float64] = field(default_factory=list)
    velocity: t.sequence[t.float64] = field(default_factory=list)
    effort: t.sequence[t.float64] = field(default_factory=list)


@dataclass
class Illuminance(IdlStruct, typename="sensor_msgs::msg::dds_::Illuminance_"):
    header: Header = field(default_factory=Header)
    illuminance: t.float64 = 0.0
    variance: t.float64 = 0.0


@dataclass
class BatteryState(IdlStruct, typename="sensor_msgs::msg::dds_::BatteryState_"):
    header: Header = field(default_factory=Header)
    voltage: t.float32 = 0.0
    temperature: t.float32 = 0.0
    current: t.float32 = 0.0
    charge: t.float32 = 0.0
    capacity: t.float32 = 0.0
    design_capacity: t.float32 = 0.0
    percentage: t.float32 = 0.0
    power_supply_status: t.uint8 = 0
    power_supply_health: t.uint8 = 0
    power_supply_technology: t.uint8 = 0
    present: bool = False
    cell_voltage: t.sequence[t.float32] = field(default_factory=list)
    cell_temperature: t.sequence[t.float32] = field(default_factory=list)
    location: str = ""
    serial_number: str = ""


@dataclass
class KeyValue(IdlStruct, typename="diagnostic_msgs::msg::dds_::KeyValue_"):
    key: str = ""
    value: str = ""


@dataclass
class DiagnosticStatus(IdlStruct, typename="diagnostic_msgs::msg::dds_::DiagnosticStatus_"):
    level: t.uint8 = 0
    name: str = ""
    message: str = ""
    hardware_id: str = ""
    values: t.sequence[KeyValue] = field(default_factory=list)


@dataclass
class DiagnosticArray(IdlStruct, typename="diagnostic_msgs::msg::dds_::DiagnosticArray_"):
    header: Header = field(default_factory=Header)
    status: t.sequence[DiagnosticStatus] = field(default_factory=list)


@dataclass
class TwistStamped(IdlStruct, typename="geometry_msgs::msg::dds_::TwistStamped_"):
    header: Header = field(default_factory=Header)
    twist: Twist = field(default_factory=Twist)


# rmw_cyclonedds puts a request header (the client's id, a sequence number) before the
# request and the reply; the server echoes it.
@dataclass
class TriggerRequest(IdlStruct, typename="std_srvs::srv::dds_::Trigger_Request_"):
    client_guid: t.uint64 = 0
    sequence_number: t.int64 = 0
    structure_needs_at_least_one_member: t.uint8 = 0


@dataclass
class TriggerResponse(IdlStruct, typename="std_srvs::srv::dds_::Trigger_Response_"):
    client_guid: t.uint64 = 0
    sequence_number: t.int64 = 0
    success: bool = False
    message: str = ""


def log(msg):
    print(f"[{time.monotonic() - T0:7.3f} s] {msg}", flush=True)


T0 = time.monotonic()
ns = "/" + args.namespace.strip("/") if args.namespace.strip("/") else ""
dp = DomainParticipant(args.domain)
reliable = Qos(Policy.Reliability.Reliable(duration(milliseconds=100)), Policy.Durability.Volatile, Policy.History.KeepLast(100))
best_effort = Qos(Policy.Reliability.BestEffort, Policy.History.KeepLast(100))

TOPICS = {
    "odom": Odometry,
    "tf": TFMessage,
    "joint_states": JointState,
    "illuminance": Illuminance,
    "battery_state": BatteryState,
    "diagnostics": DiagnosticArray,
}


class Recorder(Listener):
    def __init__(self, name):
        super().__init__()
        self.name = name
        self.samples = []  # (monotonic, sample)

    def on_data_available(self, reader):
        now = time.monotonic()
        wall = time.time()
        for s in reader.take(N=100):
            self.samples.append((now, s, wall))


readers = {}
recorders = {}
for name, ty in TOPICS.items():
    rec = Recorder(name)
    topic = Topic(dp, f"rt{ns}/{name}", ty)
    readers[name] = DataReader(dp, topic, qos=reliable, listener=rec)
    recorders[name] = rec

twist_topic = Topic(dp, f"rt{ns}/cmd_vel", Twist)
teleop = DataWriter(dp, twist_topic, qos=reliable)
intruder = DataWriter(dp, twist_topic, qos=reliable)

services = {}
for s in ("start", "pause", "resume"):
    base = f"{ns}/{args.node}/{s}"
    rq = DataWriter(dp, Topic(dp, f"rq{base}Request", TriggerRequest), qos=reliable)
    rr = DataReader(dp, Topic(dp, f"rr{base}Reply", TriggerResponse), qos=reliable)
    services[s] = (rq, rr)

result = {"topics": {}}


def latest(name):
    s = recorders[name].samples
    return s[-1][1] if s else None


def diag_values():
    d = latest("diagnostics")
    if d is None or not d.status:
        return {}
    return {kv.key: kv.value for kv in d.status[0].values}


def wait_for(pred, timeout_s, step_s=0.01):
    end = time.monotonic() + timeout_s
    while time.monotonic() < end:
        v = pred()
        if v:
            return v
        time.sleep(step_s)
    return None


def odom_speed():
    o = latest("odom")
    return None if o is None else o.twist.twist.linear.x


def odom_xy():
    o = latest("odom")
    return None if o is None else (o.pose.pose.position.x, o.pose.pose.position.y)


SEQ = [0]


def call(service, timeout_s=3.0):
    rq, rr = services[service]
    # Wait for the server's reply reader to match our request writer.
    wait_for(lambda: rq.get_matched_subscriptions() if hasattr(rq, "get_matched_subscriptions") else True, 5.0)
    SEQ[0] += 1
    guid = 0x1234_5678_9ABC_DEF0
    t0 = time.monotonic()
    rq.write(TriggerRequest(client_guid=guid, sequence_number=SEQ[0]))
    end = t0 + timeout_s
    while time.monotonic() < end:
        for r in rr.take(N=10):
            if r.sequence_number == SEQ[0]:
                dt = time.monotonic() - t0
                log(f"service {service}: success={r.success} message={r.message!r} in {dt * 1000:.1f} ms")
                return {"success": bool(r.success), "message": r.message, "ms": round(dt * 1000, 1)}
        time.sleep(0.005)
    log(f"service {service}: no reply in {timeout_s} s")
    return {"success": False, "message": "no reply", "ms": None}


if args.stamped_only:
    # Jazzy's teleop: TwistStamped. The bridge counts what its gate accepted on /diagnostics.
    stamped = DataWriter(dp, Topic(dp, f"rt{ns}/cmd_vel", TwistStamped), qos=reliable)
    wait_for(lambda: diag_values().get("cmd_vel_accepted") is not None, 20.0)
    before = int(diag_values().get("cmd_vel_accepted", 0))
    for i in range(10):
        now = time.time()
        stamped.write(TwistStamped(header=Header(stamp=Time(sec=int(now), nanosec=int(now % 1 * 1e9))),
                                   twist=Twist(linear=Vector3(x=0.05))))
        time.sleep(0.1)
    got = wait_for(lambda: int(diag_values().get("cmd_vel_accepted", 0)) - before >= 10 and
                   int(diag_values()["cmd_vel_accepted"]) - before, 4.0)
    log(f"TwistStamped: {got} of 10 accepted")
    print(f"CHECK stamped.accepted {got or 0}", flush=True)
    sys.exit(0)

# ---- 1. listen ----
log(f"domain {args.domain}, namespace {ns or '/'}: waiting for the bridge's topics")
wait_for(lambda: all(recorders[n].samples for n in ("odom", "tf", "joint_states", "illuminance", "diagnostics")), 20.0)
start = time.monotonic()
time.sleep(args.listen_s)
for name, rec in recorders.items():
    window = [s for s in rec.samples if s[0] >= start]
    rate = len(window) / args.listen_s
    first = rec.samples[0][1] if rec.samples else None
    info = {"count": len(rec.samples), "rate_hz": round(rate, 2)}
    if first is not None:
        if name == "odom":
            info["frames"] = [first.header.frame_id, first.child_frame_id]
        elif name == "tf":
            info["frames"] = [first.transforms[0].header.frame_id, first.transforms[0].child_frame_id]
        elif name == "joint_states":
            info["joints"] = list(first.name)
        elif name == "illuminance":
            info["lux"] = round(first.illuminance, 3)
            info["variance"] = round(first.variance, 5)
            info["frame"] = first.header.frame_id
        elif name == "battery_state":
            info["voltage"] = round(first.voltage, 2)
            info["present"] = bool(first.present)
            info["percentage"] = round(first.percentage, 3) if not math.isnan(first.percentage) else None
        elif name == "diagnostics":
            info["mode"] = diag_values().get("mode")
        # Stamps are the wall clock (ROS time): how old the newest was when it arrived, and
        # the mean and largest over the window.
        def age_ms(sample):
            _, m, wall = sample
            stamp = m.transforms[0].header.stamp if name == "tf" else getattr(getattr(m, "header", None), "stamp", None)
            return None if stamp is None else (wall - (stamp.sec + stamp.nanosec * 1e-9)) * 1000
        newest = age_ms(rec.samples[-1])
        if newest is not None:
            info["stamp_age_ms"] = round(newest, 1)
            ages = [a for a in map(age_ms, window) if a is not None]
            if ages:
                info["stamp_age_mean_ms"] = round(sum(ages) / len(ages), 1)
                info["stamp_age_max_ms"] = round(max(ages), 1)
    result["topics"][name] = info
    log(f"rt{ns}/{name}: {info}")

# ---- 2. teleop ----
log("teleop: pause the seek, then /cmd_vel 0.10 m/s at 10 Hz for 2 s")
result["pause_before_teleop"] = call("pause")
wait_for(lambda: abs(odom_speed() or 0.0) < 0.005, 3.0)
x0 = odom_xy()
t_first = time.monotonic()
t_moving = None
while time.monotonic() - t_first < 2.0:
    teleop.write(Twist(linear=Vector3(x=0.10), angular=Vector3(z=0.0)))
    end = time.monotonic() + 0.1
    while time.monotonic() < end:
        if t_moving is None and (odom_speed() or 0.0) > 0.05:
            t_moving = time.monotonic()
        time.sleep(0.005)
x1 = odom_xy()
t_last = time.monotonic()
dist = math.hypot(x1[0] - x0[0], x1[1] - x0[1]) if x0 and x1 else 0.0
result["teleop"] = {
    "first_cmd_to_moving_odom_ms": None if t_moving is None else round((t_moving - t_first) * 1000, 1),
    "distance_m": round(dist, 3),
    "speed_mps": round(odom_speed() or 0.0, 3),
    "mode": diag_values().get("mode"),
}
log(f"teleop: {result['teleop']}")

# ---- 3. deadman ----
t_stop = wait_for(lambda: time.monotonic() if abs(odom_speed() or 1.0) < 0.01 else None, 3.0)
result["deadman"] = {"last_cmd_to_standing_odom_ms": None if t_stop is None else round((t_stop - t_last) * 1000, 1)}
time.sleep(0.3)
result["deadman"]["mode_after"] = wait_for(lambda: diag_values().get("mode") if diag_values().get("mode") != "manual" else None, 2.0)
log(f"deadman: {result['deadman']}")

# ---- 4. bad input ----
before = diag_values()
teleop.write(Twist(linear=Vector3(x=float("nan"))))
teleop.write(Twist(linear=Vector3(x=0.0), angular=Vector3(z=float("inf"))))
for i in range(300):  # 1 kHz for 0.3 s
    teleop.write(Twist())
    time.sleep(0.001)
for i in range(5):  # a second writer while the first still holds /cmd_vel
    intruder.write(Twist(linear=Vector3(x=-0.2)))
    time.sleep(0.01)


def counters_moved():
    d = diag_values()
    keys = ("cmd_vel_refused_non_finite", "cmd_vel_refused_flood", "cmd_vel_refused_second_publisher")
    if all(int(d.get(k, 0)) > int(before.get(k, 0)) for k in keys):
        return {k: int(d[k]) for k in keys + ("cmd_vel_accepted",)}
    return None


result["bad_input"] = wait_for(counters_moved, 4.0) or {k: diag_values().get(k) for k in diag_values() if k.startswith("cmd_vel")}
log(f"bad input refused and counted: {result['bad_input']}")
wait_for(lambda: abs(odom_speed() or 1.0) < 0.01, 3.0)

# ---- 5. services ----
time.sleep(0.6)  # past the deadman: the zero flood leaves manual
result["resume"] = call("resume")
moved = wait_for(lambda: abs(odom_speed() or 0.0) > 0.02 or abs(latest("odom").twist.twist.angular.z) > 0.05, 5.0)
result["resume"]["robot_moved"] = bool(moved)
result["resume"]["mode"] = wait_for(lambda: diag_values().get("mode") if diag_values().get("mode") in ("seeking", "found") else None, 3.0)
result["pause"] = call("pause")
t_p = time.monotonic()
stood = wait_for(lambda: time.monotonic() if abs(odom_speed() or 1.0) < 0.01 and abs(latest("odom").twist.twist.angular.z) < 0.02 else None, 3.0)
result["pause"]["standing_after_ms"] = None if stood is None else round((stood - t_p) * 1000, 1)
result["pause"]["mode"] = wait_for(lambda: diag_values().get("mode") if diag_values().get("mode") == "paused" else None, 3.0)
log(f"resume: {result['resume']}")
log(f"pause: {result['pause']}")


def checks(prefix, d):
    for k, v in d.items():
        if isinstance(v, dict):
            checks(f"{prefix}{k}.", v)
        elif isinstance(v, (bool, int, float)) or v is None:
            print(f"CHECK {prefix}{k} {json.dumps(v)}", flush=True)
        elif isinstance(v, str):
            print(f"CHECK {prefix}{k} {v.replace(' ', '_')}", flush=True)
        elif isinstance(v, list):
            print(f"CHECK {prefix}{k} {','.join(str(x) for x in v)}", flush=True)


checks("", result)
print("RESULT " + json.dumps(result), flush=True)
