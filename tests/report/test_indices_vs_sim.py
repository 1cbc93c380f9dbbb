#!/usr/bin/env python3
"""convoy report's indices (report/convoy_report/indices.py) held against the C++ ones
(RobotMetrics, metrics.cpp: summary.json) on the same record:

    test_indices_vs_sim.py --convoy BIN --scenario deploy/scenarios/paper-sim.pbtxt
                           --loss-scenario deploy/scenarios/convoy-10-loss.pbtxt
                           --python-dir BUILD/python [unittest options]

Runs `convoy sim` on a 15 s copy of the paper scenario (the last-10-s window, t >= 5 s, is not
the whole run), on the same with the follower's agent killed at 8 s (it saturated before: its
ticks out of the convoy must not count in saturated_fraction), and on a 25 s copy of
convoy-10-loss whose agent 5 is killed at 12 s and not restarted (robot 5 is out for the whole
window, so its window figures are null or 0 while its J are not; robot 6 is re-chained to
robot 4), then recomputes every per-robot figure of
summary.json from DIR/run.record with indices.summary_figures() and checks each one within
1e-9 relative or 1e-12 absolute, null exactly where summary.json has null. Exit status 0 when
every check passes.
"""
import argparse
import os
import re
import subprocess
import sys
import tempfile
import unittest

REPOSITORY_DIR = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
sys.path.insert(0, os.path.join(REPOSITORY_DIR, "report"))

from convoy_report import indices, records, scenario_text  # noqa: E402

ARGS = None  # the command line: --convoy, --scenario, --loss-scenario, --python-dir
REL_TOLERANCE = 1e-9
ABS_TOLERANCE = 1e-12
SUMMARY_KEYS = {"J_e_d", "J_e_alpha_theta", "J_e_q", "J_tau", "J_z_hat", "rms_e_d_last10s_m",
                "max_abs_e_alpha_last10s_rad", "max_abs_e_theta_last10s_rad",
                "rms_e_q_last10s_m", "saturated_fraction"}
PAPER_DURATION_S = 15
LOSS_DURATION_S = 25
LOSS_KILL_AT_S = 12  # robot 5 is out from here to the end, through the window t >= 15 s
FOLLOWER_KILL_AT_S = 8  # the paper's follower, robot 2, is out from here to the end


def edited(text, substitutions):
    """text with each (pattern, replacement) applied; each pattern must match exactly once."""
    for pattern, replacement in substitutions:
        text, n = re.subn(pattern, replacement, text, flags=re.MULTILINE)
        assert n == 1, f"{pattern!r} matched {n} times"
    return text


