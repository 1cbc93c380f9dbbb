#!/usr/bin/env python3
"""A convoy service process speaks the service manager's notify protocol as a Type=notify unit
with WatchdogSec= needs (what systemd would see, without systemd): no READY=1 while it is alone
on its DDS domain, READY=1 once DDS is matched (its peer is started: the agent's is a
supervisor, the driver's and the supervisor's an agent), then
WATCHDOG=1 at least every WATCHDOG_USEC / 2; while the process is stopped (SIGSTOP, standing in
for a hung loop) no WATCHDOG=1 arrives, so systemd's watchdog would expire and restart it; after
SIGCONT they come again; every thread blocks SIGINT and SIGTERM (one watcher takes them with
sigwait, so no handler interrupts a Fast DDS wait: boost::interprocess throws on EINTR, which
once killed a supervisor given SIGTERM); SIGTERM gives STOPPING=1 and exit status 0.

convoy-discovery is `convoy discovery`: also, an agent given its address as discovery server
is counted in its STATUS ("1 participants known"), so it is a working server.

Usage: notify_process_test.py BIN_DIR SOURCE_DIR PROCESS
  PROCESS: convoy-agent, convoy-driver, convoy-supervisor or convoy-discovery
"""
import os
import signal
import socket
import subprocess
import sys
import tempfile
import time

WATCHDOG_USEC = 1_000_000  # 1 s: the notifier sends every 250 ms


def fail(message, log_path=None):
    print(f"FAIL: {message}", file=sys.stderr)
    if log_path and os.path.exists(log_path):
        with open(log_path, encoding="utf-8", errors="replace") as log:
            print("--- process log (tail) ---\n" + "".join(log.readlines()[-30:]), file=sys.stderr)
    sys.exit(1)


def receive_until(sock, deadline_s, want):
    """Datagrams until one equals/starts with want or the deadline passes; returns (found, all)."""
    got = []
    while time.monotonic() < deadline_s:
        sock.settimeout(max(0.01, deadline_s - time.monotonic()))
        try:
            message = sock.recv(4096).decode()
        except socket.timeout:
            break
        got.append(message)
        if message.startswith(want):
            return True, got
    return False, got


def threads_not_blocking_stop_signals(pid):
    """The threads of process pid whose SigBlk lacks SIGINT or SIGTERM, but for the watcher
    (convoy::dds::StopOnSignals' thread "stop-signals": the kernel shows them unblocked while it
    waits for them in sigwait)."""
    wanted = (1 << (signal.SIGINT - 1)) | (1 << (signal.SIGTERM - 1))
    unblocked = []
    for tid in os.listdir(f"/proc/{pid}/task"):
        try:
            with open(f"/proc/{pid}/task/{tid}/status") as status:
                fields = dict(line.split(":", 1) for line in status if ":" in line)
        except FileNotFoundError:  # the thread ended meanwhile
            continue
        if fields["Name"].strip() == "stop-signals":
            continue
        if int(fields["SigBlk"].strip(), 16) & wanted != wanted:
            unblocked.append(f"{tid} ({fields['Name'].strip()})")
    return unblocked


