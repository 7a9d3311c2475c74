"""The tolerances of ps7's parts on noisy data separate correct answers from named mistakes.

The hidden scenes of ps7 have pixel noise, so its noisy parts compare a student's estimate with
the reference's on the same scene within tolerances (``NOISY_*`` in
``coursecheck.parts.ps7_calibration``). This test measures, over many seeded scenes:

* harmless variants of a correct answer (the RMS instead of the mean distance in Hartley's
  normalisation; the computation in another order, simulated by a relative perturbation of
  1e-10 of the input) pass on *every* scene even with half the tolerance;
* each named mistake that reaches a noisy part fails there, even with twice the tolerance, on
  at least the share of scenes listed in ``MIN_FAILURE`` (measured; the two below 90 % are
  explained there);
* the noise itself moves the estimate much more than the tolerance: comparing with the true
  camera instead would fail correct answers.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import projective_camera as pc
import pytest
from coursecheck.mistakes import MISTAKES
from coursecheck.parts import notebook_of
from coursecheck.parts import ps7_calibration as ps7

NOTEBOOK = notebook_of("ps7_calibration")
NOISY = {pid: part for pid, part in NOTEBOOK.parts.items()
         if part.make_cases is ps7._cases_scenes}
SCENES = [case for seed in range(40) for case in ps7._cases_scenes(np.random.default_rng(seed))]

#: Share of scenes on which a mistake must fail a noisy part (measured over these 160 scenes,
#: with twice the tolerance). Not listed: the mistake does not change that part's value.
MIN_FAILURE = {
    ("first_singular_vector", pid): 1.0 for pid in NOISY
} | {
    ("no_hartley_normalisation", "ps7_dlt_projection"): 0.8,
    ("no_hartley_normalisation", "ps7_calibrate_K"): 0.9,
    ("no_hartley_normalisation", "ps7_calibrate_R"): 0.9,
    ("no_hartley_normalisation", "ps7_calibrate_C"): 0.8,
    # the plain DLT's reprojection error is within 0.3 % of the normalised one's on most
    # scenes (in float64 it is a different estimator, not a broken one)
    ("no_hartley_normalisation", "ps7_rms_error"): 0.3,
    ("not_denormalised", "ps7_dlt_projection"): 1.0,
    ("not_denormalised", "ps7_calibrate_K"): 1.0,
    ("not_denormalised", "ps7_calibrate_C"): 1.0,
    ("not_denormalised", "ps7_rms_error"): 1.0,
    ("not_normalised", "ps7_calibrate_K"): 1.0,
    ("rq_no_sign_fix", "ps7_calibrate_K"): 0.5,
    ("rq_K_sign_only", "ps7_calibrate_R"): 0.9,
    # the DLT returns P or -P at random, and only det M < 0 needs the fix: about half
    ("det_sign_not_fixed", "ps7_calibrate_R"): 0.35,
    ("no_perspective_divide", "ps7_rms_error"): 1.0,
    ("wrong_sign_of_C", "ps7_calibrate_C"): 1.0,
}


def _scaled(compare, factor: float):
    return dataclasses.replace(compare, rtol=compare.rtol * factor, atol=compare.atol * factor)


def _rms_normalization(points):
    """Hartley's similarity with the RMS distance sqrt(n) instead of the mean distance."""
    points = np.asarray(points, dtype=float)
    n = points.shape[1]
    c = points.mean(axis=0)
    s = np.sqrt(n) / np.sqrt(np.mean(np.sum((points - c) ** 2, axis=1)))
    T = np.eye(n + 1)
    T[:n, :n] *= s
    T[:n, n] = -s * c
    return T


def _failure_rate(pid: str, substitute: dict, factor: float, perturb: float = 0.0) -> float:
    part = NOISY[pid]
    compare = _scaled(part.compare, factor)
    answer = eval(part.call, NOTEBOOK.namespace(substitute))  # our own part's call
    failed = 0
    for i, case in enumerate(SCENES):
        X, x = (np.asarray(a, dtype=float) for a in case["args"])
        expected = part.reference(X, x)
        if perturb:
            rng = np.random.default_rng(i)
            X = X * (1 + perturb * rng.standard_normal(X.shape))
        try:
            failed += not compare(answer(X, x), expected)
        except (ValueError, np.linalg.LinAlgError):
            failed += 1
    return failed / len(SCENES)


@pytest.mark.parametrize("pid", sorted(NOISY))
def test_harmless_variants_pass_every_scene_with_half_the_tolerance(pid):
    assert _failure_rate(pid, {"normalization_matrix": _rms_normalization}, 0.5) == 0.0
    assert _failure_rate(pid, {}, 0.5, perturb=1e-10) == 0.0


@pytest.mark.parametrize("name, pid", sorted(MIN_FAILURE))
def test_each_mistake_fails_with_twice_the_tolerance(name, pid):
    variants = {f: v for f, v in MISTAKES[name].variants.items() if f in NOTEBOOK.functions}
    assert name in NOISY[pid].mistakes
    assert _failure_rate(pid, variants, 2.0) >= MIN_FAILURE[(name, pid)], (name, pid)


def test_every_mistake_of_a_noisy_part_is_measured():
    for pid, part in NOISY.items():
        for name in part.mistakes:
            if (name, pid) not in MIN_FAILURE:
                # a mistake of a function this part reaches that leaves its value alone
                assert _failure_rate(pid, {f: v for f, v in MISTAKES[name].variants.items()
                                           if f in NOTEBOOK.functions}, 1.0) == 0.0, (name, pid)


def test_the_noise_moves_the_estimate_far_beyond_the_tolerance():
    """Comparing with the true camera would fail correct answers: the noise of 0.5 px moves K
    by about 0.1-1 % of the focal length, more than 10 times the tolerance of 1e-4."""
    moved = []
    for seed in range(40):
        K, R, C, X, x = ps7.scene(np.random.default_rng(seed))
        estimate = pc.calibrate_camera(X, x)[0]
        moved.append(np.abs(estimate - K)[:2].max() / K[0, 0])
    assert np.median(moved) > 10 * ps7.NOISY_K.rtol
