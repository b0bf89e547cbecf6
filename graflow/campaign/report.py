"""``report.md`` of a campaign: one section per case."""

from __future__ import annotations

import math
import re
from pathlib import Path

from graflow.campaign.resolution import RUNOUT_FRACTION

MARKS = {True: "✔", False: "✘", None: "?"}
MISSING = "missing"
#: a number that is not one in a detail text ("nan", "nan cm", "inf m"): written "missing"
_NOT_A_NUMBER = re.compile(r"(?<![\w.])[-+]?(?:nan|inf)(?:\s*(?:cm|mm|km|m|s|%))?(?![\w])",
                           re.IGNORECASE)


def _cell(text: object) -> str:
    return _text(text).replace("|", "\\|").replace("\n", " ")


def _text(text: object) -> str:
    """A detail text with its not-a-number values written "missing"."""
    return _NOT_A_NUMBER.sub(MISSING, str(text))


def _value(r: dict) -> str:
    """The value of a comparison row with its units; "missing" where there is none."""
    value = r.get("value")
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        return _cell(value) if value not in (None, "") else MISSING
    text = _fmt(float(value), ".4g")
    return text if text == MISSING else f"{text} {r.get('units') or ''}".strip()


def _fmt(value: float | None, spec: str = ".3g") -> str:
    """A number, "—" where there is none to give (not applicable), "missing" where it could
    not be computed (NaN, infinite)."""
    if value is None:
        return "—"
    if isinstance(value, float) and not math.isfinite(value):
        return MISSING
    return format(value, spec)


TOLERANCE_RULE = (
    "Each front change is set against a tolerance: the measurement uncertainty of the "
    f"front where the case states one, else {RUNOUT_FRACTION:.0%} of the run's run-out (its "
    "final minus its initial front; the domain length where the front does not travel), "
    "never less than one cell; ✔ within it, ✘ beyond, ? no front.")


def _check_table(rows: list[dict], title: str, intro: str) -> list[str]:
    """The lines of a convergence check's section (nothing without rows): each run's front
    change against its tolerance."""
    if not rows:
        return []
    return ["", f"### {title}", "", intro, "",
            "| run | front change | tolerance [m] | within | detail |",
            "|---|---:|---:|:---:|---|"] + [
        f"| {r['run']} | {_front(r)} | {_tolerance(r)} | {MARKS[r.get('passed')]} | "
        f"{_cell(r['detail'])} |" for r in rows]


def _front(r: dict) -> str:
    """The front change of a row as computed ("—" where not run)."""
    if r.get("status") == "not applicable":
        return "—"
    if r.get("front_change"):
        return _cell(r["front_change"])
    return _fmt(r.get("value"), ".3g")


def _tolerance(r: dict) -> str:
    tol, dx = r.get("tolerance_m"), r.get("dx_m")
    if not isinstance(tol, (int, float)):
        return "—"
    if isinstance(dx, (int, float)) and math.isfinite(dx) and dx > 0:
        from graflow.campaign.resolution import rounded

        return rounded(tol, dx / 4)
    return f"{tol:.3g}"