def claim_domain():
    """A DDS domain of this test's own: the host-wide lock convoy::dds::DomainClaim takes
    (/tmp/convoy-dds-domain-N.lock, flock), held until the test exits."""
    import fcntl
    for offset in range(80):
        domain = 150 + (os.getpid() + offset) % 80
        handle = open(f"/tmp/convoy-dds-domain-{domain}.lock", "a")
        try:
            fcntl.flock(handle, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:
            handle.close()
            continue
        claim_domain.held = handle  # kept open: the lock lasts as long as the test
        return str(domain)
    fail("no free DDS domain in 150..229")


def main():
    bin_dir, source_dir, process = sys.argv[1:4]
    domain = claim_domain()
    port = str(21000 + os.getpid() % 20000)
    robot = os.path.join(source_dir, "deploy/robots/robot.pbtxt")
    paper = os.path.join(source_dir, "deploy/scenarios/paper-sim.pbtxt")
    hil = os.path.join(source_dir, "deploy/scenarios/paper-hil.pbtxt")
    agent = [os.path.join(bin_dir, "convoy-agent"), "--scenario", paper, "--robot-id", "1",
             "--domain", domain]
    commands = {
        "convoy-agent": agent[1:],
        "convoy-driver": ["--scenario", hil, "--robot-id", "1", "--domain", domain,
                          "--device", "/nonexistent/tty"],
        "convoy-supervisor": ["--scenario", paper, "--domain", domain],
        "convoy-discovery": ["discovery", "--listen-address", "127.0.0.1", "--port", port],
    }
    # The participant each one matches before it is ready (none: ready once it listens).
    peers = {"convoy-agent": [os.path.join(bin_dir, "convoy-supervisor"), "--scenario", paper,
                              "--domain", domain],
             "convoy-driver": agent, "convoy-supervisor": agent, "convoy-discovery": None}
    executable = "convoy" if process == "convoy-discovery" else process
    with tempfile.TemporaryDirectory() as scratch:
        path = os.path.join(scratch, "notify.sock")
        log_path = os.path.join(scratch, "process.log")
        sock = socket.socket(socket.AF_UNIX, socket.SOCK_DGRAM)
        sock.bind(path)
        env = dict(os.environ, NOTIFY_SOCKET=path, WATCHDOG_USEC=str(WATCHDOG_USEC))
        env.pop("WATCHDOG_PID", None)
        with open(log_path, "w") as log:
            child = subprocess.Popen([os.path.join(bin_dir, executable)] + commands[process],
                                     stdout=log, stderr=subprocess.STDOUT, env=env)
        client = peer = None
        try:
            if peers[process]:
                found, got = receive_until(sock, time.monotonic() + 2.0, "READY=1")
                if found:
                    fail(f"{process}: READY=1 while alone on its DDS domain ({got})", log_path)
                print(f"{process}: no READY=1 in 2 s alone on DDS domain {domain} "
                      f"({[m for m in got if m.startswith('STATUS')][:1]})")
                with open(os.path.join(scratch, "peer.log"), "w") as log:
                    peer = subprocess.Popen(peers[process], stdout=log, stderr=subprocess.STDOUT)
            found, got = receive_until(sock, time.monotonic() + 30, "READY=1")
            if not found:
                fail(f"{process}: no READY=1 within 30 s (got {got}, exit {child.poll()})", log_path)
            if f"MAINPID={child.pid}" not in got[-1]:
                fail(f"{process}: READY without MAINPID={child.pid}: {got[-1]!r}", log_path)
            print(f"{process}: {got[-1]!r}")

            start = time.monotonic()
            _, got = receive_until(sock, start + 2.0, "never")
            watchdogs = [m for m in got if m == "WATCHDOG=1"]
            # At 250 ms spacing, 2 s holds about 8; systemd needs one per WatchdogSec.
            if len(watchdogs) < 4:
                fail(f"{process}: {len(watchdogs)} WATCHDOG=1 in 2 s, expected >= 4 ({got})",
                     log_path)
            print(f"{process}: {len(watchdogs)} WATCHDOG=1 in 2 s while running")

            os.kill(child.pid, signal.SIGSTOP)
            receive_until(sock, time.monotonic() + 0.05, "never")  # drain what was in flight
            _, got = receive_until(sock, time.monotonic() + 2.0 * WATCHDOG_USEC / 1e6, "never")
            if got:
                fail(f"{process}: notified while stopped: {got}", log_path)
            print(f"{process}: nothing for {2 * WATCHDOG_USEC / 1e6:.0f} s while stopped "
                  "(systemd's watchdog would have expired)")
            os.kill(child.pid, signal.SIGCONT)
            found, got = receive_until(sock, time.monotonic() + 2.0, "WATCHDOG=1")
            if not found:
                fail(f"{process}: no WATCHDOG=1 within 2 s after SIGCONT ({got})", log_path)

            if process == "convoy-discovery":
                with open(os.path.join(scratch, "client.log"), "w") as log:
                    client = subprocess.Popen(
                        [os.path.join(bin_dir, "convoy-agent"), "--robot", robot, "--domain", domain,
                         "--discovery-server", f"127.0.0.1:{port}"],
                        stdout=log, stderr=subprocess.STDOUT)
                found, got = receive_until(sock, time.monotonic() + 20,
                                           "STATUS=1 participants known")
                if not found:
                    fail(f"{process}: a client agent was not counted within 20 s "
                         f"({[m for m in got if m.startswith('STATUS')]})", log_path)
                print(f"{process}: a client agent (--discovery-server 127.0.0.1:{port}) is known")

            unblocked = threads_not_blocking_stop_signals(child.pid)
            if unblocked:
                fail(f"{process}: threads that would run a stop-signal handler: {unblocked}",
                     log_path)
            threads = len(os.listdir(f"/proc/{child.pid}/task"))
            print(f"{process}: all {threads} threads block SIGINT and SIGTERM")
            child.send_signal(signal.SIGTERM)
            found, got = receive_until(sock, time.monotonic() + 15, "STOPPING=1")
            if not found:
                fail(f"{process}: no STOPPING=1 within 15 s of SIGTERM ({got})", log_path)
            code = child.wait(timeout=15)
            if code != 0:
                fail(f"{process}: exit status {code} after SIGTERM, expected 0", log_path)
            print(f"{process}: STOPPING=1, exit 0")
        finally:
            for other in (peer,):
                if other is not None and other.poll() is None:
                    other.terminate()
                    try:
                        other.wait(timeout=15)
                    except subprocess.TimeoutExpired:
                        other.kill()
                        other.wait()
            if client is not None:
                client.terminate()
                client.wait(timeout=15)
            if child.poll() is None:
                os.kill(child.pid, signal.SIGCONT)
                child.kill()
                child.wait()
            sock.close()


if __name__ == "__main__":
    main()
