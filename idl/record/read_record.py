#!/usr/bin/env python3
"""Summary of a convoy run record (DIR/run.record): header, ticks per robot, events, footer, and
how the file ends (clean, a cut-off tail, or a damaged entry).

    read_record.py FILE [--json] [--python-dir DIR]

The file format is documented in idl/record/include/convoy/record/record_io.hpp: the magic
"CONVOYREC1\\n", then entries [u32 LE length][u32 LE CRC-32 of the payload][payload: a serialized
convoy.record.proto.Record]. record_pb2 is generated at build time into BUILD/python
(the convoy_record_python target); it is found via --python-dir, $CONVOY_PYTHON_DIR, the import
path, or the repository's build*/python folders, in that order.

Exit status: 0 the file reads to a clean end or to a cut-off tail (a killed run), 1 a damaged
entry or bad magic, 2 bad input (no such file, no record_pb2).

read_records() is the library part (the basis of `convoy report`).
"""
import argparse
import collections
import datetime
import glob
import importlib
import json
import os
import struct
import sys
import zlib

MAGIC = b"CONVOYREC1\n"
MAX_PAYLOAD_BYTES = 64 << 20
ENTRY_HEADER = struct.Struct("<II")  # length, CRC-32 (IEEE, as zlib.crc32)


def load_pb2(python_dir=None):
    """Imports record_pb2, looking in python_dir, $CONVOY_PYTHON_DIR, sys.path, then build*/python."""
    candidates = []
    if python_dir:
        candidates.append(python_dir)
    if os.environ.get("CONVOY_PYTHON_DIR"):
        candidates.append(os.environ["CONVOY_PYTHON_DIR"])
    candidates.append(None)  # the import path as it is
    repo = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
    candidates.extend(sorted(glob.glob(os.path.join(repo, "build*", "python"))))
    errors = []
    for directory in candidates:
        if directory is not None:
            if not os.path.isfile(os.path.join(directory, "record_pb2.py")):
                continue
            sys.path.insert(0, directory)
        try:
            return importlib.import_module("record_pb2")
        except ImportError as error:
            errors.append(f"{directory or 'sys.path'}: {error}")
        finally:
            if directory is not None:
                sys.path.remove(directory)
    hint = ""
    if any("google" in e for e in errors):
        hint = (f" -- google.protobuf is missing for {sys.executable}: install python3-protobuf "
                "and run this with /usr/bin/python3")
    raise ImportError("cannot import record_pb2 (build the convoy_record_python target, then pass "
                      "--python-dir BUILD/python): " + "; ".join(errors or ["not found"]) + hint)


class ReadResult:
    """records: the whole entries read; status: "end", "truncated" or "corrupt"; error: the
    message for truncated/corrupt ("PATH: truncated at byte offset N: ...")."""

    def __init__(self):
        self.records = []
        self.status = "end"
        self.error = ""
        self.offset = 0
        self.size_bytes = 0


def read_records(path, pb2):
    """Reads every whole entry of a record file; never raises on bad content (only on a file
    that cannot be opened), mirroring the C++ RecordReader."""
    result = ReadResult()
    with open(path, "rb") as f:
        data = f.read()
    result.size_bytes = len(data)

    def fail(status, at, what):
        result.status = status
        result.offset = at
        result.error = f"{path}: {status} at byte offset {at}: {what}"
        return result

    head = data[: len(MAGIC)]
    if head != MAGIC[: len(head)]:
        return fail("corrupt", 0, f"bad magic: expected {MAGIC!r}, got {head!r}")
    if len(head) < len(MAGIC):
        return fail("truncated", 0, f"the file ends inside the magic ({len(head)} of {len(MAGIC)} bytes)")
    offset = len(MAGIC)
    while offset < len(data):
        if len(data) - offset < ENTRY_HEADER.size:
            return fail("truncated", offset, f"entry header cut short ({len(data) - offset} of 8 bytes)")
        length, stored_crc = ENTRY_HEADER.unpack_from(data, offset)
        if length == 0:
            return fail("corrupt", offset, "entry of length 0")
        if length > MAX_PAYLOAD_BYTES:
            return fail("corrupt", offset, f"absurd entry length {length} bytes (limit 64 MiB)")
        start = offset + ENTRY_HEADER.size
        present = len(data) - start
        if length > present:
            return fail("truncated", offset, f"payload cut short ({present} of {length} bytes)")
        payload = data[start : start + length]
        crc = zlib.crc32(payload) & 0xFFFFFFFF
        if crc != stored_crc:
            return fail("corrupt", offset, f"CRC mismatch (stored {stored_crc:#x}, computed {crc:#x})")
        record = pb2.Record()
        try:
            record.ParseFromString(payload)
        except Exception as error:  # google.protobuf.message.DecodeError
            return fail("corrupt", offset, f"payload is not a convoy.record.proto.Record ({error})")
        if record.WhichOneof("body") is None:
            return fail("corrupt", offset, "Record with no body")
        result.records.append(record)
        offset = start + length
    result.offset = offset
    return result


