"""Overhead of the Ray path against a local suite, side by side on this machine.

    scripts/bench-ray [ROUNDS]      (= PYTHONPATH=python .venv/bin/python python/bench_ray_overhead.py)

The plan: simple + tests/fixtures/maps/short_mixed.toml, both traffic levels, both protocols,
seeds 1–3 (18 short runs). Each round runs it as `multicruise suite --jobs 2` and through
multicruise_ray on a one-node Ray cluster with 2 CPUs (started once, before the rounds; its
start-up is reported apart), alternating, each into a fresh folder. Prints the wall times, the
ratio Ray / local and the overhead per run = (Ray − local) / runs.
"""

import os
import subprocess
import sys
import tempfile
import time

from ray.cluster_utils import Cluster

from multicruise_ray import run_plan
from multicruise_ray.driver import DEFAULT_BINARY

ROOT = os.path.abspath(os.path.join(os.path.dirname(__file__), ".."))
ARGS = [
    "--maps", "maps/simple.toml", "tests/fixtures/maps/short_mixed.toml",
    "--traffic-presets", "maps/traffic.toml", "--seeds", "3",
]


def mc(*args):
    p = subprocess.run([DEFAULT_BINARY, *args], cwd=ROOT, capture_output=True, text=True)
    if p.returncode != 0:
        sys.exit(f"multicruise {' '.join(args)}: {p.stderr}")
    return p


def without_timing(path):
    with open(path, encoding="utf-8") as f:
        t = f.read()
    return t[: t.index('"timing"')]


def main():
    rounds = int(sys.argv[1]) if len(sys.argv) > 1 else 2
    tmp = tempfile.mkdtemp(prefix="bench-ray-")
    t0 = time.monotonic()
    cluster = Cluster(initialize_head=True, head_node_args={"num_cpus": 2})
    startup = time.monotonic() - t0
    local_s, ray_s, runs = [], [], 0
    try:
        for i in range(rounds):
            local = os.path.join(tmp, f"local{i}")
            t = time.monotonic()
            mc("suite", *ARGS, "--jobs", "2", "--out", local)
            local_s.append(time.monotonic() - t)
            plan = os.path.join(tmp, f"plan{i}")
            t = time.monotonic()
            mc("plan", *ARGS, "--out", plan)
            code, errors = run_plan(plan, address=cluster.address, progress_stream=open(os.devnull, "w"))
            ray_s.append(time.monotonic() - t)
            assert code == 0 and not errors, (code, errors)
            assert without_timing(os.path.join(local, "results.json")) == without_timing(
                os.path.join(plan, "results.json")
            ), "Ray and local results differ"
            runs = len(os.listdir(os.path.join(plan, "runs")))
    finally:
        cluster.shutdown()
    print(f"Ray cluster start-up (one node, 2 CPUs): {startup:.1f} s (once)")
    for i, (l, r) in enumerate(zip(local_s, ray_s)):
        print(f"round {i + 1}: local suite --jobs 2 {l:.1f} s, Ray (plan + tasks + merge) {r:.1f} s, "
              f"ratio {r / l:.2f}, overhead {(r - l) / runs:.2f} s per run ({runs} runs)")
    l, r = sum(local_s), sum(ray_s)
    print(f"all rounds: ratio Ray / local {r / l:.2f}; overhead {(r - l) / (runs * rounds):.2f} s per run; "
          f"mean local run {l / rounds / runs * 2:.2f} s per run and core")


if __name__ == "__main__":
    main()
