"""``report.md`` of a campaign: one section per case."""

from __future__ import annotations

from pathlib import Path

MARKS = {True: "✔", False: "✘", None: "?"}


def _cell(text: object) -> str:
    return str(text).replace("|", "\\|").replace("\n", " ")


def _fmt(value: float | None, spec: str = ".3g") -> str:
    return "—" if value is None else format(value, spec)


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
            lines.append(f"- ⚠ **{r['metric']}**: {r['detail']}")
            continue
        desc = f" — {r['description']}" if r.get("description") else ""
        lines.append(f"- {MARKS[r['passed']]} **{r['metric']}**{desc}: {r['detail']}")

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
            value = r.get("value")
            value = _fmt(value, ".4g") if isinstance(value, (int, float)) else _cell(value or "")
            lines.append(f"| {r['run'] or '—'} | {_cell(r['metric'])} | {r['status']} | "
                         f"{value} {r.get('units') or ''} | {_cell(r.get('detail', ''))} |")

    res = [r for r in mine if r["kind"] == "resolution"]
    if res:
        lines += ["", "### Resolution check", "",
                  "Every run again at twice the resolution; the change of the final front is "
                  "set against the run's error against the measurements where there is one.",
                  "", "| run | front change [m] | detail |", "|---|---:|---|"]
        lines += [f"| {r['run']} | {r['value']:.4g} | {_cell(r['detail'])} |" for r in res]
    sens = [r for r in mine if r["kind"] == "sensitivity"]
    if sens:
        lines += ["", "### Sensitivity to the values the paper leaves open", "",
                  "The case rerun with another choice of each value it had to choose (see the "
                  "case's docstring); the change of the final front and profile.", "",
                  "| choice | run | front change [m] | detail |", "|---|---|---:|---|"]
        lines += [f"| {_cell(r['metric'])} | {r['run']} | {_fmt(r['value'], '.4g')} | "
                  f"{_cell(r['detail'])} |" for r in sens]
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
                         else f"{r['value']:.3e}")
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
        lines += [f"| {r['run']} | {r['metric']} | {r['value']:.3g} | {_cell(r['detail'])} |"
                  for r in pore]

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
