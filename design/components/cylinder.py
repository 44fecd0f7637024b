"""Hydraulic cylinders: areas, oil-column stiffness and rod buckling, written once for every model,
and the single-acting cylinder working in tension of the SMSP heave masts."""
from __future__ import annotations

import math
from dataclasses import dataclass

from design.components.fluid import Fluid

STEEL_YOUNGS_MODULUS_PA = 2.1e11


def piston_area_m2(bore_m):
    """Full-bore (piston-side) area pi bore^2 / 4 [m^2]."""
    return math.pi / 4.0 * bore_m**2


def annulus_area_m2(bore_m, rod_m):
    """Rod-side (annulus) area pi (bore^2 - rod^2) / 4 [m^2]."""
    return math.pi / 4.0 * (bore_m**2 - rod_m**2)


def bore_for_annulus_m(area_m2, rod_to_bore):
    """Bore whose annulus is ``area_m2`` when the rod is ``rod_to_bore`` x the bore [m]; numbers.

    The inverse of :func:`annulus_area_m2` with rod = rod_to_bore x bore.
    """
    return math.sqrt(4.0 * area_m2 / (math.pi * (1.0 - rod_to_bore**2)))


def bore_for_annulus_and_rod_m(area_m2, rod_m):
    """Bore whose annulus around a rod of ``rod_m`` is ``area_m2`` [m]; numbers.

    The inverse of :func:`annulus_area_m2` in the bore.
    """
    return math.sqrt(4.0 * area_m2 / math.pi + rod_m**2)


def chamber_volume_m3(dead_volume_m3, area_m2, extension_m):
    """Oil in a chamber, V = V_dead + A x, at an extension ``extension_m`` from its empty end [m^3]."""
    return dead_volume_m3 + area_m2 * extension_m


def oil_stiffness_n_m(bulk_modulus_pa, area_m2, volume_m3):
    """Stiffness of an oil column of ``volume_m3`` behind a piston of ``area_m2``, beta A^2 / V [N/m]."""
    return bulk_modulus_pa * area_m2**2 / volume_m3


def moving_chamber_pressures(supply_pa, piston_area_m2, annulus_area_m2, force_n):
    """(p1, p2) extending, then (p1, p2) retracting [Pa]: the chamber pressures of a single-rod
    cylinder driven by a matched, symmetric four-way valve at any steady speed against
    ``force_n`` (positive resists extension), tank at 0.

    The metering lands pass A1 v and A2 v, so by the orifice law their drops stand in the
    ratio r^2 = (A1 / A2)^2; with the force balance p1 A1 - p2 A2 = F that fixes both pressures
    (an overrunning load starves the chamber the oil enters: cavitation).
    """
    r2 = (piston_area_m2 / annulus_area_m2) ** 2
    span = r2 * piston_area_m2 + annulus_area_m2
    p2_out = (supply_pa * piston_area_m2 - force_n) / span
    p2_in = (r2 * supply_pa * piston_area_m2 - force_n) / span
    return supply_pa - r2 * p2_out, p2_out, r2 * (supply_pa - p2_in), p2_in


def euler_buckling_rod_m(force_n, length_m, safety_factor, youngs_modulus_pa=STEEL_YOUNGS_MODULUS_PA):
    """Smallest solid rod whose Euler load (pinned-pinned) is ``safety_factor`` x ``force_n`` [m].

    pi^2 E I / L^2 = SF F with I = pi d^4 / 64.
    """
    return (64.0 * safety_factor * force_n * length_m**2 / (math.pi**3 * youngs_modulus_pa)) ** 0.25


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
        return annulus_area_m2(self.bore_m, self.rod_m)

    def chamber_volume_m3(self, position_m):
        """Oil volume V(x) = V_dead + A x [m^3] at a chamber extension ``position_m`` [m]."""
        return chamber_volume_m3(self.dead_volume_m3, self.area_m2, position_m)

    def stiffness_n_m(self, position_m, fluid: Fluid):
        """Oil-column stiffness beta A^2 / V [N/m]; equals A beta / L with no dead volume."""
        return oil_stiffness_n_m(fluid.bulk_modulus_pa, self.area_m2, self.chamber_volume_m3(position_m))

    def natural_frequency_rad_s(self, mass_kg, position_m, fluid: Fluid):
        """Hydraulic natural frequency sqrt(k / m) [rad/s] of a mass on this oil column."""
        return (self.stiffness_n_m(position_m, fluid) / mass_kg) ** 0.5
