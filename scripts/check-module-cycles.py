#!/usr/bin/env python3
"""Fails when two top-level modules of one crate depend on each other, directly or around a loop.

A module depends on a sibling when its file (or folder) mentions `crate::<sibling>` or
`super::<sibling>` from the top level. `lib.rs`/`main.rs` re-exports do not count: the crate
root is allowed to know every module. DEVELOPERS.md: "no module cycles".
"""
import os
import re
import sys

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
SKIP = {"target", "fuzz", ".git"}


def crate_src_dirs():
    for dirpath, dirnames, filenames in os.walk(ROOT):
        dirnames[:] = [d for d in dirnames if d not in SKIP]
        if "Cargo.toml" in filenames and os.path.isdir(os.path.join(dirpath, "src")):
            yield os.path.join(dirpath, "src")


def modules(src):
    """Top-level module name -> list of its files."""
    mods = {}
    for entry in os.listdir(src):
        path = os.path.join(src, entry)
        if entry.endswith(".rs") and entry not in ("lib.rs", "main.rs"):
            mods.setdefault(entry[:-3], []).append(path)
        elif os.path.isdir(path) and entry != "bin":
            for dirpath, _, files in os.walk(path):
                mods.setdefault(entry, []).extend(os.path.join(dirpath, f) for f in files if f.endswith(".rs"))
    return mods


def strip_comments(text):
    text = re.sub(r"/\*.*?\*/", "", text, flags=re.S)
    return "\n".join(line.split("//", 1)[0] for line in text.splitlines())


def edges(src):
    mods = modules(src)
    graph = {m: set() for m in mods}
    for m, files in mods.items():
        for f in files:
            text = strip_comments(open(f, encoding="utf-8").read())
            for other in re.findall(r"\bcrate::(\w+)", text):
                if other in mods and other != m:
                    graph[m].add(other)
            # `super::x` from a top-level file means a sibling; inside a folder module it is internal.
            if os.path.dirname(f) == src:
                for other in re.findall(r"\bsuper::(\w+)", text):
                    if other in mods and other != m:
                        graph[m].add(other)
    return graph


def cycles(graph):
    """Strongly connected components with more than one module (Tarjan)."""
    index, low, stack, on, out, counter = {}, {}, [], set(), [], [0]

    def visit(v):
        index[v] = low[v] = counter[0]
        counter[0] += 1
        stack.append(v)
        on.add(v)
        for w in sorted(graph[v]):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = []
            while True:
                w = stack.pop()
                on.discard(w)
                comp.append(w)
                if w == v:
                    break
            if len(comp) > 1:
                out.append(sorted(comp))

    for v in sorted(graph):
        if v not in index:
            visit(v)
    return out


def main():
    found = 0
    for src in sorted(crate_src_dirs()):
        for comp in cycles(edges(src)):
            found += 1
            print(f"module cycle in {os.path.relpath(src, ROOT)}: {' <-> '.join(comp)}")
    if found:
        sys.exit(1)
    print("no module cycles")


if __name__ == "__main__":
    main()
