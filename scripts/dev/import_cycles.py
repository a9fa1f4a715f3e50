#!/usr/bin/env python3
"""Lists import circles between the modules of src/ (one node per file).

A reference is any `crate::a::b` or `super::x` path in a file's code
(comments and `#[cfg(test)]` modules excluded). Used to check the
architecture issue's rule: no circle in the import graph.
Run from the repository root: python3 scripts/dev/import_cycles.py
"""
import os
import re
import sys

SRC = "src"


def module_of(path):
    rel = os.path.relpath(path, SRC)[:-3].split(os.sep)
    if rel[-1] in ("mod", "lib", "main"):
        rel = rel[:-1]
    return tuple(rel)


def strip(text):
    text = re.sub(r"//[^\n]*", "", text)
    cut = text.find("#[cfg(test)]")
    return text if cut < 0 else text[:cut]


files = {}
for root, _, names in os.walk(SRC):
    for n in names:
        if n.endswith(".rs"):
            p = os.path.join(root, n)
            files[module_of(p)] = strip(open(p, encoding="utf-8").read())
modules = set(files)


def resolve(parts):
    """The longest known module prefix of a path."""
    for k in range(len(parts), 0, -1):
        if tuple(parts[:k]) in modules:
            return tuple(parts[:k])
    return None


edges = {m: set() for m in modules}
for m, text in files.items():
    is_dir_mod = os.path.exists(os.path.join(SRC, *m, "mod.rs")) if m else True
    for path in re.findall(r"\b((?:crate|super)(?:::(?:\{[^}]*\}|\w+))+)", text):
        segs = path.split("::")
        if segs[0] == "crate":
            base = []
            rest = segs[1:]
        else:
            base = list(m) if is_dir_mod else list(m[:-1])
            rest = segs[1:]
            while rest and rest[0] == "super":
                base = base[:-1]
                rest = rest[1:]
        targets = []
        if rest and rest[-1].startswith("{"):
            inner = rest[-1][1:-1]
            for item in inner.split(","):
                item = item.strip().split(" as ")[0].split("::")
                targets.append(base + rest[:-1] + item)
        else:
            targets.append(base + rest)
        for t in targets:
            r = resolve([s for s in t if s and s != "self"])
            if r is not None and r != m and not (m[: len(r)] == r):
                edges[m].add(r)

# Tarjan's strongly connected components.
index, low, stack, on, sccs = {}, {}, [], set(), []
sys.setrecursionlimit(10000)


def visit(v):
    index[v] = low[v] = len(index)
    stack.append(v)
    on.add(v)
    for w in edges[v]:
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
            sccs.append(comp)


for v in sorted(modules):
    if v not in index:
        visit(v)
for comp in sccs:
    print("circle:", ", ".join("::".join(c) or "crate" for c in sorted(comp)))
sys.exit(1 if sccs else 0)
