"""Webb et al. (2024): axisymmetric collapses in air of a cylinder of fluid-saturated glass
beads, and of fluid alone, at 1 g and in a geotechnical centrifuge at 4.6, 14 and 28 g, with
the fluid front and the grain front tracked against time by two cameras. Real measurements
(CC BY 4.0, cite the Zenodo DOI 10.5281/zenodo.10912850), in data/webb-2024 (see its README).

Every run of data/webb-2024/Experimental_Conditions.txt (65 tests) builds its scene from its
row: gravity G (= N g), column radius r0, grain height H_p0, fluid height H_f0, bead diameter
d_p, bead density ρ_p, packing φ_p, fluid density ρ_f and viscosity μ_f. A ``00g`` test
(d_p = 0; the table still lists H_p0 = 0.05 m for 20210816_00g) is a column of fluid alone,
H_f0 deep. Kaolin suspensions (fluid ``k``) are non-Newtonian; graflow runs them with the
table's μ_f as a Newtonian stand-in: the upstream README calls that μ_f "a representative
viscosity value based on the characteristic shear rate of the collapse (see Thesis Appendix
A.3.2)". No yield stress is modelled; the report marks these runs.

Values the experiments leave open (chosen, not fitted to the measured runs; the report shows
the scores' sensitivity to each):

* bead friction μ(I): μ1 = 0.4, μ2 = 0.6, rounded from Jop, Forterre & Pouliquen (2006,
  Nature 441) for glass beads (tan 20.9° = 0.38, tan 32.76° = 0.64); β, 𝓛 of Gray & Edwards
  (2014), the schema's defaults;
* the mixture closures of the model paper's Table 2: φ^c = 0.585, K2 = 25, K3 = 4.09,
  K4 = 1.8, μ(Iv) 0.32 / 0.7 / I0 = 0.005 (Boyer et al. 2011; Pailha & Pouliquen 2009); the
  mixture's basal friction is its μ(Iv), the beads' μ(I) acts in a pure-grain layer only;
* Manning n = 0.01 √(ν/ν_water) (docs/cases.md, the rule of the model paper's Section 2.8),
  at most 0.1 (the top of Chertock et al.'s range; the 157 mPa s glycerol would give 0.113);
* the radial domain 0.4 m, closed by a wall; 1 mm cells;
* the release: the model starts from rest at t = 0 = frame 0 (the upstream README: frame
  times are "the time after collapse initiation"); the data README gives neither a lift speed
  nor a release time, so the report adds a release delay (a shift of the model's time origin)
  as a sensitivity and shows how much of the early error it explains;
* the front criteria: the grain front is the farthest radius with more grain volume per unit
  bed area than d/4 (half the ≈ d/2 of one close layer of beads); the fluid front is the free
  water beyond the grain front spread as a film d/4 deep (for a pure-fluid run: the water
  beyond the last 1 mm of depth spread 1 mm deep) (graflow.comparison.fronts). The report
  shows the scores under other definitions.

The end time covers each measured record (its last frame plus two frames); a run without a
record runs 0.8 s √(9.81/G) (the 1 g, 8 mm record scaled with the fall time √(H/G)).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path
from typing import ClassVar

import numpy as np
from pydantic import Field

from .base import ExperimentCase, Measurement, Signature, register
from .common import MOST, fmt

FPS = 240.0  # GoPro frame rate of the runout files (upstream README)
G1 = 9.81  # 1 g of the table [m s-2]
FLUIDS = {"w": "water", "g": "glycerol–water", "k": "kaolin suspension"}
SHIPPED = ("20210816_00g_010w_050_050_001", "20210816_04g_010w_050_050_001",
           "20210816_08g_010w_050_050_001")
#: release delays of the sensitivity [s] (the measured grains sit still for about 0.05-0.1 s)
DELAYS = (0.0, 0.025, 0.05, 0.075, 0.1)
#: early part of a record [s at 1 g, scaled by √(9.81/G)]: the delays act there
EARLY = 0.15
WATER_FILM = 1e-3  # m: depth criterion of a pure-fluid front (the former 1 mm threshold)


def _root() -> Path:
    """``<data directory>/webb-2024`` (graflow.datadir: --data-dir, $GRAFLOW_DATA_DIR, else
    the installed data), looked up at each call."""
    from graflow.datadir import case_dir

    return case_dir("webb-2024")


def _data() -> Path:
    return _root() / "Runout_Output_Files"


def __getattr__(name: str) -> Path:
    # ROOT and DATA: the case's folder and its records' folder in the current data directory
    if name == "ROOT":
        return _root()
    if name == "DATA":
        return _data()
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


@dataclass(frozen=True)
class Condition:
    """One row of Experimental_Conditions.txt (SI units)."""

    code: str
    n: float
    gravity: float
    r0: float
    grain_height: float
    fluid_height: float
    diameter: float
    grain_density: float
    packing: float
    fluid: str
    fluid_density: float
    viscosity: float
    surface_tension: float

    @property
    def has_grains(self) -> bool:
        return self.diameter > 0.0

    @property
    def bead_mm(self) -> int:
        return int(round(self.diameter * 1000))

    @property
    def gravity_label(self) -> str:
        return f"{self.n:.2g} g" if self.n < 10 else f"{self.n:.0f} g"

    @property
    def fluid_name(self) -> str:
        return FLUIDS[self.fluid]

    @property
    def newtonian_stand_in(self) -> bool:
        return self.fluid == "k"

    def record(self, data_dir: Path | None = None) -> Path:
        return (data_dir or _data()) / f"{self.code}.txt"


def conditions(path: Path | None = None) -> dict[str, Condition]:
    """Test code → its :class:`Condition`, in the table's order (default: the data
    directory's ``webb-2024/Experimental_Conditions.txt``)."""
    path = path or _root() / "Experimental_Conditions.txt"
    if not path.is_file():
        raise ValueError(f"no Webb et al. conditions table {path} in the data directory "
                         "(--data-dir, $GRAFLOW_DATA_DIR, else the installed data; "
                         "'graflow examples DEST --data' copies the installed one)")
    return _conditions(path)


