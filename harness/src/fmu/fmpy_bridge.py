"""Glue between the multicruise harness (Rust, through pyo3) and FMPy's low-level FMI 2.0 API.

The harness extracts and checks the FMU itself; this module only instantiates
fmpy.fmi2.FMU2Slave on the extracted folder with a logger that keeps the FMU's messages, so that
errors can quote them. Every per-step call (setReal, doStep, getReal, ...) goes straight to the
FMU2Slave object from Rust.
"""

import ctypes
import os
import site
import sys

MAX_LINES = 200
_LABELS = ["OK", "Warning", "Discard", "Error", "Fatal", "Pending"]


def setup(site_packages):
    """Put the project venv's site-packages on sys.path and import FMPy; returns its version."""
    if site_packages not in sys.path:
        site.addsitedir(site_packages)
    import fmpy  # noqa: F401

    return fmpy.__version__


def python_tag():
    return f"python{sys.version_info[0]}.{sys.version_info[1]}"


# FMPy's native logger proxy keeps ONE target logger per process, so all instances share one
# callbacks struct and one Python logger that files lines by instance name.
_LINES = {}
_CALLBACKS = None


def _log(_env, instance, status, _category, message):
    name = instance.decode("utf-8", "replace") if instance is not None else ""
    lines = _LINES.get(name)
    if lines is None:
        return
    label = _LABELS[status] if 0 <= status < len(_LABELS) else str(status)
    text = message.decode("utf-8", "replace") if message is not None else ""
    if len(lines) >= MAX_LINES:
        del lines[0]
    lines.append(f"[{label}] {text}")


def _callbacks():
    global _CALLBACKS, _LOGGER
    if _CALLBACKS is None:
        from fmpy import calloc, free
        from fmpy.fmi2 import (
            fmi2CallbackAllocateMemoryTYPE,
            fmi2CallbackFreeMemoryTYPE,
            fmi2CallbackFunctions,
            fmi2CallbackLoggerTYPE,
        )

        _LOGGER = fmi2CallbackLoggerTYPE(_log)
        cb = fmi2CallbackFunctions()
        cb.logger = _LOGGER
        cb.allocateMemory = fmi2CallbackAllocateMemoryTYPE(calloc)
        cb.freeMemory = fmi2CallbackFreeMemoryTYPE(free)
        # FMPy's native proxy formats printf-style messages before they reach Python.
        from fmpy.logging import addLoggerProxy

        addLoggerProxy(ctypes.byref(cb))
        _CALLBACKS = cb
    return _CALLBACKS


class Slave:
    """One FMU2Slave whose logger lines are kept in `lines`."""

    def __init__(self, unzip_dir, guid, model_identifier, instance_name):
        from fmpy.fmi2 import FMU2Slave

        self.name = instance_name
        self.lines = []
        _LINES[instance_name] = self.lines
        self.fmu = FMU2Slave(
            guid=guid,
            unzipDirectory=os.fspath(unzip_dir),
            modelIdentifier=model_identifier,
            instanceName=instance_name,
        )
        self.fmu.instantiate(visible=False, callbacks=_callbacks(), loggingOn=False)

    def free(self):
        _LINES.pop(self.name, None)
        self.fmu.freeInstance()


def validate(filename):
    """FMPy's validate_fmu: a list of problem strings (empty when valid)."""
    from fmpy.validation import validate_fmu

    return [str(p) for p in validate_fmu(filename)]


def variable_refs(filename):
    """(name, valueReference) pairs as FMPy reads them, to cross-check the harness's reader."""
    from fmpy import read_model_description

    md = read_model_description(filename, validate=False)
    return [(v.name, int(v.valueReference)) for v in md.modelVariables]