def case_section(entry: dict, rows: list[dict], out_dir: Path, data_dir: Path) -> str:
    """Markdown of one case; ``entry`` is the case's record built by run_campaign."""
    name, case = entry["name"], entry["case"]
    lines = [f"## {name}: {type(case).title}", "",
             f"**Reference:** {type(case).reference}", "",
             f"**Resolution:** {case.cells} cells (case parameter `cells`"
             + (", set by --cells" if entry["cells_override"] else ", the case default")
             + "); per run: "
             + ", ".join(f"{r} {s.domain.cells} cells (dx = {s.domain.dx:.4g} m)"
                         for r, s in entry["scenes"].items()), "",
             "### Runs", "",
             "| run | steps | wall time [s] | status | solver paths |",
             "|---|---:|---:|---|---|"]
    for run, info in entry["runs"].items():
        status = info["status"] + "".join(f"; {info[k]}" for k in ("failure", "output_error")
                                          if info.get(k))
        lines.append(f"| {run} | {info['steps']} | {info['wall_time_s']:.3g} | "
                     f"{_cell(status)} | {', '.join(info['paths'])} |")

    mine = [r for r in rows if r["case"] == name]
    lines += ["", "### Signatures", ""]
    sigs = [r for r in mine if r["kind"] == "signature"]
    if not sigs:
        lines.append("The case defines no signature.")
    for r in sigs:
        if r["status"] == "error":
            lines.append(f"- ⚠ **{r['metric']}**: {_text(r['detail'])}")
            continue
        desc = f" — {r['description']}" if r.get("description") else ""
        lines.append(f"- {MARKS[r['passed']]} **{r['metric']}**{desc}: {_text(r['detail'])}")

    lines += ["", "### Comparison with measurements", ""]
    comp = [r for r in mine if r["kind"] in ("comparison", "data")]
    info = entry["data"]
    case = entry.get("case")
    folder = Path(data_dir) / (getattr(case, "data_folder", None) or name)
    if getattr(case, "compared_in_signatures", False):
        lines.append(f"measured data in {folder}/ (see its README.md) are compared in the "
                     "signatures above")
    elif not info["present"]:
        lines.append(f"no measured data in {folder}/: see {folder / 'README.md'}")
        if info["missing"]:
            lines.append("")
            lines.append("missing files: " + ", ".join(f"`{f}`" for f in info["missing"]))
    else:
        if info["note"]:
            lines += [f"*{info['note']}*", ""]
        lines += ["| run | metric | status | value | detail |", "|---|---|---|---:|---|"]
        for r in comp:
            lines.append(f"| {r['run'] or '—'} | {_cell(r['metric'])} | {r['status']} | "
                         f"{_value(r)} | {_cell(r.get('detail', ''))} |")

    lines += _check_table(
        [r for r in mine if r["kind"] == "resolution"], "Resolution check",
        "Every run again at twice the resolution. " + TOLERANCE_RULE + " Between N and 2N "
        "cells a front (a cell centre) moves by an odd number of quarter cells of the N-cell "
        "run: the change is given to that.")
    lines += _check_table(
        [r for r in mine if r["kind"] == "time_step"], "Time-step check",
        "Every run again at half its Courant number, on the same grid (fronts move by whole "
        "cells). " + TOLERANCE_RULE + " The change of the profile is set beside the one "
        "between N and 2N cells (resolution check): where it is far below it, the time step "
        "is not what limits the run's accuracy.")
    sens = [r for r in mine if r["kind"] == "sensitivity"]
    if sens:
        lines += ["", "### Sensitivity to the values the paper leaves open", "",
                  "The case rerun with another choice of each value it had to choose (see the "
                  "case's docstring); the change of the final front (in whole cells: both "
                  "runs share the grid) and profile. " + TOLERANCE_RULE + " ✘: the result "
                  "depends on the choice beyond the tolerance.", "",
                  "| choice | run | front change [m] | detail | tolerance [m] | within |",
                  "|---|---|---:|---|---:|:---:|"]
        lines += [f"| {_cell(r['metric'])} | {r['run']} | {_front(r)} | "
                  f"{_cell(r['detail'])} | {_tolerance(r)} | "
                  f"{'—' if r['status'] == 'not applicable' else MARKS[r.get('passed')]} |"
                  for r in sens]
    lines += ["", "### Conservation", "",
              "Relative change of the total volume of each phase between the first and the "
              "last output (volume leaving through an outflow boundary counts as a "
              "change).", "",
              "| run | grain volume change | fluid volume change |", "|---|---:|---:|"]
    for run in entry["runs"]:
        vals = {r["metric"]: r for r in mine if r["kind"] == "conservation" and r["run"] == run}
        cells = []
        for phase in ("grain", "fluid"):
            r = vals.get(f"{phase}_volume_change")
            cells.append("—" if r is None or r["value"] is None
                         else _fmt(float(r["value"]), ".3e"))
        lines.append(f"| {run} | {cells[0]} | {cells[1]} |")
    pore = [r for r in mine if r["kind"] == "pore_pressure" and r["value"] is not None]
    if pore:
        lines += ["", "### Pore pressure at the bed", "",
                  "Largest excess pore pressure p_e relative to the buoyant overburden "
                  "p_c + p_e over every output time and mixture cell: `excess` is at most 1 "
                  "(the bed contacts at most liquefied); `suction` above 1 means the Darcy "
                  "suction of a dilating mixture more than doubles the load on the bed "
                  "contacts (docs/two-phase.md, Section 3.3).", "",
                  "| run | metric | value | where |", "|---|---|---:|---|"]
        lines += [f"| {r['run']} | {r['metric']} | {_fmt(float(r['value']))} | "
                  f"{_cell(r['detail'])} |" for r in pore]

    extra = getattr(case, "report_sections", None)  # the case's own sections, if any
    if extra is not None:
        lines += ["", *extra(entry, rows, out_dir)]
    lines += ["", "### Plots", ""]
    for run, paths in entry["plots"].items():
        if not paths:
            lines.append(f"- {run}: no plot (no output time)")
            continue
        links = ", ".join(f"[{Path(p).name}]({Path(p).relative_to(out_dir).as_posix()})"
                          for p in paths)
        lines.append(f"- {run}: {links}")
    lines += ["", "NetCDF output: " + ", ".join(
        f"[{run}](runs/{name}/{run}.nc)" for run in entry["runs"]), ""]
    return "\n".join(lines)


def report(entries: list[dict], rows: list[dict], out_dir: Path, data_dir: Path,
           provenance: dict) -> str:
    counts = {s: sum(1 for r in rows if r["kind"] == "signature" and r["status"] == s)
              for s in ("passed", "failed", "undecided", "error")}
    head = ["# graflow campaign: " + ", ".join(e["name"] for e in entries), "",
            f"graflow {provenance['graflow_version']}, "
            + (f"commit `{provenance['git_commit']}`" if provenance.get("git_commit")
               else provenance.get("graflow_origin", "commit unknown"))
            + f", {provenance['start']} → "
            f"{provenance['end']} (UTC); configuration in [config.json](config.json), "
            "provenance in [provenance.json](provenance.json), every metric in "
            "[metrics.json](metrics.json) / [metrics.csv](metrics.csv).", "",
            f"Signatures: {counts['passed']} ✔, {counts['failed']} ✘, "
            f"{counts['undecided']} ? (undecided)"
            + (f", {counts['error']} errors" if counts["error"] else "") + ".", ""]
    return "\n".join(head) + "\n" + "\n".join(
        case_section(e, rows, out_dir, data_dir) for e in entries)
