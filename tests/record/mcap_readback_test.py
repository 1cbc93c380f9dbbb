#!/usr/bin/env python3
"""run.mcap read back by the MCAP reference libraries (@mcap/core and @mcap/nodejs from the npm
registry, through tests/js/mcap_read.mjs in the build tree's js/ folder, NODE_DIR, decoding with the schemas stored in the file), checked against
run.record read by our own reader:

- a `convoy sim` recording and a `convoy launch` recording (the recorder process): every
  message, read through the summary (footer, summary CRC, chunk and message indexes, statistics)
  and front to back (every chunk CRC), equals its run.record entry field by field; the four
  channels carry their protobuf schemas; the Data End CRC covers every byte before it;
- truncation: cut inside every chunk, one byte before its end, at its end and past its message
  indexes, the file
  reads as exactly the messages of the chunks wholly before the cut, then a cut-off tail;
- corruption: a byte flipped in a chunk is a CRC error after the chunks before it; a byte
  flipped in the summary fails the indexed read;
- our own Python reader (read_record.read_mcap, what `convoy report` reads) agrees with
  @mcap/core on every one of these files, its status "end", "truncated" or "corrupt";
- a SIGKILLed writer (convoy_record_sample_writer --live) leaves a readable file that holds
  everything up to its last chunk close, at most kFlushPeriod (1 s) before the kill.

Usage: mcap_readback_test.py --convoy BIN --scenario FILE --sample-writer BIN --node-dir DIR
                             --reader read_record.py --python-dir DIR
"""
import argparse
import importlib.util
import json
import os
import signal
import subprocess
import sys
import tempfile
import time

TOPIC = {"header": "/convoy/header", "tick": "/convoy/tick", "event": "/convoy/event",
         "footer": "/convoy/footer"}
failures = []


def check(condition, message):
    if not condition:
        failures.append(message)
        print(f"FAIL: {message}", file=sys.stderr)
    return condition


def read_mcap(args, path, mode):
    """What mcap_read.mjs made of path (--indexed or --stream); None if it refused the file."""
    result = subprocess.run(["node", os.path.join(args.node_dir, "mcap_read.mjs"), path, mode],
                            capture_output=True, text=True, timeout=120)
    if result.returncode == 2:
        sys.exit(f"mcap_read.mjs: {result.stderr}")
    if result.returncode != 0:
        return {"refused": result.stderr.strip()}
    return json.loads(result.stdout)


def load_reader(args):
    spec = importlib.util.spec_from_file_location("read_record", args.reader)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module, module.load_pb2(args.python_dir)


def python_read(args, path):
    """(status, messages) of our own Python reader (read_record.read_any: what `convoy report`
    reads), the messages as record_messages gives them."""
    reader, pb2 = load_reader(args)
    result = reader.read_any(path, pb2)
    return result.status, as_messages(result.records)


def record_messages(args, record_path):
    """run.record's entries as (topic, value) with the field names and JSON mapping that
    protobufjs's toObject gives (int64 as strings, enums by name, defaults included)."""
    reader, pb2 = load_reader(args)
    result = reader.read_records(record_path, pb2)
    check(result.status == "end", f"{record_path}: {result.status} {result.error}")
    return as_messages(result.records)


def as_messages(records):
    from google.protobuf import json_format
    messages = []
    for record in records:
        body = record.WhichOneof("body")
        value = json_format.MessageToDict(getattr(record, body), preserving_proto_field_name=True,
                                          including_default_value_fields=True)
        messages.append((TOPIC[body], value))
    return messages


