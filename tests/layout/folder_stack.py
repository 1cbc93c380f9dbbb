#!/usr/bin/env python3
"""The one-way stack of top-level folders, checked.

Resolves every project include ("convoy/..." and the generated "record/...", "scenario/...")
of every C++ file to the top-level folder that holds the header, and fails when

  * the folders' include graph has a cycle (each cycle is printed with one include per edge), or
  * a folder includes one that is not below it in LAYERS (peers, such as agents and plant,
    may not include each other either).

    folder_stack.py [ROOT] [--inject FILE:HEADER ...] [--list]

--inject pretends FILE (relative to ROOT) also includes HEADER: the ctest uses it to prove that
an added cycle fails the check. --list prints the folder graph. Exit status: 0 clean, 1 a
violation, 2 bad input. See docs/architecture.md for what each folder is.
"""
import argparse
import os
import re
import subprocess
import sys

# Lowest first. A folder may include only folders of a lower layer; folders of one layer are
# peers and may not include each other. tests/ sits above everything.
LAYERS = [
    ["control"],
    ["physics"],
    ["idl"],
    ["run"],
    ["view"],  # the live view: a run sink (run/) serving it; used by the plant
    ["agents", "supervisor", "plant", "recorder"],
    ["launcher"],
    ["tests"],
]
# Headers generated into the build tree, by the folder whose schema they come from.
GENERATED_PREFIXES = {"convoy/msg/": "idl", "record/": "idl", "scenario/": "idl"}
SOURCE_SUFFIXES = (".cpp", ".hpp", ".h", ".cc")
INCLUDE = re.compile(r'^\s*#\s*include\s*"([^"]+)"', re.MULTILINE)


def tracked_sources(root):
    try:
        out = subprocess.run(["git", "-C", root, "ls-files", "--cached", "--others",
                              "--exclude-standard"], check=True, capture_output=True,
                             text=True).stdout
        files = out.splitlines()
    except (OSError, subprocess.CalledProcessError):
        files = [os.path.relpath(os.path.join(d, f), root)
                 for d, _, names in os.walk(root) for f in names]
    return sorted(f for f in files if f.endswith(SOURCE_SUFFIXES)
                  and not f.startswith(("build", ".git")) and "/" in f)


def header_index(files):
    """'convoy/run/metrics.hpp' -> 'run' for every header below an include/ directory."""
    index = {}
    for path in files:
        parts = path.split("/")
        if "include" in parts[1:]:
            at = parts.index("include", 1)
            index.setdefault("/".join(parts[at + 1:]), set()).add(parts[0])
    return index


def folder_of_header(header, index):
    if header in index:
        folders = index[header]
        if len(folders) > 1:
            raise ValueError(f"header {header} is provided by several folders: {sorted(folders)}")
        return next(iter(folders))
    for prefix, folder in GENERATED_PREFIXES.items():
        if header.startswith(prefix):
            return folder
    return None  # a file-local header ("check.hpp") or a system one


def include_edges(root, files, injected):
    index = header_index(files)
    edges = {}  # (from_folder, to_folder) -> first "file: header" that makes it
    for path in files:
        try:
            with open(os.path.join(root, path), encoding="utf-8", errors="replace") as f:
                headers = INCLUDE.findall(f.read())
        except OSError as e:
            raise ValueError(f"{path}: {e.strerror}") from e
        headers += injected.get(path, [])
        source = path.split("/")[0]
        for header in headers:
            target = folder_of_header(header, index)
            if target is None or target == source:
                continue
            edges.setdefault((source, target), f"{path}: #include \"{header}\"")
    return edges


def find_cycles(edges):
    graph = {}
    for a, b in edges:
        graph.setdefault(a, set()).add(b)
    cycles, state, stack = [], {}, []

    def visit(node):
        state[node] = "open"
        stack.append(node)
        for nxt in sorted(graph.get(node, ())):
            if state.get(nxt) == "open":
                cycles.append(stack[stack.index(nxt):] + [nxt])
            elif nxt not in state:
                visit(nxt)
        stack.pop()
        state[node] = "done"

    for node in sorted(graph):
        if node not in state:
            visit(node)
    return cycles


def layer_violations(edges):
    rank = {folder: i for i, layer in enumerate(LAYERS) for folder in layer}
    problems = []
    for (a, b), where in sorted(edges.items()):
        if a not in rank or b not in rank:
            unknown = a if a not in rank else b
            problems.append(f"{unknown}/ is not in LAYERS (tests/layout/folder_stack.py): "
                            f"place it in the stack ({where})")
        elif rank[b] >= rank[a]:
            relation = "a peer" if rank[b] == rank[a] else "above it"
            problems.append(f"{a}/ includes {b}/, which is {relation}: {where}")
    return problems


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("root", nargs="?", default=os.path.join(os.path.dirname(
        os.path.abspath(__file__)), os.pardir, os.pardir))
    parser.add_argument("--inject", action="append", default=[], metavar="FILE:HEADER")
    parser.add_argument("--list", action="store_true")
    args = parser.parse_args(argv)
    root = os.path.abspath(args.root)
    injected = {}
    for item in args.inject:
        path, sep, header = item.partition(":")
        if not sep or not header:
            print(f"folder_stack.py: --inject: expected FILE:HEADER, got '{item}'",
                  file=sys.stderr)
            return 2
        injected.setdefault(path, []).append(header)
    files = tracked_sources(root)
    if not files:
        print(f"folder_stack.py: no C++ sources under {root}", file=sys.stderr)
        return 2
    try:
        edges = include_edges(root, files, injected)
    except ValueError as e:
        print(f"folder_stack.py: {e}", file=sys.stderr)
        return 2
    if args.list:
        for (a, b), where in sorted(edges.items()):
            print(f"{a} -> {b}    ({where})")
    cycles = find_cycles(edges)
    problems = layer_violations(edges)
    for cycle in cycles:
        print("cycle: " + " -> ".join(cycle))
        for a, b in zip(cycle, cycle[1:]):
            print(f"  {a} -> {b}: {edges[(a, b)]}")
    for problem in problems:
        print(problem)
    folders = sorted({f.split("/")[0] for f in files})
    print(f"{len(files)} files in {len(folders)} folders, {len(edges)} folder dependencies: "
          f"{len(cycles)} cycle(s), {len(problems)} layer violation(s)")
    return 1 if cycles or problems else 0


if __name__ == "__main__":
    sys.exit(main())
