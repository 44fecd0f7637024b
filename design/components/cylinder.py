"""Single-acting hydraulic cylinder working in tension (the SMSP heave masts)."""
from __future__ import annotations

import math
from dataclasses import dataclass

from design.components.fluid import Fluid


@dataclass(frozen=True)
class TensionCylinder:
    """A cylinder whose annulus (rod side) is pressurised and pulls the load up.

    The position ``x`` is the extension of the pressurised chamber from its empty end, so
    that fluid in lifts the load: ``A dx/dt = Q`` (seeds/000, eq. 12).

    Parameters
    ----------
    bore_m : piston diameter [m]
    rod_m : rod diameter [m]
    stroke_m : mechanical stroke [m]
    dead_volume_m3 : oil between valve and piston at x = 0 (lines, manifold) [m^3]
    """

    bore_m: float
    rod_m: float
    stroke_m: float
    dead_volume_m3: float = 0.0

    @property
    def area_m2(self):
        """Annulus area A [m^2] (the effective area of seeds/000, sec. 2.2)."""
        return math.pi / 4.0 * (self.bore_m**2 - self.rod_m**2)

    def chamber_volume_m3(self, position_m):
        """Oil volume V(x) = V_dead + A x [m^3] at a chamber extension ``position_m`` [m]."""
        return self.dead_volume_m3 + self.area_m2 * position_m

    def stiffness_n_m(self, position_m, fluid: Fluid):
        """Oil-column stiffness beta A^2 / V [N/m]; equals A beta / L with no dead volume."""
        return fluid.bulk_modulus_pa * self.area_m2**2 / self.chamber_volume_m3(position_m)

    def natural_frequency_rad_s(self, mass_kg, position_m, fluid: Fluid):
        """Hydraulic natural frequency sqrt(k / m) [rad/s] of a mass on this oil column."""
        return (self.stiffness_n_m(position_m, fluid) / mass_kg) ** 0.5