def compare_run(args, out_dir, label):
    expected = record_messages(args, os.path.join(out_dir, "run.record"))
    mcap = os.path.join(out_dir, "run.mcap")
    indexed = read_mcap(args, mcap, "--indexed")
    stream = read_mcap(args, mcap, "--stream")
    if "refused" in indexed or "refused" in stream:
        sys.exit(f"{label}: @mcap/core refused the file: {indexed.get('refused')} "
                 f"{stream.get('refused')}")
    check([s["name"] for s in indexed["schemas"]] ==
          [f"convoy.record.proto.{n}" for n in ("Header", "Tick", "Event", "Footer")],
          f"{label}: schemas {indexed['schemas']}")
    check(all(s["encoding"] == "protobuf" for s in indexed["schemas"]) and
          all(c["messageEncoding"] == "protobuf" for c in indexed["channels"]),
          f"{label}: not all protobuf: {indexed['schemas']} {indexed['channels']}")
    check(sorted(c["topic"] for c in indexed["channels"]) == sorted(TOPIC.values()),
          f"{label}: channels {indexed['channels']}")
    check(indexed["dataSectionCrcOk"], f"{label}: the Data End CRC does not match")
    check(stream["end"] == "clean", f"{label}: stream read ended {stream['end']}")
    got_stream = [(m["topic"], m["value"]) for m in stream["messages"]]
    check(got_stream == expected,
          f"{label}: front to back, {len(got_stream)} messages differ from run.record's "
          f"{len(expected)}" + first_difference(got_stream, expected))
    # Through the index messages come in log-time order: compare per channel, in sequence order.
    for topic in TOPIC.values():
        want = [v for t, v in expected if t == topic]
        got = [m for m in indexed["messages"] if m["topic"] == topic]
        check([m["sequence"] for m in got] == list(range(len(got))),
              f"{label}: {topic} sequence numbers out of order")
        check([m["value"] for m in got] == want,
              f"{label}: {topic} through the index: {len(got)} messages, run.record has "
              f"{len(want)}")
        counts = indexed["statistics"]["channelMessageCounts"]
        check(int(counts.get(topic, "0")) == len(want), f"{label}: statistics {topic}: {counts}")
    status, ours = python_read(args, mcap)
    check(status == "end" and ours == expected,
          f"{label}: read_record.read_mcap: {status}, {len(ours)} messages")
    ticks = [v for t, v in expected if t == TOPIC["tick"]]
    log_times = [int(m["logTime"]) for m in indexed["messages"] if m["topic"] == TOPIC["tick"]]
    check(log_times == [round(t["t_s"] * 1e9) for t in ticks],
          f"{label}: tick log times are not the ticks' sim times")
    print(f"{label}: {len(expected)} messages ({len(ticks)} ticks) in {len(indexed['chunks'])} "
          f"chunks read back by @mcap/core equal run.record; summary CRC, chunk CRCs and Data "
          f"End CRC hold")
    return indexed, stream


def first_difference(got, want):
    for i, (a, b) in enumerate(zip(got, want)):
        if a != b:
            return f"; first at {i}: {json.dumps(a)[:300]} != {json.dumps(b)[:300]}"
    return ""