@lru_cache(maxsize=4)
def _conditions(path: Path) -> dict[str, Condition]:
    out = {}
    for line in path.read_text(encoding="utf-8").splitlines()[1:]:
        c = line.split()
        if not c:
            continue
        f = [float(v) for v in c[1:10]] + [c[10]] + [float(v) for v in c[11:16]]
        out[c[0]] = Condition(code=c[0], n=f[0], gravity=f[2], r0=f[3], grain_height=f[4],
                              fluid_height=f[5], diameter=f[6], grain_density=f[7],
                              packing=f[8], fluid=f[9], fluid_density=f[12],
                              viscosity=f[13], surface_tension=f[14])
    return out


def load_record(code: str, data_dir: Path | None = None):
    """{"fluid": FrontRecord, "grain": FrontRecord} of a run, or None without its file
    (each file read once per process; the records' arrays are read-only)."""
    path = conditions()[code].record(data_dir)
    return _load_record(path) if path.is_file() else None


@lru_cache(maxsize=128)
def _load_record(path: Path):
    from graflow.comparison.fronts import load_runout

    return load_runout(path, FPS)


def manning_n(viscosity: float, density: float) -> float:
    """0.01 √(ν/ν_water) rounded to 3 decimals, at most 0.1 (docs/cases.md)."""
    return min(round(0.01 * math.sqrt(viscosity / density / 1e-6), 3), 0.1)


def _fluid_key(text: str) -> str:
    t = text.strip().lower()
    for key, name in FLUIDS.items():
        if t in (key, name, name.split("–")[0], name.split()[0]):
            return key
    raise ValueError(f"unknown fluid {text!r}; one of w (water), g (glycerol), k (kaolin)")


def select(codes=None, gravity=None, bead_mm=None, fluids=None,
           data_dir: Path | None = None) -> list[str]:
    """The run codes a campaign runs: ``codes`` (``all``: the whole table), else the whole
    table when a filter is given, else the runs whose record is in the data directory; then
    kept where every given filter matches (gravity in g within 5 %, bead diameter in mm with
    0 for the pure-fluid runs, fluid w/g/k). Raises ValueError on an unknown code."""
    table = conditions()
    if codes:
        codes = list(table) if list(codes) == ["all"] else list(codes)
        unknown = [c for c in codes if c not in table]
        if unknown:
            raise ValueError(f"unknown Webb et al. test code(s) {', '.join(unknown)}; see "
                             f"{_root() / 'Experimental_Conditions.txt'}")
    elif gravity or bead_mm or fluids:
        codes = list(table)
    else:
        codes = [c for c in table if table[c].record(data_dir).is_file()]
    keys = {_fluid_key(f) for f in fluids or ()}
    out = []
    for c in codes:
        row = table[c]
        if gravity and not any(abs(row.n - g) <= 0.05 * g for g in gravity):
            continue
        if bead_mm and row.bead_mm not in {int(b) for b in bead_mm}:
            continue
        if keys and row.fluid not in keys:
            continue
        out.append(c)
    return out


