#!/usr/bin/env python3
"""Unit tests of convoy report's arithmetic (report/convoy_report), with matplotlib blocked:

    test_report_units.py --python-dir BUILD/python [unittest options]

indices: the J indices, the last-10-s figures and saturated_fraction of small hand-built series
against values worked out by hand (ticks where the robot is out or absent do not count; a
figure of a role the robot never has is None). geometry: the platforms' surface height (the
first listed platform wins where they overlap), the z exaggeration, headings and the view.
scenario_text: torque limits from scenario texts (set per robot, in robot_defaults, absent:
1.4 N m), a text that does not parse, every shipped scenario. Also the phrases naming runs,
run labels and report.md's number format. matplotlib is made unimportable before the package
is imported (sys.modules["matplotlib"] = None), so the tests prove that none of these modules
needs it; the figures modules must fail to import. Exit status 0 when every test passes.
"""
import argparse
import glob
import math
import os
import sys
import types
import unittest

import numpy as np

sys.modules["matplotlib"] = None  # any `import matplotlib...` now raises ImportError

REPOSITORY_DIR = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
sys.path.insert(0, os.path.join(REPOSITORY_DIR, "report"))

from convoy_report import cli, geometry, indices, markdown, records, scenario_text  # noqa: E402

PYTHON_DIR = None  # --python-dir: BUILD/python (record_pb2.py, scenario_pb2.py)
TAN10 = math.tan(math.radians(10))


def load_pb2s():
    reader = records.load_read_record()
    pb2 = reader.load_pb2(PYTHON_DIR)
    return pb2, scenario_text.load_scenario_pb2(os.path.dirname(pb2.__file__))


def robot_values(**columns):
    """records.FIELDS -> array: the given columns, zeros for the others."""
    n = len(next(iter(columns.values())))
    values = {field: np.zeros(n) for field in records.FIELDS}
    values.update({field: np.asarray(column, dtype=float) for field, column in columns.items()})
    return values


class WithoutMatplotlib(unittest.TestCase):
    def test_matplotlib_is_blocked_and_the_figures_need_it(self):
        self.assertIsNone(sys.modules["matplotlib"])
        for module in ("convoy_report.plot_style", "convoy_report.figures",
                       "convoy_report.figures_3d"):
            with self.subTest(module=module), self.assertRaises(ImportError):
                __import__(module)


