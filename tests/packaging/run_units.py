#!/usr/bin/env python3
"""Runs every installed convoy unit's ExecStart line as the service manager would, without
systemd (none runs here): the unit's User= and Group= (setpriv), its EnvironmentFile= expanded
into ${VAR}, the instance name for %i, $NOTIFY_SOCKET and $WATCHDOG_USEC set, the processes in
the order a base station and robot 1 would start them. Passes when every unit's process sends
READY=1 (each is Type=notify: ready once DDS is matched, so this also shows that the installed
processes find each other), keeps sending WATCHDOG=1, and on SIGTERM sends STOPPING=1 and exits
0. Prints each unit's STATUS= lines and its time to READY.

The configs are the caller's: deb_test.sh points them at loopback (a discovery server on
127.0.0.1, a DDS domain of the test's own) before calling this.

Usage: run_units.py UNIT_DIR LOG_DIR UNIT[@INSTANCE]...
"""
import os
import re
import shlex
import signal
import socket
import subprocess
import sys
import time

WATCHDOG_USEC = 3_000_000  # the units' WatchdogSec=3s
READY_TIMEOUT_S = 40


def fail(message):
    print(f"FAIL: {message}", file=sys.stderr)
    sys.exit(1)


def unit_settings(path):
    """The [Service] keys of a unit file (the last value of each, as systemd keeps them)."""
    settings, section = {}, None
    with open(path, encoding="utf-8") as unit:
        for line in unit:
            line = line.strip()
            if not line or line.startswith(("#", ";")):
                continue
            if line.startswith("["):
                section = line
                continue
            if section == "[Service]" and "=" in line:
                key, value = line.split("=", 1)
                settings[key] = value
    return settings


def environment_file(path):
    values = {}
    with open(path, encoding="utf-8") as env:
        for line in env:
            line = line.strip()
            if line and not line.startswith("#") and "=" in line:
                key, value = line.split("=", 1)
                values[key] = value
    return values


def command_line(settings, instance):
    """ExecStart with %i and ${VAR} resolved as systemd would."""
    variables = environment_file(settings["EnvironmentFile"]) if "EnvironmentFile" in settings else {}
    text = settings["ExecStart"].replace("%i", instance)
    missing = [v for v in re.findall(r"\$\{(\w+)\}", text) if v not in variables]
    if missing:
        fail(f"ExecStart uses {missing}, not in {settings.get('EnvironmentFile')}")
    text = re.sub(r"\$\{(\w+)\}", lambda m: variables[m.group(1)], text)
    return shlex.split(text)


def main():
    unit_dir, log_dir, *units = sys.argv[1:]
    started = []  # (name, process, socket, log path, start time)
    try:
        for spec in units:
            name, _, instance = spec.partition("@")
            unit_file = os.path.join(unit_dir, f"{name}@.service" if instance else f"{name}.service")
            settings = unit_settings(unit_file)
            if settings.get("Type") != "notify":
                fail(f"{unit_file}: Type={settings.get('Type')}, expected notify")
            argv = command_line(settings, instance)
            condition = None
            with open(unit_file, encoding="utf-8") as unit:
                for line in unit:
                    if line.startswith("ConditionPathExists="):
                        condition = line.split("=", 1)[1].strip().replace("%i", instance)
            if condition and not os.path.exists(condition):
                fail(f"{spec}: ConditionPathExists={condition} does not hold")
            sock_path = os.path.join(log_dir, f"{spec}.notify")
            sock = socket.socket(socket.AF_UNIX, socket.SOCK_DGRAM)
            sock.bind(sock_path)
            os.chmod(sock_path, 0o666)  # the unit's user sends to it
            env = {"PATH": "/usr/bin:/bin", "NOTIFY_SOCKET": sock_path,
                   "WATCHDOG_USEC": str(WATCHDOG_USEC), "LANG": "C.UTF-8"}
            user, group = settings.get("User", "root"), settings.get("Group", "root")
            full = ["setpriv", f"--reuid={user}", f"--regid={group}", "--init-groups", "--", *argv]
            log_path = os.path.join(log_dir, f"{spec}.log")
            with open(log_path, "w") as log:
                process = subprocess.Popen(full, stdout=log, stderr=subprocess.STDOUT, env=env,
                                           cwd="/")
            print(f"{spec}: {' '.join(argv)} (as {user}:{group})")
            started.append((spec, process, sock, log_path, time.monotonic()))

        # Every process ready, in any order: each needs the others to be matched.
        pending = {spec for spec, *_ in started}
        statuses = {spec: [] for spec in pending}
        deadline = time.monotonic() + READY_TIMEOUT_S
        while pending and time.monotonic() < deadline:
            for spec, process, sock, log_path, at in started:
                if process.poll() is not None:
                    with open(log_path, errors="replace") as log:
                        tail = "".join(log.readlines()[-15:])
                    fail(f"{spec} exited {process.returncode} before it was ready:\n{tail}")
                sock.settimeout(0.05)
                try:
                    while True:
                        message = sock.recv(4096).decode()
                        if message.startswith("STATUS="):
                            statuses[spec].append(message[7:])
                        if message.startswith("READY=1") and spec in pending:
                            pending.discard(spec)
                            print(f"{spec}: READY=1 after {time.monotonic() - at:.1f} s "
                                  f"(STATUS: {' | '.join(statuses[spec]) or 'none'})")
                except (socket.timeout, BlockingIOError):
                    pass
        if pending:
            fail(f"no READY=1 within {READY_TIMEOUT_S} s from {sorted(pending)} "
                 f"(STATUS: {[statuses[s] for s in sorted(pending)]})")

        for spec, process, sock, log_path, at in started:
            sock.settimeout(2.0 * WATCHDOG_USEC / 1e6)
            got = []
            try:
                while "WATCHDOG=1" not in got:
                    got.append(sock.recv(4096).decode())
            except socket.timeout:
                fail(f"{spec}: no WATCHDOG=1 within {2 * WATCHDOG_USEC / 1e6:.0f} s of being ready")
        print(f"{len(started)} units ready and feeding their watchdogs")

        for spec, process, sock, log_path, at in reversed(started):
            process.send_signal(signal.SIGTERM)
            code = process.wait(timeout=15)
            sock.settimeout(0.5)
            messages = []
            try:
                while True:
                    messages.append(sock.recv(4096).decode())
            except socket.timeout:
                pass
            if code != 0 or "STOPPING=1" not in messages:
                fail(f"{spec}: after SIGTERM exit {code}, STOPPING=1 {'sent' if 'STOPPING=1' in messages else 'missing'}")
        print("every unit: STOPPING=1 and exit 0 on SIGTERM")
    finally:
        for spec, process, sock, log_path, at in started:
            if process.poll() is None:
                process.kill()
                process.wait()
            sock.close()


if __name__ == "__main__":
    main()
