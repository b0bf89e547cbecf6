"""NetCDF-4 writing and reading; every encoding choice of graflow's files lives here.

Files are written atomically: to a temporary file in the target directory, then
``os.replace``; the temporary file is removed on any error.
"""

from __future__ import annotations

import contextlib
import os
import tempfile
from collections.abc import Iterator
from pathlib import Path

import netCDF4
import numpy as np
import xarray as xr

from graflow.variables import FILL_VALUE, VARIABLES

ENGINE = "netcdf4"
FORMAT = "NETCDF4"
GAUGE_GROUP = "gauges"
COMPLEVEL = 4


def _umask() -> int:
    mask = os.umask(0o022)
    os.umask(mask)
    return mask


@contextlib.contextmanager
def atomic_path(path: str | os.PathLike) -> Iterator[Path]:
    """Yield a temporary path next to ``path``; on success move it onto ``path``.

    The temporary name keeps ``path``'s suffix (writers that pick a format by extension
    still work).  On any exception the temporary file is removed and the target is left
    untouched.  Raises :class:`FileNotFoundError` if the parent directory is missing.
    """
    target = Path(path)
    parent = target.parent
    if not parent.is_dir():
        raise FileNotFoundError(f"output directory {str(parent)!r} does not exist")
    fd, tmp_name = tempfile.mkstemp(prefix=f".{target.name}.", suffix=f".tmp{target.suffix}",
                                    dir=parent)
    os.close(fd)
    tmp = Path(tmp_name)
    os.chmod(tmp, 0o666 & ~_umask())  # mkstemp makes 0600; give the usual file mode
    try:
        yield tmp
        os.replace(tmp, target)
    except BaseException:
        with contextlib.suppress(FileNotFoundError):
            tmp.unlink()
        raise


# xarray writes the CF ``coordinates`` attribute itself, listing the non-index coordinates
# whose dims a data variable spans (gauges: "station_name station_x").
def _encoding(ds: xr.Dataset) -> dict[str, dict[str, object]]:
    enc: dict[str, dict[str, object]] = {}
    for name, var in ds.variables.items():
        spec = VARIABLES.get(str(name))
        # missing data only where the table allows it (the fractions of absent layers: NaN
        # in memory, FILL_VALUE on disk, NaN again when read); no _FillValue elsewhere
        missing = spec is not None and bool(spec.missing_where_thin)
        e: dict[str, object] = {"_FillValue": FILL_VALUE if missing else None}
        if np.issubdtype(var.dtype, np.floating):
            e["dtype"] = "float64"  # never downcast
        elif np.issubdtype(var.dtype, np.integer):  # flags keep their (table) dtype
            e["dtype"] = var.dtype
        if name in ds.data_vars or (name not in ds.dims and var.dtype.kind != "U"):
            # data and auxiliary coordinates (X, Z, the surfaces' X), not strings
            e |= {"zlib": True, "complevel": COMPLEVEL, "shuffle": True}
        enc[str(name)] = e
    return enc


def _to_netcdf(ds: xr.Dataset, path: Path, mode: str, group: str | None) -> None:
    ds.to_netcdf(path, mode=mode, format=FORMAT, engine=ENGINE, group=group,
                 encoding=_encoding(ds))


def write_netcdf(
    path: str | os.PathLike, ds: xr.Dataset, gauges: xr.Dataset | None = None
) -> Path:
    """Write ``ds`` (root group) and ``gauges`` (group ``gauges``) atomically to ``path``."""
    target = Path(path)
    with atomic_path(target) as tmp:
        _to_netcdf(ds, tmp, "w", None)
        if gauges is not None:
            _to_netcdf(gauges, tmp, "a", GAUGE_GROUP)
    return target


def _load(path: Path, group: str | None) -> xr.Dataset:
    with xr.open_dataset(path, engine=ENGINE, group=group, decode_times=False,
                         decode_timedelta=False) as ds:
        return ds.load()


def open_run(path: str | os.PathLike) -> tuple[xr.Dataset, xr.Dataset | None]:
    """Read a graflow file fully into memory: ``(main, gauges or None)``; the file is closed.

    Raises :class:`FileNotFoundError` for a missing file and :class:`OSError` for one
    that is not a readable NetCDF file.
    """
    source = Path(path)
    if not source.is_file():
        raise FileNotFoundError(f"no such file: {str(source)!r}")
    try:
        with netCDF4.Dataset(source, "r") as nc:
            has_gauges = GAUGE_GROUP in nc.groups
    except OSError as exc:
        raise OSError(f"cannot read {str(source)!r} as NetCDF: {exc}") from exc
    main = _load(source, None)
    gauges = _load(source, GAUGE_GROUP) if has_gauges else None
    return main, gauges