def summarize(result, pb2):
    """A plain dict: header, ticks per robot, events, footer, end of file."""
    role_name = lambda value: pb2.Role.Name(value).removeprefix("ROLE_").lower()
    summary = {
        "header": None,
        "ticks": 0,
        "t_first_s": None,
        "t_last_s": None,
        "ticks_per_robot": {},
        "saturated_per_robot": {},
        "events": [],
        "footer": None,
        "status": result.status,
        "error": result.error,
        "entries": len(result.records),
        "size_bytes": result.size_bytes,
    }
    per_robot = collections.Counter()
    saturated = collections.Counter()
    for record in result.records:
        body = record.WhichOneof("body")
        if body == "header":
            h = record.header
            summary["header"] = {
                "scenario_name": h.scenario_name,
                "scenario_path": h.scenario_path,
                "scenario_text_bytes": len(h.scenario_text.encode()),
                "controller": h.controller,
                "plant": h.plant,
                "mode": h.mode,
                "convoy_version": h.convoy_version,
                "start_unix_ns": h.start_unix_ns,
                "step_s": h.step_s,
                "duration_s": h.duration_s,
                "robots": [{"id": r.id, "leader_id": r.leader_id, "role": role_name(r.role)}
                           for r in h.robots],
            }
        elif body == "tick":
            t = record.tick
            summary["ticks"] += 1
            if summary["t_first_s"] is None:
                summary["t_first_s"] = t.t_s
            summary["t_last_s"] = t.t_s
            for r in t.robots:
                per_robot[r.robot_id] += 1
                saturated[r.robot_id] += int(r.saturated)
        elif body == "event":
            e = record.event
            summary["events"].append({"t_s": e.t_s, "kind": e.kind, "robot_id": e.robot_id,
                                      "detail": e.detail})
        elif body == "footer":
            f = record.footer
            summary["footer"] = {"ticks": f.ticks, "wall_s": f.wall_s,
                                 "gaps_per_robot": {str(g.robot_id): g.gaps for g in f.gaps_per_robot}}
    summary["ticks_per_robot"] = {str(k): v for k, v in sorted(per_robot.items())}
    summary["saturated_per_robot"] = {str(k): v for k, v in sorted(saturated.items())}
    return summary


def print_summary(path, s, out=sys.stdout):
    p = lambda *a: print(*a, file=out)
    p(f"record {path}: {s['size_bytes']} bytes, {s['entries']} entries")
    h = s["header"]
    if h is None:
        p("header: none")
    else:
        started = datetime.datetime.fromtimestamp(h["start_unix_ns"] / 1e9, datetime.timezone.utc)
        p(f"scenario {h['scenario_name']} ({h['scenario_path']}, {h['scenario_text_bytes']} bytes of text)")
        p(f"  controller {h['controller']}, plant {h['plant']}, mode {h['mode']}, "
          f"convoy {h['convoy_version']}, started {started.isoformat(timespec='seconds')}")
        p(f"  step {h['step_s']:g} s, duration {h['duration_s']:g} s")
        for r in h["robots"]:
            lead = f" of {r['leader_id']}" if r["leader_id"] else ""
            p(f"  robot {r['id']}: {r['role']}{lead}")
    if s["ticks"]:
        p(f"ticks: {s['ticks']} (t = {s['t_first_s']:g} .. {s['t_last_s']:g} s)")
    else:
        p("ticks: 0")
    for robot_id, n in s["ticks_per_robot"].items():
        p(f"  robot {robot_id}: {n} ticks, {s['saturated_per_robot'][robot_id]} saturated")
    p(f"events: {len(s['events'])}")
    for e in s["events"]:
        p(f"  t = {e['t_s']:.3f} s  {e['kind']}  robot {e['robot_id']}  {e['detail']}")
    f = s["footer"]
    if f is None:
        p("footer: none (the run did not finish)")
    else:
        gaps = ", ".join(f"robot {k}: {v}" for k, v in f["gaps_per_robot"].items()) or "none"
        p(f"footer: {f['ticks']} ticks, wall {f['wall_s']:.3f} s, gaps {gaps}")
    if s["status"] == "end":
        p("end: clean")
    else:
        p(f"end: {s['status']}: {s['error']}")


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("file", help="a run record (DIR/run.record)")
    parser.add_argument("--json", action="store_true", help="print the summary as JSON")
    parser.add_argument("--python-dir", help="the folder of record_pb2.py (BUILD/python)")
    args = parser.parse_args(argv)
    try:
        pb2 = load_pb2(args.python_dir)
    except ImportError as error:
        print(f"read_record.py: {error}", file=sys.stderr)
        return 2
    try:
        result = read_records(args.file, pb2)
    except OSError as error:
        print(f"read_record.py: cannot read {args.file}: {error.strerror}", file=sys.stderr)
        return 2
    summary = summarize(result, pb2)
    if args.json:
        json.dump(summary, sys.stdout, indent=2)
        print()
    else:
        print_summary(args.file, summary)
    return 1 if result.status == "corrupt" else 0


if __name__ == "__main__":
    sys.exit(main())
