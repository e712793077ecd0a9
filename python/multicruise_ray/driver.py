"""The Ray driver: check every node, submit one task per run, write the run folders back, merge."""

import json
import os
import shutil
import subprocess
import sys
import tempfile

from . import tasks
from .progress import Progress

#: This checkout's release binary (the default of --binary).
DEFAULT_BINARY = os.path.abspath(
    os.path.join(os.path.dirname(__file__), "..", "..", "target", "release", "multicruise")
)


class DriverError(Exception):
    """A problem that stops the job before or after the runs (bad plan, a node that cannot run
    it, the merge failing to start)."""


def read_plan(plan_dir):
    path = os.path.join(plan_dir, "plan.json")
    try:
        with open(path, encoding="utf-8") as f:
            plan = json.load(f)
    except OSError as e:
        raise DriverError(f"no plan at {path} ({e}); make one with `multicruise plan … --out DIR`") from None
    if plan.get("format") != "multicruise-suite-plan":
        raise DriverError(f"{path}: not a multicruise plan (format {plan.get('format')!r})")
    return plan


def finished_ok(plan_dir, run):
    """Whether PLAN/runs/ID holds an ok record of this run already (a resumed job skips it)."""
    try:
        with open(os.path.join(plan_dir, "runs", run["id"], "record.json"), encoding="utf-8") as f:
            rec = json.load(f)["record"]
    except (OSError, ValueError, KeyError):
        return False
    return rec.get("status") == "ok" and rec.get("fingerprint") == run["fingerprint"]


def write_run(plan_dir, result):
    """Writes a task's run folder to PLAN/runs/ID through a temporary sibling and a rename."""
    runs = os.path.join(plan_dir, "runs")
    os.makedirs(runs, exist_ok=True)
    tmp = tempfile.mkdtemp(prefix=f".{result['id']}-", dir=runs)
    for name, data in result["files"].items():
        with open(os.path.join(tmp, name), "wb") as f:
            f.write(data)
    dst = os.path.join(runs, result["id"])
    if os.path.isdir(dst):
        shutil.rmtree(dst)
    os.rename(tmp, dst)


def stage_ship(plan_dir, binary):
    """A folder with plan.json, inputs/ and bin/multicruise: the job's working_dir."""
    stage = tempfile.mkdtemp(prefix="multicruise-ray-ship-")
    shutil.copy2(os.path.join(plan_dir, "plan.json"), stage)
    if os.path.isdir(os.path.join(plan_dir, "inputs")):
        shutil.copytree(os.path.join(plan_dir, "inputs"), os.path.join(stage, "inputs"))
    os.makedirs(os.path.join(stage, "bin"))
    if not os.path.isfile(binary):
        raise DriverError(f"--ship: no multicruise binary at {binary} on the driver (scripts/setup builds it)")
    shutil.copy2(binary, os.path.join(stage, "bin", "multicruise"))
    return stage


def check_nodes(ray, plan_dir, binary, ship):
    """Runs the check task on every alive node; raises DriverError naming each node that cannot
    run the plan."""
    from ray.util.scheduling_strategies import NodeAffinitySchedulingStrategy

    check = ray.remote(num_cpus=0, max_retries=1)(tasks.check_node)
    nodes = [n for n in ray.nodes() if n.get("Alive")]
    refs = [
        check.options(
            scheduling_strategy=NodeAffinitySchedulingStrategy(node_id=n["NodeID"], soft=False)
        ).remote(plan_dir, binary, ship)
        for n in nodes
    ]
    bad = [(node, msg) for node, ok, msg in ray.get(refs) if not ok]
    if bad:
        raise DriverError(
            "these nodes cannot run the plan:\n"
            + "\n".join(f"  {node}: {msg}" for node, msg in bad)
        )
    return len(nodes)


def run_plan(
    plan_dir,
    binary=DEFAULT_BINARY,
    address=None,
    ship=False,
    max_retries=3,
    merge=True,
    progress_stream=None,
    init_kwargs=None,
):
    """Runs every run of the plan in ``plan_dir`` not finished ok yet as a Ray task, writes the
    run folders to ``plan_dir/runs/``, and merges (``multicruise merge plan_dir`` on the
    driver). Returns the merge's exit code (0: every run ok; 1: some failed or missing) and the
    list of runs that could not run (``[(id, message)]``)."""
    import ray

    plan_dir = os.path.abspath(plan_dir)
    binary = os.path.abspath(binary)
    plan = read_plan(plan_dir)
    todo = [r for r in plan["runs"] if not finished_ok(plan_dir, r)]
    runtime_env = {"py_modules": [os.path.dirname(os.path.abspath(__file__))]}
    stage = None
    if ship:
        stage = stage_ship(plan_dir, binary)
        runtime_env["working_dir"] = stage
    try:
        ray.init(address=address, runtime_env=runtime_env, **(init_kwargs or {}))
        try:
            nodes = check_nodes(ray, plan_dir, binary, ship)
            progress = Progress(len(plan["runs"]), progress_stream)
            for r in plan["runs"]:
                if r not in todo:
                    progress.finished(r["id"], "ok", "finished earlier, same fingerprint")
            task = ray.remote(num_cpus=1, max_retries=max_retries, retry_exceptions=False)(tasks.run_one)
            pending = {task.remote(plan_dir, binary, ship, r["id"]): r["id"] for r in todo}
            errors = []
            while pending:
                ready, _ = ray.wait(list(pending), num_returns=1, timeout=0.5)
                progress.update(len(pending) - len(ready))
                for ref in ready:
                    run_id = pending.pop(ref)
                    try:
                        result = ray.get(ref)
                    except Exception as e:  # noqa: BLE001 - a task that could not run
                        msg = str(getattr(e, "cause", None) or e).strip().splitlines()[-1]
                        errors.append((run_id, msg))
                        progress.finished(run_id, "error", msg)
                        continue
                    write_run(plan_dir, result)
                    status = "ok" if result["returncode"] == 0 else "failed"
                    progress.finished(run_id, status, result["node"])
            progress.close()
        finally:
            ray.shutdown()
    finally:
        if stage:
            shutil.rmtree(stage, ignore_errors=True)
    stream = progress_stream or sys.stderr
    if errors:
        for run_id, msg in errors:
            stream.write(f"ray-suite: NOT RUN {run_id}: {msg}\n")
    if not merge:
        return 0, errors
    try:
        p = subprocess.run([binary, "merge", plan_dir], stdin=subprocess.DEVNULL)
    except OSError as e:
        raise DriverError(f"cannot start {binary} merge: {e}") from None
    stream.write(f"ray-suite: {len(plan['runs'])} runs on {nodes} nodes; results: {plan_dir}/results.json\n")
    return p.returncode, errors
