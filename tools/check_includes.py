#!/usr/bin/env python3
"""Checks that no two modules of fedrl include each other, directly or through others.

A module is a file stem: folder/name.hpp with folder/name.cpp (and folder/name_impl.hpp, the
private part of a module, when it has one). Module A depends on module B when one of A's files
includes one of B's. The layers (one library per folder, linked in order) are enforced by the
build: an include of a higher folder's header does not compile. This checks what the build does
not: a cycle of modules within and across folders (runner <-> worker, say).

Usage: tools/check_includes.py [SOURCE_DIR]   (exit 0: no cycle; 1: the cycles, printed)
"""
import os
import re
import sys

FOLDERS = ["engine", "network", "envs", "agents", "federation", "analysis", "scenarios",
           "experiments", "cli"]
INCLUDE = re.compile(r'^\s*#\s*include\s+"([^"]+)"', re.M)


def module_of(path):
    stem = os.path.splitext(path)[0]
    return stem[:-len("_impl")] if stem.endswith("_impl") else stem


def modules(root):
    deps = {}
    for folder in FOLDERS:
        for dirpath, _, files in os.walk(os.path.join(root, folder)):
            for f in sorted(files):
                if not f.endswith((".cpp", ".hpp")):
                    continue
                rel = os.path.relpath(os.path.join(dirpath, f), root)
                with open(os.path.join(root, rel), encoding="utf-8") as fh:
                    included = INCLUDE.findall(fh.read())
                m = module_of(rel)
                deps.setdefault(m, set())
                for inc in included:
                    n = module_of(inc)
                    if n != m and os.path.exists(os.path.join(root, inc)):
                        deps[m].add(n)
    return deps


def cycles(deps):
    """The strongly connected components of more than one module (Tarjan)."""
    index, low, on, stack, comps = {}, {}, set(), [], []

    def visit(v):
        index[v] = low[v] = len(index)
        stack.append(v)
        on.add(v)
        for w in sorted(deps.get(v, ())):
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
                comps.append(sorted(comp))

    sys.setrecursionlimit(10000)
    for v in sorted(deps):
        if v not in index:
            visit(v)
    return comps


def main():
    root = sys.argv[1] if len(sys.argv) > 1 else os.path.join(os.path.dirname(__file__), "..")
    deps = modules(root)
    comps = cycles(deps)
    for comp in comps:
        print("modules that include each other: " + ", ".join(comp))
    print(f"check_includes: {len(deps)} modules, {len(comps)} cycles")
    return 1 if comps else 0


if __name__ == "__main__":
    sys.exit(main())
