"""The plant family widened to the oil's bulk modulus and the seals' friction."""
import pytest

from design.systems.smsp import SMSPParams, plant_family
from design.systems.smsp_loops import numeric_coefficients
from design.systems.smsp_design import SMSPRequirements


def test_default_family_is_the_twelve_plants():
    plants = SMSPRequirements().plants()
    assert len(plants) == 12
    assert all(pl.plant_params(SMSPParams()) == SMSPParams() for pl in plants)


def test_widened_family_multiplies_and_names_its_plants():
    req = SMSPRequirements(bulk_moduli_pa=(500e6, 1000e6), friction_factors=(0.5, 1.5))
    plants = req.plants()
    assert len(plants) == 12 * 2 * 2
    assert len({pl.name for pl in plants}) == len(plants)
    assert "beta 500 MPa" in plants[0].name and "friction x0.5" in plants[0].name


def test_softer_oil_lowers_the_hydraulic_frequency_and_friction_adds_damping():
    """omega_h ~ sqrt(beta): halving beta from 1000 to 500 MPa lowers it by about 1/sqrt(2);
    the mast mass is rigid, so the ratio is close to exact (within 10 %)."""
    p = SMSPParams()
    soft, stiff = plant_family(bulk_moduli_pa=(500e6, 1000e6))[0], plant_family(bulk_moduli_pa=(500e6, 1000e6))[12]
    w_soft = numeric_coefficients(p, soft)["heave"][2]
    w_stiff = numeric_coefficients(p, stiff)["heave"][2]
    assert w_soft / w_stiff == pytest.approx(0.5**0.5, rel=0.1)
    low, high = plant_family(friction_factors=(0.5, 2.0))[0], plant_family(friction_factors=(0.5, 2.0))[12]
    assert numeric_coefficients(p, high)["heave"][3] > numeric_coefficients(p, low)["heave"][3]
