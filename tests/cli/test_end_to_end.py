"""End to end with the real solver: `graflow run` on the shipped scenes, the file against
`graflow.simulate`, CF compliance of a real output, the numba cache, a failing run."""

import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import xarray as xr
import yaml
from typer.testing import CliRunner

import graflow
from graflow.cli import app
from graflow.io import open_run

SCENES = Path(__file__).resolve().parents[2] / "experiments" / "scenes"
runner = CliRunner()


@pytest.mark.parametrize("name", ["dam_break_wet", "granular_dam_break", "chute_with_runout"])
def test_run_file_equals_simulate(tmp_path, name):
    out = tmp_path / f"{name}.nc"
    res = runner.invoke(app, ["run", str(SCENES / f"{name}.yaml"), "--output", str(out), "-q"])
    assert res.exit_code == 0, res.output
    ds, gauges = open_run(out)
    mem = graflow.simulate(SCENES / f"{name}.yaml")
    for var in mem.data_vars:
        np.testing.assert_array_equal(ds[var].values, mem[var].values, err_msg=var)
    np.testing.assert_array_equal(ds["time"].values, mem["time"].values)
    assert ds.attrs["graflow_scene"] == mem.attrs["graflow_scene"]
    assert ds.attrs["graflow_status"] == "completed"
    if "gauges" in yaml.safe_load((SCENES / f"{name}.yaml").read_text()):
        assert gauges is not None and gauges.sizes["station"] >= 1


def test_real_output_passes_cf_checker(tmp_path):
    from compliance_checker.runner import CheckSuite, ComplianceChecker

    out = tmp_path / "stoker.nc"
    res = runner.invoke(app, ["run", str(SCENES / "dam_break_wet.yaml"), "-o", str(out), "-q"])
    assert res.exit_code == 0, res.output
    CheckSuite.load_all_available_checkers()
    report = tmp_path / "report.json"
    _, errors = ComplianceChecker.run_checker(str(out), ["cf:1.11"], 0, "normal",
                                             output_filename=str(report), output_format="json")
    assert not errors, report.read_text()  # the checker itself ran without an exception
    # and found no error: every high-priority check scores full marks (the CLI's "errors")
    import json

    result = next(iter(json.loads(report.read_text()).values()))
    failed = [c["name"] for c in result["high_priorities"] if c["value"][0] < c["value"][1]]
    assert failed == [], failed


def test_failing_run_exits_3_and_keeps_good_states(tmp_path):
    scene = yaml.safe_load((SCENES / "dam_break_wet.yaml").read_text())
    scene["initial"]["fluid_layer"] = {  # torn apart by opposite velocities, Courant 1
        "thickness": {"shapes": [{"kind": "box", "start": -0.2, "end": 0.2, "value": 0.05}]},
        "velocity": {"shapes": [{"kind": "box", "start": -1, "end": 0, "value": -8.0},
                                {"kind": "box", "start": 0, "end": 1, "value": 8.0}]}}
    scene["numerics"].update(courant=1.0, limiter_theta=2.0, output_interval=0.002,
                             max_step_halvings=0)
    path = tmp_path / "bad.yaml"
    path.write_text(yaml.safe_dump(scene))
    out = tmp_path / "bad.nc"
    res = runner.invoke(app, ["run", str(path), "-o", str(out), "-q"])
    assert res.exit_code == 3
    assert "fluid_layer_thickness" in res.output and "cell" in res.output
    ds, _ = open_run(out)
    assert ds.attrs["graflow_status"] == "failed"
    assert np.isfinite(ds["fluid_layer_thickness"].values).all()
    assert ds["fluid_layer_thickness"].values.min() >= 0


def test_second_process_uses_the_numba_cache(tmp_path):
    # after one run the kernels' cache index files exist beside their sources, and a new
    # process loads them instead of compiling (numba's stats: no new compilation)
    graflow.simulate(SCENES / "dam_break_wet.yaml")
    cache = Path(graflow.__file__).parent / "numerics" / "__pycache__"
    assert any(p.name.startswith("stepper.advance") for p in cache.glob("*.nbi"))
    code = ("import graflow, graflow.numerics.stepper as s; "
            f"graflow.simulate({str(SCENES / 'dam_break_wet.yaml')!r}); "
            "print(len(s.advance.stats.cache_hits), len(s.advance.stats.cache_misses))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True).stdout.split()
    assert int(out[0]) >= 1 and int(out[1]) == 0, out


def test_outputs_reopen_with_plain_xarray(tmp_path):
    out = tmp_path / "g.nc"
    runner.invoke(app, ["run", str(SCENES / "granular_dam_break.yaml"), "-o", str(out), "-q"])
    with xr.open_dataset(out, decode_times=False) as ds:
        assert ds["grain_layer_thickness"].attrs["units"] == "m"
        assert "Conventions" in ds.attrs