@register
class Webb2024(ExperimentCase):
    name: ClassVar[str] = "webb-2024"
    title: ClassVar[str] = ("Webb et al. (2024) axisymmetric saturated column collapses in air "
                            "at 1-28 g")
    reference: ClassVar[str] = ("Webb, W. (2024), Zenodo doi:10.5281/zenodo.10912850 (CC BY "
                                "4.0); Webb et al., Granular Matter (2024), "
                                "doi:10.1007/s10035-024-01408-4")
    profile_times: ClassVar[tuple[float, ...]] = (0.0, 0.1, 0.2, 0.4)
    measurements: ClassVar[tuple[Measurement, ...]] = tuple(
        Measurement(f"Runout_Output_Files/{code}.txt", code, "front",
                    "fluid and grain fronts, two cameras") for code in SHIPPED)
    compared_in_signatures: ClassVar[bool] = True

    cells: int = Field(400, ge=10, description="cells over the radial domain (1 mm at 0.4 m)")
    radius: float = Field(0.4, gt=0.1, description="radial domain [m] (chosen)")
    run_codes: tuple[str, ...] | None = Field(
        None, description="test codes to run ('all': the table); default: the runs whose "
                          "record is in data/webb-2024/Runout_Output_Files")
    gravity_levels: tuple[float, ...] | None = Field(
        None, description="keep runs at these N (g; within 5 %)")
    bead_sizes: tuple[int, ...] | None = Field(
        None, description="keep runs with these bead diameters [mm] (0: pure fluid)")
    fluids: tuple[str, ...] | None = Field(None, description="keep runs with these fluids "
                                                             "(w, g, k)")
    end_time: float | None = Field(None, gt=0, description="simulated time [s]; default: "
                                   "the record's last frame plus two, else 0.8 s √(9.81/G)")
    mu1: float = Field(0.4, description="μ1 of the beads (Jop et al. 2006: 0.38)")
    mu2: float = Field(0.6, description="μ2 of the beads (Jop et al. 2006: 0.64)")
    manning_scale: float = Field(1.0, gt=0, description="factor on the Manning n rule")
    critical_fraction: float = Field(0.585, description="φ^c (model paper Table 2)")
    k2: float = Field(25.0, description="K2 (Table 2)")
    k3: float = Field(4.09, description="K3 (Table 2)")
    k4: float = Field(1.8, description="K4 (Table 2)")
    dilatancy: bool = Field(True, description="granular dilatancy (Table 2 closures)")
    iv_mu1: float = Field(0.32, description="μ1 of the mixture's μ(Iv) basal friction "
                                            "(Table 2, Boyer et al. 2011)")
    release_delay: float = Field(0.0, ge=0, description="model release after frame 0 [s] "
                                                        "(upstream README: frame 0 = release)")
    grain_threshold: float = Field(0.25, gt=0, description="grain front: grain volume per "
                                   "bed area above this many bead diameters")
    film: float = Field(0.25, gt=0, description="fluid front: the free water beyond the grain "
                        "front spread this many bead diameters deep")
    tolerance: float = Field(0.25, gt=0, description="front RMS error accepted, relative to "
                             "the front's travel (chosen: a quarter of it)")

    # --- runs ---------------------------------------------------------------------------

    def selected(self) -> list[str]:
        return select(self.run_codes, self.gravity_levels, self.bead_sizes, self.fluids)

    def sensitivities(self):
        return {"bead friction 0.35 / 0.55": {"mu1": 0.35, "mu2": 0.55},
                "bead friction 0.45 / 0.65": {"mu1": 0.45, "mu2": 0.65},
                "bead friction 0.38 / 0.64 (Jop et al. 2006)": {"mu1": 0.38, "mu2": 0.64},
                "Manning n × 0.5": {"manning_scale": 0.5},
                "Manning n × 2": {"manning_scale": 2.0},
                "φ^c 0.57": {"critical_fraction": 0.57},
                "φ^c 0.60": {"critical_fraction": 0.60},
                "K2 × 0.5": {"k2": 12.5}, "K2 × 2": {"k2": 50.0},
                "K3 × 0.5": {"k3": 2.045}, "K3 × 2": {"k3": 8.18},
                "K4 × 0.5": {"k4": 0.9}, "K4 × 2": {"k4": 3.6},
                "no dilatancy": {"dilatancy": False},
                "mixture μ(Iv) μ1 0.25": {"iv_mu1": 0.25},
                "mixture μ(Iv) μ1 0.40": {"iv_mu1": 0.40}}

    def run_end_time(self, code: str) -> float:
        if self.end_time is not None:
            return self.end_time
        record = load_record(code)
        if record is not None:
            return float(record["fluid"].time[-1]) + 2.0 / FPS
        return round(0.8 * math.sqrt(G1 / conditions()[code].gravity), 4)

    def scene_data(self, code: str) -> dict:
        """The scene of test ``code`` as a dict (parse_scene input)."""
        c = conditions()[code]
        n = min(round(manning_n(c.viscosity, c.fluid_density) * self.manning_scale, 4), 0.1)
        what = (f"{c.bead_mm} mm glass beads saturated with {c.fluid_name}" if c.has_grains
                else f"{c.fluid_name} alone")
        stand_in = (" Kaolin suspension run as a Newtonian fluid of the table's "
                    "representative viscosity (no yield stress)." if c.newtonian_stand_in
                    else "")
        data = {"title": f"Webb et al. (2024) {code}: {what} at {c.gravity_label}",
                "description": f"Experimental_Conditions.txt row {code}.{stand_in}",
                "domain": {"length": self.radius, "cells": self.cells, "left": "wall",
                           "right": "wall", "geometry": "axisymmetric"},
                "fluid": {"density": c.fluid_density, "viscosity": c.viscosity,
                          "manning_n": n},
                "numerics": {"end_time": self.run_end_time(code), "output_interval": 1 / FPS,
                             "gravity": c.gravity}}
        box = lambda h: {"shapes": [{"kind": "box", "start": 0.0, "end": c.r0, "value": h}]}
        if not c.has_grains:
            data["initial"] = {"fluid_layer": {"thickness": box(c.fluid_height)}}
            return data
        if c.fluid_height < c.grain_height:
            raise ValueError(f"{code}: fluid below the grain top (H_f0 < H_p0) is not a "
                             "saturated column")
        data["grains"] = {"diameter": c.diameter, "density": c.grain_density,
                          "volume_fraction": c.packing,
                          "rheology": {"kind": "mu_i", "mu1": self.mu1, "mu2": self.mu2}}
        data["mixture"] = {"critical_volume_fraction": self.critical_fraction,
                           "k2": self.k2, "k3": self.k3, "k4": self.k4,
                           "dilatancy": self.dilatancy,
                           "rheology": {"kind": "mu_iv", "mu1": self.iv_mu1, "mu2": 0.7,
                                        "i0": 0.005}}
        data["initial"] = {"mixture_layer": {"thickness": box(c.grain_height),
                                             "solid_volume_fraction": {"background": c.packing}}}
        if c.fluid_height > c.grain_height:
            data["initial"]["fluid_layer"] = {"thickness": box(c.fluid_height - c.grain_height)}
        return data

    def runs(self):
        from graflow.schemas import parse_scene

        codes = self.selected()
        if not codes:
            raise ValueError("no Webb et al. run selected (no record in "
                             f"{_data()} and no --runs/filter, or the filters match none)")
        return {code: parse_scene(self.scene_data(code)) for code in codes}

    # --- fronts and scores ----------------------------------------------------------------

    def model_fronts(self, code: str, ds, grain_threshold=None, film=None):
        """(t [s], fluid front [m], grain front [m] or None) by the case's criteria."""
        from graflow.comparison import fronts as F

        c = conditions()[code]
        t = F.times(ds)
        if not c.has_grains:
            return t, F.fluid_front(ds, film or WATER_FILM), None
        rp = F.grain_front(ds, (grain_threshold or self.grain_threshold) * c.diameter,
                           c.packing)
        return t, F.fluid_front(ds, (film or self.film) * c.diameter, edge=rp), rp

    def scores(self, code: str, ds, delay=None, **criteria) -> dict | None:
        """{"fluid": score, "grain": score or None, "lead": agreement or None} against the
        run's record (None without one)."""
        from graflow.comparison import fronts as F

        record = load_record(code)
        if record is None:
            return None
        delay = self.release_delay if delay is None else delay
        c = conditions()[code]
        t, rf, rp = self.model_fronts(code, ds, **criteria)
        out = {"fluid": F.score_front(t, rf, record["fluid"], c.r0, delay),
               "grain": None, "lead": None}
        if rp is not None:
            out["grain"] = F.score_front(t, rp, record["grain"], c.r0, delay)
            out["lead"] = F.lead_agreement(t, rf, rp, record["fluid"], record["grain"], delay)
        return out

    def measurement_errors(self, results):
        """Run → its largest front-radius RMS error against the data [m] (for the report's
        resolution check)."""
        out = {}
        for code, ds in results.items():
            s = self.scores(code, ds)
            if s is None:
                continue
            rms = [p["rms"] for p in (s["fluid"], s["grain"]) if p and p["status"] == "ok"]
            if rms:
                out[code] = float(max(rms))
        return out

    def measurement_uncertainties(self, results):
        """Run → the measurement uncertainty of its fronts [m]: the larger RMS camera spread
        of its two phases (for the report's resolution and sensitivity tolerances)."""
        out = {}
        for code, ds in results.items():
            s = self.scores(code, ds)
            if s is None:
                continue
            unc = [p["uncertainty_rms"] for p in (s["fluid"], s["grain"])
                   if p and p["status"] == "ok" and np.isfinite(p["uncertainty_rms"])]
            if unc:
                out[code] = float(max(unc))
        return out

    def signatures(self, results):
        out = []
        for code in self.selected():
            if code not in results:
                out.append(Signature(f"{code}_fronts_match", "front radii against the data",
                                     None, "run missing"))
                continue
            s = self.scores(code, results[code])
            if s is None:
                out.append(Signature(f"{code}_fronts_match", "front radii against the data",
                                     None, f"no measured record ({_data().name}/{code}.txt)"))
                continue
            phases = [(p, s[p]) for p in ("fluid", "grain") if s[p] is not None]
            ok = all(v["status"] == "ok" and v["rms_rel"] <= self.tolerance
                     and v["n_vanished"] == 0 for _, v in phases)
            out.append(Signature(
                f"{code}_fronts_match",
                f"{code}: every front's RMS error within {self.tolerance:g} of its travel "
                "over the whole record, no front vanished",
                bool(ok), "; ".join(_describe(p, v) for p, v in phases)))
            if s["lead"] is not None:
                lead = s["lead"]
                frac = lead.get("fraction")
                out.append(Signature(
                    f"{code}_fluid_front_leads",
                    f"{code}: the model's fluid-front lead r_f − r_p has the measured sign at "
                    f"most frames (more than {MOST:g})",
                    None if frac is None else bool(frac > MOST),
                    "no common frame" if frac is None else
                    f"same sign at {frac:.0%} of {lead['n_frames']} frames (measured lead > 0 "
                    f"at {lead['measured_positive']:.0%}, model at "
                    f"{lead['model_positive']:.0%}; mean lead measured "
                    f"{lead['mean_lead_measured'] * 1e3:.3g} mm, model "
                    f"{lead['mean_lead_model'] * 1e3:.3g} mm)"))
        return out

    # --- metric rows (campaign hook) ------------------------------------------------------

    def metric_rows(self, results, variants=None):
        """Rows of the campaign's metrics: with ``variants`` None the scores of every run
        (per phase and camera), the fluid-lead agreement, the release-delay and
        front-definition sensitivities; with ``variants`` (label → run → dataset) the scores
        of each open-parameter variant and their change from the case's."""
        if variants is not None:
            return self._variant_rows(results, variants)
        rows = []
        for code, ds in results.items():
            rows += _volume_rows(code, ds)
            s = self.scores(code, ds)
            if s is None:
                rows.append(_row(code, "comparison", "fronts", "missing", None, "",
                                 f"no measured record {_data().name}/{code}.txt"))
                continue
            for phase in ("fluid", "grain"):
                v = s[phase]
                if v is None:
                    continue
                if v["status"] != "ok":
                    rows.append(_row(code, "comparison", f"{phase}_front_rms", "missing", None,
                                     "m", v["reason"], score=v))
                    continue
                rows.append(_row(code, "comparison", f"{phase}_front_rms", "ok", v["rms"], "m",
                                 _describe(phase, v), score=v))
                for key, units in (("rms_rel", "1"), ("final_error", "m"), ("final_rel", "1"),
                                   ("bias", "m"), ("uncertainty_rms", "m"),
                                   ("rms_over_uncertainty", "1"), ("n_vanished", "1")):
                    rows.append(_row(code, "comparison", f"{phase}_front_{key}", "ok",
                                     _num(v[key]), units, ""))
                for k, rms in enumerate(v["rms_camera"], start=1):
                    rows.append(_row(code, "comparison", f"{phase}_front_rms_camera{k}",
                                     "ok" if rms is not None else "missing", rms, "m",
                                     "" if rms is not None else f"camera {k} sees no front"))
            if s["lead"] is not None:
                lead = s["lead"]
                rows.append(_row(code, "comparison", "fluid_lead_sign_fraction",
                                 lead["status"], lead.get("fraction"), "1",
                                 lead.get("reason", ""), score=lead))
            rows += self._delay_rows(code, ds)
            rows += self._definition_rows(code, ds)
        return rows

    def _delay_rows(self, code, ds):
        """Scores with the model released 0-0.1 s after frame 0: whole record and its early
        part (t ≤ EARLY √(9.81/G))."""
        from graflow.comparison.fronts import FrontRecord, score_front

        c = conditions()[code]
        early = EARLY * math.sqrt(G1 / c.gravity)
        record = load_record(code)
        t, rf, rp = self.model_fronts(code, ds)
        rows = []
        for phase, r in (("fluid", rf), ("grain", rp)):
            if r is None:
                continue
            rec = record[phase]
            cut = rec.time <= early
            part = FrontRecord(phase, rec.time[cut], tuple(cam[cut] for cam in rec.cameras))
            for delay in DELAYS:
                whole = score_front(t, r, rec, c.r0, delay)
                if whole["status"] != "ok":
                    continue
                e = score_front(t, r, part, c.r0, delay)
                e_rms = e.get("rms") if e["status"] == "ok" else None
                rows.append(_row(code, "release_delay", f"{phase}@{delay:g}s", "ok",
                                 whole["rms"], "m",
                                 f"whole-record RMS {whole['rms'] * 100:.3g} cm, early "
                                 f"(t ≤ {early:.3g} s) RMS {_num_cm(e_rms)} cm",
                                 score={"delay": delay, "phase": phase, "rms": whole["rms"],
                                        "early_rms": e_rms, "early_end": early}))
        return rows

    def _definition_rows(self, code, ds):
        from graflow.comparison import fronts as F

        c = conditions()[code]
        record = load_record(code)
        t = F.times(ds)
        defs = {}
        if c.has_grains:
            d = c.diameter
            rp = F.grain_front(ds, self.grain_threshold * d, c.packing)
            for k in (0.125, 0.5, 1.0):
                defs[f"fluid: film {k:g} d"] = ("fluid", F.fluid_front(ds, k * d, edge=rp))
            defs["fluid: film 1 mm"] = ("fluid", F.fluid_front(ds, 1e-3, edge=rp))
            for h in (1e-3, 1e-4):
                defs[f"fluid: thickness > {h * 1e3:g} mm"] = (
                    "fluid", F.threshold_front(ds, F.fluid_volume(ds), h))
            for k in (0.125, 0.5):
                defs[f"grain: volume > {k:g} d"] = ("grain", F.grain_front(ds, k * d, c.packing))
            defs["grain: volume > 1 mm"] = ("grain", F.grain_front(ds, 1e-3, c.packing))
        else:
            for h in (5e-4, 2e-3):
                defs[f"fluid: film {h * 1e3:g} mm"] = ("fluid", F.fluid_front(ds, h))
            for h in (1e-3, 1e-4):
                defs[f"fluid: thickness > {h * 1e3:g} mm"] = (
                    "fluid", F.threshold_front(ds, F.fluid_volume(ds), h))
        rows = []
        for label, (phase, r) in defs.items():
            v = F.score_front(t, r, record[phase], c.r0, self.release_delay)
            ok = v["status"] == "ok"
            rows.append(_row(code, "front_definition", label, v["status"],
                             v["rms"] if ok else None, "m",
                             (f"RMS {v['rms'] * 100:.3g} cm, final error "
                              f"{_cm(v['final_error'])}, vanished at {v['n_vanished']} frames"
                              if ok else v["reason"]), score=v))
        return rows

    def _variant_rows(self, results, variants):
        rows = []
        for label, runs in variants.items():
            for code, ds in runs.items():
                base = self.scores(code, results[code]) if code in results else None
                s = self.scores(code, ds)
                if s is None or base is None:
                    continue
                for phase in ("fluid", "grain"):
                    v, b = s[phase], base[phase]
                    if v is None or v["status"] != "ok" or b["status"] != "ok":
                        continue
                    rows.append(_row(code, "score_sensitivity", f"{label}: {phase}", "ok",
                                     v["rms"], "m",
                                     f"RMS {v['rms'] * 100:.3g} cm (case {b['rms'] * 100:.3g} "
                                     f"cm, change {(v['rms'] - b['rms']) * 100:+.3g} cm); "
                                     f"final error {_cm(v['final_error'])} (case "
                                     f"{_cm(b['final_error'])}); vanished {v['n_vanished']}",
                                     score={"label": label, "phase": phase, "rms": v["rms"],
                                            "base_rms": b["rms"],
                                            "final_error": v["final_error"],
                                            "base_final_error": b["final_error"]}))
        return rows

    # --- report (campaign hook) -----------------------------------------------------------

    def report_sections(self, entry, rows, out_dir):
        """The fronts section of report.md: criteria and release, the scores per run and
        phase, the summary by gravity, bead size and fluid, the fluid-lead agreement, the
        release-delay, front-definition and open-parameter sensitivities, the front plots
        (written under plots/<case>/ from the runs' NetCDF files)."""
        try:
            lines = _sections(self, entry, rows, Path(out_dir))
        except Exception as exc:  # noqa: BLE001 - the rest of the report still matters
            lines = ["### Fronts against the measurements", "",
                     f"⚠ the section could not be written: {type(exc).__name__}: {exc}"]
        return lines + calibration_lines(calibration_file())


