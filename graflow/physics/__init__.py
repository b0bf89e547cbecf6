"""Physics of graflow: closures (friction laws) as small scalar functions.

Each function is a numba kernel on floats only; its docstring names the paper's equation
(see ``docs/model.md`` for units and every deviation from the printed equations).
"""
import graflow.jit  # noqa: F401 - the kernel-source cache stamp, before any kernel exists
