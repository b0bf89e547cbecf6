"""The one metadata table of graflow's output variables.

:data:`VARIABLES` feeds the NetCDF attributes (:mod:`graflow.io.cf`), the reference page
``docs/output-format.md`` (:func:`markdown_table`) and ``graflow variables``.  Adding a
variable means adding rows here: a :class:`VariableSpec` per field and, for a new layer,
a :class:`Layer` in :data:`LAYERS` -- its top-surface variables are generated from it.
Flag variables (``flow_regime``, see :data:`FLOW_REGIMES`) have no units and carry
``flag_values`` (in their dtype) and ``flag_meanings``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

#: The units of every time coordinate graflow writes (``time``, ``gauge_time``).  CF
#: requires a reference epoch on a time coordinate; graflow's time is elapsed simulated
#: time, so the epoch is nominal.  The shift keyword is written ``Since``: UDUNITS-2 reads
#: it case-insensitively (its scanner's ``since [Ss][Ii][Nn][Cc][Ee]``), so cf_units,
#: cftime and the IOOS compliance checker see a time reference, while xarray decodes
#: dates only where the units contain the lower-case ``since``
#: (``CFDatetimeCoder.decode``), so a default ``xr.open_dataset`` gives float seconds, as
#: ``graflow.simulate`` does.  docs/output-format.md (Time) gives the choice and what each
#: tool shows; tests/io/test_time_encoding.py fails if a tool starts decoding it.
TIME_UNITS = "s Since 1970-01-01 00:00:00"
#: the further CF attributes of a time coordinate (with ``standard_name = "time"``)
TIME_ATTRS: tuple[tuple[str, object], ...] = (
    ("axis", "T"), ("calendar", "standard"), ("units_metadata", "leap_seconds: none"))


@dataclass(frozen=True)
class VariableSpec:
    """Metadata of one output variable.

    ``units`` is a UDUNITS string (empty only for string labels); ``standard_name`` is set
    only where the CF standard-name table has a fitting entry; ``description`` is written
    as the CF ``comment`` attribute; ``location`` is ``"cell"`` (cell centres),
    ``"station"`` (gauge stations) or ``"time"``.  ``attrs`` holds further CF attributes
    (``axis``, ``cf_role``, ``flag_values``/``flag_meanings``) as ``(key, value)`` pairs;
    ``dtype`` is the numpy dtype of the values (string labels: ``"str"``).
    ``coordinates`` is the CF ``coordinates`` attribute of the variable in the root group:
    the auxiliary coordinates that place its values in the horizontal/vertical frame (every
    name listed there is an auxiliary coordinate, see :data:`AUXILIARY_COORDINATES`).
    ``missing_where_thin`` names the thickness variable of the layer the value describes:
    where that layer is not thicker than the scene's h_min it is absent, and the value is
    missing (NaN in the :mod:`graflow.io.cf` datasets, :data:`FILL_VALUE` on disk).
    """

    name: str
    units: str
    long_name: str
    dims: tuple[str, ...]
    standard_name: str | None = None
    symbol: str = ""
    description: str = ""
    location: str = "cell"
    attrs: tuple[tuple[str, object], ...] = ()
    dtype: str = "float64"  # e.g. "int8" for a flag variable (with flag_values/meanings)
    missing_where_thin: str = ""
    coordinates: str = ""

    def cf_attrs(self) -> dict[str, object]:
        """The NetCDF attributes of the variable, in a stable order."""
        out: dict[str, object] = {}
        if self.standard_name:
            out["standard_name"] = self.standard_name
        out["long_name"] = self.long_name
        if self.units:
            out["units"] = self.units
        out.update(self.attrs)
        if self.description:
            out["comment"] = self.description
        return out


@dataclass(frozen=True)
class Layer:
    """One layer of the flow stack; :data:`LAYERS` lists them from the bed upwards."""

    name: str  # prefix of the layer's variables, e.g. "grain_layer"
    thickness: str  # its thickness variable
    label: str  # human-readable, for legends
    symbol: str  # symbol of its thickness


#: The layers from the bed upwards: the saturated mixture, pure grains, pure fluid.  Where
#: a layer is absent its thickness is zero, so its top coincides with the top of the layer
#: below.
LAYERS: tuple[Layer, ...] = (
    Layer("mixture_layer", "mixture_layer_thickness", "saturated mixture", "h^m"),
    Layer("grain_layer", "grain_layer_thickness", "pure grains", "h^g"),
    Layer("fluid_layer", "fluid_layer_thickness", "pure fluid", "h^pf"),
)

#: The flow regimes of ``flow_regime`` (paper Section 3.1, Figure 3); the flag value of
#: each is its index.
FLOW_REGIMES: tuple[str, ...] = (
    "empty", "pure_grains", "pure_fluid", "saturated_mixture", "under_saturated",
    "over_saturated",
)

X = ("x",)
TX = ("time", "x")

#: the CF ``_FillValue`` of the variables that can be missing (``missing_where_thin``): the
#: netCDF default fill of a double, so that readers outside graflow mask it too
FILL_VALUE = 9.969209968386869e36

_ROWS: list[VariableSpec] = [
    # --- coordinates ----------------------------------------------------------------
    VariableSpec("x", "m", "distance along the bed", X, symbol="x",
                 description="bed-following coordinate of the cell centres",
                 attrs=(("axis", "X"),)),
    VariableSpec("time", TIME_UNITS, "simulated time", ("time",), standard_name="time",
                 symbol="t", location="time",
                 description="elapsed simulated time; the reference epoch is nominal",
                 attrs=TIME_ATTRS),
    # --- static bed geometry (x) ----------------------------------------------------
    VariableSpec("bed_inclination", "radian", "bed inclination", X, symbol="ζ",
                 description="local downslope inclination of the bed, positive "
                             "descending in +x"),
    VariableSpec("bed_curvature", "m-1", "bed curvature", X, symbol="κ",
                 description="κ = -dζ/dx"),
    VariableSpec("bed_horizontal_position", "m", "horizontal position of the bed", X,
                 symbol="X", description="X = ∫ cos ζ dx"),
    VariableSpec("bed_elevation", "m", "elevation of the bed", X, symbol="Z",
                 description="Z = -∫ sin ζ dx", attrs=(("positive", "up"),)),
    # --- solver fields (time, x): the keys of RunResult.fields ----------------------
    VariableSpec("mixture_layer_thickness", "m", "saturated mixture layer thickness", TX,
                 symbol="h^m", description="thickness of the saturated grain-fluid mixture "
                                           "layer, normal to the bed (bottom of the stack)"),
    VariableSpec("mixture_layer_solid_volume_fraction", "1",
                 "saturated mixture layer solid volume fraction", TX, symbol="φ^s",
                 description="solid volume fraction of the mixture where the layer is "
                             "thicker than h_min, else missing (_FillValue); the fluid "
                             "fraction is φ^f = 1 - φ^s; the phase volumes of thinner "
                             "films are in mixture_layer_grain_equivalent_thickness and "
                             "mixture_layer_fluid_equivalent_thickness",
                 missing_where_thin="mixture_layer_thickness"),
    VariableSpec("mixture_layer_grain_velocity", "m s-1",
                 "saturated mixture layer grain velocity", TX, symbol="ū^s",
                 description="depth-averaged velocity of the grains of the mixture along "
                             "the bed"),
    VariableSpec("mixture_layer_fluid_velocity", "m s-1",
                 "saturated mixture layer fluid velocity", TX, symbol="ū^f",
                 description="depth-averaged velocity of the pore fluid of the mixture "
                             "along the bed"),
    VariableSpec("grain_layer_thickness", "m", "pure-grain layer thickness", TX,
                 symbol="h^g", description="thickness of the pure-grain layer, "
                                           "normal to the bed"),
    VariableSpec("grain_layer_velocity", "m s-1", "pure-grain layer velocity", TX,
                 symbol="ū^g", description="depth-averaged grain velocity along the bed"),
    VariableSpec("grain_layer_solid_volume_fraction", "1",
                 "pure-grain layer solid volume fraction", TX, symbol="φ^g",
                 description="solid volume fraction where the layer is thicker than "
                             "h_min, else missing (_FillValue)",
                 missing_where_thin="grain_layer_thickness"),
    VariableSpec("fluid_layer_thickness", "m", "pure-fluid layer thickness", TX,
                 symbol="h^pf", description="thickness of the pure-fluid layer, "
                                            "normal to the bed"),
    VariableSpec("fluid_layer_velocity", "m s-1", "pure-fluid layer velocity", TX,
                 symbol="ū^pf", description="depth-averaged fluid velocity along the bed"),
    VariableSpec("fluid_layer_fluid_volume_fraction", "1",
                 "pure-fluid layer fluid volume fraction", TX,
                 description="1 where the layer is thicker than h_min, else missing "
                             "(_FillValue)",
                 missing_where_thin="fluid_layer_thickness"),
    VariableSpec("basal_excess_pore_pressure", "Pa", "basal excess pore fluid pressure", TX,
                 symbol="p_e",
                 description="excess over hydrostatic of the pore fluid pressure at the bed "
                             "(Eq. 80): negative where the mixture dilates, positive where "
                             "it compacts; 0 without mixture, without dilatancy, or in a "
                             "mixture not thicker than a grain (which does not dilate)"),
    VariableSpec("basal_particle_pressure", "Pa", "basal particle pressure", TX,
                 symbol="p_b^p",
                 description="pressure carried by the mixture grains at the bed, Eq. 80: "
                             "(ρ^s - ρ^f) h^m φ^s g cos ζ - p_e (Eq. 79 without dilatancy); "
                             "0 without mixture"),
    VariableSpec("flow_regime", "", "flow regime of the cell (Section 3.1, Figure 3)", TX,
                 dtype="int8",
                 description="CF flag: " + ", ".join(
                     f"{i} {name}" for i, name in enumerate(FLOW_REGIMES))
                 + " (under_saturated: pure grains over the mixture; over_saturated: "
                   "pure fluid over the mixture)",
                 attrs=(("flag_values", np.arange(len(FLOW_REGIMES), dtype="int8")),
                        ("flag_meanings", " ".join(FLOW_REGIMES)))),
]


def _surface_rows(prefix: str, what: str, symbol: str, height: str) -> list[VariableSpec]:
    point = f"point (X + H sin ζ, Z + H cos ζ), H = {height}"
    return [
        VariableSpec(f"{prefix}_horizontal_position", "m",
                     f"horizontal position of the {what}", TX, symbol=f"X_{symbol}",
                     description=f"horizontal coordinate of the {point}"),
        VariableSpec(f"{prefix}_elevation", "m", f"elevation of the {what}", TX,
                     symbol=f"Z_{symbol}", description=f"vertical coordinate of the {point}",
                     attrs=(("positive", "up"),)),
    ]


# --- derived in graflow.io.cf (time, x): the phase volumes of the mixture (defined in
# films too, where its solid fraction is missing) and surfaces in the horizontal/vertical
# frame
_ROWS += [
    VariableSpec("mixture_layer_grain_equivalent_thickness", "m",
                 "saturated mixture layer grain volume per unit bed area", TX,
                 symbol="h^m φ^s",
                 description="h^m φ^s: the grain volume of the mixture per unit bed area, "
                             "everywhere (0 without mixture), films thinner than h_min "
                             "included"),
    VariableSpec("mixture_layer_fluid_equivalent_thickness", "m",
                 "saturated mixture layer pore-fluid volume per unit bed area", TX,
                 symbol="h^m φ^f",
                 description="h^m (1 - φ^s): the pore-fluid volume of the mixture per unit "
                             "bed area, everywhere (0 without mixture), films thinner than "
                             "h_min included"),
]
_ROWS += _surface_rows("free_surface", "free surface", "s",
                       " + ".join(layer.symbol for layer in LAYERS) + " (absent layers: 0)")
for _i, _layer in enumerate(LAYERS):
    _ROWS += _surface_rows(f"{_layer.name}_top", f"top of the {_layer.label} layer",
                           _layer.name.split("_")[0][0],
                           " + ".join(lay.symbol for lay in LAYERS[: _i + 1]))

# --- gauges group (station time series) -----------------------------------------------
_ROWS += [
    VariableSpec("station_name", "", "gauge station name", ("station",),
                 location="station", attrs=(("cf_role", "timeseries_id"),), dtype="str"),
    VariableSpec("station_x", "m", "gauge station distance along the bed", ("station",),
                 symbol="x", location="station"),
    VariableSpec("gauge_time", TIME_UNITS, "gauge sampling time", ("gauge_time",),
                 standard_name="time", symbol="t", location="time",
                 description="elapsed simulated time; the reference epoch is nominal",
                 attrs=TIME_ATTRS),
]

#: the auxiliary coordinates of a variable over x that has no others: the bed point of its
#: cell in the horizontal/vertical frame
BED_POINT = "bed_horizontal_position bed_elevation"


def _with_coordinates(spec: VariableSpec) -> VariableSpec:
    """``spec`` with its CF ``coordinates``: the elevation of the bed or of a surface is
    placed by that line's own horizontal position, every other variable over x (but the
    horizontal positions themselves) by the bed point of its cell."""
    from dataclasses import replace

    if spec.coordinates or "x" not in spec.dims or spec.name == "x":
        return spec
    if spec.name.endswith("_elevation"):  # the bed or a surface: Z(X) of that line
        return replace(spec, coordinates=spec.name.removesuffix("_elevation")
                       + "_horizontal_position")
    if spec.name.endswith("_horizontal_position"):
        return spec
    return replace(spec, coordinates=BED_POINT)


_ROWS = [_with_coordinates(spec) for spec in _ROWS]
VARIABLES: dict[str, VariableSpec] = {spec.name: spec for spec in _ROWS}
assert len(VARIABLES) == len(_ROWS), "duplicate variable names in the table"

#: the static bed-geometry variables (dims (x)), attributes of the same name on RunResult
STATIC = tuple(n for n, s in VARIABLES.items() if s.dims == X and n != "x")
#: the variables named in some variable's ``coordinates``: coordinates (not data variables)
#: of the root dataset, as xarray reads them from the file
AUXILIARY_COORDINATES = tuple(dict.fromkeys(
    c for s in VARIABLES.values() for c in s.coordinates.split()))
assert all(c in VARIABLES for c in AUXILIARY_COORDINATES)
#: dims of a solver field sampled at the gauges
GAUGE_DIMS = ("station", "gauge_time")


_INTRO = """\
# graflow output format

