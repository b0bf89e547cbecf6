"""graflow.comparison.fronts: a synthetic two-camera record (camera 1 sees no grain front,
frame 2 is a gap, camera 2 loses the fluid front after frame 3) scored against a known model
front, every metric checked against the value computed by hand in the comments."""

import numpy as np
import pytest
import xarray as xr

from graflow.comparison import fronts as F

NAN = float("nan")
#           frame, camera 1: r_f v_f r_p v_p, camera 2: r_f v_f r_p v_p
ROWS = [(0, 0.10, 0, NAN, NAN, 0.11, 0, 0.09, 0),
        (1, 0.12, 0, NAN, NAN, 0.13, 0, 0.10, 0),
        (2, NAN, NAN, NAN, NAN, NAN, NAN, NAN, NAN),
        (3, 0.16, 0, NAN, NAN, 0.15, 0, 0.12, 0),
        (4, 0.18, 0, NAN, NAN, NAN, NAN, 0.13, 0),
        (5, 0.20, 0, NAN, NAN, NAN, NAN, 0.14, 0)]
FPS = 10.0  # frame k at t = k / 10 s
T_MODEL = np.arange(6) / FPS
FLUID_MODEL = np.array([0.095, 0.128, 0.14, 0.152, 0.18, NAN])  # vanishes at t = 0.5 s
GRAIN_MODEL = np.array([0.10, 0.11, 0.12, 0.13, 0.14, 0.15])
R0 = 0.05
TOL = 1e-12  # the hand values are exact decimals: round-off of a few operations


@pytest.fixture
def record(tmp_path):
    path = tmp_path / "run.txt"
    lines = ["Frame r_f1 v_f1 r_p1 v_p1 r_f2 v_f2 r_p2 v_p2"]
    lines += ["  ".join("nan" if isinstance(v, float) and np.isnan(v) else str(v) for v in r)
              for r in ROWS]
    path.write_text("\n".join(lines) + "\n")
    return F.load_runout(path, FPS)


def test_cameras_combine_to_mean_and_spread(record):
    fluid, grain = record["fluid"], record["grain"]
    assert fluid.time == pytest.approx(T_MODEL)
    # both cameras: the mean and half their difference; one camera: its value, no spread
    np.testing.assert_allclose(fluid.value, [0.105, 0.125, NAN, 0.155, 0.18, 0.20], atol=TOL)
    np.testing.assert_allclose(fluid.spread, [0.005, 0.005, NAN, 0.005, NAN, NAN], atol=TOL)
    np.testing.assert_array_equal(fluid.seen, [2, 2, 0, 2, 1, 1])
    # camera 1 sees no grain front at all: camera 2 alone
    np.testing.assert_allclose(grain.value, [0.09, 0.10, NAN, 0.12, 0.13, 0.14], atol=TOL)
    assert np.isnan(grain.spread).all() and not grain.empty


def test_fluid_score_by_hand(record):
    s = F.score_front(T_MODEL, FLUID_MODEL, record["fluid"], R0)
    assert s["status"] == "ok"
    # scored frames 0, 1, 3, 4: errors −0.01, +0.003, −0.003, 0 (frame 2 a gap, frame 5
    # vanished in the model)
    assert s["n_frames"] == 6 and s["n_measured"] == 5 and s["n_scored"] == 4
    assert s["n_gap"] == 1 and s["n_vanished"] == 1 and s["first_vanished"] == pytest.approx(0.5)
    assert s["n_two_cameras"] == 3 and s["n_uncovered"] == 0
    assert s["rms"] == pytest.approx(np.sqrt((1e-4 + 9e-6 + 9e-6) / 4), abs=TOL)
    assert s["bias"] == pytest.approx(-0.01 / 4, abs=TOL)
    assert s["max_abs"] == pytest.approx(0.01, abs=TOL)
    # the last measured frame (t = 0.5 s) is where the model front vanished: no final error,
    # never the last radius held
    assert np.isnan(s["final_error"]) and np.isnan(s["final_model"])
    assert s["final_measured"] == pytest.approx(0.20) and s["travel"] == pytest.approx(0.15)
    assert s["rms_rel"] == pytest.approx(s["rms"] / 0.15, rel=1e-12)
    assert s["uncertainty_rms"] == pytest.approx(0.005, abs=TOL)
    assert s["rms_over_uncertainty"] == pytest.approx(s["rms"] / 0.005, rel=1e-12)
    assert s["within_spread"] == pytest.approx(2 / 3)  # |−0.01| > 0.005 at frame 0
    cam1, cam2 = s["rms_camera"]
    # camera 1 at frames 0, 1, 3, 4: −0.005, 0.008, −0.008, 0; camera 2 at 0, 1, 3:
    # −0.015, −0.002, 0.002
    assert cam1 == pytest.approx(np.sqrt((25e-6 + 64e-6 + 64e-6) / 4), abs=TOL)
    assert cam2 == pytest.approx(np.sqrt((225e-6 + 4e-6 + 4e-6) / 3), abs=TOL)


