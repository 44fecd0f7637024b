"""Point-to-point moves: the minimum-jerk profile (Flash and Hogan, J. Neurosci. 5, 1985) that
industrial motion references use, and the bounds its peaks keep."""
from __future__ import annotations

import numpy as np

PEAK_VELOCITY = 1.875  # x distance / duration: 30 tau^2 (1 - tau)^2 at tau = 1/2
PEAK_ACCELERATION = 5.7735  # x distance / duration^2: 60 tau (1 - tau)(1 - 2 tau) at tau = 1/2 -+ 1/(2 sqrt 3)


def minimum_jerk(tau):
    """(position, velocity x duration) fractions of a minimum-jerk move at normalised time ``tau``
    (clipped to 0..1): 10 tau^3 - 15 tau^4 + 6 tau^5 and its derivative."""
    tau = np.clip(tau, 0.0, 1.0)
    return tau ** 3 * (10 - 15 * tau + 6 * tau ** 2), 30 * tau ** 2 * (1 - tau) ** 2
