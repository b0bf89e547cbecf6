"""RunResult -> CF-annotated xarray Datasets (pure: no I/O, no encoding choices).

Attributes come from :data:`graflow.variables.VARIABLES` only; encodings (dtype,
compression, fill values) live in :mod:`graflow.io.netcdf`, but for the CF ``coordinates``
attribute of each root variable (the table's ``coordinates``), which is kept in the
variable's ``encoding`` as xarray keeps it when it reads a file.  The variables named there
(the bed's and the surfaces' horizontal positions, the bed elevation) are coordinates of the
root dataset, as they are when xarray reads the file back.  The root's global attributes
describe the geometry (``graflow_geometry``, ``graflow_x_coordinate``, the bed) and name the
gauge group when there are gauges.  Any subset of the table's
(time, x) variables may be present (the layers a run has, the mixture diagnostics, the
int8 ``flow_regime`` flag); layer tops are stacked from the bed per
:data:`graflow.variables.LAYERS` (mixture, grains, fluid).

Absent layers: a variable with ``missing_where_thin`` in the table (the solid and fluid
fractions of the layers) is NaN wherever its layer is not thicker than the scene's h_min
(the solver's raw arrays keep numbers there); the mixture's phase volumes h^m φ^s and
h^m φ^f, films included, are derived from the raw arrays, before that masking.
"""

from __future__ import annotations

from datetime import datetime, timezone

import numpy as np
import xarray as xr

from graflow._version import __version__
from graflow.result import RunResult
from graflow.variables import (
    AUXILIARY_COORDINATES,
    GAUGE_DIMS,
    LAYERS,
    STATIC,
    TX,
    VARIABLES,
)

#: the NetCDF group of the gauge (station) time series
GAUGE_GROUP = "gauges"

CONVENTIONS = "CF-1.11"
REFERENCES = (
    "two-layer two-phase depth-averaged model with dilatancy; see graflow docs/model.md"
)


