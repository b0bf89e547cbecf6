"""NetCDF writing and reading; every encoding choice of graflow's files lives here.

Two ways to write:

* :func:`write_netcdf` writes a whole file atomically: to a temporary file in the target
  directory (``.NAME.PID.XXXX.tmpSUFFIX``), then ``os.replace``; the temporary file is
  removed on any error.  ``graflow.simulate(...).to_netcdf``-style writes and the final
  file of ``graflow run`` go this way: NetCDF-4, compressed, the gauges as a group;
  graflow's datasets with netCDF4 directly (:mod:`graflow.io.writer`, the file xarray
  would write), any other with xarray.
* :class:`RunFile` is the working file of ``graflow run``, appended as the run goes: NetCDF
  classic (64-bit offset) with an unlimited ``time`` dimension, one record per output time,
  synced and fsync'd after each.  A classic file commits a record by the record count in
  its header, written after the record's data, so a process killed at any moment leaves a
  file that opens and holds exactly the committed output times (an HDF5 file killed during
  an append can be unreadable or hold ragged variables).  Besides the output variables it
  holds what a resumed run needs: the stepper's full state at every output time
  (``restart_*``), the raw gauge series and, optionally, wall-clock checkpoints between
  output times (``checkpoint_*``).  Its global attribute ``graflow_run_status``
  (``running``, ``interrupted`` or ``failed``) is padded to a fixed width so that it is
  rewritten in place.  When the run ends the final file replaces it.
"""

from __future__ import annotations

import contextlib
import os
import tempfile
from collections.abc import Iterator
from dataclasses import dataclass, field
from pathlib import Path

import netCDF4
import numpy as np
import xarray as xr

try:
    import fcntl
except ImportError:  # pragma: no cover - not POSIX: no lock
    fcntl = None  # type: ignore[assignment]

from graflow.io import writer
from graflow.io.cf import GAUGE_GROUP
from graflow.variables import FILL_VALUE, VARIABLES

ENGINE = "netcdf4"
FORMAT = "NETCDF4"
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
    fd, tmp_name = tempfile.mkstemp(prefix=f".{target.name}.{os.getpid()}.",
                                    suffix=f".tmp{target.suffix}", dir=parent)
    os.close(fd)
    tmp = Path(tmp_name)
    LIVE_TEMPS.add(tmp)
    try:
        os.chmod(tmp, 0o666 & ~_umask())  # mkstemp makes 0600; give the usual file mode
        yield tmp
        os.replace(tmp, target)
    except BaseException:
        with contextlib.suppress(FileNotFoundError):
            tmp.unlink()
        raise
    finally:
        LIVE_TEMPS.discard(tmp)


#: The temporary files of :func:`atomic_path` being written by this process (a signal
#: that abandons a write removes them).
LIVE_TEMPS: set[Path] = set()


def _pid_alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True


def remove_stale_temps(path: str | os.PathLike) -> list[Path]:
    """Remove the temporary files of earlier writes of ``path`` whose process is gone (a
    write killed by SIGKILL leaves ``.NAME.PID.XXXX.tmpSUFFIX``); returns those removed."""
    target = Path(path)
    prefix = f".{target.name}."
    removed = []
    for tmp in target.parent.glob(f"{glob_escape(prefix)}*.tmp{glob_escape(target.suffix)}"):
        pid = tmp.name[len(prefix):].split(".", 1)[0]
        if pid.isdigit() and (int(pid) == os.getpid() or _pid_alive(int(pid))):
            continue
        with contextlib.suppress(FileNotFoundError):
            tmp.unlink()
            removed.append(tmp)
    return removed


