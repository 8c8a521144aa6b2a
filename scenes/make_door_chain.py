#!/usr/bin/env python3
"""Writes a door-chain scene: k parallel walls, each with a door (open or closed) and a permanent
gap at its north end; 2^k hypotheses. An SE(2) robot crosses from x = 0 to the far side. Used for
the scaling study and the observation benchmarks (k = 10: 1024 hypotheses).

    python3 scenes/make_door_chain.py 10 > scenes/door_chain_10.json
"""
import json
import sys


def box(name, x, y, z, sx, sy, sz):
    return {"name": name, "box": {"size": {"x": sx, "y": sy, "z": sz}},
            "pose": {"position": {"x": x, "y": y, "z": z}}}


def scene(k):
    spacing = 1.5
    obstacles, objects = [], []
    for i in range(k):
        x = spacing * (i + 1)
        # Wall from y = -1.5 to 2.0 with the door in y in [-0.5, 0.5]; y in [2, 3] stays open.
        obstacles.append(box(f"wall_{i}_south", x, -1.0, 0.5, 0.1, 1.0, 1.0))
        obstacles.append(box(f"wall_{i}_north", x, 1.25, 0.5, 0.1, 1.5, 1.0))
        objects.append({"id": f"door_{i}", "states": [
            {"name": "open"},
            {"name": "closed", "solids": [box(f"door_{i}", x, 0.0, 0.5, 0.1, 1.0, 1.0)]}]})
    length = spacing * (k + 1)
    return {
        "id": f"door_chain_{k}",
        "description": f"{k} walls in a row, each with a door that is open or closed and a "
                       f"permanent gap at its north end ({2 ** k} hypotheses).",
        "robot": {
            "kind": "SE2",
            "footprint": {"disk": {"radius": 0.15}, "height": 0.5},
            "bounds": {"x_min": -0.5, "x_max": length + 0.5, "y_min": -1.5, "y_max": 3.0},
            "camera": {"mount": {"position": {"x": 0.1, "y": 0, "z": 0.4}},
                       "horizontal_fov_deg": 60, "near": 0.1, "far": 4.0},
        },
        "obstacles": obstacles,
        "objects": objects,
        "hypotheses": {"generation": "ALL_COMBINATIONS"},
        "start": [0.0, 0.0, 0.0],
        "goals": [{"name": "far_side", "pose": {"configuration": [length, 0.0, 0.0],
                                               "position_tolerance": 0.3, "yaw_tolerance": 3.2},
                   "all_hypotheses": True}],
        "planner": {"time_budget": 5, "seed": 1},
    }


if __name__ == "__main__":
    print(json.dumps(scene(int(sys.argv[1]) if len(sys.argv) > 1 else 10), indent=1))