<!-- Generated by graflow.variables.markdown_table(); regenerate with
     `graflow variables --markdown > docs/output-format.md`. Do not edit by hand. -->

`graflow run` writes one NetCDF-4 file following CF-1.11:

* the root group holds the coordinates `x` and `time`, the static bed geometry (`x`)
  and the gridded fields (`time`, `x`); only the layers present in the scene are written
  (a mixture run writes all three layers, the basal pressures and `flow_regime`);
* auxiliary coordinates (CF `coordinates` attribute, column *coordinates* below): every
  variable over `x` is placed by the bed point of its cell, `bed_horizontal_position` X
  and `bed_elevation` Z; the elevation of the bed and of each surface (free surface, top of
  each layer) by that line's own horizontal position, so a CF tool draws Z_s against X_s;
  the elevations carry `positive = "up"`; xarray reads every variable named there as a
  coordinate (in memory, `graflow.simulate` gives the same split);
* layers stack from the bed upwards: saturated mixture, pure grains, pure fluid; the
  top surface of each present layer and the free surface (top of the stack) are derived;
* `flow_regime` is a CF flag variable: `int8`, no `units`, `flag_values` 0 to 5 and
  `flag_meanings` `empty pure_grains pure_fluid saturated_mixture under_saturated
  over_saturated` (paper Section 3.1, Figure 3);
