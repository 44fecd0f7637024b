"""The compensator is set to the payload before each run (seeds/000 sec. 4: "the supply
pressure was reduced or increased accordingly"): SMSPParams.at_payload."""
import casadi as ca
import pytest

from design.systems.smsp import GRAVITY_M_S2, SMSPParams, plant_family

RATED = 22.0e3 / GRAVITY_M_S2


def test_one_setting_for_every_payload_is_the_same_design():
    p = SMSPParams(supply_pressure_pa=20e6)
    assert p.at_payload(0.0) is p and p.at_payload(RATED) is p


@pytest.mark.parametrize("payload, expected_mpa", [(0.0, 12.0), (RATED / 2, 16.0), (RATED, 20.0), (2 * RATED, 20.0)])
def test_the_setting_runs_linearly_from_the_empty_table_to_the_rated_payload(payload, expected_mpa):
    p = SMSPParams(supply_pressure_pa=20e6, empty_table_supply_fraction=0.6)
    assert p.at_payload(payload).supply_pressure_pa == pytest.approx(expected_mpa * 1e6, rel=1e-12)
    assert p.at_payload(payload).pump().setting_pa == pytest.approx(expected_mpa * 1e6, rel=1e-12)


def test_a_symbolic_fraction_gives_a_symbolic_setting():
    x = ca.SX.sym("f")
    p = SMSPParams(supply_pressure_pa=20e6).with_values(empty_table_supply_fraction=x)
    f = ca.Function("ps", [x], [p.at_payload(0.0).supply_pressure_pa])
    assert float(f(0.5)) == pytest.approx(10e6)


def test_each_plant_of_the_family_sees_its_payloads_setting():
    p = SMSPParams(supply_pressure_pa=20e6, empty_table_supply_fraction=0.5)
    settings = {pl.payload_kg: pl.plant_params(p).supply_pressure_pa for pl in plant_family((0.0, RATED))}
    assert settings == {0.0: pytest.approx(10e6), RATED: pytest.approx(20e6)}


def test_a_negative_payload_is_refused():
    with pytest.raises(ValueError, match=r"payload_kg = -1.0 is not allowed; allowed 0 or more"):
        SMSPParams().at_payload(-1.0)
