"""Hydraulic fluid properties, and the hydraulic power a flow carries."""
from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class Fluid:
    """Mineral hydraulic oil.

    Parameters
    ----------
    bulk_modulus_pa : effective bulk modulus beta [Pa]; 690 MPa is the value the SMSP paper
        assumes (seeds/000, sec. 2.2 and 3.1), it includes entrained air and hose compliance.
    density_kg_m3 : density rho [kg/m^3]; ISO VG 46 mineral oil at about 40 degC.
    """

    bulk_modulus_pa: float = 690e6
    density_kg_m3: float = 870.0


def hydraulic_power_w(flow_m3_s, pressure_pa):
    """Hydraulic power p Q [W] of ``flow_m3_s`` at ``pressure_pa``."""
    return flow_m3_s * pressure_pa