* the volume fractions of a layer not thicker than the scene's h_min (an absent layer or a
  film) are missing: `_FillValue` = 9.969209968386869e36 (the netCDF default of a double)
  on disk, NaN when read; the mixture's phase volumes per unit bed area,
  `mixture_layer_grain_equivalent_thickness` (h^m φ^s) and
  `mixture_layer_fluid_equivalent_thickness` (h^m φ^f), are defined everywhere, films
  included (sum them for the phase volumes); no other variable has missing values;
* the group `gauges` (present only when the scene has gauges) is a CF discrete sampling
  geometry with `featureType = "timeSeries"`: dimensions `station` and `gauge_time`,
  the solver fields sampled at the stations with dims (`station`, `gauge_time`);
* the geometry, in global attributes: `graflow_geometry` (`cartesian`, a plane flow per
  unit width, or `axisymmetric`, x the radius r from the axis on a level bed),
  `graflow_geometry_comment`, `graflow_x_coordinate` (what x is: `distance along the bed`
  or `radius r: …`, also the `long_name` of `x` in an axisymmetric file),
  `graflow_bed_kind` (`constant`, `segments`, `table`) and the range of the bed inclination
  in degrees, `graflow_bed_inclination_min_deg` and `graflow_bed_inclination_max_deg`
  (the inclination of each cell is `bed_inclination`, in radian);
