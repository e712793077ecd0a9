"""The Ray tasks: check a node, execute one run. Plain functions here; the driver wraps them
with ``ray.remote`` and its options."""

import ctypes
import os
import platform
import shutil
import signal
import subprocess
import tempfile

#: Files of a run folder sent back to the driver.
RUN_FILES = ("summary.json", "run.mcap", "run.log", "suite_inputs.json", "record.json")

_PR_SET_PDEATHSIG = 1


def _die_with_parent():
    """In the child: be killed when the Ray worker that started it dies (Linux)."""
    try:
        libc = ctypes.CDLL("libc.so.6", use_errno=True)
        libc.prctl(_PR_SET_PDEATHSIG, signal.SIGKILL)
    except OSError:
        pass


def _node_name():
    try:
        import ray

        ctx = ray.get_runtime_context()
        return f"{ray.util.get_node_ip_address()} (node {ctx.get_node_id()[:12]})"
    except Exception:  # noqa: BLE001 - outside Ray (tests of the functions)
        return platform.node()


def _where(plan_dir, binary, ship):
    """The plan folder and binary on this node: the driver's paths, or the shipped copies in
    the job's working_dir (the task's current folder)."""
    if ship:
        here = os.getcwd()
        exe = os.path.join(here, "bin", "multicruise")
        if os.path.isfile(exe) and not os.access(exe, os.X_OK):
            os.chmod(exe, 0o755)
        return here, exe
    return plan_dir, binary


def check_node(plan_dir, binary, ship):
    """Whether this node can run the plan: returns (node, ok, message)."""
    node = _node_name()
    plan_dir, binary = _where(plan_dir, binary, ship)
    if not os.path.isfile(binary):
        how = "it was not shipped" if ship else "put it on a shared filesystem at that path, or pass --ship"
        return node, False, f"no multicruise binary at {binary} ({how})"
    if not os.access(binary, os.X_OK):
        return node, False, f"{binary} is not executable"
    if not os.path.isfile(os.path.join(plan_dir, "plan.json")):
        return node, False, (
            f"no plan at {os.path.join(plan_dir, 'plan.json')}: the plan folder is not on a "
            "shared filesystem here (pass --ship)"
        )
    try:
        p = subprocess.run(
            [binary, "run-one", plan_dir, "--check"],
            stdin=subprocess.DEVNULL,
            capture_output=True,
            text=True,
            timeout=120,
        )
    except OSError as e:
        return node, False, f"cannot start {binary}: {e}"
    if p.returncode != 0:
        msg = (p.stderr.strip() or p.stdout.strip() or f"exit code {p.returncode}").splitlines()[-1]
        return node, False, f"`{binary} run-one --check`: {msg}"
    return node, True, p.stdout.strip().splitlines()[-1] if p.stdout.strip() else "ok"


def run_one(plan_dir, binary, ship, run_id):
    """Executes run ``run_id`` on this node into a scratch folder and returns
    ``{"id", "node", "returncode", "files": {name: bytes}}``. Raises RuntimeError when
    ``multicruise run-one`` could not run it at all (no record.json)."""
    node = _node_name()
    plan_dir, binary = _where(plan_dir, binary, ship)
    scratch = tempfile.mkdtemp(prefix=f"multicruise-ray-{run_id}-")
    try:
        try:
            p = subprocess.run(
                [binary, "run-one", plan_dir, run_id, "--out-root", scratch],
                stdin=subprocess.DEVNULL,
                capture_output=True,
                text=True,
                preexec_fn=_die_with_parent,
            )
        except OSError as e:
            raise RuntimeError(f"run {run_id} on {node}: cannot start {binary}: {e}") from None
        run_dir = os.path.join(scratch, "runs", run_id)
        if not os.path.isfile(os.path.join(run_dir, "record.json")):
            tail = (p.stderr.strip() or p.stdout.strip() or "(no output)").splitlines()[-1]
            raise RuntimeError(
                f"run {run_id} on {node}: `{binary} run-one` exited with {p.returncode} "
                f"without a record: {tail}"
            )
        files = {}
        for name in RUN_FILES:
            path = os.path.join(run_dir, name)
            if os.path.isfile(path):
                with open(path, "rb") as f:
                    files[name] = f.read()
        return {"id": run_id, "node": node, "returncode": p.returncode, "files": files}
    finally:
        shutil.rmtree(scratch, ignore_errors=True)
