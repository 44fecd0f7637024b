"""The chi-square test of a fit (issue 25, item 2): "the model explains the data" or "physics is
missing (p = ...)" from the residuals and the stated sigmas, p < 0.01 (optimize.calibrate.P_MISSING).

Data made by the model itself with noise at its stated sigma must pass about 99 % of the time (the
p-value is uniform), data with an effect the model lacks must fail.  The draws are seeded; each
bound is a binomial quantile at 0.1 % either side, so a correct test fails about once in 500 runs
of a seed and a wrong degrees-of-freedom count (e.g. not counting the priors) fails it."""
import casadi as ca
import numpy as np
import pytest
from scipy.stats import binom

from optimize import cabin_calibration as cabin
from optimize.calibrate import P_MISSING, FitParameter, fit

X = np.linspace(0.0, 1.0, 9)
SIGMA = 0.01


def quadratic(th):
    return th["a"] + th["b"] * ca.DM(X) ** 2


def rate_bounds(draws: int, p: float) -> tuple[int, int]:
    """The counts a binomial(draws, p) falls outside with probability 0.1 % each side."""
    return int(binom.ppf(0.001, draws, p)), int(binom.ppf(0.999, draws, p))


def test_data_the_model_made_passes_at_the_rate_the_threshold_says():
    """100 draws of a + b x^2 at its stated sigma, no priors: 7 degrees of freedom (9 points - 2
    parameters).  At most the 99.9 % quantile of binomial(100, 0.01) fail, and p < 0.5 in a binomial
    half of them (counting 9 degrees of freedom, not 7, would put p < 0.5 in about 3 of 10)."""
    rng = np.random.default_rng(11)
    params = [FitParameter("a", "", -5, 5, 1.0, "offset"), FitParameter("b", "", -5, 5, 1.0, "gain")]
    p = []
    for _ in range(100):
        y = 0.3 + 2.0 * X ** 2 + rng.normal(0.0, SIGMA, X.size)
        result = fit(params, quadratic, y, np.full(X.size, SIGMA), [""] * X.size, starts=1)
        assert result.dof == 7 and result.failure is None
        p.append(result.p_value)
    p = np.array(p)
    assert np.count_nonzero(p < P_MISSING) <= rate_bounds(100, P_MISSING)[1]
    low, high = rate_bounds(100, 0.5)
    assert low <= np.count_nonzero(p < 0.5) <= high


def test_a_prior_counts_as_one_more_measurement():
    """With a prior on b (the truth drawn from it, as a prior claims), the prior's residual is one
    more term of chi2 and one more degree of freedom: 9 points + 1 prior - 2 parameters = 8."""
    rng = np.random.default_rng(12)
    params = [FitParameter("a", "", -5, 5, 1.0, "offset"), FitParameter("b", "", -5, 5, 1.0, "gain", 2.0, 0.05)]
    p = []
    for _ in range(100):
        b = rng.normal(2.0, 0.05)
        y = 0.3 + b * X ** 2 + rng.normal(0.0, SIGMA, X.size)
        result = fit(params, quadratic, y, np.full(X.size, SIGMA), [""] * X.size, starts=1)
        assert result.dof == 8
        p.append(result.p_value)
    p = np.array(p)
    assert np.count_nonzero(p < P_MISSING) <= rate_bounds(100, P_MISSING)[1]
    low, high = rate_bounds(100, 0.5)
    assert low <= np.count_nonzero(p < 0.5) <= high


def test_a_missing_term_is_physics_missing():
    """a + b x^2 fitted to data with a sine the model lacks, 5 sigma in amplitude: every draw fails."""
    rng = np.random.default_rng(13)
    params = [FitParameter("a", "", -5, 5, 1.0, "offset"), FitParameter("b", "", -5, 5, 1.0, "gain")]
    for _ in range(10):
        y = 0.3 + 2.0 * X ** 2 - 0.05 * np.sin(2 * np.pi * X) + rng.normal(0.0, SIGMA, X.size)
        result = fit(params, quadratic, y, np.full(X.size, SIGMA), [""] * X.size, starts=1)
        assert not result.explains_data and "physics is missing (p = " in result.verdict


@pytest.fixture(scope="module")
def cabin_model():
    data = cabin.load(cabin.shipped_data_path())
    predict = cabin.predictor(data)
    truth = {p.name: p.prior_mean for p in cabin.PARAMETERS}
    return data, predict, np.array(ca.DM(predict(truth))).ravel()


def test_the_cabin_model_s_own_data_at_5_percent_noise_explains_the_data(cabin_model):
    """The issue: data made by the cabin's model with 5 % noise was judged to be missing physics by
    the fixed 5-point mark.  20 draws at sigma 5 points (truth at the priors): at most 3 fail
    (binomial(20, 0.01) exceeds 3 with probability 4e-5, 2 with 1e-3)."""
    data, predict, clean = cabin_model
    rng = np.random.default_rng(14)
    failed = 0
    for _ in range(20):
        y = clean + rng.normal(0.0, 0.05, clean.size)
        result = fit(list(cabin.PARAMETERS), predict, y, np.full(clean.size, 0.05), cabin.labels(data), starts=1)
        assert result.dof == 4 and result.failure is None  # 4 points + 3 priors - 3 parameters
        failed += not result.explains_data
    assert failed <= rate_bounds(20, P_MISSING)[1] == 3


def test_a_loss_the_cabin_model_lacks_is_physics_missing(cabin_model):
    """An amplitude-dependent loss the model lacks, 10 points off the 6-degree 0.5 Hz test, sigma 1.5
    points: the fit (3 parameters, priors) cannot absorb it, and at least 18 of 20 draws fail (all
    20 of this seed do, the largest p 0.004; at sigma 2 points 16 of 20 do)."""
    data, predict, clean = cabin_model
    rng = np.random.default_rng(15)
    failed = 0
    for _ in range(20):
        y = clean + np.array([-0.10, 0.0, 0.0, 0.0]) + rng.normal(0.0, 0.015, clean.size)
        result = fit(list(cabin.PARAMETERS), predict, y, np.full(clean.size, 0.015), cabin.labels(data), starts=1)
        failed += not result.explains_data
    assert failed >= 18
