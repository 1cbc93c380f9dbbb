"""The scenario text a run record's header holds (the scenario file as the run read it), parsed
with protobuf's text format into idl/scenario/scenario.proto's Scenario message (scenario_pb2,
generated at build time next to record_pb2 in BUILD/python by the convoy_scenario_python
target): the robots' per-wheel torque limits, for the torque figure's saturation lines.
"""
import importlib.util
import os

from google.protobuf import text_format

DEFAULT_TORQUE_LIMIT_NM = 1.4  # scenario.proto RobotModel.torque_limit_nm's default


class ScenarioTextError(ValueError):
    """The text is not a Scenario in protobuf text format (the message says where and why)."""


def load_scenario_pb2(python_dir):
    """Imports scenario_pb2 from python_dir (the folder of record_pb2.py); ImportError if it is
    not there."""
    path = os.path.join(python_dir, "scenario_pb2.py")
    if not os.path.isfile(path):
        raise ImportError(f"cannot import scenario_pb2: {path} does not exist (build the "
                          "convoy_scenario_python target)")
    spec = importlib.util.spec_from_file_location("scenario_pb2", path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def parse_scenario(text, scenario_pb2):
    """The Scenario message of text; ScenarioTextError if text is not one."""
    scenario = scenario_pb2.Scenario()
    try:
        text_format.Parse(text, scenario)
    except text_format.ParseError as error:
        raise ScenarioTextError(f"not a scenario (scenario.proto text format): {error}") from error
    return scenario


def torque_limits_nm(scenario):
    """(per-wheel torque limit per robot id, the limit of a robot the scenario does not list):
    a robot's model.torque_limit_nm, else robot_defaults.model's, else 1.4, as the loader
    (idl/scenario/src/loader.cpp) resolves it."""
    defaults = scenario.robot_defaults.model
    default_nm = (defaults.torque_limit_nm if defaults.HasField("torque_limit_nm")
                  else DEFAULT_TORQUE_LIMIT_NM)
    per_robot_nm = {robot.id: (robot.model.torque_limit_nm
                               if robot.model.HasField("torque_limit_nm") else default_nm)
                    for robot in scenario.robot}
    return per_robot_nm, default_nm
