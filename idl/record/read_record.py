#!/usr/bin/env python3
"""Summary of a convoy run record (DIR/run.record, or its MCAP twin DIR/run.mcap): header, ticks per robot, events, footer, and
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


def _begin(path, magic):
    """A reader's start: (result, data, fail, early). data is the whole file; fail(status, at,
    what) ends result with an error; early is that ended result when the magic is wrong or cut
    off, else None."""
    result = ReadResult()
    with open(path, "rb") as f:
        data = f.read()
    result.size_bytes = len(data)

    def fail(status, at, what):
        result.status = status
        result.offset = at
        result.error = f"{path}: {status} at byte offset {at}: {what}"
        return result

    head = data[: len(magic)]
    if head != magic[: len(head)]:
        return result, data, fail, fail("corrupt", 0, f"bad magic: expected {magic!r}, got {head!r}")
    if len(head) < len(magic):
        return result, data, fail, fail(
            "truncated", 0, f"the file ends inside the magic ({len(head)} of {len(magic)} bytes)")
    return result, data, fail, None


def read_records(path, pb2):
    """Reads every whole entry of a record file; never raises on bad content (only on a file
    that cannot be opened), mirroring the C++ RecordReader."""
    result, data, fail, early = _begin(path, MAGIC)
    if early:
        return early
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


MCAP_MAGIC = b"\x89MCAP0\r\n"
MCAP_TOPICS = {"/convoy/header": "header", "/convoy/tick": "tick", "/convoy/event": "event",
               "/convoy/footer": "footer"}
MCAP_RECORD_HEAD = struct.Struct("<BQ")  # opcode, content length
(OP_HEADER, OP_FOOTER, OP_SCHEMA, OP_CHANNEL, OP_MESSAGE, OP_CHUNK, OP_DATA_END) = (
    0x01, 0x02, 0x03, 0x04, 0x05, 0x06, 0x0F)


def read_mcap(path, pb2):
    """Reads the messages of a convoy run.mcap (idl/record/include/convoy/record/mcap_record.hpp)
    front to back as Records, like read_records: never raises on bad content; status "end" at
    the Data End record (with the Footer and magic at the end), "truncated" where the file stops
    inside a record or before Data End (a killed writer: what it lost is the open chunk) or
    inside the summary (nothing lost), "corrupt" for bad magic, a chunk CRC
    mismatch, a compressed chunk, an unknown channel or an unparsable message."""
    result, data, fail, early = _begin(path, MCAP_MAGIC)
    if early:
        return early
    bodies = {}  # channel id -> Record body name

    def string_at(content, at):
        (size,) = struct.unpack_from("<I", content, at)
        return content[at + 4 : at + 4 + size].decode("utf-8", "replace"), at + 4 + size

    def records_in(content, base):
        """(opcode, body, offset) of each whole record in content; raises ValueError if cut."""
        at = 0
        while at < len(content):
            if len(content) - at < MCAP_RECORD_HEAD.size:
                raise ValueError(base + at, "record header cut short")
            opcode, length = MCAP_RECORD_HEAD.unpack_from(content, at)
            start = at + MCAP_RECORD_HEAD.size
            if length > len(content) - start:
                raise ValueError(base + at, f"record cut short ({len(content) - start} of "
                                 f"{length} bytes)")
            yield opcode, content[start : start + length], base + at
            at = start + length

    def take(opcode, body, at):
        """Handles one data-section record; returns an error text or None."""
        if opcode == OP_CHANNEL:
            (channel_id,) = struct.unpack_from("<H", body, 0)
            topic, _ = string_at(body, 4)
            if topic in MCAP_TOPICS:
                bodies[channel_id] = MCAP_TOPICS[topic]
        elif opcode == OP_MESSAGE:
            (channel_id,) = struct.unpack_from("<H", body, 0)
            if channel_id not in bodies:
                return f"message on channel {channel_id}, which no Channel record named"
            record = pb2.Record()
            try:
                getattr(record, bodies[channel_id]).ParseFromString(body[22:])
            except Exception as error:  # google.protobuf.message.DecodeError
                return f"message is not a {bodies[channel_id]} ({error})"
            result.records.append(record)
        return None

    offset = len(MCAP_MAGIC)
    try:
        for opcode, body, at in records_in(data[offset:], offset):
            result.offset = at
            if opcode == OP_DATA_END:
                result.offset = at + MCAP_RECORD_HEAD.size + len(body)
                # The summary must end in the Footer record and the magic; its content (the
                # index) is not needed front to back.
                footer_at = len(data) - len(MCAP_MAGIC) - MCAP_RECORD_HEAD.size - 20
                if (data[-len(MCAP_MAGIC):] != MCAP_MAGIC or footer_at < result.offset or
                        data[footer_at] != OP_FOOTER):
                    return fail("truncated", len(data), "the file ends inside its summary "
                                "(every message is there, the index is not)")
                return result
            if opcode == OP_CHUNK:
                size = len(body)
                start_of_records = 8 + 8 + 8 + 4
                if size < start_of_records + 4:
                    return fail("corrupt", at, "chunk record too short")
                (stored_crc,) = struct.unpack_from("<I", body, 24)
                compression, after = string_at(body, start_of_records)
                if compression:
                    return fail("corrupt", at, f"compressed chunk ({compression!r}): convoy "
                                "writes uncompressed chunks only")
                (records_size,) = struct.unpack_from("<Q", body, after)
                records = body[after + 8 : after + 8 + records_size]
                if len(records) != records_size:
                    return fail("corrupt", at, "chunk records shorter than their length")
                if stored_crc != 0 and zlib.crc32(records) & 0xFFFFFFFF != stored_crc:
                    return fail("corrupt", at, f"chunk CRC mismatch (stored {stored_crc:#x}, "
                                f"computed {zlib.crc32(records) & 0xFFFFFFFF:#x})")
                try:
                    for inner, inner_body, inner_at in records_in(records, 0):
                        error = take(inner, inner_body, inner_at)
                        if error:
                            return fail("corrupt", at, f"in the chunk: {error}")
                except ValueError as cut:
                    return fail("corrupt", at, f"in the chunk at {cut.args[0]}: {cut.args[1]}")
            else:
                error = take(opcode, body, at)
                if error:
                    return fail("corrupt", at, error)
    except ValueError as cut:
        return fail("truncated", cut.args[0], cut.args[1])
    except struct.error as error:
        return fail("corrupt", result.offset, f"malformed record ({error})")
    return fail("truncated", len(data), "the file ends before the Data End record (a killed "
                "writer: the records of its open chunk are lost)")


def read_any(path, pb2):
    """read_mcap for an MCAP file (by its magic), read_records otherwise."""
    with open(path, "rb") as f:
        head = f.read(len(MCAP_MAGIC))
    return read_mcap(path, pb2) if head[:4] == MCAP_MAGIC[:4] else read_records(path, pb2)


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
    parser.add_argument("file", help="a run record (DIR/run.record or DIR/run.mcap)")
    parser.add_argument("--json", action="store_true", help="print the summary as JSON")
    parser.add_argument("--python-dir", help="the folder of record_pb2.py (BUILD/python)")
    args = parser.parse_args(argv)
    try:
        pb2 = load_pb2(args.python_dir)
    except ImportError as error:
        print(f"read_record.py: {error}", file=sys.stderr)
        return 2
    try:
        result = read_any(args.file, pb2)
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