* with gauges, the root names their group, `graflow_gauge_group = "gauges"`, and the
  stations, `graflow_gauge_stations` (comma-separated): a tool that shows only the root
  group (ncview, `xr.open_dataset(path)`) says where the time series are
  (`xr.open_dataset(path, group="gauges")`);
* global attributes: `Conventions`, `title`, `source`, `history`, `references`,
  `graflow_version`, `graflow_scene` (the full scene as JSON), `graflow_paths`,
  `graflow_time_integrator`, `graflow_courant` and `graflow_limiter_theta` (the scheme used:
  `auto` resolved by path, Cr 0.5, θ 2, `ssp_rk2` on one medium, Cr 0.4, θ 1.3, `ssp_rk3` on
  two phases), `graflow_auto_settings` (which of the three the scene left `auto`),
  `graflow_status` (`completed` or `failed`), `graflow_steps`, `graflow_wall_time_s`
  and, for a failed run, `graflow_failure`.

The upward bed normal is (sin ζ, cos ζ), so a surface at height H above the bed lies at
(X + H sin ζ, Z + H cos ζ) in the horizontal/vertical frame.

What generic tools show (checked on a Stoker, a saturated-column and an axisymmetric
file with gauges):

* `ncdump -h`: the `coordinates` attribute of every variable, `positive = "up"` on the
  elevations, the geometry and gauge global attributes, and the group `gauges` with its
  `featureType = "timeSeries"` and `coordinates = "station_name station_x"`;