def calibration_file() -> Path:
    """The calibration result of the case shipped with it
    (``calibration/webb-2024/calibration.json`` next to this module: what
    ``graflow calibrate calibration/webb-2024.yaml`` wrote)."""
    return Path(__file__).resolve().parent / "calibration" / "webb-2024" / "calibration.json"


def calibration_lines(path: Path) -> list[str]:
    """The report's calibration section from a ``graflow calibrate`` result (nothing when
    there is none): the fitted values with their uncertainty, set apart from the unfitted
    defaults the rest of the report uses, and the scores of the fit and held-out runs with
    either."""
    import json

    try:
        summary = json.loads(Path(path).read_text(encoding="utf-8"))
    except FileNotFoundError:
        return []
    except (OSError, ValueError) as exc:
        return ["### Calibration (fitted values; not used above)", "",
                f"⚠ the calibration result {path} could not be read: {exc}", ""]
    fit, test = summary["fit"], summary.get("test") or {}
    defaults = summary.get("defaults") or {}
    spec = summary.get("spec") or {}
    cells = (spec.get("case") or {}).get("cells")
    cm = lambda v: "—" if v is None else f"{v * 100:.3g}"
    lines = ["### Calibration (fitted values; not used above)", "",
             "Everything above runs the case's **unfitted defaults** (the docstring's "
             "choices). Separately, `graflow calibrate` fitted "
             + ", ".join(f"`{p}`" for p in summary["parameters"])
             + f" on {', '.join(summary['fit_runs'])} only"
             + (f" ({cells} cells)" if cells else "") + ", minimising the RMS front-radius "
             "error over every scored frame of its fluid and grain fronts (the case's own "
             "scores, camera mean, whole record; a vanished model front counts with the "
             "front's travel), and scored the fitted values on runs not used for the fit: "
             + (", ".join(test.get("runs", [])) or "none") + ". The values below are not "
             "the case's defaults; rerun the campaign with them to use them.", "",
             "| parameter | unfitted default | fitted | 95 % region | bounds |",
             "|---|---:|---:|---|---|"]
    for name, f in summary["parameters"].items():
        d = (defaults.get("values") or {}).get(name)
        edge = " (reaches a bound)" if f.get("region_reaches_a_bound") else ""
        lines.append(f"| `{name}` | {'—' if d is None else format(d, '.4g')} | "
                     f"{f['value']:.4g} ± {f['uncertainty']:.2g} | "
                     f"[{f['low']:.4g}, {f['high']:.4g}]{edge} | "
                     f"[{f['bounds'][0]:g}, {f['bounds'][1]:g}] |")
    lines += ["", "RMS front-radius error [cm] with either set of values:", "",
              "| run | role | phase | unfitted defaults | fitted |", "|---|---|---|---:|---:|"]
    fitted_scores = [("fit", r) for r in fit.get("scores", [])] + [
        ("held out", r) for r in test.get("scores", [])]
    default_scores = {(r["run"], r.get("phase")): r for r in
                      (defaults.get("fit") or {}).get("scores", [])
                      + (defaults.get("test") or {}).get("scores", [])}
    for role, r in fitted_scores:
        d = default_scores.get((r["run"], r.get("phase"))) or {}
        lines.append(f"| {r['run']} | {role} | {r.get('phase') or '—'} | "
                     f"{cm(d.get('rms'))} | {cm(r.get('rms'))} |")
    total = lambda d: cm((d or {}).get("rms"))
    lines += ["", f"All fronts of the fit runs: {total(defaults.get('fit'))} cm with the "
              f"defaults, {cm(fit.get('rms'))} cm fitted; of the held-out runs: "
              f"{total(defaults.get('test'))} cm with the defaults, {total(test)} cm fitted. "
              "The uncertainty is the extent of the confidence region of nonlinear least "
              "squares, which counts every frame as an independent measurement: successive "
              "frames are correlated, so it understates the real uncertainty; a region that "
              "reaches a bound means the data want a value beyond it.", ""]
    return lines