def surface_in_horizontal_frame(
    X: np.ndarray, Z: np.ndarray, zeta: np.ndarray, H: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """Point at height ``H`` above the bed along the upward normal (sin ζ, cos ζ).

    ``X``, ``Z``, ``zeta`` are bed arrays over x; ``H`` broadcasts against them (e.g. of
    shape (time, x)).  Returns ``(X + H sin ζ, Z + H cos ζ)``.
    """
    H = np.asarray(H, dtype=float)
    return X + H * np.sin(zeta), Z + H * np.cos(zeta)


def _var(name: str, data, dims: tuple[str, ...] | None = None) -> xr.Variable:
    """The variable ``name`` of the table; on its own dims (the root group) with its CF
    ``coordinates`` in its encoding, on other ``dims`` (the gauges) without."""
    spec = VARIABLES[name]
    values = np.array(data, dtype=spec.dtype)  # a copy, in the table's dtype
    # fastpath: values is an array already (without it xarray looks for dask arrays, and
    # imports dask.array to do so: 0.4 s of a run, graflow.io.writer)
    var = xr.Variable(dims or spec.dims, values, attrs=spec.cf_attrs(), fastpath=True)
    if spec.coordinates and dims is None:
        var.encoding["coordinates"] = spec.coordinates
    return var


def _check_field(name: str, shape: tuple[int, ...], array: np.ndarray, where: str) -> None:
    if name not in VARIABLES or VARIABLES[name].dims != TX:
        raise ValueError(f"{where} has {name!r}, which is not a (time, x) variable "
                         "of graflow.variables.VARIABLES")
    if np.shape(array) != shape:
        raise ValueError(f"{where}[{name!r}] has shape {np.shape(array)}, expected {shape}")
    flags = dict(VARIABLES[name].attrs).get("flag_values")
    if flags is not None:  # a flag variable: every value must be one of its flag values
        values = np.asarray(array)
        bad = ~np.isin(values, flags)
        if bad.any():
            raise ValueError(f"{where}[{name!r}] has {values[bad].flat[0]!r}, which is not "
                             f"one of its flag values {np.asarray(flags).tolist()}")


def h_min_of(result: RunResult) -> float:
    """The scene's h_min (0 for a scene without numerics: then only layers of zero
    thickness count as absent)."""
    return float(getattr(getattr(result.scene, "numerics", None), "h_min", 0.0))


MIXTURE_GRAINS = "mixture_layer_grain_equivalent_thickness"
MIXTURE_FLUID = "mixture_layer_fluid_equivalent_thickness"


def output_fields(fields: dict[str, np.ndarray], h_min: float) -> dict[str, np.ndarray]:
    """The solver's raw fields as written: the mixture's phase volumes added (where its
    thickness and solid fraction are given, and they are not there yet), then every
    ``missing_where_thin`` variable NaN where its layer's thickness is ≤ h_min (a variable
    whose thickness is not among ``fields`` is kept as it is)."""
    out = dict(fields)
    hm = fields.get("mixture_layer_thickness")
    phi = fields.get("mixture_layer_solid_volume_fraction")
    if hm is not None and phi is not None:
        hm, phi = np.asarray(hm, dtype=float), np.asarray(phi, dtype=float)
        out.setdefault(MIXTURE_GRAINS, hm * phi)  # what volume sums computed before
        out.setdefault(MIXTURE_FLUID, hm * (1.0 - phi))
    for name, array in fields.items():
        thickness = VARIABLES[name].missing_where_thin if name in VARIABLES else ""
        if thickness and thickness in fields:
            h = np.asarray(fields[thickness], dtype=float)
            out[name] = np.where(h > h_min, np.asarray(array, dtype=float), np.nan)
    return out


def _scheme_attrs(scene) -> dict[str, object]:
    """The scheme the run used, 'auto' resolved by path: ``graflow_time_integrator``,
    ``graflow_courant``, ``graflow_limiter_theta``, and ``graflow_auto_settings`` (which of
    them the scene left 'auto'; '' for none). Empty for a scene without numerics (a
    synthetic result)."""
    from graflow.binding import auto_settings, scheme

    try:
        used, auto = scheme(scene), auto_settings(scene)
    except AttributeError:
        return {}
    return {"graflow_time_integrator": str(used["time_integrator"]),
            "graflow_courant": float(used["courant"]),
            "graflow_limiter_theta": float(used["limiter_theta"]),
            "graflow_auto_settings": ", ".join(auto)}


X_MEANING = {"cartesian": "distance along the bed",
             "axisymmetric": "radius r: distance from the axis along the level bed"}
GEOMETRY_COMMENT = {
    "cartesian": "plane flow per unit width over a bed in the vertical (X, Z) plane; x is "
                 "the distance along the bed",
    "axisymmetric": "radially spreading flow around a vertical axis at x = 0 on a level "
                    "bed; x is the radius r",
}


def geometry_of(scene) -> str:
    """``cartesian`` or ``axisymmetric``: the scene's domain geometry (``cartesian`` for a
    scene without a domain)."""
    return str(getattr(getattr(scene, "domain", None), "geometry", "cartesian"))


def _geometry_attrs(result: RunResult) -> dict[str, object]:
    """Global attributes that describe the geometry: kind, meaning of x, the bed."""
    geometry = geometry_of(result.scene)
    zeta = np.degrees(np.asarray(result.bed_inclination, dtype=float))
    attrs: dict[str, object] = {
        "graflow_geometry": geometry,
        "graflow_geometry_comment": GEOMETRY_COMMENT.get(geometry, geometry),
        "graflow_x_coordinate": X_MEANING.get(geometry, "distance along the bed"),
    }
    bed = getattr(result.scene, "bed", None)
    if bed is not None and getattr(bed, "kind", None):
        attrs["graflow_bed_kind"] = str(bed.kind)
    if zeta.size:
        attrs["graflow_bed_inclination_min_deg"] = float(np.min(zeta))
        attrs["graflow_bed_inclination_max_deg"] = float(np.max(zeta))
    return attrs


def _gauge_attrs(result: RunResult) -> dict[str, object]:
    """Root attributes that lead to the gauge group (none without gauges)."""
    if not result.gauge_names:
        return {}
    return {"graflow_gauge_group": GAUGE_GROUP,
            "graflow_gauge_stations": ", ".join(str(n) for n in result.gauge_names)}


def _global_attrs(result: RunResult) -> dict[str, object]:
    scene = result.scene
    attrs: dict[str, object] = {"Conventions": CONVENTIONS, "title": str(scene.title)}
    institution = getattr(scene, "institution", None)
    if institution:
        attrs["institution"] = str(institution)
    stamp = datetime.now(timezone.utc).isoformat(timespec="seconds")
    attrs |= {
        "source": f"graflow {__version__}",
        "history": f"{stamp} graflow run",
        "references": REFERENCES,
        "graflow_version": __version__,
        "graflow_scene": scene.to_json(),
        "graflow_paths": ",".join(result.paths),
        "graflow_status": result.status,
        "graflow_steps": int(result.steps),
        "graflow_wall_time_s": float(result.wall_time),
    }
    attrs |= _geometry_attrs(result) | _gauge_attrs(result)
    attrs |= _scheme_attrs(scene)
    if result.status == "failed":
        attrs["graflow_failure"] = (
            result.failure.message if result.failure is not None else "run failed"
        )
    return attrs


def layer_tops(fields: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
    """Height above the bed of the top of each present layer, stacked per :data:`LAYERS`.

    Keys are layer names; absent layers (thickness not in ``fields``) are skipped.
    """
    tops: dict[str, np.ndarray] = {}
    height = None
    for layer in LAYERS:
        if layer.thickness not in fields:
            continue
        h = np.asarray(fields[layer.thickness], dtype=float)
        height = h if height is None else height + h
        tops[layer.name] = height
    return tops


def to_dataset(result: RunResult) -> xr.Dataset:
    """The main (root-group) dataset: coordinates, bed geometry, fields, derived surfaces."""
    shape = (len(result.times), len(result.x))
    for name, array in result.fields.items():
        _check_field(name, shape, array, "RunResult.fields")
    static = {n: np.asarray(getattr(result, n), dtype=float) for n in STATIC}
    for name, array in static.items():
        if array.shape != shape[1:]:
            raise ValueError(f"RunResult.{name} has shape {array.shape}, expected {shape[1:]}")

    data_vars: dict[str, xr.Variable] = {n: _var(n, a) for n, a in static.items()}
    fields = output_fields(result.fields, h_min_of(result))
    for name in VARIABLES:  # table order
        if name in fields:
            data_vars[name] = _var(name, fields[name])

    X, Z, zeta = (static[n] for n in
                  ("bed_horizontal_position", "bed_elevation", "bed_inclination"))
    tops = layer_tops(result.fields)
    free = list(tops.values())[-1] if tops else np.zeros(shape)  # top of the stack
    surfaces = {"free_surface": free} | {f"{n}_top": h for n, h in tops.items()}
    for prefix, H in surfaces.items():
        Xs, Zs = surface_in_horizontal_frame(X, Z, zeta, H)
        data_vars[f"{prefix}_horizontal_position"] = _var(f"{prefix}_horizontal_position", Xs)
        data_vars[f"{prefix}_elevation"] = _var(f"{prefix}_elevation", Zs)

    x = _var("x", result.x)
    geometry = geometry_of(result.scene)
    if geometry == "axisymmetric":  # x is the radius
        x.attrs["long_name"] = X_MEANING[geometry]
    coords = {"x": x, "time": _var("time", result.times)}
    coords |= {n: data_vars.pop(n) for n in AUXILIARY_COORDINATES if n in data_vars}
    return xr.Dataset(data_vars, coords=coords, attrs=_global_attrs(result))


def gauge_dataset(result: RunResult) -> xr.Dataset | None:
    """The gauges group (CF timeSeries, orthogonal multidimensional), or None without gauges."""
    if not result.gauge_names:
        return None
    shape = (len(result.gauge_names), len(result.gauge_times))
    if np.shape(result.gauge_x) != shape[:1]:
        raise ValueError(f"RunResult.gauge_x has shape {np.shape(result.gauge_x)}, "
                         f"expected {shape[:1]}")
    data_vars = {}
    for name, array in result.gauge_fields.items():
        if name in VARIABLES:
            _check_field(name, shape, array, "RunResult.gauge_fields")
    fields = output_fields(result.gauge_fields, h_min_of(result))
    for name in VARIABLES:
        if name in fields:
            array = fields[name]
            # the CF `coordinates` attribute ("station_x station_name") is encoding:
            # graflow.io.netcdf writes it
            data_vars[name] = _var(name, array, GAUGE_DIMS)
    unknown = set(result.gauge_fields) - set(data_vars)
    if unknown:
        raise ValueError(f"RunResult.gauge_fields has unknown variables {sorted(unknown)}")
    coords = {
        "station_name": _var("station_name", [str(n) for n in result.gauge_names]),
        "station_x": _var("station_x", result.gauge_x),
        "gauge_time": _var("gauge_time", result.gauge_times),
    }
    attrs = {"featureType": "timeSeries", "title": f"{result.scene.title}: gauges"}
    return xr.Dataset(data_vars, coords=coords, attrs=attrs)


def to_datasets(result: RunResult) -> tuple[xr.Dataset, xr.Dataset | None]:
    """``(to_dataset(result), gauge_dataset(result))``."""
    return to_dataset(result), gauge_dataset(result)
