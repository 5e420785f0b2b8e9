#!/usr/bin/env python3
"""Fails when the workspace's crate graph breaks one of DEVELOPERS.md's layering rules:

- no package depends on a package that builds a binary (a process's code is its library
  crate under crates/; its binary package is main.rs and the tests that run it);
- the pure crates (messages, codecs, math, the tick, the world, the simulator) do not reach
  iceoryx2 through their normal dependencies: only the transport links it.

Reads `cargo metadata` (the resolved graph of Cargo.lock; nothing is built).
"""
import json
import os
import subprocess
import sys

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
# The crates whose normal dependency closure must not contain iceoryx2.
TRANSPORT_FREE = [
    "lightseek-tb3", "lightseek-msg", "lightseek-dxl", "lightseek-lux", "lightseek-core",
    "lightseek-control", "lightseek-world", "lightseek-emu", "lightseek-device", "lightseek-sim",
]


def main():
    out = subprocess.run(["cargo", "metadata", "--format-version", "1"],
                         cwd=ROOT, capture_output=True, text=True, check=True).stdout
    meta = json.loads(out)
    members = set(meta["workspace_members"])
    by_id = {p["id"]: p for p in meta["packages"]}
    name_of = {pid: by_id[pid]["name"] for pid in by_id}
    bins = {by_id[pid]["name"] for pid in members
            if any("bin" in t["kind"] for t in by_id[pid]["targets"])}
    errors = []
    for pid in members:
        p = by_id[pid]
        for d in p["dependencies"]:
            if d["name"] in bins and d.get("path"):
                kind = d["kind"] or "normal"
                errors.append(f"{p['name']} depends ({kind}) on {d['name']}, a package with a binary:"
                              f" depend on its library crate instead")
    # normal (and build) edges of the resolved graph
    edges = {}
    for node in meta["resolve"]["nodes"]:
        edges[node["id"]] = [d["pkg"] for d in node["deps"]
                             if any(k["kind"] in (None, "build") for k in d["dep_kinds"])]
    ids = {name_of[pid]: pid for pid in members}
    for name in TRANSPORT_FREE:
        if name not in ids:
            errors.append(f"{name}: not a workspace member (update scripts/check-crate-graph.py)")
            continue
        seen, stack, via = set(), [ids[name]], {}
        while stack:
            cur = stack.pop()
            for nxt in edges.get(cur, []):
                if nxt not in seen:
                    seen.add(nxt)
                    via[nxt] = cur
                    stack.append(nxt)
        hit = [pid for pid in seen if name_of[pid] == "iceoryx2"]
        if hit:
            path, cur = [], hit[0]
            while cur != ids[name]:
                path.append(name_of[cur])
                cur = via[cur]
            errors.append(f"{name} links iceoryx2: {name} -> " + " -> ".join(reversed(path)))
    for e in errors:
        print(f"check-crate-graph: {e}", file=sys.stderr)
    if errors:
        sys.exit(1)
    print(f"check-crate-graph: no package links one of {len(bins)} binary packages; "
          f"{len(TRANSPORT_FREE)} pure crates free of iceoryx2")


if __name__ == "__main__":
    main()
