"""Hydraulic fluid properties."""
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