class IndicesAgainstSim(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.work = tempfile.TemporaryDirectory(prefix="convoy-indices-test-")
        reader = records.load_read_record()
        cls.pb2 = reader.load_pb2(ARGS.python_dir)
        scenario_pb2 = scenario_text.load_scenario_pb2(os.path.dirname(cls.pb2.__file__))
        duration = r"^duration_s:\s*[0-9.eE+-]+"
        paper = [(duration, f"duration_s: {PAPER_DURATION_S}")]
        # name: (source, substitutions, text appended)
        copies = {
            "paper": (ARGS.scenario, paper, ""),
            "paper-follower-lost": (ARGS.scenario, paper,
                                    f"fault {{ at_s: {FOLLOWER_KILL_AT_S} kill_agent: 2 }}\n"),
            "loss": (ARGS.loss_scenario, [
                (duration, f"duration_s: {LOSS_DURATION_S}"),
                (r"^fault \{ at_s: 20 kill_agent: 5 \}",
                 f"fault {{ at_s: {LOSS_KILL_AT_S} kill_agent: 5 }}"),
                (r"^fault \{ at_s: 40 restart_agent: 5 \}\n", "")], ""),
        }
        cls.runs = {}
        for name, (source, substitutions, appended) in copies.items():
            with open(source, encoding="utf-8") as f:
                text = edited(f.read(), substitutions) + appended
            scenario = os.path.join(cls.work.name, f"{name}.pbtxt")
            with open(scenario, "w", encoding="utf-8") as f:
                f.write(text)
            out = os.path.join(cls.work.name, name)
            subprocess.run([ARGS.convoy, "sim", scenario, "--out", out, "--quiet", "--no-csv"],
                           check=True, timeout=240)
            cls.runs[name] = records.read_run(out, name, reader, cls.pb2, scenario_pb2)

    @classmethod
    def tearDownClass(cls):
        cls.work.cleanup()

    def check_against_summary(self, run):
        mine = indices.summary_figures(run, self.pb2)
        theirs = {robot["id"]: robot for robot in run.summary["per_robot"]}
        self.assertEqual(set(mine), set(theirs))
        compared = 0
        for robot_id, figures in sorted(mine.items()):
            self.assertEqual(set(figures), SUMMARY_KEYS)
            for key in sorted(SUMMARY_KEYS):
                got, want = figures[key], theirs[robot_id][key]
                with self.subTest(run=run.label, robot=robot_id, key=key):
                    if want is None or got is None:
                        self.assertIsNone(got, f"summary.json has null, indices.py {got}")
                        self.assertIsNone(want, f"indices.py has None, summary.json {want}")
                        continue
                    self.assertLessEqual(abs(got - want),
                                         max(ABS_TOLERANCE, REL_TOLERANCE * abs(want)),
                                         f"indices.py {got!r}, summary.json {want!r}")
                    compared += 1
        return mine, compared

    def test_paper_sim(self):
        run = self.runs["paper"]
        self.assertEqual(run.header.duration_s, PAPER_DURATION_S)
        self.assertTrue((run.t < PAPER_DURATION_S - 10).any(), "the window is the whole run")
        mine, compared = self.check_against_summary(run)
        # The leader: 3 J, rms_e_q, max_abs_e_theta, saturated_fraction; the follower: 4 J,
        # rms_e_d and the two max-abs, saturated_fraction.
        self.assertEqual(compared, 6 + 8)
        self.assertTrue(any(f["saturated_fraction"] > 0 for f in mine.values()),
                        "no saturated tick: saturated_fraction is not tested")

    def test_paper_sim_with_the_follower_lost(self):
        run = self.runs["paper-follower-lost"]
        follower = run.robots[2]
        out = follower.role == self.pb2.ROLE_OUT
        self.assertTrue(out.any(), "robot 2 is never out")
        self.assertTrue(follower.saturated[~out].any(), "robot 2 never saturates in the convoy")
        mine, _ = self.check_against_summary(run)
        # Over all ticks, out ones included, the fraction would differ: the check has teeth.
        self.assertNotAlmostEqual(mine[2]["saturated_fraction"],
                                  follower.saturated.sum() / len(run.t))

    def test_convoy_with_a_robot_lost(self):
        run = self.runs["loss"]
        lost = run.robots[5]
        self.assertTrue((lost.role == self.pb2.ROLE_OUT).any(), "robot 5 is never out")
        robot6 = run.robots[6]
        self.assertEqual(set(robot6.leader[robot6.role == self.pb2.ROLE_FOLLOWER].tolist()),
                         {4, 5}, "robot 6 is not re-chained from robot 5 to robot 4")
        mine, _ = self.check_against_summary(run)
        self.assertIsNone(mine[5]["rms_e_d_last10s_m"])
        self.assertIsNotNone(mine[5]["J_e_d"])


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--convoy", required=True, help="the convoy binary")
    parser.add_argument("--scenario", required=True, help="deploy/scenarios/paper-sim.pbtxt")
    parser.add_argument("--loss-scenario", required=True,
                        help="deploy/scenarios/convoy-10-loss.pbtxt")
    parser.add_argument("--python-dir", required=True,
                        help="BUILD/python (record_pb2.py, scenario_pb2.py)")
    ARGS, unittest_args = parser.parse_known_args()
    unittest.main(argv=[sys.argv[0]] + unittest_args, verbosity=2)