def test_grain_score_by_hand(record):
    s = F.score_front(T_MODEL, GRAIN_MODEL, record["grain"], R0)
    # camera 2 alone, the model 1 cm ahead at each of its 5 frames
    assert s["n_scored"] == 5 and s["n_gap"] == 1 and s["n_vanished"] == 0
    assert s["rms"] == pytest.approx(0.01, abs=TOL) and s["bias"] == pytest.approx(0.01, abs=TOL)
    assert s["final_error"] == pytest.approx(0.01, abs=TOL)
    assert s["travel"] == pytest.approx(0.09) and s["final_rel"] == pytest.approx(0.01 / 0.09)
    assert s["rms_camera"][0] is None and s["rms_camera"][1] == pytest.approx(0.01, abs=TOL)
    # no frame seen by both cameras: no spread to set the error against
    assert s["n_two_cameras"] == 0 and np.isnan(s["uncertainty_rms"])
    assert s["within_spread"] is None


def test_lead_sign_agreement_by_hand(record):
    a = F.lead_agreement(T_MODEL, FLUID_MODEL, GRAIN_MODEL, record["fluid"], record["grain"])
    # frames 0, 1, 3, 4 (2: gap, 5: model fluid front vanished); measured leads all > 0,
    # the model's −0.005, 0.018, 0.022, 0.04
    assert a["n_frames"] == 4 and a["fraction"] == pytest.approx(0.75)
    assert a["measured_positive"] == 1.0 and a["model_positive"] == 0.75


def test_empty_record_is_missing_not_a_pass(record):
    empty = F.FrontRecord("grain", T_MODEL, (np.full(6, NAN), np.full(6, NAN)))
    s = F.score_front(T_MODEL, GRAIN_MODEL, empty, R0)
    assert s["status"] == "missing" and "no camera" in s["reason"]
    gone = F.score_front(T_MODEL, np.full(6, NAN), record["grain"], R0)
    assert gone["status"] == "missing" and gone["n_vanished"] == 5


def test_model_release_delay_and_end():
    r, covered = F.model_at([0.0, 1.0, 2.0], [1.0, 2.0, NAN], [0.0, 0.5, 1.5, 2.5, 3.5],
                            delay=0.5)
    # model times −0.5 (before its release: its initial state), 0, 1, 2 (vanished), 3 (past
    # its last output: not covered)
    np.testing.assert_array_equal(covered, [True, True, True, True, False])
    assert r[:3] == pytest.approx([1.0, 1.0, 2.0]) and np.isnan(r[3:]).all()
    s = F.score_front([0.0, 1.0], [1.0, 2.0], F.FrontRecord("fluid", np.array([0.0, 2.0]),
                                                            (np.array([1.0, 3.0]),)), 0.0)
    assert s["n_uncovered"] == 1 and s["n_scored"] == 1


def _film(h_film, cells=200, length=0.2):
    """One output: a grain body to 0.05 m, then a free-water film of 1e-6 m3 spread to depth
    ``h_film`` (axisymmetric)."""
    dx = length / cells
    x = (np.arange(cells) + 0.5) * dx
    grains = np.where(x < 0.05, 0.03, 0.0)
    annulus = (x > 0.05) & (x < 0.05 + 1e-6 / (2 * np.pi * 0.05 * h_film))
    water = np.where(annulus, h_film, 0.0)
    water *= 1e-6 / float(np.sum(water * 2 * np.pi * x) * dx)  # exactly 1e-6 m3
    dims = ("time", "x")
    return xr.Dataset({"mixture_layer_grain_equivalent_thickness": (dims, grains[None]),
                       "mixture_layer_fluid_equivalent_thickness": (dims, 0.0 * grains[None]),
                       "fluid_layer_thickness": (dims, water[None])},
                      coords={"x": x, "time": [0.0]})


def test_film_front_follows_the_water_volume_not_a_threshold():
    """The fluid front from the free-water volume beyond the grain front is the same for a
    film 2 mm or 0.5 mm deep (the same volume); the 1 mm thickness threshold loses the film
    when it thins below 1 mm (no pore water in this body: the front vanishes)."""
    fronts, thresholds = [], []
    for h in (2e-3, 0.5e-3):
        ds = _film(h)
        rp = F.grain_front(ds, 1e-3, 0.6)
        assert rp[0] == pytest.approx(0.0495)  # last cell centre below 0.05 m
        fronts.append(F.fluid_front(ds, 1e-3, edge=rp)[0])
        thresholds.append(F.threshold_front(ds, F.fluid_volume(ds), 1e-3)[0])
    expected = np.sqrt(0.0495 ** 2 + 1e-6 / (np.pi * 1e-3))  # √(r_p² + V/(π film))
    assert fronts == pytest.approx([expected, expected], rel=1e-12)
    assert thresholds[0] > 0.05 and np.isnan(thresholds[1])
