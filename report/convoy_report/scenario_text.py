"""The scenario text a run record's header holds (the scenario file as the run read it): the
per-wheel torque limits of its robots, for the torque figure's saturation lines.
"""
import re

DEFAULT_TORQUE_LIMIT_NM = 1.4  # scenario.proto RobotModel.torque_limit_nm's default


def parse_text_format(text):
    """A minimal protobuf text-format parser: a dict of field -> list of values (dicts for
    messages, strings for scalars). Enough to find torque limits in a scenario."""
    text = re.sub(r"#[^\n]*", "", text)
    tokens = re.findall(r'"(?:[^"\\]|\\.)*"|[{}:]|[^\s{}:"]+', text)
    root, stack, key = {}, [], None
    current = root
    i = 0
    while i < len(tokens):
        token = tokens[i]
        if token == "}":
            current = stack.pop() if stack else root
        elif token == ":":
            pass
        elif token == "{":
            child = {}
            current.setdefault(key, []).append(child)
            stack.append(current)
            current = child
        elif i + 1 < len(tokens) and tokens[i + 1] in ("{", ":"):
            key = token
            if tokens[i + 1] == ":" and i + 2 < len(tokens) and tokens[i + 2] != "{":
                current.setdefault(key, []).append(tokens[i + 2].strip('"'))
                i += 3
                continue
        i += 1
    return root


def torque_limits_nm(scenario_text):
    """Per-wheel torque limit per robot id (robot.model, robot_defaults.model, else 1.4)."""
    try:
        tree = parse_text_format(scenario_text)
    except (IndexError, KeyError, ValueError):
        return {}, DEFAULT_TORQUE_LIMIT_NM

    def limit_of(block):
        for model in block.get("model", []):
            for value in model.get("torque_limit_nm", []):
                try:
                    return float(value)
                except ValueError:
                    return None
        return None

    default = DEFAULT_TORQUE_LIMIT_NM
    for defaults in tree.get("robot_defaults", []):
        default = limit_of(defaults) or default
    per_robot = {}
    for robot in tree.get("robot", []):
        try:
            robot_id = int(robot.get("id", ["0"])[0])
        except ValueError:
            continue
        per_robot[robot_id] = limit_of(robot) or default
    return per_robot, default