class Indices(unittest.TestCase):
    """One robot, dt = 2.5 s, 6 ticks at t = 0 .. 12.5 s of a 15 s run (the last 10 s: the
    ticks at t >= 5 s, i.e. 2 .. 5): a follower at ticks 0-3, out at tick 4 (with values that
    would show if it counted), the leader at tick 5."""
    DT_S = 2.5
    DURATION_S = 15.0
    T_S = np.arange(6) * DT_S
    LEADING = np.array([False, False, False, False, False, True])
    FOLLOWING = np.array([True, True, True, True, False, False])
    SATURATED = np.array([True, False, False, True, True, False])
    VALUES = robot_values(
        error1=[1, 2, 3, -1, 100, 3],  # e_d as a follower, e_x as the leader
        error2=[0.5, -1, 0, 2, 100, 4],  # e_alpha, e_y
        error3=[0, 1, -2, 0.5, 100, -3],  # e_theta
        tau1_nm=[1, 0, 0, 1, 100, 0], tau2_nm=[0, 2, 0, 1, 100, 0],
        tau3_nm=[0, 0, -1, 1, 100, 0],
        z_hat1=[0.5] * 4 + [100, 0.5], z_hat2=[0.5] * 4 + [100, 0.5],
        z_hat3=[0.5] * 4 + [100, 0.5])

    def summary(self, leading=None, following=None):
        return indices.robot_summary(
            self.T_S, self.VALUES, self.LEADING if leading is None else leading,
            self.FOLLOWING if following is None else following, self.SATURATED, self.DT_S,
            self.DURATION_S)

    def test_cumulative_j(self):
        j = indices.robot_cumulative(self.VALUES, self.LEADING, self.FOLLOWING, self.DT_S)
        # e_d^2 = 1, 4, 9, 1 as a follower, times 2.5 s.
        np.testing.assert_allclose(j["J_e_d"], [2.5, 12.5, 35, 37.5, 37.5, 37.5])
        # e_alpha^2 + e_theta^2 = 0.25, 2, 4, 4.25.
        np.testing.assert_allclose(j["J_e_alpha_theta"],
                                   [0.625, 5.625, 15.625, 26.25, 26.25, 26.25])
        # e_x^2 + e_y^2 = 9 + 16 at the leader tick.
        np.testing.assert_allclose(j["J_e_q"], [0, 0, 0, 0, 0, 62.5])
        # sum tau_i^2 = 1, 4, 1, 3, (out), 0.
        np.testing.assert_allclose(j["J_tau"], [2.5, 12.5, 15, 22.5, 22.5, 22.5])
        # sum z_hat^2 = 0.75 at each of the 5 ticks in the convoy.
        np.testing.assert_allclose(j["J_z_hat"], 1.875 * np.array([1, 2, 3, 4, 4, 5]))

    def test_summary_figures(self):
        want = {"J_e_d": 37.5, "J_e_alpha_theta": 26.25, "J_e_q": 62.5, "J_tau": 22.5,
                "J_z_hat": 9.375,
                "rms_e_d_last10s_m": math.sqrt((9 + 1) / 2),  # ticks 2, 3
                "max_abs_e_alpha_last10s_rad": 2.0,  # |0|, |2|
                "max_abs_e_theta_last10s_rad": 3.0,  # |-2|, |0.5| following, |-3| leading
                "rms_e_q_last10s_m": 5.0,  # sqrt(9 + 16) at tick 5
                "saturated_fraction": 0.4}  # ticks 0 and 3 of the 5 in the convoy
        got = self.summary()
        self.assertEqual(set(got), set(want))
        for key, value in want.items():
            with self.subTest(key=key):
                self.assertAlmostEqual(got[key], value, places=12)

    def test_figures_of_a_role_never_held_are_none(self):
        never = np.zeros(6, dtype=bool)
        follower_only = self.summary(leading=never)
        for key in ("J_e_q", "rms_e_q_last10s_m"):
            self.assertIsNone(follower_only[key], key)
        self.assertEqual(follower_only["max_abs_e_theta_last10s_rad"], 2.0)
        leader_only = self.summary(following=never)
        for key in ("J_e_d", "J_e_alpha_theta", "rms_e_d_last10s_m",
                    "max_abs_e_alpha_last10s_rad"):
            self.assertIsNone(leader_only[key], key)
        self.assertEqual(leader_only["J_tau"], 0.0)  # no torque at the leader tick
        self.assertEqual(leader_only["saturated_fraction"], 0.0)

    def test_a_robot_never_in_the_convoy(self):
        never = np.zeros(6, dtype=bool)
        got = self.summary(leading=never, following=never)
        self.assertEqual({k for k, v in got.items() if v is not None},
                         {"J_tau", "J_z_hat", "max_abs_e_theta_last10s_rad",
                          "saturated_fraction"})
        for key in ("J_tau", "J_z_hat", "max_abs_e_theta_last10s_rad", "saturated_fraction"):
            self.assertEqual(got[key], 0.0, key)

    def test_a_role_only_before_the_window(self):
        # Followers at ticks 0 and 1 only (t < 5 s): J counts them, the window has none.
        early = np.array([True, True, False, False, False, False])
        got = self.summary(leading=np.zeros(6, dtype=bool), following=early)
        self.assertAlmostEqual(got["J_e_d"], 12.5)
        self.assertIsNone(got["rms_e_d_last10s_m"])
        self.assertIsNone(got["max_abs_e_alpha_last10s_rad"])
        self.assertEqual(got["max_abs_e_theta_last10s_rad"], 0.0)

    def test_a_run_shorter_than_the_window_is_all_window(self):
        got = indices.robot_summary(self.T_S, self.VALUES, self.LEADING, self.FOLLOWING,
                                    self.SATURATED, self.DT_S, 5.0)
        self.assertAlmostEqual(got["rms_e_d_last10s_m"], math.sqrt((1 + 4 + 9 + 1) / 4))
        self.assertEqual(got["max_abs_e_alpha_last10s_rad"], 2.0)

    def test_absent_ticks_do_not_count(self):
        # A robot without a sample at ticks 0-1 (NaN values, role unset): not in the convoy.
        values = {field: column.copy() for field, column in self.VALUES.items()}
        for column in values.values():
            column[:2] = np.nan
        following = self.FOLLOWING & (np.arange(6) >= 2)
        got = indices.robot_summary(self.T_S, values, self.LEADING, following, self.SATURATED,
                                    self.DT_S, self.DURATION_S)
        self.assertAlmostEqual(got["J_e_d"], 25.0)  # (9 + 1) * 2.5
        self.assertAlmostEqual(got["J_tau"], 10.0)  # (1 + 3 + 0) * 2.5
        self.assertAlmostEqual(got["saturated_fraction"], 1 / 3)

    def test_run_level_figures_use_the_header_and_roles(self):
        pb2, _ = load_pb2s()
        series = records.RobotSeries(7, 6)
        series.role[:] = np.where(self.LEADING, pb2.ROLE_LEADER,
                                  np.where(self.FOLLOWING, pb2.ROLE_FOLLOWER, pb2.ROLE_OUT))
        series.saturated[:] = self.SATURATED
        series.values = self.VALUES
        run = records.Run("dir", "label")
        run.header = pb2.Header(step_s=self.DT_S, duration_s=self.DURATION_S)
        run.t = self.T_S
        run.robots = {7: series}
        self.assertEqual(indices.summary_figures(run, pb2)[7], self.summary())
        self.assertAlmostEqual(float(indices.cumulative_indices(run, pb2)[7]["J_e_d"][-1]), 37.5)


