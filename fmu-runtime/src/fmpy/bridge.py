"""Glue between the fmu-runtime crate (Rust, through pyo3) and FMPy's low-level FMI 2.0/3.0 API.

The runtime extracts and checks the FMU itself; this module only instantiates FMPy's
FMU2Slave / FMU3Slave (Co-Simulation) or FMU2Model / FMU3Model (Model Exchange) on the
extracted folder with a logger that keeps the FMU's messages, so that errors can quote them.
Co-Simulation per-step calls (setReal, doStep, getReal, ...) go straight to the FMPy object from
Rust; the Model Exchange calls the runtime's integrator makes go through `Model`, which converts
ctypes arrays to and from Python lists of floats (IEEE doubles: no value changes on the way).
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
    """One FMPy instance (`fmu`) whose logger lines are kept in `lines`.

    version 2 or 3; model_exchange False (Co-Simulation) or True."""

    def __init__(self, unzip_dir, guid, model_identifier, instance_name, version, model_exchange):
        self.name = instance_name
        self.lines = []
        kwargs = dict(
            guid=guid,
            unzipDirectory=os.fspath(unzip_dir),
            modelIdentifier=model_identifier,
            instanceName=instance_name,
        )
        if version == 2:
            from fmpy.fmi2 import FMU2Model, FMU2Slave

            _LINES[instance_name] = self.lines
            self.fmu = (FMU2Model if model_exchange else FMU2Slave)(**kwargs)
            self.fmu.instantiate(visible=False, callbacks=_callbacks(), loggingOn=False)
        else:
            from fmpy.fmi3 import FMU3Model, FMU3Slave

            def log3(_env, status, _category, message):
                label = _LABELS[status] if 0 <= status < len(_LABELS) else str(status)
                text = message.decode("utf-8", "replace") if message is not None else ""
                if len(self.lines) >= MAX_LINES:
                    del self.lines[0]
                self.lines.append(f"[{label}] {text}")

            self.fmu = (FMU3Model if model_exchange else FMU3Slave)(**kwargs)
            self.fmu.instantiate(visible=False, loggingOn=False, logMessage=log3)
        self.version = version

    def free(self):
        _LINES.pop(self.name, None)
        self.fmu.freeInstance()

    # Model Exchange, both versions: lists in, lists out.

    def set_states(self, x):
        self.fmu.setContinuousStates((ctypes.c_double * len(x))(*x), len(x))

    def get_states(self, n):
        a = (ctypes.c_double * n)()
        self.fmu.getContinuousStates(a, n)
        return list(a)

    def get_derivatives(self, n):
        a = (ctypes.c_double * n)()
        if self.version == 2:
            self.fmu.getDerivatives(a, n)
        else:
            self.fmu.getContinuousStateDerivatives(a, n)
        return list(a)

    def get_event_indicators(self, n):
        a = (ctypes.c_double * n)()
        self.fmu.getEventIndicators(a, n)
        return list(a)

    def update_discrete_states(self):
        """(new discrete states needed, terminate, values of states changed, next event time or None)"""
        if self.version == 2:
            need, term, _nominals, changed, defined, t = self.fmu.newDiscreteStates()
        else:
            need, term, _nominals, changed, defined, t = self.fmu.updateDiscreteStates()
        return bool(need), bool(term), bool(changed), (float(t) if defined else None)

    def completed_integrator_step(self):
        enter, term = self.fmu.completedIntegratorStep(True)
        return bool(enter), bool(term)

    def do_step3(self, t, h):
        """FMI 3.0 Co-Simulation doStep; returns terminateSimulation."""
        _event, term, _early, _last = self.fmu.doStep(t, h)
        return bool(term)


def validate(filename):
    """FMPy's validate_fmu: a list of problem strings (empty when valid)."""
    from fmpy.validation import validate_fmu

    return [str(p) for p in validate_fmu(filename)]


def variable_refs(filename):
    """(name, valueReference) pairs as FMPy reads them, to cross-check the harness's reader."""
    from fmpy import read_model_description

    md = read_model_description(filename, validate=False)
    return [(v.name, int(v.valueReference)) for v in md.modelVariables]