* `gdalinfo` (GDAL 3.6): every global attribute (`NC_GLOBAL#graflow_geometry=…`,
  `NC_GLOBAL#graflow_gauge_group=gauges`) and those of the group (`/gauges/NC_GLOBAL#
  featureType=timeSeries`), one subdataset per field; `gdalinfo NETCDF:"run.nc":VAR` gives a
  band of the field with its `coordinates`; `gdalmdiminfo` lists the group `gauges` and
  each array with its dimensions, unit and attributes;
* cf_xarray (0.11): axes X (`x`) and T (`time`), the vertical coordinate `bed_elevation`
  (`ds.cf["vertical"]`), each field's auxiliary coordinates; in the group, the discrete
  sampling geometry with `timeseries_id` `station_name` and the time `gauge_time`;
* the IOOS compliance checker (`cchecker.py --test cf:1.11`): no error, one warning (its
  §4.2 longitude test takes any `axis = "X"` coordinate for a longitude); it does not
  descend into groups: the gauge group written as a file of its own has no error either.
* ncview 2.1.8 (Debian; run under Xvfb on the saturated-column example with its gauge,
  screenshots in docs/figures/ncview-root.png and docs/figures/ncview-gauges.png): two
  variable groups, `/ (27 vars)` and `gauges (12 vars)`; a field over (`time`, `x`) is drawn
  as an x–time image with the file's `title`, the field's long name and its range in m, and
  the axes `time` 0 … 1 with units `s Since 1970-…` (numbers, not dates) and `x`
  0.001 … 0.699 m; a gauge series is a line plot against `gauge_time`. ncview notes on its
  terminal that it ignores the `coordinates` attributes, since it maps coordinates only
  with 0 or 2 dimensions of size above 1 (graflow's auxiliary coordinates have one, `x`).

## Time

Every time coordinate graflow writes, `time` and the gauges' `gauge_time`, in the final
file, the working file of `graflow run` and a sweep's file, holds the elapsed simulated
seconds since the release as float64, with

```
time:standard_name = "time" ;
time:units = "s Since 1970-01-01 00:00:00" ;
time:axis = "T" ;
time:calendar = "standard" ;
time:units_metadata = "leap_seconds: none" ;
```

(`graflow.variables.TIME_UNITS`; the epoch is nominal). A default
`xarray.open_dataset(path)` gives `time` as float64 seconds equal to
`graflow.simulate`'s, `.sel(time=0.5)` works, and the IOOS compliance checker reports no
error. The capital S is the choice, and why it works:

* CF 1.11 (§4.4) asks for time units in the format of UDUNITS: a time unit, the word
  `since` and a reference datetime. The UDUNITS-2 library reads its shift keywords
  without regard to case: its scanner (`lib/scanner.l` of Unidata/UDUNITS-2, already so
  in the scanner of 2008-2009) defines `since [Ss][Ii][Nn][Cc][Ee]` (and `after`, `from`,
  `ref` alike) and returns the SHIFT token for any of them, so
  `s Since 1970-01-01 00:00:00` is the same unit as `s since 1970-01-01 00:00:00` to the
  UDUNITS-2 C library, to cf_units (which calls it) and to the checker (which converts
  the units with cf_units and parses the date with cftime, whose `_datesplit` compares
  `sincestring.lower()` with `since`); the grammar in the UDUNITS-2 documentation writes
  the keywords in lower case, and parsers that follow it to the letter refuse the capital
  (below);
* xarray decodes a variable to dates only where its `units` contain the lower-case
  `since` (`CFDatetimeCoder.decode`: `"since" in units`), so it leaves graflow's time as
  the stored floats, with its attributes.

What each tool shows (checked on a hand-made file and a Stoker run with a gauge, with
xarray 2026.9, cf_xarray 0.11.3, compliance-checker 6.1.0, cf_units 3.3.1, cftime 1.6.7,
netCDF4 1.7.6, pint-xarray 0.6.1 and ncdump of netCDF-C 4.9.0):

| tool | `s Since 1970-01-01 00:00:00` (written) | `s since 1970-01-01 00:00:00` (before) |
|---|---|---|
| `xr.open_dataset(path)` | float64 seconds, `.sel(time=0.5)` works, equal to `graflow.simulate` | datetime64 in 1970, `.sel(time=0.5)` KeyError |
| `xr.open_dataset(path, decode_times=False)`, `graflow.io.open_run(path)` | float64 seconds (the same dataset) | float64 seconds |
| `xr.open_dataset(path, decode_times=xr.coders.CFDatetimeCoder())` | float64 seconds (not decoded) | datetime64 |
| cf_xarray | axis T: `time` (and `gauge_time` in the group) | the same |
| `cchecker.py --test cf:1.11` | 0 errors; its §4.4 time-coordinate check runs on `time` and passes; its CF-1.9 check that the reference seconds are below 60 matches only a lower-case `since` and is not run | 0 errors, that check run too |
| `cf_units.Unit(units)` | a time reference, converted to `seconds since 1970-01-01` with factor 1 and offset 0 | the same |
| `cftime.num2date(t, units, "standard")`, `netCDF4.num2date` | dates: 0.5 gives 1970-01-01 00:00:00.5 | the same |
| pure-Python UDUNITS-2 grammars: pyudunits2 0.1 (the checker's units library only where cf_units is missing, on emscripten), cf_units' private `_udunits2_parser` (its LaTeX output) | SyntaxError ("mismatched input ':'"): their lexers take the keywords in lower case only | a time reference |
| pint-xarray 0.6.1 (pint 0.25.3), `ds.pint.quantify(unit_registry=cf_xarray.units.units)` | TypeError: pint parses the units as a unit and fails (pint-xarray leaves out only units that match `<unit> since <date>` in lower case); `ds.pint.quantify({"time": None}, unit_registry=cf_xarray.units.units)` (`"gauge_time"` in the group) attaches every other unit | every unit attached, `time` left as it is |
| `ncdump -t -v time` | the numbers, `time = 0, 0.05, 0.1, …` | dates, `"1970-01-01 00:00:0.500000"` |
| `ncdump -h`, `gdalinfo` (GDAL 3.6.2), `gdalmdiminfo` | the attributes as written (`time#units=s Since 1970-01-01 00:00:00`; gdalmdiminfo: `"unit": "s Since 1970-01-01 00:00:00"`) | the same |

Of the tools checked, pint-xarray and the pure-Python grammars read the file worse than
before; with pint-xarray, name the time coordinate with `None` in `quantify` (row above).

Not checked: ncview, Panoply and other tools that parse units with UDUNITS-2 or
netCDF-Java's equivalent; reading the keyword without regard to case, they may still show
dates in 1970 (the numbers are the seconds either way).

The encoding relies on xarray testing the keyword case-sensitively. The guard test
`tests/io/test_time_encoding.py::test_guard_xarray_does_not_decode_graflow_time_to_dates`
fails the day an xarray release reads it otherwise, and
`test_guard_units_are_seconds_since_the_epoch_for_cf_units_and_cftime` the day UDUNITS-2,
cf_units or cftime stop reading `Since` as the shift keyword; the table below is where a
new choice would start.

Dates, if wanted (the epoch is nominal: the dates are 1970-01-01 plus the simulated time):

```python
import cftime, xarray as xr
ds = xr.open_dataset("run.nc")
dates = cftime.num2date(ds["time"].values, ds["time"].units, ds["time"].calendar)
# or with xarray's own decoding: lower-case the keyword first
ds["time"].attrs["units"] = ds["time"].attrs["units"].replace("Since", "since")
ds = xr.decode_cf(ds)  # time as datetime64 in 1970
```

Files written before this encoding (units with a lower-case `since`) open as float
seconds with `decode_times=False` or `graflow.io.open_run`, which graflow's readers use.

The encodings tried before (compliance-checker 6.1.0 and xarray 2026.9, on a file of a
`time` coordinate and one (`time`, `x`) field); none but the last gives both float seconds
with a default `xarray.open_dataset` and no checker error:

| `time` attributes | default `xr.open_dataset` | checker errors |
|---|---|---|
| `units = "s since 1970-01-01 00:00:00"`, `calendar = "standard"` (written until this change) | datetime64 in 1970, `.sel(time=0.5)` KeyError | 0 |
| the same, `calendar = "none"` | ValueError: unable to decode time units | 0 |
| `units = "s"`, `standard_name = "time"` | float64, `.sel(time=0.5)` works | 2: §3.1 "time must be in a valid units format <unit> since <epoch>", §4.4 "time does not have correct time units" |
| `units = "s"` or `"seconds"`, `axis = "T"`, no `standard_name` | float64 | 2: §4.4 (an `axis = "T"` variable is a time coordinate) and §5.1 |
| `units = "s"`, neither `axis` nor `standard_name` | float64 | 1: §5.1 "Coordinate variable 'time' should have standard_name='time'" |
| `units = "s @ 1970-01-01 00:00:00"` (or `from`, `after`, `ref`: UDUNITS synonyms of `since`) | float64 | 2 (§3.1, §4.4; its calendar check raises "no 'since' in unit_string") |
| xarray's timedelta encoding (`units = "milliseconds"`, `dtype = "timedelta64[ns]"`, `standard_name = "time"`) | timedelta64, `.sel(time=0.5)` KeyError | 2 (§3.1, §4.4, as for `"s"`) |
| `units = "s Since 1970-01-01 00:00:00"` (or `SINCE`), `calendar = "standard"` (written) | float64, `.sel(time=0.5)` works | 0 |

The rules behind the table: xarray decodes every variable whose `units` contain the
lower-case `since` to dates (`xarray.coding.times.CFDatetimeCoder.decode`, with no
per-variable way out) and timedeltas only with a `dtype` attribute; the checker requires
a dimension named `time` to have a coordinate variable with `standard_name = "time"`
(`check_spatiotemporal_dims_have_coordinate_vars`, §5.1, keyed on the dimension's name),
and a `standard_name = "time"` variable to have units convertible to
`seconds since 1970-01-01` (`_check_valid_standard_units`, §3.1), a test of UDUNITS-2,
which reads `Since` as `since`. Renaming the dimension (e.g. to `t`, units `s`) would
satisfy both as well, but it would change `.sel(time=…)` and every reader of `ds["time"]`.

## Variables

"""


def _cell(text: str) -> str:
    return text.replace("|", "\\|")


def markdown_table() -> str:
    """The text of ``docs/output-format.md``, generated from :data:`VARIABLES`."""
    lines = [
        "| name | dims | units | symbol | long_name | standard_name | coordinates "
        "| description |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for s in VARIABLES.values():
        dims = ", ".join(s.dims)
        coords = " ".join(f"`{c}`" for c in s.coordinates.split())
        lines.append(
            f"| `{s.name}` | ({dims}) | `{s.units}` | {_cell(s.symbol)} | "
            f"{_cell(s.long_name)} | {s.standard_name or ''} | {coords} | "
            f"{_cell(s.description)} |"
        )
    return _INTRO + "\n".join(lines) + "\n"
