"""Profile: where the two-phase kernels spend their time, by function (Linux ``perf``).

numba's machine code has no symbols that ``perf`` can see, so the child process writes a
``/tmp/perf-<pid>.map`` (the JIT symbol-map format perf reads) with the address of every
function in the libraries of ``advance_stack`` and of the kernels it calls as first-class
functions (``update_stack``, ``_stage``: graflow.numerics.mixture_stepper.time_loop), then advances the benchmark's saturated mixture
dam break (workflows/benchmark_paths.py, N = 1e4) for ``--seconds``; the parent runs it under
``perf record`` and reports each kernel's share of the samples taken inside numba code
(numba's ``NRT_incref``/``NRT_decref`` included: reference counts a kernel keeps). Needs
``perf`` (Debian: linux-perf) and a fresh compile: the numba cache is bypassed
(NUMBA_CACHE_DIR in a temporary directory), since functions loaded from the cache have no
addresses to map. Not a test and not a timing: shares only.

    python workflows/profile_two_phase.py [--case two_phase_saturated] [--cells 10000]
        [--seconds 20] [--out workflows/results/profile_two_phase.json]
"""

from __future__ import annotations

import argparse
import os
import re
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).parent))


KERNEL_MODULES = ("coupled_friction", "dilatancy", "mixture_stepper", "mixture_sources", "multilayer", "single_layer",
                  "reconstruction",
                  "boundary", "mixture", "friction")
LIBM = ("cbrt", "expm1", "exp", "log", "pow")  # libm calls made by the kernels


def _demangle(name: str) -> str:
    """``module.function`` from numba's Itanium-style name ``_ZN8graflow8numerics15mixture_
    sources14layer_frictionB3v48...`` (length-prefixed parts, up to the first ABI tag)."""
    parts, i = [], name.find("_ZN") + 3
    while 2 < i < len(name) and name[i].isdigit():
        j = i
        while name[j].isdigit():
            j += 1
        k = int(name[i:j])
        parts.append(name[j:j + k])
        i = j + k
    return ".".join(parts[-2:]) if len(parts) >= 2 else name[:60]


def _libm_name(symbol: str) -> str:
    """``exp`` of libm's ``exp@GLIBC_2.2.5``, ``__ieee754_exp_fma``, ``__exp_fma``."""
    name = symbol.split("@")[0].lstrip("_")
    name = name.removeprefix("ieee754_")
    return name.removesuffix("_fma").removesuffix("_avx2")


def child(case: str, cells: int, seconds: float) -> None:
    from benchmark_paths import scene_for
    from graflow.numerics import mixture_stepper as ms
    from graflow.two_phase import TwoPhaseStepper

    scene = scene_for(case, cells, 1e-3)
    path = TwoPhaseStepper(scene)

    loop = ms.time_loop(path.U, path.records)
    ms.bind_kernels(path.U, path.records)

    def advance(steps):
        return loop(path.U, *path.records, 0.0, 1e9, steps, 0, ms.update_stack, ms._stage)

    advance(1)  # compile
    addrs = []
    for kernel in (ms.advance_stack, ms.update_stack, ms._stage):
        lib = kernel.overloads[kernel.signatures[0]].library
        names = sorted(set(re.findall(r'define [^@]*@"?([^"( ]+)"?\(', lib.get_llvm_str())))
        addrs += [(a, n) for n in names if (a := lib.get_pointer_to_function(n))]
    # a function linked into several libraries has an address in each: the first is kept
    addrs = list({a: (a, n) for a, n in addrs}.values())
    # numba's reference counting lives in its runtime's library, not in the kernels': map it
    # too, so that a kernel that keeps reference counts shows them (graflow/jit.py)
    from numba.core.runtime import nrt

    addrs = sorted(addrs + [(a, n) for n in ("NRT_incref", "NRT_decref")
                            if (a := nrt.rtsys.library.get_pointer_to_function(n))])
    with open(f"/tmp/perf-{os.getpid()}.map", "w") as fh:
        for (a, n), (b, _) in zip(addrs, addrs[1:] + [(addrs[-1][0] + 65536, "")]):
            fh.write(f"{a:x} {b - a:x} {_demangle(n)}\n")
    t0 = time.perf_counter()
    while time.perf_counter() - t0 < seconds:
        advance(50)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--case", default="two_phase_saturated")
    parser.add_argument("--cells", type=int, default=10000)
    parser.add_argument("--seconds", type=float, default=20.0)
    parser.add_argument("--child", action="store_true", help=argparse.SUPPRESS)
    parser.add_argument("--out", type=Path,
                        default=Path(__file__).parent / "results" / "profile_two_phase.json")
    args = parser.parse_args()
    if args.child:
        child(args.case, args.cells, args.seconds)
        return
    perf = shutil.which("perf")
    if perf is None:
        sys.exit("profile_two_phase: 'perf' not found (Debian: apt-get install linux-perf)")
    with tempfile.TemporaryDirectory() as tmp:
        data = Path(tmp) / "perf.data"
        env = {**os.environ, "NUMBA_CACHE_DIR": tmp}
        subprocess.run([perf, "record", "-q", "-F", "2000", "-o", str(data), sys.executable,
                        __file__, "--child", "--case", args.case, "--cells", str(args.cells),
                        "--seconds", str(args.seconds)], check=True, env=env)
        report = subprocess.run([perf, "report", "-i", str(data), "--stdio", "--sort", "sym"],
                                capture_output=True, text=True, check=True).stdout
    shares = {}
    for line in report.splitlines():
        m = re.match(r"\s*([\d.]+)%\s+\[\.\]\s+(\S+)", line)
        if not m:
            continue
        symbol = m.group(2)
        if _libm_name(symbol) in LIBM:
            symbol = "libm." + _libm_name(symbol)  # exp@GLIBC and __ieee754_exp_fma as one
        if (symbol.split(".")[0] in KERNEL_MODULES or symbol.startswith("libm.")
                or symbol.startswith("NRT_")):
            shares[symbol] = shares.get(symbol, 0.0) + float(m.group(1))
    total = sum(shares.values())
    rows = sorted(((k, 100.0 * v / total) for k, v in shares.items()), key=lambda kv: -kv[1])
    for name, share in rows:
        print(f"{share:6.1f} %  {name}")
    from graflow.campaign.files import write_json

    write_json(args.out, {"case": args.case, "cells": args.cells, "seconds": args.seconds,
                          "definition": "share of perf samples inside the kernels (numba code "
                                        "and the libm calls it makes), percent",
                          "shares_percent": dict(rows)})
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
