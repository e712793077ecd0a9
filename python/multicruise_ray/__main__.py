"""python -m multicruise_ray PLAN_DIR [--address ADDR] [--ship] [--binary PATH] [--max-retries N]"""

import argparse
import sys

from . import DriverError, run_plan
from .driver import DEFAULT_BINARY


def main(argv=None):
    ap = argparse.ArgumentParser(
        prog="python -m multicruise_ray",
        description="Run a `multicruise plan` folder on a Ray cluster, one task per run, and merge.",
    )
    ap.add_argument("plan_dir", metavar="PLAN_DIR", help="folder written by `multicruise plan --out`")
    ap.add_argument(
        "--address",
        default=None,
        help="Ray cluster address (`auto`: the cluster this machine is part of; default: "
        "RAY_ADDRESS, else a new one-machine Ray instance)",
    )
    ap.add_argument(
        "--binary",
        default=DEFAULT_BINARY,
        help=f"multicruise executable, at the same path on every node unless --ship (default {DEFAULT_BINARY})",
    )
    ap.add_argument(
        "--ship",
        action="store_true",
        help="upload the binary and the plan's inputs to every node (Ray runtime_env working_dir) "
        "instead of using a shared filesystem",
    )
    ap.add_argument(
        "--max-retries", type=int, default=3, help="retries of a task whose worker or node died (default 3)"
    )
    ap.add_argument("--num-cpus", type=int, default=None, help="CPUs of a new local Ray instance (no --address)")
    a = ap.parse_args(argv)
    init = {"num_cpus": a.num_cpus} if a.num_cpus and not a.address else {}
    try:
        code, errors = run_plan(
            a.plan_dir,
            binary=a.binary,
            address=a.address,
            ship=a.ship,
            max_retries=a.max_retries,
            progress_stream=sys.stderr,
            init_kwargs=init,
        )
    except DriverError as e:
        print(f"ray-suite: error: {e}", file=sys.stderr)
        return 2
    return 1 if errors else code


if __name__ == "__main__":
    sys.exit(main())
