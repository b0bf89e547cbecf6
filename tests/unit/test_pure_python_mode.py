"""The kernels also run as plain Python (``NUMBA_DISABLE_JIT=1``), the way to trace a step
with prints or a debugger (docs/contributing.md): the compile-time selections
(``numba.extending.overload``) pick their implementation at run time there, and the bit casts
of graflow.physics.elementary have a numpy form. A short run of a pure-fluid, a pure-grain and
a two-phase scene gives the numbers of the compiled run (to 1e-12: the compiled code may fuse
or reorder a few floating-point operations)."""

import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from graflow.schemas import load_scene
from graflow.solver import run

SCENES = Path(__file__).resolve().parents[2] / "experiments" / "scenes"
FIELDS = ("fluid_layer_thickness", "grain_layer_thickness", "mixture_layer_thickness",
          "mixture_layer_solid_volume_fraction")

_SCRIPT = """
import json, sys
import numpy as np
from graflow.schemas import load_scene
from graflow.solver import run
scene = load_scene(sys.argv[1]).model_copy(deep=True)
{patch}
r = run(scene)
print(json.dumps({{k: np.nan_to_num(np.asarray(v, float)).tolist()
                  for k, v in r.fields.items() if k in {fields!r}}}))
"""


def _patched(scene):
    """The scene on 40 cells, to 50 ms (a few steps); PATCH is the same in the child."""
    d = scene.model_dump()
    d["domain"]["cells"] = 40
    d["numerics"].update(end_time=0.05, output_interval=None, output_times=None)
    d.pop("gauges", None)
    return type(scene).model_validate(d)


PATCH = ("d = scene.model_dump(); d['domain']['cells'] = 40; "
         "d['numerics'].update(end_time=0.05, output_interval=None, output_times=None); "
         "d.pop('gauges', None); scene = type(scene).model_validate(d)")


@pytest.mark.parametrize("name", ["dam_break_wet.yaml", "granular_dam_break.yaml",
                                  "saturated_column_dense.yaml"])
def test_pure_python_run_gives_the_compiled_numbers(name):
    path = SCENES / name
    compiled = run(_patched(load_scene(path)))
    assert compiled.steps >= 2  # a few steps of every stage (50 ms)
    env = {**os.environ, "NUMBA_DISABLE_JIT": "1"}
    out = subprocess.run([sys.executable, "-c", _SCRIPT.format(patch=PATCH, fields=FIELDS),
                          str(path)], capture_output=True, text=True, env=env, timeout=600)
    assert out.returncode == 0, out.stderr[-2000:]
    pure = json.loads(out.stdout.strip().splitlines()[-1])
    assert pure, "no field came back"
    for key, values in pure.items():
        ref = np.nan_to_num(np.asarray(compiled.fields[key], float))
        np.testing.assert_allclose(np.asarray(values), ref, rtol=1e-12, atol=1e-15,
                                   err_msg=key)