def _volume_rows(code, ds) -> list[dict]:
    """Relative change of each phase's volume ∫ h 2πr dr between the first and the last
    output (the campaign's conservation table sums h dx, a plane flow's measure)."""
    from .common import volumes

    c = conditions().get(code)
    if c is None or ds.sizes.get("time", 0) == 0:
        return []
    rows = []
    for phase, v in zip(("grain", "fluid"), volumes(ds, c.packing, axisymmetric=True)):
        v = np.asarray(v, float)
        if v[0] > 0:
            rows.append(_row(code, "axisymmetric_conservation", f"{phase}_volume_change", "ok",
                             float(v[-1] / v[0] - 1.0), "1",
                             f"{v[0]:.9g} → {v[-1]:.9g} m3 (∫ h 2πr dr)"))
    return rows


def _num(x):
    return None if x is None or not np.isfinite(x) else float(x)


def _cm(x):
    return "—" if x is None or not np.isfinite(x) else f"{x * 100:+.3g} cm"


def _describe(phase, v) -> str:
    if v["status"] != "ok":
        return f"{phase} front: {v['reason']}"
    cams = ", ".join(f"camera {k} {r * 100:.3g} cm" if r is not None else f"camera {k} —"
                     for k, r in enumerate(v["rms_camera"], start=1))
    vanished = (f"; VANISHED in the model at {v['n_vanished']} frames from t = "
                f"{v['first_vanished']:.3g} s" if v["n_vanished"] else "")
    return (f"{phase} front RMS {v['rms'] * 100:.3g} cm = {v['rms_rel']:.2f} of its "
            f"{v['travel'] * 100:.3g} cm travel ({cams}); final error "
            f"{_cm(v['final_error'])} ({fmt(v['final_rel'], 2)} of the travel); camera spread "
            f"{fmt(v['uncertainty_rms'] * 100, 2)} cm RMS (error/spread "
            f"{fmt(v['rms_over_uncertainty'], 3)}), {v['n_scored']} of {v['n_measured']} "
            f"measured frames scored, {v['n_gap']} in gaps{vanished}")


