"""Two-node Ray cluster in one machine (ray.cluster_utils.Cluster, 1 CPU per node): runs a plan
through multicruise_ray while one Ray worker process is killed mid-run, then checks the node
check's error for a missing binary and the --ship path.

    python python/tests/ray_two_nodes.py PLAN_DIR SHIP_PLAN_DIR BINARY KILL_PATTERN

Prints one JSON line: {"killed_worker_pid", "killed_run", "worker_cmdline", "nodes"}. Exits
non-zero on any failed check. Run by harness/tests/slow_e2e_ray.rs, which compares the merged
results.json files with local suites of the same plans.
"""

import json
import os
import signal
import sys
import threading
import time

import ray
from ray.cluster_utils import Cluster

from multicruise_ray import DriverError, run_plan


def cmdline(pid):
    try:
        with open(f"/proc/{pid}/cmdline", "rb") as f:
            return [a.decode(errors="replace") for a in f.read().split(b"\0") if a]
    except OSError:
        return []


def ppid(pid):
    try:
        with open(f"/proc/{pid}/status", encoding="utf-8") as f:
            for line in f:
                if line.startswith("PPid:"):
                    return int(line.split()[1])
    except OSError:
        pass
    return None


def kill_first_worker(plan_dir, pattern, killed, stop):
    """Kills (SIGKILL) the Ray worker process whose `multicruise run-one PLAN ID` child runs
    a run whose id contains `pattern`, once the child has been going for 0.5 s."""
    seen = {}
    while not stop.is_set():
        for entry in os.listdir("/proc"):
            if not entry.isdigit():
                continue
            pid = int(entry)
            a = cmdline(pid)
            if len(a) >= 4 and a[0].endswith("multicruise") and a[1] == "run-one" and a[2] == plan_dir:
                if pattern not in a[3]:
                    continue
                first = seen.setdefault(pid, time.monotonic())
                if time.monotonic() - first < 0.5:
                    continue
                parent = ppid(pid)
                pc = cmdline(parent) if parent else []
                os.kill(parent, signal.SIGKILL)
                killed.update(killed_worker_pid=parent, killed_run=a[3], worker_cmdline=" ".join(pc)[:200])
                return
        time.sleep(0.05)


def main():
    plan_dir, ship_plan_dir, binary, pattern = sys.argv[1:5]
    plan_dir = os.path.abspath(plan_dir)
    cluster = Cluster(initialize_head=True, head_node_args={"num_cpus": 1})
    cluster.add_node(num_cpus=1)
    cluster.wait_for_nodes()
    try:
        killed, stop = {}, threading.Event()
        killer = threading.Thread(target=kill_first_worker, args=(plan_dir, pattern, killed, stop), daemon=True)
        killer.start()
        code, errors = run_plan(plan_dir, binary=binary, address=cluster.address, progress_stream=sys.stderr)
        stop.set()
        killer.join()
        assert not errors, errors
        assert code == 0, f"merge exited {code}"
        assert killed.get("killed_worker_pid"), "no worker was killed: the run finished before the killer saw it"
        assert "ray" in killed["worker_cmdline"].lower(), killed

        # A node without the binary: the job stops before any run, naming both nodes.
        try:
            run_plan(plan_dir, binary="/nonexistent/multicruise", address=cluster.address)
            raise AssertionError("a missing binary was not reported")
        except DriverError as e:
            msg = str(e)
            assert msg.count("no multicruise binary at /nonexistent/multicruise") == 2, msg

        # --ship: the binary and the inputs travel in the runtime environment.
        code, errors = run_plan(
            ship_plan_dir, binary=binary, address=cluster.address, ship=True, progress_stream=sys.stderr
        )
        assert not errors and code == 0, (code, errors)
        nodes = len([n for n in ray.nodes() if n.get("Alive")]) if ray.is_initialized() else 2
        print(json.dumps({**killed, "nodes": nodes}))
    finally:
        cluster.shutdown()


if __name__ == "__main__":
    main()
