"""A system's declarations are checked when it loads (design.contract.declarations): each defect
is refused in one line naming the system, the table and the field."""
from __future__ import annotations

import types
from dataclasses import dataclass

import pytest

from design.contract.declarations import check_declarations, declaration_problems
from design.contract.system import DIMENSIONLESS, Declared, quantity
from tests.optimize.toy_system import SYSTEM, ToyDuty, ToyParameters, ToyRequirements, ToySystem


def _refusal(system) -> str:
    with pytest.raises(ValueError) as info:
        check_declarations(system)
    message = str(info.value)
    assert "\n" not in message
    return message


def test_the_toy_and_the_servo_declarations_pass():
    from design.systems.merritt_servo import SYSTEM as servo

    assert declaration_problems(SYSTEM) == []
    assert declaration_problems(servo) == []


def test_a_number_with_an_empty_unit_is_refused():
    @dataclass(frozen=True)
    class Unitless(Declared):
        ratio: float = quantity(0.5, "", 0.0, 1.0, "a ratio that forgot to say it is dimensionless")

    class System(ToySystem):
        name = "unitless"
        Parameters = Unitless

    message = _refusal(System())
    assert message.startswith("unitless: Parameters.ratio has no unit")
    assert repr(DIMENSIONLESS) in message


def test_dimensionless_and_text_fields_pass():
    @dataclass(frozen=True)
    class Fine(Declared):
        ratio: float = quantity(0.5, DIMENSIONLESS, 0.0, 1.0, "a ratio")
        mode: str = quantity("a", "", kind=str, choices=("a", "b"), description="a choice: text needs no unit")

    class System(ToySystem):
        name = "fine"
        Parameters = Fine

    check_declarations(System())


def test_a_plain_dataclass_field_is_refused():
    @dataclass(frozen=True)
    class Plain(ToyRequirements):
        forgotten_m: float = 0.3  # not a quantity(): dropped from the CLI, the TOML and the result file

    class System(ToySystem):
        name = "plain"
        Requirements = Plain

    message = _refusal(System())
    assert message.startswith("plain: Requirements.forgotten_m is a plain dataclass field")
    assert "quantity(" in message


def test_an_empty_range_is_refused_at_quantity_blaming_the_range():
    with pytest.raises(ValueError) as info:
        quantity(1.0, "m", 2.0, 0.5, "a stroke whose bounds are swapped")
    message = str(info.value)
    assert "range is empty" in message and "low must be <= high" in message
    assert "low=2.0, high=0.5" in message and "a stroke whose bounds are swapped" in message
    assert "out of range" not in message  # the value is not to blame


def test_a_default_outside_its_range_names_the_system():
    @dataclass(frozen=True)
    class Outside(Declared):
        scatter: float = quantity(2.0, DIMENSIONLESS, 0.0, 1.0, "scatter")

    class System(ToySystem):
        name = "outside"
        Parameters = Outside

    message = _refusal(System())
    assert message.startswith("outside: Outside.scatter = 2.0 is out of range")


def test_an_initial_guess_missing_a_variable_is_refused():
    class System(ToySystem):
        name = "short-guess"

        def variables(self, case):
            return super().variables(case) + [types.SimpleNamespace(name="offset_n")]

    message = _refusal(System())
    assert message.startswith("short-guess: initial_guess() lacks offset_n")
    assert "gain_n, offset_n" in message


def test_a_misspelt_initial_guess_key_is_refused():
    class System(ToySystem):
        name = "misspelt"

        def initial_guess(self, case):
            return {"gain_n": 5.0, "gian_n": 5.0}

    message = _refusal(System())
    assert message == ("misspelt: initial_guess() key 'gian_n' is not a decision variable; choose one of: gain_n")


def test_a_reserve_naming_no_requirement_is_refused_and_its_key_is_free_text():
    class System(ToySystem):
        name = "reserve"
        reserves = {"effect on any record, free text": "min_efect"}

    message = _refusal(System())
    assert message.startswith("reserve: reserves['effect on any record, free text'] = 'min_efect' names no field "
                              "of Requirements")
    assert message.endswith("choose one of: min_effect")

    class Good(ToySystem):
        reserves = {"effect on any record, free text": "min_effect"}

    check_declarations(Good())


def test_several_problems_give_one_line_with_the_count():
    @dataclass(frozen=True)
    class Bad(Declared):
        a: float = quantity(0.5, "", 0.0, 1.0, "no unit")
        b: float = 1.0

    class System(ToySystem):
        name = "many"
        Parameters, Duty = Bad, ToyDuty

    message = _refusal(System())
    assert message.startswith("many: Parameters.a has no unit") and message.endswith("(and 1 more problem)")


def test_a_bad_system_does_not_load(tmp_path, monkeypatch):
    from optimize.system_run import load_system

    (tmp_path / "bad_system_module.py").write_text(
        "from tests.optimize.toy_system import ToySystem\n"
        "class Bad(ToySystem):\n"
        "    name = 'bad'\n"
        "    reserves = {'effect': 'nothing'}\n"
        "SYSTEM = Bad()\n")
    monkeypatch.syspath_prepend(str(tmp_path))
    with pytest.raises(ValueError, match=r"^bad: reserves\['effect'\] = 'nothing' names no field"):
        load_system("bad_system_module")
    assert load_system("tests.optimize.toy_system") is not None
    assert ToyParameters.fields()["scatter"].unit == DIMENSIONLESS


def test_a_dimensionless_field_shows_no_unit_in_messages_and_tables():
    from design.contract.schema import describe
    from design.systems.merritt_servo import Parameters

    with pytest.raises(ValueError) as info:
        Parameters(rod_to_bore=2.0)
    assert str(info.value) == "Parameters.rod_to_bore = 2.0 is out of range; allowed 0.2 to 0.8"
    row = next(line for line in describe({"parameters": Parameters.fields()}).splitlines() if "rod_to_bore" in line)
    assert row.split()[1] == "-"
