"""The per-record draw of a fitted distribution (design/fitted_draw.py, issue 25 item 7): seeded,
and with the calibration's median, lopsided 95 % interval and correlation.

The tolerances are sampling errors of 4000 draws: a 2.5 % quantile of a normal scatters by
sqrt(0.025 x 0.975 / 4000) / phi(1.96) = 0.042 sd, the split normal's median by 1 / (2 f(m)
sqrt(4000)) = 0.0099 (sd_below + sd_above) (f(m), its density at the median), a correlation of
0.66 by (1 - 0.66^2) / sqrt(4000) = 0.009; each bound is 3.5 to 4.5 of those."""
import numpy as np
import pytest

from design.fitted_draw import FittedDistribution

NAMES = ("command_delay_s", "valve_extend_gain", "valve_retract_gain")
CORRELATION = ((1.0, -0.47, 0.66), (-0.47, 1.0, -0.69), (0.66, -0.69, 1.0))
WIDE = dict(low=(0.0, 0.1, 0.1), high=(1.0, 10.0, 10.0))  # the ranges hold all but 1e-9 of it
DIST = FittedDistribution(NAMES, (0.0605, 1.2, 1.1), (0.0044, 0.14, 0.12), (0.0141, 0.29, 0.21), CORRELATION, **WIDE)
DRAWS = 4000


@pytest.fixture(scope="module")
def draws():
    return np.array([[DIST.draw(seed)[n] for n in NAMES] for seed in range(DRAWS)])


def test_a_record_s_draw_depends_on_its_seed_alone():
    forward = [DIST.draw(seed) for seed in range(3001, 3011)]
    backward = [DIST.draw(seed) for seed in reversed(range(3001, 3011))][::-1]  # another worker's order
    assert forward == backward
    assert forward[0] != forward[1]


def test_the_draws_have_the_fitted_median_interval_and_correlation(draws):
    median, below, above = (np.array(v) for v in (DIST.median, DIST.sd_below, DIST.sd_above))
    assert np.all(np.abs(np.median(draws, axis=0) - median) <= 0.04 * (below + above))
    assert np.all(np.abs(np.quantile(draws, 0.025, axis=0) - (median - 1.959964 * below)) <= 0.15 * below)
    assert np.all(np.abs(np.quantile(draws, 0.975, axis=0) - (median + 1.959964 * above)) <= 0.15 * above)
    latent = (draws - median) / np.where(draws < median, below, above)  # back to the copula's normal
    assert np.allclose(np.corrcoef(latent.T), np.array(CORRELATION), atol=0.04)


def test_draws_stay_in_the_physical_ranges():
    """A range that cuts the lower tail of a gain (as the cabin's 0.1 does a wide fit's): every draw
    inside, the correlation's sign kept."""
    tight = FittedDistribution(NAMES, (0.0605, 0.4, 0.7), (0.0044, 0.25, 0.25), (0.0141, 0.5, 0.4), CORRELATION,
                               low=(0.0, 0.3, 0.1), high=(1.0, 10.0, 10.0))
    x = np.array([[tight.draw(seed)[n] for n in NAMES] for seed in range(500)])
    assert x[:, 1].min() >= 0.3  # a third of the untruncated draws fall below
    assert np.corrcoef(x[:, 1], x[:, 2])[0, 1] < -0.3


@pytest.mark.parametrize("change, field", [
    ({"sd_below": (0.0044, 0.0, 0.12)}, "sd_below of valve_extend_gain = 0.0 must be a number above 0"),
    ({"sd_above": (-0.01, 0.29, 0.21)}, "sd_above of command_delay_s = -0.01 must be a number above 0"),
    ({"correlation": ((1, 0.99, 0.99), (0.99, 1, -0.99), (0.99, -0.99, 1))}, "is not positive definite"),
    ({"correlation": ((1, 0.5, 0), (0.4, 1, 0), (0, 0, 1))}, "symmetric 3 x 3 matrix"),
    ({"median": (2.0, 1.2, 1.1)}, "median of command_delay_s = 2.0 is outside its range 0 to 1"),
])
def test_a_malformed_distribution_is_refused_naming_what(change, field):
    args = dict(names=NAMES, median=DIST.median, sd_below=DIST.sd_below, sd_above=DIST.sd_above,
                correlation=CORRELATION, **WIDE)
    with pytest.raises(ValueError, match=field.replace("(", r"\(")) as info:
        FittedDistribution(**{**args, **change})
    assert "\n" not in str(info.value)