class Geometry(unittest.TestCase):
    """surface_height(platforms, x, y) and the 3D figure's helpers, worked out by hand."""

    @classmethod
    def setUpClass(cls):
        cls.pb2, _ = load_pb2s()
        # exp2: x in [-2, 0.25], y in [-2, 2], 10 deg rising towards -x: 0 at the low edge
        # x = 0.25.
        cls.exp2 = cls.pb2.Platform(x_min_m=-2, x_max_m=0.25, y_min_m=-2, y_max_m=2,
                                    tilt_rad=math.radians(10), uphill_heading_rad=math.pi)
        # Rising along +y: 0 at y_min_m = 0.
        cls.north = cls.pb2.Platform(x_min_m=-1, x_max_m=1, y_min_m=0, y_max_m=2, tilt_rad=0.1,
                                     uphill_heading_rad=math.pi / 2)

    def expect(self, platforms, x, y, want):
        got = [float(v) for v in geometry.surface_height(platforms, x, y)]
        self.assertEqual(len(got), len(want))
        for g, w in zip(got, want):
            if math.isnan(w):
                self.assertTrue(math.isnan(g), f"got {got}, expected {want}")
            else:
                self.assertAlmostEqual(g, w, delta=1e-12, msg=f"got {got}, expected {want}")

    def test_exp2_on_at_edges_and_off(self):
        # On the platform, at its low edge, its high edge, off it in x, in y, in -x.
        self.expect([self.exp2], [-0.25, 0.25, -2.0, 0.0, 0.5, 0.0, -3.0],
                    [0.0, 0.0, 1.0, 0.0, 0.0, 2.5, 0.0],
                    [0.5 * TAN10, 0.0, 2.25 * TAN10, 0.25 * TAN10, 0.0, 0.0, 0.0])

    def test_rising_along_y(self):
        self.expect([self.north], [0.0, 0.5, 0.0, 1.5], [0.0, 1.0, 1.5, 1.5],
                    [0.0, math.tan(0.1), 1.5 * math.tan(0.1), 0.0])

    def test_negative_tilt_falls_along_the_heading(self):
        # 0 at y_max_m = 2, highest at y_min_m = 0.
        falling = self.pb2.Platform(x_min_m=-1, x_max_m=1, y_min_m=0, y_max_m=2, tilt_rad=-0.1,
                                    uphill_heading_rad=math.pi / 2)
        self.expect([falling], [0.0, 0.0, 0.0], [2.0, 0.5, 0.0],
                    [0.0, 1.5 * math.tan(0.1), 2.0 * math.tan(0.1)])

    def test_overlap_first_listed_wins_and_nan_stays_nan(self):
        self.expect([self.north, self.exp2], [-0.25, -0.25, float("nan")], [1.0, -1.0, 0.0],
                    [math.tan(0.1), 0.5 * TAN10, float("nan")])
        self.expect([self.exp2, self.north], [-0.25], [1.0], [0.5 * TAN10])
        owner = geometry.platform_owner([self.north, self.exp2], [-0.25, -0.25, 5.0, np.nan],
                                        [1.0, -1.0, 0.0, 0.0])
        self.assertEqual(owner.tolist(), [0, 1, -1, -1])

    def test_grids_keep_their_shape_and_no_platforms_is_flat(self):
        grid = geometry.surface_height([self.exp2], [[-0.25, 0.25], [-0.75, 1.0]],
                                       [[0.0], [1.0]])
        self.assertEqual(grid.shape, (2, 2))
        self.expect([], [0.0, -0.25], [0.0, 0.0], [0.0, 0.0])

    def test_visible_rects_cut_out_earlier_platforms(self):
        bounds = (-3.0, 3.0, -3.0, 3.0)
        rects = geometry.visible_rects([self.north, self.exp2], bounds)
        self.assertEqual(rects[0], [(-1, 1, 0, 2)])
        # exp2 minus its overlap [-1, 0.25] x [0, 2] with north: the strip left of it and the
        # part below it (the pieces right of and above it are empty).
        self.assertEqual(rects[1], [(-2, -1, -2, 2), (-1, 0.25, -2, 0)])

    def test_z_exaggeration(self):
        # wanted = 0.3 * xy span / z span, rounded down to 1, 1.5, 2, 2.5, 3, 4 or 5.
        self.assertEqual(geometry.z_exaggeration(1.0, 10.0), 3)  # wanted 3
        self.assertEqual(geometry.z_exaggeration(0.125, 1.0), 2)  # wanted 2.4
        self.assertEqual(geometry.z_exaggeration(0.12, 1.0), 2.5)  # wanted 2.5
        self.assertEqual(geometry.z_exaggeration(0.01, 1.0), 5)  # wanted 30: at most 5
        self.assertEqual(geometry.z_exaggeration(1.0, 1.0), 1)  # wanted 0.3: never below 1
        self.assertEqual(geometry.z_exaggeration(0.0, 1.0), 1)  # flat

    def test_heading_names_and_view(self):
        self.assertEqual(geometry.heading_name(math.pi), "−x")
        self.assertEqual(geometry.heading_name(-math.pi / 2), "−y")
        self.assertEqual(geometry.heading_name(2 * math.pi), "+x")
        self.assertEqual(geometry.heading_name(0.5), "28.6° from +x")
        # Uphill -x: across the slope from -y (-90°), turned 25° towards -60° at most: -65°.
        self.assertAlmostEqual(geometry.view_azimuth_deg(math.pi), -65.0)
        # Uphill +y: from -x or +x (180° or 0°); 0° is nearer -60°, turned by 25°: -25°.
        self.assertAlmostEqual(geometry.view_azimuth_deg(math.pi / 2), -25.0)