def _row(run, kind, metric, status, value, units, detail, score=None) -> dict:
    from .base import metric_row

    return metric_row(run, kind, metric, status, value, units, detail, score)


def _sections(case: Webb2024, entry, rows, out_dir: Path) -> list[str]:
    import xarray as xr

    from graflow.campaign.front_plots import delay_figure, front_figure, summary_figure
    from graflow.comparison.fronts import LEAD_DEADBAND

    name = entry["name"]
    mine = [r for r in rows if r["case"] == name]
    table = conditions()
    score = {(r["run"], r["metric"]): r.get("score") for r in mine
             if r["kind"] == "comparison" and r.get("score") is not None}
    lines = ["### Fronts against the measurements", "",
             f"Measured: `{_data()}` (Webb 2024, Zenodo doi:10.5281/zenodo.10912850, "
             f"CC BY 4.0), frame k at t = k/{FPS:g} s. Each phase's front is the mean of the "
             "two cameras where both see one, the one that does elsewhere; half their "
             "difference is the measurement's spread, against which each error is set "
             "(error/spread: RMS error over the RMS spread). Every frame of the record is "
             "scored; frames where no camera sees a front are gaps; a model front that "
             "vanishes is counted as "
             "vanished, never held.", "",
             f"**Release:** the model starts from rest at t = 0 = frame 0 + "
             f"{case.release_delay:g} s (the upstream README: frame times are the time "
             "after collapse initiation; the data give no lift speed or release time). "
             "Release-delay sensitivity below.", "",
             f"**Front criteria:** grain front: the farthest radius where the grain volume "
             f"per bed area φ^g h^g + h^m φ^s exceeds {case.grain_threshold:g} d (d the bead "
             f"diameter); fluid front: the fluid beyond the grain front (free water and the "
             f"pores of any mixture there) spread as a film {case.film:g} d deep, r_f = "
             f"√(r_p² + V/(π·{case.film:g} d)); pure-fluid runs: the water beyond the last "
             f"{WATER_FILM * 1e3:g} mm of depth spread {WATER_FILM * 1e3:g} mm deep. A lead "
             f"below {LEAD_DEADBAND * 1e3:g} mm counts as no lead.", ""]
    vol = [r for r in mine if r["kind"] == "axisymmetric_conservation"]
    if vol:
        lines += ["**Volume in the plane of revolution** (the conservation table above sums "
                  "h dx, the measure of a plane flow; these runs are axisymmetric): relative "
                  "change of ∫ h 2πr dr between the first and the last output: "
                  + ", ".join(f"{r['run']} {r['metric'].split('_')[0]} {r['value']:.2e}"
                              for r in vol), ""]
    kaolin = [r for r in entry["runs"] if r in table and table[r].newtonian_stand_in]
    if kaolin:
        lines += ["**Newtonian stand-in:** " + ", ".join(kaolin) + " are kaolin suspensions "
                  "(non-Newtonian), run as Newtonian fluids with the table's representative "
                  "viscosity μ_f (upstream README: 'based on the characteristic shear rate of "
                  "the collapse', Thesis Appendix A.3.2); no yield stress.", ""]
    lines += ["| run | N | beads | fluid | phase | RMS [cm] | RMS / travel | final error [cm] "
              "| final / travel | spread [cm] | error / spread | camera 1 [cm] | camera 2 "
              "[cm] | scored / measured | gaps | vanished |",
              "|---|---:|---:|---|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|"]
    groups: dict[tuple, dict[str, list]] = {}
    no_record = []
    for run in entry["runs"]:
        c = table.get(run)
        if c is None:
            continue
        fluid = c.fluid_name + (" (Newtonian stand-in)" if c.newtonian_stand_in else "")
        key = (c.gravity_label, f"{c.bead_mm} mm" if c.has_grains else "none", fluid)
        g = groups.setdefault(key, {"n": [], "fluid": [], "grain": [], "fluid_final": [],
                                    "grain_final": [], "lead": []})
        found = False
        for phase in ("fluid", "grain"):
            v = score.get((run, f"{phase}_front_rms"))
            if v is None:
                continue
            found = True
            if v.get("status") != "ok":
                lines.append(f"| {run} | {c.n:.3g} | {key[1]} | {fluid} | {phase} | — | — | "
                             f"— | — | — | — | — | — | — | — | {v.get('reason', '')} |")
                continue
            cam = ["—" if x is None else f"{x * 100:.3g}" for x in v["rms_camera"]] + ["—"]
            lines.append(
                f"| {run} | {c.n:.3g} | {key[1]} | {fluid} | {phase} | {v['rms'] * 100:.3g} | "
                f"{fmt(v['rms_rel'], 3)} | {_cm(v['final_error'])} | {fmt(v['final_rel'], 3)} | "
                f"{fmt(v['uncertainty_rms'] * 100, 2)} | {fmt(v['rms_over_uncertainty'], 3)} | "
                f"{cam[0]} | {cam[1]} | {v['n_scored']} / {v['n_measured']} | {v['n_gap']} | "
                f"{v['n_vanished']} |")
            g[phase].append(v["rms_rel"])
            g[f"{phase}_final"].append(v["final_rel"])
        lead = score.get((run, "fluid_lead_sign_fraction"))
        if lead is not None and lead.get("status") == "ok":
            g["lead"].append(lead["fraction"])
        if found:
            g["n"].append(run)
        else:
            no_record.append(run)
    if no_record:
        lines += ["", "Runs without a measured record (not scored): " + ", ".join(no_record)]
    mean = lambda v: fmt(float(np.mean(v)), 3) if v else "—"
    lines += ["", "#### Summary by gravity, bead size and fluid", "",
              "Means over the scored runs of each group (errors relative to the front's "
              "travel, the measured final radius minus r0).", "",
              "| gravity | beads | fluid | runs | fluid RMS / travel | grain RMS / travel | "
              "fluid final / travel | grain final / travel | fluid-lead sign agreement |",
              "|---|---|---|---:|---:|---:|---:|---:|---:|"]
    for key, g in sorted(groups.items(), key=lambda kv: (float(kv[0][0].split()[0]), kv[0][1:])):
        if g["n"]:
            lines.append(f"| {key[0]} | {key[1]} | {key[2]} | {len(g['n'])} | "
                         f"{mean(g['fluid'])} | {mean(g['grain'])} | {mean(g['fluid_final'])} | "
                         f"{mean(g['grain_final'])} | {mean(g['lead'])} |")
    leads = [(r["run"], r.get("score")) for r in mine if r["metric"] == "fluid_lead_sign_fraction"]
    if leads:
        lines += ["", "#### Fluid leads the grains", "",
                  "Share of the frames (both fronts measured and modelled) at which the "
                  "model's lead r_f − r_p has the measured sign.", "",
                  "| run | same sign | frames | measured lead > 0 | model lead > 0 | mean lead "
                  "measured [mm] | mean lead model [mm] |", "|---|---:|---:|---:|---:|---:|---:|"]
        for run, v in leads:
            if v and v.get("status") == "ok":
                lines.append(f"| {run} | {v['fraction']:.0%} | {v['n_frames']} | "
                             f"{v['measured_positive']:.0%} | {v['model_positive']:.0%} | "
                             f"{v['mean_lead_measured'] * 1e3:.3g} | "
                             f"{v['mean_lead_model'] * 1e3:.3g} |")
    # release delay
    delay = [r for r in mine if r["kind"] == "release_delay"]
    plots: list[str] = []
    if delay:
        lines += ["", "#### Release delay", "",
                  "The model released d s after frame 0 (a shift of its time origin; before "
                  "its release it stands at its initial state). RMS over the whole record and "
                  f"over its early part (t ≤ {EARLY:g} s √(9.81/G)); 'explained': the share of "
                  "the early RMS at no delay that the best delay removes.", "",
                  "| run | phase | " + " | ".join(f"{d:g} s" for d in DELAYS)
                  + " | explained (best delay) |", "|---|---|" + "---:|" * (len(DELAYS) + 1)]
        by = {}
        for r in delay:
            s = r["score"]
            by.setdefault((r["run"], s["phase"]), {})[s["delay"]] = s
        for (run, phase), d in by.items():
            early = [d[k]["early_rms"] if k in d else None for k in DELAYS]
            cells = [f"{d[k]['rms'] * 100:.3g} ({_num_cm(d[k]['early_rms'])})" if k in d
                     else "—" for k in DELAYS]
            ok = [(e, k) for e, k in zip(early, DELAYS) if e is not None]
            expl = "—"
            if ok and early[0]:
                best, k = min(ok)
                expl = f"{1 - best / early[0]:.0%} ({k:g} s)"
            lines.append(f"| {run} | {phase} | " + " | ".join(cells) + f" | {expl} |")
        lines.append("")
        lines.append("Cells: whole-record RMS [cm] (early RMS [cm]).")
        for run in {r for r, _ in by}:
            whole = {p: [by[(run, p)][k]["rms"] if k in by[(run, p)] else None for k in DELAYS]
                     for (r2, p) in by if r2 == run}
            early = {p: [by[(run, p)][k]["early_rms"] if k in by[(run, p)] else None
                         for k in DELAYS] for (r2, p) in by if r2 == run}
            path = out_dir / "plots" / name / run / "release_delay.png"
            _save(delay_figure(DELAYS, early, whole, run), path)
            plots.append(f"[{run} release delay]({path.relative_to(out_dir).as_posix()})")
    defs = [r for r in mine if r["kind"] == "front_definition"]
    if defs:
        lines += ["", "#### Sensitivity to the front definition", "",
                  "The same runs scored with other front criteria (the case's own in the table "
                  "above); 'thickness > h' is the plain threshold (its front jumps when a film "
                  "crosses h).", "", "| run | definition | RMS [cm] | detail |",
                  "|---|---|---:|---|"]
        lines += [f"| {r['run']} | {r['metric']} | "
                  f"{'—' if r['value'] is None else format(r['value'] * 100, '.3g')} | "
                  f"{r['detail']} |" for r in defs]
    sens = [r for r in mine if r["kind"] == "score_sensitivity"]
    if sens:
        lines += ["", "#### Sensitivity of the scores to the values the experiments leave open",
                  "", "Each open value changed in turn (case docstring, docs/cases.md); "
                  "nothing is fitted to the measured runs.", "",
                  "| choice: phase | run | RMS [cm] | detail |", "|---|---|---:|---|"]
        lines += [f"| {r['metric']} | {r['run']} | {r['value'] * 100:.3g} | {r['detail']} |"
                  for r in sens]
    # front plots from the NetCDF files
    labels, rel = [], {"fluid": [], "grain": []}
    for run, info in entry["runs"].items():
        if not info.get("file") or run not in table:
            continue
        c = table[run]
        with xr.open_dataset(out_dir / info["file"]) as ds:
            ds.load()
            t, rf, rp = case.model_fronts(run, ds)
        record = load_record(run) or {}
        model = {"fluid": (t, rf)} | ({"grain": (t, rp)} if rp is not None else {})
        title = (f"{run}: {c.bead_mm} mm beads, " if c.has_grains else f"{run}: ") \
            + f"{c.fluid_name}, {c.gravity_label}"
        path = out_dir / "plots" / name / run / "fronts.png"
        _save(front_figure(title, {p: record.get(p) for p in model}, model,
                           case.release_delay, c.r0), path)
        plots.append(f"[{run} fronts]({path.relative_to(out_dir).as_posix()})")
        if record:
            labels.append(run)
            for phase in rel:
                v = score.get((run, f"{phase}_front_rms"))
                rel[phase].append(v["rms_rel"] if v and v.get("status") == "ok" else None)
    if labels:
        path = out_dir / "plots" / name / "front_errors.png"
        _save(summary_figure(labels, rel, case.tolerance), path)
        plots.append(f"[front errors]({path.relative_to(out_dir).as_posix()})")
    lines += ["", "Front plots: " + (", ".join(plots) if plots else "none"), ""]
    return lines


def _num_cm(x):
    return "—" if x is None or not np.isfinite(x) else f"{x * 100:.3g}"


def _save(fig, path: Path) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, format="png")
