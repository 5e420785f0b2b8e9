"""A Zenoh router from another client (Eclipse Zenoh for Python) and an independent reader of
the fleet message, written from docs/fleet.md's table alone: the fleet links connect to it as
clients, and it prints, per robot, what it decoded from the last message it saw.

usage: router.py PORT SECONDS
"""
import json
import struct
import sys
import time

import zenoh

port, secs = int(sys.argv[1]), float(sys.argv[2])
conf = zenoh.Config()
conf.insert_json5("mode", '"router"')
conf.insert_json5("listen/endpoints", json.dumps([f"tcp/127.0.0.1:{port}"]))
conf.insert_json5("scouting/multicast/enabled", "false")
session = zenoh.open(conf)
seen = {}


def on_state(sample):
    data = bytes(sample.payload.to_bytes())
    key = str(sample.key_expr)
    entry = seen.setdefault(key, {"messages": 0, "bad": 0})
    if len(data) != 64:
        entry["bad"] += 1
        return
    # offset 0: u16 version, u16 robot_id, u8 mode, u8 flags, u16 reserved, u32 seq, u32 boot,
    # u64 t_unix_ns; offset 24: ten f32 (x, y, heading, pos_bound, light, grad x/y, p xx/xy/yy).
    version, robot, mode, flags, reserved, seq, boot, t_unix_ns = struct.unpack_from("<HHBBHIIQ", data, 0)
    x, y, heading, bound, light, gx, gy, pxx, pxy, pyy = struct.unpack_from("<10f", data, 24)
    entry["messages"] += 1
    entry.update(version=version, robot=robot, mode=mode, flags=flags, reserved=reserved, seq=seq,
                 boot=boot, age_ms=(time.time_ns() - t_unix_ns) / 1e6, x=x, y=y, heading=heading,
                 bound=bound, light=light, grad_x=gx, grad_y=gy, p_xx=pxx, p_xy=pxy, p_yy=pyy)


subscriber = session.declare_subscriber("lightseek/fleet/v1/*/state", on_state)
print("READY", flush=True)
time.sleep(secs)
for key, entry in sorted(seen.items()):
    print(json.dumps({"key": key, **entry}), flush=True)
subscriber.undeclare()
session.close()
