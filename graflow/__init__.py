"""graflow: two-layer, two-phase depth-averaged simulation of grain–fluid mixture flows.

>>> import graflow
>>> graflow.__version__ == graflow._version.__version__
True

``graflow.simulate(scene)`` runs a scene (a :class:`graflow.schemas.Scene`, a mapping or a
scene file) and returns the CF-annotated :class:`xarray.Dataset` that ``graflow run`` writes;
``graflow.solver.run`` gives the raw arrays, ``graflow.io.gauge_dataset`` the station series.
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path
from typing import TYPE_CHECKING

from graflow._version import __version__

if TYPE_CHECKING:  # pragma: no cover
    import xarray as xr

    from graflow.result import RunResult
    from graflow.schemas import Scene

__all__ = ["SimulationFailed", "__version__", "simulate", "sweep"]


class SimulationFailed(RuntimeError):
    """A run blew up (NaN or negative thickness); ``dataset`` keeps every state up to the
    last good one and ``result.failure`` says where and when."""

    def __init__(self, result: "RunResult", dataset: "xr.Dataset"):
        super().__init__(result.failure.message if result.failure else "run failed")
        self.result = result
        self.dataset = dataset


def simulate(scene: "Scene | Mapping | str | Path", progress=None) -> "xr.Dataset":
    """Run ``scene`` and return its CF-annotated output dataset (without the gauges).

    Raises :class:`graflow.schemas.SceneError` for an invalid scene and
    :class:`SimulationFailed` when the run blows up.
    """
    from graflow.io import to_dataset
    from graflow.schemas import Scene, load_scene, parse_scene
    from graflow.solver import run

    if isinstance(scene, (str, Path)):
        scene = load_scene(scene)
    elif isinstance(scene, Mapping):
        scene = parse_scene(scene)
    elif not isinstance(scene, Scene):
        raise TypeError(f"scene must be a Scene, a mapping or a path, not {type(scene).__name__}")
    result = run(scene, progress=progress)
    dataset = to_dataset(result)
    if result.status == "failed":
        raise SimulationFailed(result, dataset)
    return dataset


from graflow import sweep  # noqa: E402 - the callable package: graflow.sweep(spec, output)
