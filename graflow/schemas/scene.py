"""The complete scene description: :class:`Scene`.

A scene gathers the domain, bed geometry, media, initial state, numerics and
gauges of one simulation. Cross-section consistency (a layer needs its
medium, the mixture layer both media; initial data valid at every cell centre,
the mixture's solid volume fraction within (0, mixture.max_volume_fraction];
gauges inside the domain) is checked here; per-section bounds are checked by the section models.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from pydantic import model_validator

from graflow.schemas.base import NO_UNITS, SchemaModel, SchemaProblems, quantity
from graflow.schemas import limits
from graflow.schemas.errors import SceneError
from graflow.schemas.bed import Bed, BedSegment, ConstantBed, SegmentedBed, TableBed
from graflow.schemas.domain import Boundary, Domain
from graflow.schemas.gauges import Gauges, Station
from graflow.schemas.initial import InitialState, LayerInitial, MixtureInitial
from graflow.schemas.media import CoulombRheology, Fluid, Grains, MuIRheology, MuIvRheology, Rheology
from graflow.schemas.mixture import Mixture, MixtureRheology
from graflow.schemas.numerics import Numerics
from graflow.schemas.profiles import Box, Gaussian, Profile, ProfileTable, Ramp, Shape, Trapezoid

__all__ = [
    "Bed",
    "BedSegment",
    "Boundary",
    "Box",
    "ConstantBed",
    "CoulombRheology",
    "Domain",
    "Fluid",
    "Gauges",
    "Gaussian",
    "Grains",
    "InitialState",
    "LayerInitial",
    "Mixture",
    "MixtureInitial",
    "MixtureRheology",
    "MuIRheology",
    "MuIvRheology",
    "Numerics",
    "Profile",
    "ProfileTable",
    "Ramp",
    "Rheology",
    "Scene",
    "SegmentedBed",
    "Shape",
    "Station",
    "TableBed",
    "Trapezoid",
]


#: ``graflow run`` warns where numerics.h_min exceeds this share of the deepest initial flow
#: (:meth:`Scene._dry_threshold_warnings`): the error it adds is then about 1 % or more
H_MIN_SHARE_WARNED = 1e-2


def _check_finite(problems: list, loc: tuple[str, ...], x: np.ndarray, values: np.ndarray) -> bool:
    """Append a problem unless ``values`` are finite at every cell centre; True if they are."""
    if np.all(np.isfinite(values)):
        return True
    i = int(np.argmax(~np.isfinite(values)))
    problems.append((loc, f"must be finite at every cell centre (non-finite at x = {x[i]:.6g})", float(values[i])))
    return False


def _check_thickness(problems: list, loc: tuple[str, ...], x: np.ndarray, h: np.ndarray) -> bool:
    """Append a problem unless ``h`` is finite and >= 0 at every cell centre; True if it is."""
    if not _check_finite(problems, loc, x, h):
        return False
    if h.min() < 0.0:
        i = int(np.argmin(h))
        problems.append((loc, f"must be >= 0 at every cell centre (minimum {h[i]:.6g} at x = {x[i]:.6g})", float(h[i])))
        return False
    return True


class Scene(SchemaModel):
    """A full graflow simulation scene (SI units; angles in degrees)."""

    title: str = quantity("graflow scene", description="short human-readable title", units=NO_UNITS)
    description: str = quantity("", description="free-text description of the scene", units=NO_UNITS)
    domain: Domain = quantity(description="computational domain and boundary conditions", units=NO_UNITS)
    bed: Bed = quantity(
        ConstantBed(),
        description="bed geometry: 'constant', 'segments' or 'table' (default: horizontal)",
        units=NO_UNITS,
    )
    fluid: Fluid | None = quantity(
        None, description="fluid properties; required by initial.fluid_layer and initial.mixture_layer",
        units=NO_UNITS,
    )
    grains: Grains | None = quantity(
        None, description="grain properties; required by initial.grain_layer and initial.mixture_layer",
        units=NO_UNITS,
    )
    mixture: Mixture = quantity(
        default_factory=Mixture,
        description="closures of the saturated grain–fluid mixture layer (dilatancy, μ(Iv)); defaults of Table 2",
        units=NO_UNITS,
    )
    initial: InitialState = quantity(description="initial layers (at least one)", units=NO_UNITS)
    numerics: Numerics = quantity(description="scheme parameters, end time and output schedule", units=NO_UNITS)
    gauges: Gauges | None = quantity(None, description="optional gauge stations", units=NO_UNITS)

    @model_validator(mode="after")
    def _check_consistency(self) -> Scene:
        problems: list[tuple[tuple[str | int, ...], str, Any]] = []
        nothing = SchemaProblems.NOTHING
        initial = self.initial
        layers = {  # name: (initial data, media it needs, its velocity profiles)
            "grain_layer": (initial.grain_layer, ("grains",), ("velocity",)),
            "fluid_layer": (initial.fluid_layer, ("fluid",), ("velocity",)),
            "mixture_layer": (initial.mixture_layer, ("fluid", "grains"), ("grain_velocity", "fluid_velocity")),
        }
        if all(layer is None for layer, _, _ in layers.values()):
            problems.append(
                (
                    ("initial",),
                    "give at least one of initial.grain_layer, initial.fluid_layer and initial.mixture_layer",
                    nothing,
                )
            )
        for medium in ("grains", "fluid"):
            needing = [f"initial.{n}" for n, (lay, media, _) in layers.items() if lay is not None and medium in media]
            if needing and getattr(self, medium) is None:
                what = "diameter, rheology, ..." if medium == "grains" else "density, viscosity, manning_n"
                given = " and ".join(needing) + (" is" if len(needing) == 1 else " are")
                problems.append(
                    ((medium,), f"{given} given but `{medium}` is missing: add a `{medium}:` section ({what})", nothing)
                )
        x = self.domain.cell_centres()
        for name, (layer, _, velocities) in layers.items():
            if layer is None:
                continue
            h = layer.thickness.evaluate(x)
            thickness_ok = _check_thickness(problems, ("initial", name, "thickness"), x, h)
            for velocity in velocities:
                _check_finite(problems, ("initial", name, velocity), x, getattr(layer, velocity).evaluate(x))
            if name == "mixture_layer" and thickness_ok:
                self._check_solid_fraction(problems, x, h)
        if self.gauges is not None:
            lo, hi = self.domain.origin, self.domain.origin + self.domain.length
            for i, st in enumerate(self.gauges.stations):
                if not lo <= st.x <= hi:
                    problems.append(
                        (("gauges", "stations", i, "x"), f"station must lie within the domain [{lo:g}, {hi:g}] m", st.x)
                    )
        if problems:
            raise SchemaProblems(problems)
        return self

    def _check_solid_fraction(self, problems: list, x: np.ndarray, h: np.ndarray) -> None:
        """φ^s of the initial mixture in (0, mixture.max_volume_fraction] wherever h^m > 0."""
        phi = self.initial.mixture_layer.solid_volume_fraction.evaluate(x)  # type: ignore[union-attr]
        if not _check_finite(problems, ("initial", "mixture_layer", "solid_volume_fraction"), x, phi):
            return
        hi = self.mixture.max_volume_fraction
        bad = (h > 0.0) & ~((phi > 0.0) & (phi <= hi))
        if bad.any():
            i = int(np.argmax(bad))
            problems.append(
                (
                    ("initial", "mixture_layer", "solid_volume_fraction"),
                    f"must lie in (0, {hi:g}] (mixture.max_volume_fraction) wherever the mixture thickness "
                    f"is > 0 (value {phi[i]:.6g} at x = {x[i]:.6g})",
                    float(phi[i]),
                )
            )

    def input_warnings(self) -> list[str]:
        """Valid settings that do not fit the run (an output or gauge interval longer than
        the run, a dry threshold that is not small against the flow): ``graflow run`` prints
        them and records them in the file."""
        warnings = self.numerics.schedule_warnings()
        warnings.extend(self._dry_threshold_warnings())
        if self.gauges is not None and self.gauges.interval > self.numerics.end_time:
            warnings.append(f"gauges.interval = {self.gauges.interval:g} s is longer than "
                            f"numerics.end_time = {self.numerics.end_time:g} s: the stations "
                            "sample only t = 0")
        return warnings

    def deepest_initial_flow(self) -> float:
        """The largest initial thickness of all layers together over the cell centres, in m
        (0 for a scene that starts dry)."""
        x = self.domain.cell_centres()
        total = np.zeros_like(x)
        for layer in (self.initial.grain_layer, self.initial.fluid_layer, self.initial.mixture_layer):
            if layer is not None:
                total += layer.thickness.evaluate(x)
        return float(total.max(initial=0.0))

    def _dry_threshold_warnings(self) -> list[str]:
        """``numerics.h_min`` above :data:`H_MIN_SHARE_WARNED` of the deepest initial flow (and
        a scene that holds no material at all).
        Layers thinner than h_min are dry for the scheme, so the thin margins of a flow lag:
        in Thacker's sloshing bowl the relative L1 error after one period is about h_min over
        the depth (measured: 2.0e-2 at 2 %, 1.0e-2 at 1 %, 1.1e-3 at 0.1 %; the scheme's own
        error at N = 800 is 8.8e-5; docs/numerics.md, "The dry threshold")."""
        deepest = self.deepest_initial_flow()
        h_min = self.numerics.h_min
        if deepest <= 0.0:
            return ["every initial layer is 0 m thick at every cell centre: the run holds no "
                    "material and nothing will move (give initial.*.thickness a value > 0)"]
        if h_min <= H_MIN_SHARE_WARNED * deepest:
            return []
        return [f"numerics.h_min = {h_min:g} m is {100.0 * h_min / deepest:.3g} % of the deepest "
                f"initial flow ({deepest:.3g} m): layers thinner than h_min count as dry, and the "
                "flow's thin margins lag by an error of about that share (docs/numerics.md, "
                f"\"The dry threshold\"); give numerics.h_min <= {1e-3 * deepest:.2g} m (0.1 % "
                "of the depth) for a flow this shallow"]

    def to_json(self, indent: int | None = None) -> str:
        """Canonical JSON of the fully resolved scene (defaults included)."""
        return self.model_dump_json(indent=indent)

    @classmethod
    def from_json(cls, text: str | bytes) -> Scene:
        """Parse a scene from JSON text; raises :class:`~graflow.schemas.errors.SceneError`
        (also for a duplicate key, or text larger or nested deeper than a scene file may be,
        as :func:`~graflow.schemas.loading.load_scene`)."""
        from pydantic import ValidationError

        raw = text.decode("utf-8", "replace") if isinstance(text, bytes) else text
        try:
            limits.check_json_text(raw)
        except limits._InputError as exc:
            raise SceneError([f"scene JSON refused: {exc}"]) from None
        try:
            return cls.model_validate_json(text)
        except ValidationError as exc:
            raise SceneError.from_validation_error(exc, cls) from None