def truncation_and_corruption(args, mcap, indexed, stream, scratch):
    data = open(mcap, "rb").read()
    chunks = indexed["chunks"]
    per_chunk = [c["messages"] for c in stream["chunks"]]
    check(len(per_chunk) == len(chunks), f"{len(per_chunk)} chunks streamed, {len(chunks)} indexed")
    full = [(m["topic"], m["value"]) for m in stream["messages"]]
    cuts = []
    for i, chunk in enumerate(chunks):
        whole_before = sum(per_chunk[:i])
        cuts += [(chunk["offset"] + 20, whole_before), (chunk["chunkEnd"] - 1, whole_before),
                 (chunk["chunkEnd"], whole_before + per_chunk[i]),
                 (chunk["end"], whole_before + per_chunk[i])]
    cuts += [(8, 0), (len(data) - 1, len(full))]
    cut_path = os.path.join(scratch, "cut.mcap")
    for cut, expected_count in cuts:
        with open(cut_path, "wb") as f:
            f.write(data[:cut])
        got = read_mcap(args, cut_path, "--stream")
        messages = [(m["topic"], m["value"]) for m in got.get("messages", [])]
        check(got.get("end", "").startswith("cut-off"), f"cut at {cut}: ended {got.get('end')}")
        check(messages == full[:expected_count],
              f"cut at {cut} of {len(data)}: {len(messages)} messages, expected the first "
              f"{expected_count}")
        status, ours = python_read(args, cut_path)
        check(status == "truncated" and ours == full[:expected_count],
              f"cut at {cut}: read_record.read_mcap: {status}, {len(ours)} messages, expected "
              f"truncated after {expected_count}")
    print(f"truncation: {len(cuts)} cuts (at, before and inside every chunk) each read as "
          f"exactly the messages of the whole chunks before the cut, then a cut-off tail")

    # A flipped byte in a middle chunk's records: a CRC error after the chunks before it.
    if check(len(chunks) >= 3, "the run has fewer than 3 chunks"):
        middle = len(chunks) // 2
        before = sum(per_chunk[:middle])
        flipped = bytearray(data)
        flipped[chunks[middle]["offset"] + 60] ^= 0x01
        with open(cut_path, "wb") as f:
            f.write(flipped)
        got = read_mcap(args, cut_path, "--stream")
        check("crc" in got.get("end", "").lower(), f"flipped chunk byte: ended {got.get('end')}")
        check(len(got.get("messages", [])) == before,
              f"flipped chunk byte: {len(got.get('messages', []))} messages before the error, "
              f"expected {before}")
        status, ours = python_read(args, cut_path)
        check(status == "corrupt" and len(ours) == before,
              f"flipped chunk byte: read_record.read_mcap: {status}, {len(ours)} messages")
        print(f"corruption: a flipped byte in chunk {middle} is {got.get('end')!r} after the "
              f"{before} messages of the chunks before it")
    flipped = bytearray(data)
    flipped[len(data) - 40] ^= 0x01  # inside the summary offsets
    with open(cut_path, "wb") as f:
        f.write(flipped)
    got = read_mcap(args, cut_path, "--indexed")
    check("refused" in got and "crc" in got["refused"].lower(),
          f"flipped summary byte: indexed read gave {str(got)[:200]}")
    print(f"corruption: a flipped summary byte is refused by the indexed reader: "
          f"{got.get('refused', '')[-80:]!r}")


def converted(args, sim_dir, scratch):
    """`convoy to-mcap`: an old-format run.record becomes an MCAP file with the same messages;
    an existing file is kept unless --force; a cut-off record converts up to its last entry."""
    record = os.path.join(sim_dir, "run.record")
    out = os.path.join(scratch, "converted.mcap")
    proc = subprocess.run([args.convoy, "to-mcap", record, "--out", out], capture_output=True,
                          text=True, timeout=120)
    check(proc.returncode == 0, f"to-mcap exited {proc.returncode}: {proc.stderr}")
    expected = record_messages(args, record)
    indexed = read_mcap(args, out, "--indexed")
    check("refused" not in indexed, f"to-mcap's file refused by @mcap/core: {indexed}")
    check([(m["topic"], m["value"]) for m in read_mcap(args, out, "--stream")["messages"]] ==
          expected, "to-mcap's file does not hold run.record's messages")
    again = subprocess.run([args.convoy, "to-mcap", record, "--out", out], capture_output=True,
                           text=True, timeout=120)
    check(again.returncode == 2 and "--force" in again.stderr,
          f"to-mcap over an existing file: exit {again.returncode}, {again.stderr!r}")
    cut = os.path.join(scratch, "cut.record")
    with open(record, "rb") as source, open(cut, "wb") as target:
        data = source.read()
        target.write(data[: len(data) - 1000])
    proc = subprocess.run([args.convoy, "to-mcap", cut, "--out", out, "--force"],
                          capture_output=True, text=True, timeout=120)
    status, ours = python_read(args, out)
    check(proc.returncode == 0 and "truncated" in proc.stderr and status == "end" and
          ours == expected[: len(ours)] and len(ours) < len(expected),
          f"to-mcap of a cut record: exit {proc.returncode}, {status}, {len(ours)} messages")
    print(f"to-mcap: run.record's {len(expected)} messages converted and read back by "
          f"@mcap/core; a cut record converts its first {len(ours)}")


