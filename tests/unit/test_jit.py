"""The kernel decorators of graflow.jit: which kernels borrow their arrays (no reference
counting), and that borrowing removes the reference counts an ordinary kernel keeps."""

import importlib
import pkgutil
import re

import numpy as np
import pytest
from numba import njit
from numba.core.registry import CPUDispatcher

import graflow.numerics
import graflow.physics
from graflow import jit


def _kernels():
    """(qualified name, dispatcher) of every numba kernel defined in graflow.numerics and
    graflow.physics (inlined helpers excluded: they compile into their callers)."""
    found = []
    for package in (graflow.numerics, graflow.physics):
        for info in pkgutil.iter_modules(package.__path__, package.__name__ + "."):
            module = importlib.import_module(info.name)
            for name, obj in vars(module).items():
                if (isinstance(obj, CPUDispatcher) and obj.py_func.__module__ == info.name
                        and obj.targetoptions.get("inline", "never") != "always"):
                    found.append((f"{info.name}.{name}", obj))
    return found


def test_the_installed_numba_takes_the_option():
    # without it every kernel keeps its reference counts: the same numbers, but the
    # two-phase kernels lose about a third of their speed (graflow/jit.py)
    assert jit.HAS_NRT_OPTION


def test_every_kernel_but_the_allocating_ones_borrows():
    kernels = dict(_kernels())
    assert len(kernels) > 40  # the walk found the kernels
    for name in jit.ALLOCATING_KERNELS:
        assert name in kernels, f"{name} is not a kernel any more: update jit.ALLOCATING_KERNELS"
        assert kernels[name].targetoptions.get("_nrt", True), name
    wrong = [name for name, k in kernels.items()
             if name not in jit.ALLOCATING_KERNELS and k.targetoptions.get("_nrt", True)]
    assert not wrong, f"not borrowing_kernel: {wrong}"
    # every kernel, borrowing or not, is cached and takes numpy's error model
    assert all(k.targetoptions["error_model"] == "numpy" and k._cache.__class__.__name__
               != "NullCache" for k in kernels.values())


def _helper_with_branch(e, x):
    if x > 0.0:
        e[0] += x
    else:
        e[1] -= x


def _loop(e, xs):
    for x in xs:
        helper(e, x)
    return e[0] + e[1]


def _nrt_calls(options):
    """NRT_incref/NRT_decref calls in the optimised IR of ``_loop`` compiled with
    ``options`` (no cache), and its result."""
    global helper
    helper = njit(inline="always")(_helper_with_branch)
    kernel = njit(**{**options, "cache": False})(_loop)
    e, xs = np.zeros(2), np.array([1.0, -2.0, 3.0])
    value = kernel(e, xs)
    ir = kernel.inspect_llvm(kernel.signatures[0])
    return len(re.findall(r"call void @NRT_(?:incref|decref)", ir)), value


def test_borrowing_removes_the_reference_counts_of_an_inlined_helper():
    counted, v_counted = _nrt_calls(jit.KERNEL_OPTIONS)
    borrowed, v_borrowed = _nrt_calls(jit.BORROWING_OPTIONS)
    # the ordinary kernel keeps the pair around the helper's branch (numba #2350)
    assert counted > 0
    assert borrowed == 0
    assert v_counted == v_borrowed == 6.0


def test_a_borrowing_kernel_cannot_allocate():
    def allocate(n):
        a = np.empty(n)
        a[0] = 1.0
        return a[0]

    with pytest.raises(Exception, match="empty"):
        njit(**{**jit.BORROWING_OPTIONS, "cache": False})(allocate)(3)


def _holds_array(ty) -> bool:
    from numba.core import types

    if isinstance(ty, types.Array):
        return True
    if isinstance(ty, types.BaseTuple):
        return any(_holds_array(t) for t in ty.types)
    return False


def test_no_borrowing_kernel_returns_an_array():
    # an array a borrowing kernel hands back (a view of its argument, say) carries no
    # reference of its own: a counting caller would release it once too often. Run a short
    # scene of each path, then check the result types of every kernel compiled in this
    # process: all of them when the cache was cold (CI), the ones Python calls directly
    # when it was warm (a kernel loaded from the cache brings its callees' code, not their
    # signatures).
    from graflow.schemas import parse_scene
    from graflow.solver import run

    box = {"shapes": [{"kind": "box", "start": 0.0, "end": 0.5, "value": 0.1}]}
    grains = {"diameter": 1e-3, "rheology": {"kind": "mu_i", "mu1": 0.38, "mu2": 0.64}}
    for media, initial in (({"fluid": {"manning_n": 0.01}}, {"fluid_layer": {"thickness": box}}),
                           ({"grains": grains}, {"grain_layer": {"thickness": box}}),
                           ({"fluid": {}, "grains": grains},
                            {"mixture_layer": {"thickness": box,
                                               "solid_volume_fraction": {"background": 0.58}}})):
        run(parse_scene({"domain": {"length": 1.0, "cells": 20}, **media, "initial": initial,
                         "bed": {"kind": "constant", "inclination": 20.0},
                         "numerics": {"end_time": 0.01}}))
    compiled = [(name, k) for name, k in _kernels() if k.overloads]
    assert compiled
    wrong = [f"{name} -> {cres.signature.return_type}" for name, k in compiled
             if not k.targetoptions.get("_nrt", True)
             for cres in k.overloads.values() if _holds_array(cres.signature.return_type)]
    assert not wrong, wrong
