"""Reading a run directory: DIR/run.mcap, or DIR/run.record where there is no run.mcap (through idl/record/read_record.py and the generated
record_pb2) into a Run with its header, events, footer and one RobotSeries of numpy arrays per
robot, plus DIR/summary.json when there is one. Also the phrases that name a set of runs
(figure titles, report.md's heading).
"""
import importlib.util
import json
import os
import sys

import numpy as np

from . import scenario_text

REPOSITORY_DIR = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
READ_RECORD_PATH = os.path.join(REPOSITORY_DIR, "idl", "record", "read_record.py")
# The RobotTick fields kept per robot as float arrays.
FIELDS = ["x_m", "y_m", "theta_rad", "ref1", "ref2", "ref3", "error1", "error2", "error3",
          "tau1_nm", "tau2_nm", "tau3_nm", "z_hat1", "z_hat2", "z_hat3", "e_hat2_1", "e_hat2_2",
          "e_hat2_3"]


class ReportError(Exception):
    """Bad input: the message is printed and the exit status is 2."""


def warn(message):
    print(f"convoy report: warning: {message}", file=sys.stderr)


def load_read_record():
    """idl/record/read_record.py as a module (read_records, load_pb2, the framing constants)."""
    spec = importlib.util.spec_from_file_location("convoy_read_record", READ_RECORD_PATH)
    if spec is None or spec.loader is None:
        raise ReportError(f"cannot load {READ_RECORD_PATH}")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


class RobotSeries:
    """One robot's ticks as numpy arrays (NaN where the robot has no sample)."""

    def __init__(self, robot_id, n):
        self.id = robot_id
        self.role = np.zeros(n, dtype=int)  # record Role; 0 where absent
        self.leader = np.zeros(n, dtype=int)
        self.saturated = np.zeros(n, dtype=bool)
        self.status = np.zeros(n, dtype=int)
        self.values = {f: np.full(n, np.nan) for f in FIELDS}


class Run:
    """A run directory: header, events, per-robot series, summary.json."""

    def __init__(self, directory, label):
        self.dir = directory
        self.label = label
        self.header = None
        self.events = []
        self.footer = None
        self.t = None
        self.ticks = []  # the Tick messages, for --csv
        self.robots = {}  # id -> RobotSeries
        self.summary = None
        self.read_status = "end"
        self.torque_limit_nm = {}
        self.default_torque_limit_nm = scenario_text.DEFAULT_TORQUE_LIMIT_NM

    @property
    def controller(self):
        return self.header.controller if self.header else "?"

    @property
    def scenario(self):
        return self.header.scenario_name if self.header else "?"

    @property
    def legend(self):
        return f"{self.label} ({self.controller})"

    @property
    def pose_source(self):
        """"true" or "measured"; records from before Header.pose_source were all `convoy sim`'s,
        i.e. true poses."""
        return (self.header.pose_source if self.header else "") or "true"

    @property
    def total_gaps(self):
        """The footer's gaps summed over the robots; None without a footer (a killed run)."""
        if self.footer is None:
            return None
        return sum(g.gaps for g in self.footer.gaps_per_robot)

    def ids_with_role(self, role):
        return [i for i, r in sorted(self.robots.items()) if (r.role == role).any()]


# The most robots a scenario may have (kMaxRobots, idl/scenario/include/convoy/scenario/
# scenario.hpp): a record that lists more is refused before its series are allocated.
MAX_ROBOTS = 1024


def read_run(directory, label, reader, pb2, scenario_pb2):
    """The Run of directory; ReportError on bad input, a warning for a cut-off or damaged
    record tail (the entries before it are used) or a missing or unreadable summary.json.
    reader: read_record.py (load_read_record()), pb2: record_pb2, scenario_pb2: its
    neighbour (scenario_text.load_scenario_pb2())."""
    # run.mcap where there is one (convoy writes both); run.record alone in older run folders.
    mcap, record = os.path.join(directory, "run.mcap"), os.path.join(directory, "run.record")
    path = mcap if os.path.isfile(mcap) else record
    if not os.path.isfile(path):
        raise ReportError(f"no run record: neither {mcap} nor {record} exists (run `convoy sim` "
                          "with a record, i.e. without --no-record)")
    try:
        result = reader.read_any(path, pb2)
    except OSError as error:
        raise ReportError(f"cannot read {path}: {error.strerror}") from error
    run = Run(directory, label)
    run.read_status = result.status
    if result.status != "end":
        warn(f"{result.error}; using the {len(result.records)} whole entries before it")
    for record in result.records:
        body = record.WhichOneof("body")
        if body == "header":
            run.header = record.header
        elif body == "tick":
            run.ticks.append(record.tick)
        elif body == "event":
            run.events.append(record.event)
        elif body == "footer":
            run.footer = record.footer
    if run.header is None:
        raise ReportError(f"{path}: the record has no header")
    if not run.ticks:
        raise ReportError(f"{path}: the record has no ticks")
    n = len(run.ticks)
    run.t = np.array([tick.t_s for tick in run.ticks])
    if len(run.header.robots) > MAX_ROBOTS:
        raise ReportError(f"{path}: the header lists {len(run.header.robots)} robots, more than "
                          f"the {MAX_ROBOTS} a scenario may have")
    for info in run.header.robots:
        run.robots[info.id] = RobotSeries(info.id, n)
    for k, tick in enumerate(run.ticks):
        for r in tick.robots:
            series = run.robots.get(r.robot_id)
            if series is None:
                if len(run.robots) >= MAX_ROBOTS:
                    raise ReportError(f"{path}: tick {k} names robot {r.robot_id}, past the "
                                      f"{MAX_ROBOTS} robots a scenario may have")
                series = run.robots[r.robot_id] = RobotSeries(r.robot_id, n)
            series.role[k] = r.role
            series.leader[k] = r.leader_id
            series.saturated[k] = r.saturated
            series.status[k] = r.step_status
            for f in FIELDS:
                series.values[f][k] = getattr(r, f)
    try:
        scenario = scenario_text.parse_scenario(run.header.scenario_text, scenario_pb2)
    except scenario_text.ScenarioTextError as error:
        raise ReportError(f"{path}: the header's scenario text is {error}") from error
    run.torque_limit_nm, run.default_torque_limit_nm = scenario_text.torque_limits_nm(scenario)
    summary_path = os.path.join(directory, "summary.json")
    if os.path.isfile(summary_path):
        try:
            with open(summary_path, encoding="utf-8") as f:
                run.summary = json.load(f)
        except (OSError, ValueError) as error:
            warn(f"cannot read {summary_path}: {error}")
    else:
        warn(f"no {summary_path}: the report shows the record's indices only")
    return run


def summary_robot(run, robot_id):
    """summary.json's per_robot entry of robot_id; None without one."""
    if not run.summary:
        return None
    for r in run.summary.get("per_robot", []):
        if r.get("id") == robot_id:
            return r
    return None


def title_of(runs):
    scenarios = sorted({r.scenario for r in runs})
    controllers = [r.controller for r in runs]
    return f"{', '.join(scenarios)} — controller: {' vs '.join(controllers)}"


def poses_phrase(runs):
    """"true poses" / "measured poses", or per run when the runs differ."""
    sources = {run.pose_source for run in runs}
    if len(sources) == 1:
        return f"{sources.pop()} poses"
    return "poses: " + ", ".join(f"{run.label} {run.pose_source}" for run in runs)
