#!/usr/bin/env python3
"""Fails when the workspace's crate graph breaks one of DEVELOPERS.md's layering rules:

- no package depends on a package that builds a binary (a process's code is its library
  crate under crates/; its binary package is main.rs and the tests that run it);
- the pure crates (messages, codecs, math, the config layer, the tick, the world, the
  simulator) do not reach iceoryx2 through their normal dependencies: only the transport
  links it;
- nor do the fuzz targets' (fuzz/Cargo.toml, outside the workspace: the daemon's config and
  validation without its `process` feature);
- only fleet-link reaches zenoh (the robot's control processes and the ops tool never do).

Reads `cargo metadata` (the resolved graph of the lock files; nothing is built).
"""
import json
import os
import subprocess
import sys

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
# The crates whose normal dependency closure must not contain iceoryx2.
TRANSPORT_FREE = [
    "lightseek-tb3", "lightseek-msg", "lightseek-dxl", "lightseek-lux", "lightseek-config", "lightseek-core",
    "lightseek-control", "lightseek-world", "lightseek-emu", "lightseek-device", "lightseek-sim", "lightseek-fleet",
]


def metadata(manifest=None):
    cmd = ["cargo", "metadata", "--format-version", "1"]
    if manifest:
        cmd += ["--manifest-path", manifest]
    return json.loads(subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True, check=True).stdout)


# The one package that may link Zenoh (issue 26: the robot's control processes never do).
ZENOH_LINKERS = {"fleet-link"}


def iceoryx2_path(meta, root, target="iceoryx2"):
    """The normal (and build) dependency path from `root` (a package id) to `target`, or None."""
    name_of = {p["id"]: p["name"] for p in meta["packages"]}
    edges = {}
    for node in meta["resolve"]["nodes"]:
        edges[node["id"]] = [d["pkg"] for d in node["deps"]
                             if any(k["kind"] in (None, "build") for k in d["dep_kinds"])]
    seen, stack, via = set(), [root], {}
    while stack:
        cur = stack.pop()
        for nxt in edges.get(cur, []):
            if nxt not in seen:
                seen.add(nxt)
                via[nxt] = cur
                stack.append(nxt)
    hit = [pid for pid in seen if name_of[pid] == target]
    if not hit:
        return None
    path, cur = [], hit[0]
    while cur != root:
        path.append(name_of[cur])
        cur = via[cur]
    return " -> ".join([name_of[root]] + list(reversed(path)))


def main():
    meta = metadata()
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
    ids = {name_of[pid]: pid for pid in members}
    for name in TRANSPORT_FREE:
        if name not in ids:
            errors.append(f"{name}: not a workspace member (update scripts/check-crate-graph.py)")
            continue
        path = iceoryx2_path(meta, ids[name])
        if path:
            errors.append(f"{name} links iceoryx2: {path}")
    for name, pid in sorted(ids.items()):
        if name in ZENOH_LINKERS:
            continue
        path = iceoryx2_path(meta, pid, "zenoh")
        if path:
            errors.append(f"{name} links zenoh (only {', '.join(sorted(ZENOH_LINKERS))} may): {path}")
    fuzz = metadata(os.path.join(ROOT, "fuzz", "Cargo.toml"))
    path = iceoryx2_path(fuzz, fuzz["resolve"]["root"])
    if path:
        errors.append(f"the fuzz targets link iceoryx2: {path}")
    for e in errors:
        print(f"check-crate-graph: {e}", file=sys.stderr)
    if errors:
        sys.exit(1)
    print(f"check-crate-graph: no package links one of {len(bins)} binary packages; "
          f"{len(TRANSPORT_FREE)} pure crates and the fuzz targets free of iceoryx2; "
          f"zenoh only in {', '.join(sorted(ZENOH_LINKERS))}")


if __name__ == "__main__":
    main()
