#!/usr/bin/env python3
"""Compares two output trees of scripts/regression_outputs.sh.

Usage: compare_outputs.py [--ignore-configs] DIR_A DIR_B

Every file must exist in both trees and agree: JSON / JSON lines as parsed
values, CSV cell by cell, HDF5 files dataset by dataset and attribute by
attribute (h5py), GLB files by their JSON and buffer views, text line by line,
anything else byte for byte. Fields,
columns, attributes and text lines that hold run times or memory (names
matching TIMING below) are left out, since they differ between any two runs;
so are the trees' own paths (written as <OUT>) and durations in text
("12 s", "3.4 ms"). Needs h5py (Debian's python3-h5py: run it with
/usr/bin/python3 where another python3 comes first on PATH).
--ignore-configs also leaves out the run configurations (config.json,
*.config.json, the "config" entry of results.json and HDF5 "config"
attributes), for a change that only changes how options are recorded.
Prints each difference and exits 1 if there is one.
"""
import csv
import json
import os
import re
import sys

TIMING = re.compile(
    r"(time|timing|(^|_)ms(_|$)|_us$|_s$|seconds|fps|peak|memory|elapsed|"
    r"\bms\b|µs|\bMB\b|\bKB\b|\bGB\b|per second|trained in|handtrack_version)",
    re.IGNORECASE)


DURATION = re.compile(r"\b\d+(\.\d+)?(e[-+]?\d+)? ?(s|ms|µs|us|fps)\b")
ROOT = [""]  # the tree being read, replaced by <OUT>


def text(value):
    return DURATION.sub("<T>", value.replace(ROOT[0], "<OUT>"))


def strip(value):
    if isinstance(value, dict):
        return {k: strip(v) for k, v in value.items() if not TIMING.search(k)}
    if isinstance(value, list):
        return [strip(v) for v in value]
    if isinstance(value, str):
        return value.replace(ROOT[0], "<OUT>")
    return value


def read_json(path):
    with open(path) as f:
        if path.endswith(".jsonl"):
            return [strip(json.loads(line)) for line in f if line.strip()]
        return strip(json.load(f))


def read_csv(path):
    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    if not rows:
        return rows
    keep = [i for i, name in enumerate(rows[0]) if not TIMING.search(name)]
    return [[r[i].replace(ROOT[0], "<OUT>") for i in keep if i < len(r)]
            for r in rows]


def read_text(path):
    # A table whose header ends in a time column ("... L1 ms"): the rows'
    # last cell is a time.
    out, timed_table = [], False
    with open(path, errors="replace") as f:
        for line in f.read().splitlines():
            cells = line.split()
            if TIMING.search(line):
                timed_table = line.rstrip().endswith(" ms")
                continue
            if timed_table and len(cells) >= 5 and \
                    re.fullmatch(r"[-+0-9.e]+", cells[-1]):
                line = " ".join(cells[:-1]) + " <T>"
            else:
                timed_table = False
            out.append(text(line))
    return out


def read_h5(path):
    import h5py
    import numpy as np
    out = {}

    def attrs(name, obj):
        for k, v in obj.attrs.items():
            if TIMING.search(k) or TIMING.search(name):
                continue
            if k == "config" or k.endswith("_json"):
                try:
                    v = json.dumps(strip(json.loads(v)), sort_keys=True)
                except (TypeError, ValueError):
                    pass
            out[f"{name}@{k}"] = np.asarray(v).tobytes()

    def visit(name, obj):
        attrs(name, obj)
        if isinstance(obj, h5py.Dataset) and not TIMING.search(name):
            out[name] = obj[()].tobytes() if obj.shape != () else \
                np.asarray(obj[()]).tobytes()

    with h5py.File(path, "r") as f:
        attrs("/", f)
        f.visititems(visit)
    return out


def read_glb(path):
    # The JSON chunk and every bufferView's bytes: what the file says.
    # Bytes between views are padding (older builds left garbage there).
    import struct
    with open(path, "rb") as f:
        data = f.read()
    (json_length,) = struct.unpack("<I", data[12:16])
    gltf = json.loads(data[20:20 + json_length])
    start = 20 + json_length + 8
    views = [data[start + v.get("byteOffset", 0):
                  start + v.get("byteOffset", 0) + v["byteLength"]]
             for v in gltf.get("bufferViews", [])]
    return [gltf, views]


def read(path):
    if path.endswith(".glb"):
        return read_glb(path)
    if path.endswith((".json", ".jsonl")):
        return read_json(path)
    if path.endswith(".csv"):
        return read_csv(path)
    if path.endswith((".h5", ".hdf5")):
        return read_h5(path)
    if path.endswith((".txt", ".log", ".md")):
        return read_text(path)
    with open(path, "rb") as f:
        return f.read()


def files(root):
    out = set()
    for d, _, names in os.walk(root):
        for n in names:
            out.add(os.path.relpath(os.path.join(d, n), root))
    return out


IGNORE_CONFIGS = [False]


def is_config_file(name):
    base = os.path.basename(name)
    return base == "config.json" or base.endswith(".config.json")


def without_config(value):
    if isinstance(value, dict):
        return {k: v for k, v in value.items() if k != "config" and
                not k.endswith("@config")}
    return value


def main(argv):
    args = [x for x in argv[1:] if x != "--ignore-configs"]
    IGNORE_CONFIGS[0] = len(args) != len(argv) - 1
    if len(args) != 2:
        sys.exit(__doc__)
    a, b = args
    fa, fb = files(a), files(b)
    bad = 0
    for f in sorted(fa ^ fb):
        print(f"only in {'A' if f in fa else 'B'}: {f}")
        bad += 1
    for f in sorted(fa & fb):
        if f == "commands.txt":
            continue
        if IGNORE_CONFIGS[0] and is_config_file(f):
            continue
        ROOT[0] = os.path.abspath(a)
        va = read(os.path.join(a, f))
        ROOT[0] = os.path.abspath(b)
        vb = read(os.path.join(b, f))
        if IGNORE_CONFIGS[0]:
            va, vb = without_config(va), without_config(vb)
        if va != vb:
            bad += 1
            print(f"differs: {f}")
            if isinstance(va, list) and isinstance(vb, list):
                for i, (x, y) in enumerate(zip(va, vb)):
                    if x != y:
                        print(f"  first at item {i}:\n    A {str(x)[:300]}\n    B {str(y)[:300]}")
                        break
                if len(va) != len(vb):
                    print(f"  {len(va)} vs {len(vb)} items")
            elif isinstance(va, dict):
                keys = sorted(k for k in set(va) | set(vb) if va.get(k) != vb.get(k))
                print("  " + ", ".join(keys[:10]))
    n = len(fa & fb)
    print(f"{n} files compared, {bad} differences")
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
