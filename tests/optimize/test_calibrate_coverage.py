"""Honest intervals (issue 25, item 1): the 95 % intervals of hyde calibrate cover a known truth on
synthetic cabin data, the cabin calibration's own model at 12 frequencies (0.25-3 Hz), at 0.2 %,
1 % and 5 % noise (standard deviations of 0.002, 0.01 and 0.05 in damping), seeded.

The issue's mark is at least 17 of 20 draws per parameter and noise level; a method that covers
95 % fails it with probability 1.6 % per parameter and level, one that covers 80 % with 59 %.
Two truths: drawn from the priors each draw (what a Gaussian prior claims of the rig), and the
issue's 70 ms and valve gains 1.0 / 0.8.  The reported interval is the profile likelihood's
(optimize.calibrate.profile_intervals); the Gauss-Newton one beside it covers the issue's truth
at 0.2 % noise only 17 and 16 of 20 for the gains (seed 22): the delay and the gains trade along
a curved valley (the gains correlated -0.99) that the Gauss-Newton ellipse cuts short on one
side.  A truth far from the priors (50 ms, 1.5 / 0.6), where the data alone hardly tell the two
valve gains apart and the priors decide between them, the prior's interval cannot cover (5 and 6
of 20 for the gains at 0.2 % noise); the report says so and gives the interval of the data alone
beside it (optimize.calibrate.data_alone_intervals), which covers it (the last test).
benchmarks/calibration_coverage.py runs all of it with 40 draws."""
import numpy as np
import pytest

from optimize import cabin_calibration as cabin
from optimize.calibrate import synthetic_coverage

FREQUENCIES = np.linspace(0.25, 3.0, 12)
NAMES = [p.name for p in cabin.PARAMETERS]


@pytest.fixture(scope="module")
def predict():
    return cabin.predictor({"frequency": FREQUENCIES, "amplitude": np.radians(np.full(FREQUENCIES.size, 4.0))})


def from_the_priors(rng):
    return {p.name: rng.normal(p.prior_mean, p.prior_sd) for p in cabin.PARAMETERS}


@pytest.mark.parametrize("sigma", [0.002, 0.01, 0.05])
def test_the_intervals_cover_a_truth_drawn_from_the_priors(predict, sigma):
    result = synthetic_coverage(list(cabin.PARAMETERS), predict, from_the_priors, sigma, 20, seed=21)
    assert result["failed"] == 0
    assert all(result["covered"][name] >= 17 for name in NAMES), result["covered"]
    assert all(result["covered_gauss_newton"][name] >= 17 for name in NAMES), result["covered_gauss_newton"]


@pytest.mark.parametrize("sigma", [0.002, 0.01, 0.05])
def test_the_intervals_cover_the_issue_s_truth(predict, sigma):
    truth = dict(zip(NAMES, (0.070, 1.0, 0.8)))
    result = synthetic_coverage(list(cabin.PARAMETERS), predict, truth, sigma, 20, seed=22)
    assert result["failed"] == 0
    assert all(result["covered"][name] >= 17 for name in NAMES), result["covered"]


def test_where_the_priors_decide_the_report_says_so(predict):
    """Truth 50 ms and gains 1.5 / 0.6, 2-3 prior sd from the priors.  At 5 % noise the data alone
    give the gains intervals of about +-1 or more, the priors +-0.4: every draw flags both gains
    "THE PRIOR DOMINATES".  At 0.2 % noise the Gauss-Newton data-alone interval sees one valley
    only, but the data-only fit from 24 starts finds the second (the gains swapped about), and the
    priors choose: of 10 draws (seed 24) 8 flag the gains, whose prior intervals cover the truth
    only 2 and 2 times, while the interval of the data alone (the hull of the profile intervals
    about every data valley) covers it 10 times each (of 20: 19, 19 and 19; a method that covers
    95 % passes the mark of 9 of 10 with probability 0.91, one that covers 50 % with 0.01).  At the
    issue's truth near the priors none of 5 draws is flagged."""
    far = dict(zip(NAMES, (0.050, 1.5, 0.6)))
    result = synthetic_coverage(list(cabin.PARAMETERS), predict, far, 0.05, 5, seed=23, profile=False)
    assert result["prior_dominated"]["valve_extend_gain"] == 5 and result["prior_dominated"]["valve_retract_gain"] == 5
    result = synthetic_coverage(list(cabin.PARAMETERS), predict, far, 0.002, 10, seed=24, valleys=True)
    assert result["prior_dominated"]["valve_extend_gain"] >= 7 and result["prior_dominated"]["valve_retract_gain"] >= 7
    assert all(result["covered_data_alone"][name] >= 9 for name in NAMES), result["covered_data_alone"]
    assert result["covered"]["valve_extend_gain"] <= 5 and result["covered"]["valve_retract_gain"] <= 5
    near = dict(zip(NAMES, (0.070, 1.0, 0.8)))
    result = synthetic_coverage(list(cabin.PARAMETERS), predict, near, 0.002, 5, seed=24, profile=False, valleys=True)
    assert result["prior_dominated"]["valve_extend_gain"] <= 1 and result["prior_dominated"]["valve_retract_gain"] <= 1
