#!/usr/bin/env python3
"""Writes fuzz/corpus/: small valid seed files for the libFuzzer targets, made here (no
nuScenes data). Run from the repository root: python3 fuzz/make_corpus.py"""
import json, math, os, pickle, struct

root = os.path.join(os.path.dirname(os.path.abspath(__file__)), "corpus")

def put(rel, data):
    path = os.path.join(root, rel)
    os.makedirs(os.path.dirname(path), exist_ok=True)
    with open(path, "wb") as f:
        f.write(data if isinstance(data, bytes) else data.encode())

def tok(kind, i):
    n = str(i)
    return kind + "0" * (31 - len(n)) + n

# The tiny world of tests/data/tiny_dataroot.hpp: one scene, six samples (a 2 s gap), one car.
t0 = 1532402927647951
times = [0.0, 0.5, 1.0, 3.0, 3.5, 4.0]
xs, ys, yaws = [0, 5, 11, 30, 36, 43], [0, 0, 1, 1, 1, 1], [0.0, 0.1, 0.3, 0.3, 3.1, -3.1]
cat, log, scene, mp = tok("a", 1), tok("a", 2), tok("a", 3), tok("a", 4)
tables = {
    "category": [{"token": cat, "name": "vehicle.car", "description": ""}],
    "log": [{"token": log, "logfile": "", "vehicle": "", "date_captured": "2018-08-01", "location": "boston-seaport"}],
    "map": [{"token": mp, "category": "semantic_prior", "filename": "maps/x.png", "log_tokens": [log]}],
    "scene": [{"token": scene, "log_token": log, "nbr_samples": 6, "first_sample_token": tok("b", 0),
               "last_sample_token": tok("b", 5), "name": "scene-a", "description": "tiny"}],
    "sample": [{"token": tok("b", i), "timestamp": t0 + int(times[i] * 1e6), "prev": tok("b", i - 1) if i else "",
                "next": tok("b", i + 1) if i < 5 else "", "scene_token": scene} for i in range(6)],
    "sample_annotation": [{"token": tok("c", i), "sample_token": tok("b", i), "instance_token": tok("d", 0),
                           "visibility_token": "4", "attribute_tokens": [], "translation": [xs[i], ys[i], 0.5],
                           "size": [1.9, 4.5, 1.6], "rotation": [math.cos(yaws[i] / 2), 0.0, 0.0, math.sin(yaws[i] / 2)],
                           "prev": tok("c", i - 1) if i else "", "next": tok("c", i + 1) if i < 5 else "",
                           "num_lidar_pts": 1, "num_radar_pts": 0} for i in range(6)],
    "instance": [{"token": tok("d", 0), "category_token": cat, "nbr_annotations": 6,
                  "first_annotation_token": tok("c", 0), "last_annotation_token": tok("c", 5)}],
    "ego_pose": [{"token": tok("e", 0), "timestamp": t0, "rotation": [1.0, 0.0, 0.0, 0.0], "translation": [0.0, 0.0, 0.0]}],
}
order = ["category", "log", "map", "scene", "sample", "instance", "sample_annotation", "ego_pose"]
for name in order:
    text = json.dumps(tables[name], indent=1)
    put("../tables_world/%s.json" % name, text)
    put("tables/%s" % name, bytes([order.index(name)]) + text.encode())
put("json_records/sample_annotation.json", json.dumps(tables["sample_annotation"], indent=1))
put("json_records/scene.json", json.dumps(tables["scene"]))

# Map expansion: tests/data/parser_fuzz_test.cpp fuzz_map().
nodes = [(0, 0), (10, 0), (10, 10), (0, 10), (3, 3), (7, 3), (7, 7), (3, 7), (20, 20), (25, 20), (12, 0), (14, 2), (12, 4)]
m = {"version": "1.3", "canvas_edge": [100.0, 100.0],
     "node": [{"token": "n%d" % i, "x": float(x), "y": float(y)} for i, (x, y) in enumerate(nodes)],
     "polygon": [{"token": "p0", "exterior_node_tokens": ["n0", "n1", "n2", "n3"],
                  "holes": [{"node_tokens": ["n4", "n5", "n6", "n7"]}]},
                 {"token": "p1", "exterior_node_tokens": ["n10", "n11", "n12"], "holes": []}],
     "line": [{"token": "l0", "node_tokens": ["n8", "n9"]}],
     "drivable_area": [{"token": "da0", "polygon_tokens": ["p0", "p1"]}],
     "lane": [{"token": "lane-0", "polygon_token": "p0", "lane_type": "CAR"}],
     "lane_connector": [{"token": "lc-0", "polygon_token": "p1"}],
     "road_divider": [{"token": "rd0", "line_token": "l0"}], "lane_divider": [{"token": "ld0", "line_token": "l0"}],
     "arcline_path_3": {"lane-0": [{"start_pose": [1.0, 1.0, 0.0], "end_pose": [9.0, 1.0, 0.0], "shape": "LSR",
                                    "radius": 999.0, "segment_length": [0.0, 8.0, 0.0]}],
                        "lc-0": [{"start_pose": [12.0, 0.0, 1.0], "end_pose": [12.0, 4.0, 3.0], "shape": "LRL",
                                  "radius": 2.0, "segment_length": [1.0, 2.0, 0.5]}]},
     "connectivity": {"lane-0": {"incoming": [], "outgoing": ["lc-0"]}, "lc-0": {"incoming": ["lane-0"], "outgoing": []}}}