def glob_escape(text: str) -> str:
    return "".join(f"[{c}]" if c in "*?[" else c for c in text)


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
    """Write ``ds`` into ``path`` (``mode`` "w": a new file, "a": add ``group``): with
    netCDF4 directly where :func:`graflow.io.writer.writable` (graflow's datasets; the file
    xarray writes, without its imports of dask), else with xarray."""
    encoding = _encoding(ds)
    if writer.writable(ds, encoding):
        with netCDF4.Dataset(path, mode, format=FORMAT) as nc:
            writer.write_group(nc.createGroup(group) if group else nc, ds, encoding)
    else:
        ds.to_netcdf(path, mode=mode, format=FORMAT, engine=ENGINE, group=group,
                     encoding=encoding)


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
    # graflow's time units (``s Since ...``, graflow.variables.TIME_UNITS) are not decoded
    # by a default open either; decode_times=False also reads the files of earlier graflow
    # versions (``s since ...``) as float seconds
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


# --- the working file of a run ----------------------------------------------------------------

WORKING_FORMAT = "NETCDF3_64BIT_OFFSET"
RUN_STATUS = "graflow_run_status"
#: ``graflow_run_status`` of a working file (a run that has not ended well, or not ended)
INCOMPLETE = ("running", "interrupted", "failed")
_STATUS_WIDTH = max(len(s) for s in INCOMPLETE)
#: global attributes of the final file that a working file does not have (they are known
#: only when the run ends)
_FINAL_ONLY = ("graflow_status", "graflow_steps", "graflow_wall_time_s", "graflow_failure")
_TIME_X = ("time", "x")


@dataclass(frozen=True)
class RunFileInfo:
    """What a graflow file says about its run (:func:`inspect_run`)."""

    path: Path
    status: str  # graflow_run_status: running, interrupted, failed (working files),
    #              completed, blew_up (final files; files of older graflow: from graflow_status)
    scene_json: str = field(repr=False)
    times: int  # output times held
    last_time: float  # the last of them [s] (nan: none)
    planned_times: int  # output times of the whole run (0: not recorded)

    @property
    def incomplete(self) -> bool:
        return self.status in INCOMPLETE

    def summary(self) -> str:
        held = f"{self.times} of {self.planned_times}" if self.planned_times else f"{self.times}"
        upto = f", t \u2264 {self.last_time:.6g} s" if self.times else ""
        return f"status {self.status}, {held} output times{upto}"


def inspect_run(path: str | os.PathLike) -> RunFileInfo | None:
    """The run status of the graflow file ``path``; None for a file that is not a graflow
    output file.  Raises :class:`OSError` for a file that is not readable as NetCDF."""
    source = Path(path)
    try:
        with netCDF4.Dataset(source, "r") as nc:
            attrs = set(nc.ncattrs())
            if "graflow_scene" not in attrs or "time" not in nc.variables:
                return None
            status = str(nc.getncattr(RUN_STATUS)).strip() if RUN_STATUS in attrs else (
                "completed" if nc.getncattr("graflow_status") == "completed" else "blew_up")
            time = nc.variables["time"]
            n = len(time)
            last = float(time[n - 1]) if n else float("nan")
            planned = int(nc.getncattr("graflow_output_times")) if (
                "graflow_output_times" in attrs) else 0
            return RunFileInfo(source, status, str(nc.getncattr("graflow_scene")), n, last,
                               planned)
    except OSError as exc:
        raise OSError(f"cannot read {str(source)!r} as NetCDF: {exc}") from exc


def mark_status(path: str | os.PathLike, status: str) -> bool:
    """Set ``graflow_run_status`` of the closed working file ``path``; False if it could
    not be set (the file keeps its committed records either way)."""
    try:
        RunFile(Path(path), netCDF4.Dataset(path, "a")).close(status)
    except (OSError, RuntimeError, ValueError):
        return False
    return True


