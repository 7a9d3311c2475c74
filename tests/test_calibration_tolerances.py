"""The tolerances of ps7's parts on noisy data, measured: they accept the truth and every sound
estimator by a wide margin and reject the plain DLT on every far scene.

ps7's parts on noisy scenes grade properties of the answer (``coursecheck.properties``): the
camera's sum of squared reprojection errors may exceed the best camera's by at most
``EXCESS_SIGMAS2`` (48.9) noise variances, and K, R and C must each be the factor of such a
camera. Over 40 seeded case lists (160 scenes, half of them far and noisy) this test measures
that

* the true camera of every scene passes every part (the acceptance region is a confidence
  region of the truth);
* another sound estimator, the DLT with all three equations of x x PX = 0 per point, stays
  below half the margin on every scene;
* the plain DLT (no Hartley normalisation, a catalogued mistake) exceeds the margin on every
  far scene (measured: the least excess of these 80 is 1.18 times the margin, of 150 other far
  scenes 1.7 times), so that every student's two far scenes catch it.
"""

from __future__ import annotations

import numpy as np
import projective_camera as pc
import pytest
from coursecheck import properties
from coursecheck.mistakes.calibration import dlt_projection_raw
from coursecheck.parts import ps7_calibration as ps7
from test_exercises_alternatives import dlt_projection as three_equation_dlt

SEEDS = range(40)


def _scenes():
    """(K, R, C, X, pixels, far) of the scenes ``ps7._cases_scenes`` draws, in its order."""
    out = []
    for seed in SEEDS:
        rng = np.random.default_rng(seed)
        for far in (False, False, True, True):
            kind = {"noise": ps7.FAR_NOISE, "distance": ps7.FAR} if far else {}
            out.append((*ps7.scene(rng, **kind), far))
    return out


SCENES = _scenes()


def test_the_scenes_are_the_hidden_cases():
    rng = np.random.default_rng(SEEDS[0])
    cases = ps7._cases_scenes(rng)
    for case, (*_, X, x, _far) in zip(cases, SCENES[:4], strict=True):
        np.testing.assert_array_equal(case["args"][0], X)
        np.testing.assert_array_equal(case["args"][1], x)


def _excess(P, X, x) -> float:
    """How many noise variances the camera's sum of squares exceeds the best camera's by."""
    fit = properties.scene_fit(X, x, pc.dlt_projection(X, x))
    return (properties.sum_of_squares(P, X, x) - fit.ssr) / fit.variance


@pytest.mark.parametrize("index", range(0, len(SCENES), 8))
def test_the_true_camera_passes_every_part(index):
    for K, R, C, X, x, _far in SCENES[index:index + 8]:
        case = {"args": [X.tolist(), x.tolist()]}
        assert properties.Reprojects().accepts(pc.projection_matrix(K, R, C), None, case)
        for quantity, value in (("K", K), ("R", R), ("C", C)):
            assert properties.NearScene(quantity=quantity).accepts(value, None, case), quantity


def test_a_sound_estimator_stays_within_half_the_margin():
    worst = max(_excess(three_equation_dlt(X, x), X, x) for *_, X, x, _far in SCENES)
    assert worst < properties.EXCESS_SIGMAS2 / 2, worst
    assert worst < properties.RMS_EXCESS_SIGMAS2, worst   # its RMS passes ps7_rms_error too


def test_the_plain_dlt_exceeds_the_margin_on_every_far_scene():
    least = min(_excess(dlt_projection_raw(X, x), X, x) for *_, X, x, far in SCENES if far)
    assert least > properties.EXCESS_SIGMAS2, least


def _whole_search_verdict(fit, quantity, value) -> bool:
    """NearScene's verdict with every search run to its end (the profile before it stopped at
    the first camera within the bound): the smallest sum of squares from both starts."""
    R = value if quantity == "R" else None
    if quantity == "K":
        fixed, held = slice(0, 5), value[[0, 0, 0, 1, 1], [0, 1, 2, 1, 2]]
    else:
        fixed, held = (slice(5, 8), 0.0) if quantity == "R" else (slice(8, 11), value)
    R0 = fit.R if R is None else R
    best = np.inf
    for theta in (fit.theta, properties._linear_start(fit, quantity, value, R0)):
        if theta is None:
            continue
        x0, residuals, jacobian = fit.search_problem(fixed, held, R0, theta)
        for x in (x0, properties._least_squares(residuals, x0, jacobian)):
            r = residuals(x)
            best = min(best, float(r @ r))
    return best <= fit.bound


def test_stopping_at_the_first_camera_within_the_bound_keeps_the_verdict():
    verdicts = []
    for K, R, C, X, x, _far in SCENES[:12]:
        fit = properties.scene_fit(X, x, pc.dlt_projection(X, x))
        case = {"args": [X.tolist(), x.tolist()]}
        K_raw, R_raw, C_raw = pc.decompose_projection(dlt_projection_raw(X, x))
        wide = np.diag([1.05, 0.95, 1.0]) @ K  # a focal length 5 % off each way
        for quantity, value in (("K", K), ("K", K_raw), ("K", wide), ("R", R), ("R", R_raw),
                                ("C", C), ("C", C_raw)):
            got = properties.NearScene(quantity=quantity).accepts(value, None, case)
            assert got == _whole_search_verdict(fit, quantity, np.asarray(value)), quantity
            verdicts.append(got)
    assert True in verdicts and False in verdicts  # both ways are checked