def killed_writer(args, scratch):
    path = os.path.join(scratch, "live.record")
    writer = subprocess.Popen([args.sample_writer, path, "--live"], stdout=subprocess.PIPE,
                              text=True)
    try:
        check(writer.stdout.readline().strip() == "ready", "the live writer did not start")
        time.sleep(1.5)
        os.kill(writer.pid, signal.SIGKILL)
        writer.wait(timeout=10)
    finally:
        if writer.poll() is None:
            writer.kill()
            writer.wait()
    got = read_mcap(args, os.path.join(scratch, "live.mcap"), "--stream")
    messages = got.get("messages", [])
    ticks = [m["value"] for m in messages if m["topic"] == TOPIC["tick"]]
    check(messages and messages[0]["topic"] == TOPIC["header"], "killed writer: no header")
    check([int(t["tick"]) for t in ticks] == list(range(len(ticks))),
          "killed writer: the ticks read are not 0, 1, 2, ...")
    check(got.get("end", "").startswith("cut-off") or got.get("end") == "clean",
          f"killed writer: ended {got.get('end')}")
    last_t_s = ticks[-1]["t_s"] if ticks else 0.0
    # Killed 1.5 s after the start; chunks close at least once a second.
    check(last_t_s >= 0.5 - 1e-9 and len(ticks) > 0,
          f"killed writer: the last tick read is at {last_t_s:.3f} s of 1.5 s")
    status, ours = python_read(args, os.path.join(scratch, "live.mcap"))
    check(status == "truncated" and ours == [(m["topic"], m["value"]) for m in messages],
          f"killed writer: read_record.read_mcap: {status}, {len(ours)} messages, "
          f"@mcap/core {len(messages)}")
    hostile_bytes(args, os.path.join(scratch, "live.mcap"), scratch)
    print(f"killed writer: {len(ticks)} ticks readable, the last at {last_t_s:.3f} s of 1.5 s "
          f"(at most 1 s lost), end {got.get('end')!r}")


def hostile_bytes(args, path, scratch):
    """read_record.read_any never raises on a damaged file: 400 seeded mutations (flipped
    bytes, overwritten lengths, cuts) each give a status and the messages before the damage."""
    import random
    reader, pb2 = load_reader(args)
    data = open(path, "rb").read()
    rng = random.Random(20261224)
    mutated_path = os.path.join(scratch, "mutated.mcap")
    statuses = {}
    for _ in range(400):
        mutated = bytearray(data)
        for _ in range(rng.randint(1, 4)):
            at = rng.randrange(len(mutated))
            if rng.random() < 0.3:  # a length field's bytes: absurd sizes
                mutated[at:at + 8] = rng.randbytes(8)
            else:
                mutated[at] ^= 1 << rng.randrange(8)
        if rng.random() < 0.3:
            del mutated[rng.randrange(len(mutated)):]
        with open(mutated_path, "wb") as f:
            f.write(mutated)
        try:
            result = reader.read_any(mutated_path, pb2)
        except Exception as error:  # the property under test
            check(False, f"read_any raised {type(error).__name__}: {error}")
            return
        statuses[result.status] = statuses.get(result.status, 0) + 1
    print(f"hostile bytes: 400 mutated files read without an exception: {statuses}")


def main():
    parser = argparse.ArgumentParser()
    for name in ("--convoy", "--scenario", "--sample-writer", "--node-dir", "--reader",
                 "--python-dir"):
        parser.add_argument(name, required=True)
    args = parser.parse_args()
    with tempfile.TemporaryDirectory(prefix="convoy-mcap-") as scratch:
        sim_dir = os.path.join(scratch, "sim")
        subprocess.run([args.convoy, "sim", args.scenario, "--out", sim_dir], check=True,
                       stdout=subprocess.DEVNULL, timeout=120)
        indexed, stream = compare_run(args, sim_dir, "convoy sim")
        truncation_and_corruption(args, os.path.join(sim_dir, "run.mcap"), indexed, stream,
                                  scratch)
        launch_dir = os.path.join(scratch, "launch")
        launched = subprocess.run([args.convoy, "launch", args.scenario, "--out", launch_dir],
                                  capture_output=True, text=True, timeout=240)
        if check(launched.returncode == 0, f"convoy launch exited {launched.returncode}: "
                                           f"{launched.stderr[-2000:]}"):
            compare_run(args, launch_dir, "convoy launch (convoy-record)")
        converted(args, sim_dir, scratch)
        killed_writer(args, scratch)
    if failures:
        sys.exit(f"{len(failures)} check(s) failed")
    print("OK")


if __name__ == "__main__":
    main()