class RunFile:
    """The working file of a run (see the module docstring): create it with the dataset of
    t = 0 (:meth:`create`) or reopen one to resume it (:meth:`reopen`), then
    :meth:`append` each output time, :meth:`checkpoint` between them, :meth:`close`
    with its final status."""

    def __init__(self, path: Path, nc: netCDF4.Dataset):
        self.path = path
        self.nc = nc
        self._fd = os.open(path, os.O_RDONLY)  # fsync flushes the file through any descriptor
        try:  # one writer at a time (the lock goes with the process, SIGKILL included)
            if fcntl is not None:
                fcntl.flock(self._fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            os.close(self._fd)
            nc.close()
            raise BlockingIOError(f"{str(path)!r} is being written by another process "
                                  "(a graflow run still running)") from None
        self._closed = False
        self._records = len(nc.dimensions["time"])

    # -- creating --------------------------------------------------------------------------

    @classmethod
    def create(cls, path: str | os.PathLike, ds0: xr.Dataset, rows: int, cells: int,
               gauge_shape: tuple[int, int], planned_times: int) -> RunFile:
        """A new working file at ``path`` holding ``ds0`` (the dataset of the first output
        time); the stepper state has ``rows`` × ``cells`` values, the raw gauge series
        ``rows`` × ``gauge_shape`` (stations, gauge times)."""
        target = Path(path)
        nc = netCDF4.Dataset(target, "w", format=WORKING_FORMAT)
        try:
            nc.set_fill_off()
            nc.createDimension("time", None)
            nc.createDimension("x", ds0.sizes["x"])
            nc.createDimension("restart_row", rows)
            nc.createDimension("restart_cell", cells)
            nc.createDimension("checkpoint_slot", 2)
            stations, gauge_times = gauge_shape
            if stations:
                nc.createDimension("station", stations)
                nc.createDimension("gauge_time", gauge_times)
            for name, var in ds0.variables.items():
                spec = VARIABLES.get(str(name))
                missing = spec is not None and bool(spec.missing_where_thin)
                dtype = "i1" if var.dtype == np.int8 else "f8"
                v = nc.createVariable(str(name), dtype, var.dims,
                                      fill_value=FILL_VALUE if missing else False)
                v.setncatts({k: val for k, val in var.attrs.items()})
                if var.encoding.get("coordinates"):  # the CF auxiliary coordinates, as
                    v.setncattr("coordinates", var.encoding["coordinates"])  # finally
                if "time" not in var.dims:
                    v[:] = var.values
            _restart_variables(nc, bool(stations))
            attrs = {k: v for k, v in ds0.attrs.items() if k not in _FINAL_ONLY}
            attrs[RUN_STATUS] = "running".ljust(_STATUS_WIDTH)
            attrs["graflow_output_times"] = int(planned_times)
            nc.setncatts(attrs)
            nc.variables["checkpoint_valid"][...] = -1
            nc.sync()
        except BaseException:
            nc.close()
            with contextlib.suppress(FileNotFoundError):
                target.unlink()
            raise
        return cls(target, nc)

    @classmethod
    def reopen(cls, path: str | os.PathLike) -> RunFile:
        """An existing working file, opened to append to it (a resumed run)."""
        target = Path(path)
        nc = netCDF4.Dataset(target, "a")
        nc.set_fill_off()
        run_file = cls(target, nc)
        run_file.set_status("running")
        return run_file

    # -- writing ---------------------------------------------------------------------------

    @property
    def records(self) -> int:
        """Output times committed (also after :meth:`close`)."""
        return self._records

    def _commit(self) -> None:
        self.nc.sync()
        os.fsync(self._fd)

    def _write_gauges(self, rec) -> None:
        if "restart_gauge_state" not in self.nc.variables or rec.gauge_count == 0:
            return
        # every sample up to the record's count (the values written before are the same)
        self.nc.variables["restart_gauge_state"][:, :, : rec.gauge_count] = \
            rec.gauge_state[:, :, : rec.gauge_count]

    def append(self, ds1: xr.Dataset, rec) -> None:
        """Append the output time of ``rec`` (an :class:`graflow.controller.OutputRecord`)
        with its output variables ``ds1`` (a dataset of that one time); committed when this
        returns."""
        k = rec.index
        nc = self.nc
        if k != self.records:
            raise ValueError(f"record {k} appended to {self.path} holding {self.records}")
        self._write_gauges(rec)
        given = ds1.variables
        for name, var in nc.variables.items():
            if var.dimensions[:1] != ("time",) or name.startswith("restart_") or name == "time":
                continue
            values = given[name].values[0]
            if "_FillValue" in var.ncattrs():
                values = np.where(np.isnan(values), FILL_VALUE, values)
            var[k, ...] = values
        nc.variables["restart_state"][k] = rec.state
        nc.variables["restart_steps"][k] = float(rec.steps)
        nc.variables["restart_wall_time"][k] = float(rec.wall_time)
        nc.variables["restart_gauge_count"][k] = int(rec.gauge_count)
        nc.variables["time"][k] = float(rec.time)  # the record is committed by the sync
        self._commit()
        self._records = k + 1

    def checkpoint(self, rec) -> None:
        """Save the state of ``rec`` (a checkpoint between output times) in the slot not
        in use, then mark that slot valid: a kill at any moment leaves one valid slot."""
        nc = self.nc
        current = int(nc.variables["checkpoint_valid"][...])
        slot = 0 if current != 0 else 1
        self._write_gauges(rec)
        nc.variables["checkpoint_state"][slot] = rec.state
        nc.variables["checkpoint_time"][slot] = float(rec.time)
        nc.variables["checkpoint_steps"][slot] = float(rec.steps)
        nc.variables["checkpoint_wall_time"][slot] = float(rec.wall_time)
        nc.variables["checkpoint_gauge_count"][slot] = int(rec.gauge_count)
        self._commit()
        nc.variables["checkpoint_valid"][...] = slot
        self._commit()

    def set_status(self, status: str) -> None:
        """Rewrite ``graflow_run_status`` in place (one of :data:`INCOMPLETE`)."""
        if status not in INCOMPLETE:
            raise ValueError(f"status {status!r}: expected one of {INCOMPLETE}")
        self.nc.setncattr(RUN_STATUS, status.ljust(_STATUS_WIDTH))
        self._commit()

    def close(self, status: str | None = None) -> None:
        """Close the file, first setting its status (if given)."""
        if self._closed:
            return
        try:
            if status is not None:
                self.set_status(status)
        finally:
            self._closed = True
            try:
                self.nc.close()
            finally:
                os.close(self._fd)

    # -- reading ---------------------------------------------------------------------------

    def resume_state(self):
        """The :class:`graflow.controller.ResumeState` of the committed records (and of a
        valid checkpoint after the last of them)."""
        from graflow.controller import ResumeState

        nc = self.nc
        n = self.records
        if n == 0:
            raise ValueError(f"{self.path} holds no output time")
        times = np.asarray(nc.variables["time"][:n], dtype=float)
        states = np.asarray(nc.variables["restart_state"][:n], dtype=float)
        if "restart_gauge_state" in nc.variables:
            gauge_state = np.asarray(nc.variables["restart_gauge_state"][:], dtype=float)
        else:
            gauge_state = np.zeros((len(nc.dimensions["restart_row"]), 0, 0))
        t = float(times[-1])
        state = states[-1]
        steps = float(nc.variables["restart_steps"][n - 1])
        wall = float(nc.variables["restart_wall_time"][n - 1])
        count = int(nc.variables["restart_gauge_count"][n - 1])
        slot = int(nc.variables["checkpoint_valid"][...])
        if slot in (0, 1) and float(nc.variables["checkpoint_time"][slot]) > t:
            t = float(nc.variables["checkpoint_time"][slot])
            state = np.asarray(nc.variables["checkpoint_state"][slot], dtype=float)
            steps = float(nc.variables["checkpoint_steps"][slot])
            wall = float(nc.variables["checkpoint_wall_time"][slot])
            count = int(nc.variables["checkpoint_gauge_count"][slot])
        return ResumeState(times=times, states=[s.copy() for s in states], time=t,
                           state=state.copy(), steps=int(steps), wall_time=wall,
                           gauge_count=count, gauge_state=gauge_state)


def _restart_variables(nc: netCDF4.Dataset, gauges: bool) -> None:
    def var(name, dtype, dims, long_name, units=None):
        v = nc.createVariable(name, dtype, dims, fill_value=False)
        v.long_name = long_name
        if units:
            v.units = units
        return v

    state = ("restart_row", "restart_cell")
    var("restart_state", "f8", ("time", *state),
        "full stepper state at the output time (conserved variables, ghost cells included)")
    var("restart_steps", "f8", ("time",), "time steps taken since t = 0", "1")
    var("restart_wall_time", "f8", ("time",), "wall time of the run since t = 0", "s")
    var("restart_gauge_count", "i4", ("time",), "gauge samples recorded", "1")
    if gauges:
        var("restart_gauge_state", "f8", ("restart_row", "station", "gauge_time"),
            "raw gauge samples (the stepper's rows at the stations)")
    var("checkpoint_state", "f8", ("checkpoint_slot", *state),
        "full stepper state at a wall-clock checkpoint")
    var("checkpoint_time", "f8", ("checkpoint_slot",), "simulated time of the checkpoint", "s")
    var("checkpoint_steps", "f8", ("checkpoint_slot",), "time steps taken since t = 0", "1")
    var("checkpoint_wall_time", "f8", ("checkpoint_slot",), "wall time of the run since t = 0",
        "s")
    var("checkpoint_gauge_count", "i4", ("checkpoint_slot",), "gauge samples recorded", "1")
    var("checkpoint_valid", "i4", (), "the checkpoint slot that holds a complete checkpoint "
        "(-1: none)")


class RunOutput:
    """The output records of a running run (:class:`graflow.controller.RunHooks`'s
    ``on_output`` and ``on_checkpoint``) into its working file at ``path``: created at the
    first record (t = 0), or ``resumed`` (an open :class:`RunFile`).  Each write runs in
    ``stop.deferred()`` (a :class:`graflow.controller.StopRequests`): a signal waits for the
    record to be committed.  ``attrs`` are added to the file's global attributes."""

    def __init__(self, path: str | os.PathLike, planned_times: int, stop=None,
                 attrs: dict | None = None, resumed: RunFile | None = None):
        self.path = Path(path)
        self.planned_times = planned_times
        self.stop = stop
        self.attrs = dict(attrs or {})
        self.file = resumed
        self.last_time = float("nan")
        if resumed is not None and resumed.records:
            self.last_time = float(resumed.nc.variables["time"][resumed.records - 1])

    def _region(self):
        return self.stop.deferred() if self.stop is not None else contextlib.nullcontext()

    def _dataset(self, rec) -> xr.Dataset:
        from graflow.io.cf import to_dataset

        result = rec.source.result([rec.time], [rec.state], rec.steps, rec.wall_time, None,
                                   gauges=False)
        ds = to_dataset(result)
        ds.attrs.update(self.attrs)
        return ds

    def record(self, rec) -> None:
        with self._region():
            ds = self._dataset(rec)
            if self.file is None:  # made under a temporary name, in place with t = 0
                raw = rec.gauge_state
                with atomic_path(self.path) as tmp:
                    run_file = RunFile.create(tmp, ds, rec.state.shape[0], rec.state.shape[1],
                                              raw.shape[1:] if raw.shape[1] else (0, 0),
                                              self.planned_times)
                    try:
                        run_file.append(ds, rec)
                    except BaseException:
                        run_file.close()
                        raise
                run_file.path = self.path
                self.file = run_file
            else:
                self.file.append(ds, rec)
            self.last_time = rec.time

    def checkpoint(self, rec) -> None:
        if self.file is None:
            return
        with self._region():
            self.file.checkpoint(rec)

    @property
    def records(self) -> int:
        return self.file.records if self.file is not None else 0

    def close(self, status: str | None = None) -> None:
        """Close the working file (setting ``status``); a failure to set it is ignored
        (the file keeps its committed records)."""
        if self.file is None:
            return
        if self.file._closed:
            if status is not None:
                mark_status(self.file.path, status)
            return
        try:
            self.file.close(status)
        except (OSError, RuntimeError):
            with contextlib.suppress(OSError, RuntimeError):
                self.file.close()

    def discard(self) -> None:
        """Close and remove the working file."""
        self.close()
        if self.file is not None:
            with contextlib.suppress(FileNotFoundError):
                self.file.path.unlink()
