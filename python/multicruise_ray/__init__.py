"""Run a MultiCruise suite plan on a Ray cluster: one Ray task per run.

    multicruise plan --maps maps --seeds 3 --out PLAN      # on the driver: the plan that travels
    scripts/ray-suite PLAN [--address auto] [--ship]       # = .venv/bin/python -m multicruise_ray

Each run is a Ray task with ``num_cpus=1`` that calls ``multicruise run-one PLAN ID`` on the
node it lands on, into a scratch folder of that node, and returns the run folder's files to the
driver, which writes them to ``PLAN/runs/ID/``. A task whose worker process or node dies is
retried by Ray (``--max-retries``, default 3); a run that fails inside the simulation is a
finished, failed run (not retried: the same inputs fail the same way). At the end the driver
calls ``multicruise merge PLAN``, so ``PLAN/results.json`` is byte-identical (``timing``
aside) to a local ``multicruise suite`` of the same plan.

Where the binary and the inputs come from on each node:

* shared filesystem (default): every node sees the plan folder and the binary at the driver's
  absolute paths (``--binary``, default ``target/release/multicruise`` of this checkout);
* ``--ship``: the plan folder (plan.json and inputs/, not runs/) and the binary are uploaded to
  every node as the Ray job's runtime environment ``working_dir``; the nodes need only Ray in
  the same Python (which Ray requires anyway) and the shared libraries the binary links
  (libpython of that Python).

Before any run, one check task per node runs ``multicruise run-one PLAN --check`` there: a node
without the binary, without a file of the plan (the FMU, a map, …) or, for the ``fmpy``
backend, without the venv stops the job with an error naming the node and what is missing.
"""

#: The Ray version this package is tested with (requirements-ray.txt pins it).
RAY_VERSION = "2.60.0"

from .driver import DriverError, run_plan  # noqa: E402

__all__ = ["RAY_VERSION", "DriverError", "run_plan"]