for layer in ["road_segment", "road_block", "ped_crossing", "walkway", "stop_line", "carpark_area", "traffic_light"]:
    m[layer] = []
put("map_expansion/map.json", json.dumps(m))

a, b = "a" * 32 + "_" + "1" * 32, "b" * 32 + "_" + "2" * 32
put("split/prediction_scenes", b"\x00" + json.dumps({"world-1": [a], "world-2": [b, a], "scene-0103": [b]}).encode())
put("split/splits", b"\x01" + json.dumps({"train": ["world-2", "world-9"], "val": ["world-1"], "holdout": []}).encode())

def record(inst, modes, x0):
    return {"instance": inst, "sample": "7" * 32,
            "prediction": [[[x0 + k + 0.5 * i, -1.25 * i] for i in range(12)] for k in range(modes)],
            "probabilities": [1.0 / (k + 1) for k in range(modes)]}
put("submission/two.json", "[\n" + ",\n".join(json.dumps(r, separators=(",", ":")) for r in
                                             [record("a" * 32, 3, 100.0), record("b" * 32, 1, -7.5)]) + "\n]\n")

def npy(descr, shape, values):
    fmt = {"<f4": "<%df", "<f8": "<%dd"}[descr]
    header = "{'descr': '%s', 'fortran_order': False, 'shape': (%s), }" % (descr, ", ".join(map(str, shape)) + ("," if len(shape) == 1 else ""))
    header += " " * ((64 - (10 + len(header) + 1) % 64) % 64) + "\n"
    return b"\x93NUMPY\x01\x00" + struct.pack("<H", len(header)) + header.encode() + struct.pack(fmt % len(values), *values)
put("npy/f32.npy", npy("<f4", (3, 2, 2), [0.25 * i - 1 for i in range(12)]))
put("npy/f64.npy", npy("<f8", (2, 3), [-2.0, 1.5, 0.0, 3.25, 1e3, -7.0]))

put("pickle/set.pkl", pickle.dumps([[[0.0, 1.0], [2.0, 3.0]], [[4.0, 5.0], [6.0, 7.0]]], protocol=3))
put("pickle/ints.pkl", pickle.dumps([[[1, 2], [3, 400]], [[-5, 6], [70000, 8]]], protocol=2))

def dynamic(hybrid):
    d = {"format": "covernet.dynamic_set", "version": 1, "kind": "hybrid" if hybrid else "dynamic", "epsilon_m": 2.0,
         "model": {"name": "kinematic_bicycle", "integration": "rk4", "wheelbase_m": 3.1, "dt_s": 0.5, "horizon": 12,
                   "step_s": 0.05, "max_steer_rad": 0.0, "lateral_speed_floor_mps": 1.0, "speed_knots_per_octave": 4},
         "profiles": [{"steering": "lateral_accel", "segments": [{"until_s": 6.0, "lateral_accel_mps2": 0.25, "accel_mps2": -1.5}]},
                      {"steering": "steer_angle", "segments": [{"until_s": 2.0, "steer_rad": 0.1, "accel_mps2": 1.0},
                                                               {"until_s": 6.0, "steer_rad": -0.05, "accel_mps2": 0.0}]}],
         "fixed": [[[0.1 * (2 * t + 24 * k) - 1.7, 0.1 * (2 * t + 1 + 24 * k) - 1.7] for t in range(12)] for k in range(2)] if hybrid else []}
    return json.dumps(d, sort_keys=True, separators=(",", ":")) + "\n"
put("dynamic_set/dynamic.json", dynamic(False))
put("dynamic_set/hybrid.json", dynamic(True))
