#!/usr/bin/env python3
"""read_record.py on files written by the C++ writer (convoy_record_sample_writer): a clean run,
a cut-off tail, a flipped byte, a bad magic, a missing file."""
import argparse
import json
import os
import subprocess
import sys
import tempfile


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("--writer", required=True)
    parser.add_argument("--reader", required=True)
    parser.add_argument("--python-dir", required=True)
    parser.add_argument("--convoy", help="the convoy binary: also check `convoy sim`'s record")
    parser.add_argument("--scenario", help="with --convoy: the scenario to run")
    args = parser.parse_args()
    failures = []

    def check(condition, what):
        print(("ok   " if condition else "FAIL ") + what)
        if not condition:
            failures.append(what)

    def read(path, *extra):
        run = subprocess.run([sys.executable, args.reader, path, "--python-dir", args.python_dir,
                              *extra], capture_output=True, text=True, timeout=60)
        return run.returncode, run.stdout, run.stderr

    with tempfile.TemporaryDirectory() as tmp:
        path = os.path.join(tmp, "run.record")
        subprocess.run([args.writer, path, "50"], check=True, timeout=60)
        code, out, err = read(path, "--json")
        check(code == 0, f"clean file: exit 0 (got {code}: {err.strip()})")
        s = json.loads(out)
        check(s["status"] == "end" and s["error"] == "", "clean file: status end")
        check(s["header"]["scenario_name"] == "sample", "header scenario name")
        check([r["role"] for r in s["header"]["robots"]] == ["leader", "follower"], "header roles")
        check(s["ticks"] == 50, f"50 ticks (got {s['ticks']})")
        check(s["ticks_per_robot"] == {"1": 50, "2": 45}, f"ticks per robot {s['ticks_per_robot']}")
        check([e["kind"] for e in s["events"]] == ["robot_lost", "robot_rejoined"], "events")
        check(s["footer"] is not None and s["footer"]["ticks"] == 50, "footer ticks")
        check(s["entries"] == 1 + 50 + 2 + 1, f"entries {s['entries']}")
        code, out, _ = read(path)
        check(code == 0 and "robot 2: 45 ticks" in out and "end: clean" in out,
              "text summary:\n" + out)

        cut = os.path.join(tmp, "cut.record")
        subprocess.run([args.writer, cut, "50", "--cut", "5"], check=True, timeout=60)
        code, out, _ = read(cut, "--json")
        s = json.loads(out)
        check(code == 0, "cut-off tail: exit 0 (readable)")
        check(s["status"] == "truncated" and "truncated at byte offset" in s["error"],
              f"cut-off tail: truncated ({s['error']})")
        check(s["footer"] is None and s["ticks"] == 50, "cut-off tail: the footer is lost, the ticks are not")

        with open(path, "rb") as f:
            data = bytearray(f.read())
        data[len(data) // 2] ^= 0xFF
        damaged = os.path.join(tmp, "damaged.record")
        with open(damaged, "wb") as f:
            f.write(data)
        code, out, _ = read(damaged, "--json")
        s = json.loads(out)
        check(code == 1 and s["status"] == "corrupt" and "CRC mismatch" in s["error"],
              f"flipped byte: corrupt, exit 1 ({s['error']})")
        check(0 < s["ticks"] < 50, f"flipped byte: the ticks before it are read ({s['ticks']})")

        data = bytearray(open(path, "rb").read())
        data[0:4] = b"JUNK"
        bad = os.path.join(tmp, "bad.record")
        open(bad, "wb").write(data)
        code, out, _ = read(bad, "--json")
        s = json.loads(out)
        check(code == 1 and "corrupt at byte offset 0: bad magic" in s["error"], "bad magic")

        code, _, err = read(os.path.join(tmp, "missing.record"))
        check(code == 2 and "missing.record" in err, "missing file: exit 2 naming it")

        if args.convoy:
            out = os.path.join(tmp, "sim")
            subprocess.run([args.convoy, "sim", args.scenario, "--out", out, "-q", "--no-csv"],
                           check=True, timeout=120)
            code, text, err = read(os.path.join(out, "run.record"), "--json")
            s = json.loads(text)
            check(code == 0 and s["status"] == "end", f"convoy sim: a clean record ({err.strip()})")
            check(s["header"]["scenario_name"] == "paper-sim", "convoy sim: header scenario")
            check(s["ticks"] == 6000 and s["ticks_per_robot"] == {"1": 6000, "2": 6000},
                  f"convoy sim: 6000 ticks of both robots ({s['ticks_per_robot']})")
            check(s["footer"] is not None and s["footer"]["ticks"] == 6000, "convoy sim: footer")
            out = os.path.join(tmp, "sim-no-record")
            subprocess.run([args.convoy, "sim", args.scenario, "--out", out, "-q", "--no-record"],
                           check=True, timeout=120)
            check(not os.path.exists(os.path.join(out, "run.record")) and
                  os.path.exists(os.path.join(out, "summary.json")),
                  "convoy sim --no-record: summary.json, no run.record")

    print(f"read_record.py: {len(failures)} failed")
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