class ScenarioText(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        _, cls.scenario_pb2 = load_pb2s()

    def limits(self, text):
        return scenario_text.torque_limits_nm(
            scenario_text.parse_scenario(text, self.scenario_pb2))

    def test_limits_set_per_robot_and_in_the_defaults(self):
        text = """
            robot_defaults { model { torque_limit_nm: 2.0 mass_kg: 1.5 } }  # a comment
            robot { id: 1 }
            robot { id: 2 leader_id: 1 model { torque_limit_nm: 0.8 } }
        """
        self.assertEqual(self.limits(text), ({1: 2.0, 2: 0.8}, 2.0))
        self.assertEqual(self.limits("robot { id: 3 model { torque_limit_nm: 0.5 } }"),
                         ({3: 0.5}, 1.4))

    def test_limit_absent_is_the_default(self):
        self.assertEqual(scenario_text.DEFAULT_TORQUE_LIMIT_NM, 1.4)
        self.assertEqual(self.limits("robot { id: 1 model { mass_kg: 2 } } robot { id: 2 }"),
                         ({1: 1.4, 2: 1.4}, 1.4))
        self.assertEqual(self.limits(""), ({}, 1.4))

    def test_invalid_text_is_a_clear_error(self):
        cases = {"robot { id: 1 model { torque_limit: 2 } }": "torque_limit",
                 "robot { id: 1\n  model { torque_limit_nm: 2 }": "2:30",
                 "robot { id: one }": "one",
                 "duration_s: 1 duration_s: 2": "duration_s"}
        for text, named in cases.items():
            with self.subTest(text=text):
                with self.assertRaises(scenario_text.ScenarioTextError) as caught:
                    scenario_text.parse_scenario(text, self.scenario_pb2)
                message = str(caught.exception)
                self.assertIn("scenario.proto", message)
                self.assertIn(named, message)

    def test_every_shipped_scenario_parses(self):
        paths = sorted(glob.glob(os.path.join(REPOSITORY_DIR, "deploy", "scenarios", "*.pbtxt")))
        self.assertTrue(paths)
        for path in paths:
            with self.subTest(path=path), open(path, encoding="utf-8") as f:
                per_robot, _ = self.limits(f.read())
                self.assertTrue(per_robot)
                self.assertTrue(all(limit > 0 for limit in per_robot.values()))


class Labels(unittest.TestCase):
    def test_poses_phrase(self):
        def run(label, source):
            return types.SimpleNamespace(label=label, pose_source=source)

        self.assertEqual(records.poses_phrase([run("a", "true"), run("b", "true")]),
                         "true poses")
        self.assertEqual(records.poses_phrase([run("a", "measured")]), "measured poses")
        self.assertEqual(records.poses_phrase([run("a", "true"), run("b", "measured")]),
                         "poses: a true, b measured")

    def test_run_labels(self):
        self.assertEqual(cli.run_labels(["out/x", "other/x/", "my run"]),
                         ["x-1", "x-2", "my_run"])

    def test_number_format(self):
        self.assertEqual(markdown.fmt(None), "–")
        self.assertEqual(markdown.fmt(float("inf")), "inf")
        self.assertEqual(markdown.fmt(1 / 3), "0.3333333333")
        self.assertEqual(markdown.rel_diff(1.0, 1.5), 1 / 3)
        self.assertEqual(markdown.rel_diff(0.0, 0.0), 0.0)
        self.assertIsNone(markdown.rel_diff(None, 1.0))


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--python-dir", required=True,
                        help="BUILD/python (record_pb2.py, scenario_pb2.py)")
    args, unittest_args = parser.parse_known_args()
    PYTHON_DIR = args.python_dir
    unittest.main(argv=[sys.argv[0]] + unittest_args, verbosity=2)
