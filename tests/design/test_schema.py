"""Tests for :mod:`design.contract.schema`, the TOML configuration validator."""

from __future__ import annotations

import math
import random
import re

import pytest

from design.contract.schema import ConfigError, Field, describe, load_config, validate

SCHEMA = {
    "plant": {
        "bore_m": Field("bore_m", "m", float, 0.03, 0.3, description="piston bore"),
        "payload_n": Field("payload_n", "N", float, low=0.0, description="payload"),
        "stroke_m": Field("stroke_m", "m", float, high=3.0, description="stroke"),
        "gain": Field("gain", "", float, description="dimensionless gain"),
        "pistons": Field("pistons", "", int, 1, 8, description="piston count"),
        "teeth": Field("teeth", "", int, choices=(12, 16, 24), description="teeth"),
        "relief": Field("relief", "", bool, description="relief valve fitted"),
    },
    "profile": {
        "ship": Field(
            "ship", "", str, choices=("carrier", "destroyer", "frigate"),
            description="ship class",
        ),
        "label": Field("label", "", str, description="free text"),
        "supply_pa": Field("supply_pa", "Pa", float, 1e5, 35e6, description="supply"),
    },
}


def _raises(data: dict, message: str, source: str = "config") -> ConfigError:
    """Assert ``validate`` raises a ConfigError whose message is exactly one line."""
    with pytest.raises(ConfigError, match="^" + re.escape(message) + "$") as info:
        validate(data, SCHEMA, source=source)
    return info.value


# --------------------------------------------------------------------------
# successful validation
# --------------------------------------------------------------------------


def test_valid_values_returned_converted_and_only_given_keys():
    out = validate(
        {"plant": {"bore_m": 0.05, "pistons": 4, "relief": True}}, SCHEMA
    )
    assert out == {"plant": {"bore_m": 0.05, "pistons": 4, "relief": True}}


def test_int_accepted_and_converted_for_float_field():
    out = validate({"plant": {"payload_n": 1000}}, SCHEMA)
    value = out["plant"]["payload_n"]
    assert value == 1000.0 and type(value) is float


def test_integral_float_accepted_for_int_field():
    out = validate({"plant": {"pistons": 3.0}}, SCHEMA)
    assert out["plant"]["pistons"] == 3 and type(out["plant"]["pistons"]) is int


def test_bounds_are_inclusive():
    out = validate({"plant": {"bore_m": 0.03, "payload_n": 0, "stroke_m": 3}}, SCHEMA)
    assert out["plant"] == {"bore_m": 0.03, "payload_n": 0.0, "stroke_m": 3.0}


def test_empty_config_and_empty_section():
    assert validate({}, SCHEMA) == {}
    assert validate({"plant": {}}, SCHEMA) == {"plant": {}}


# --------------------------------------------------------------------------
# message shapes
# --------------------------------------------------------------------------


def test_out_of_range_two_bounds():
    _raises(
        {"plant": {"bore_m": -0.1}},
        "config: [plant] bore_m = -0.1 is out of range; allowed 0.03 to 0.3 m",
    )


def test_out_of_range_uses_g_format_for_bounds():
    _raises(
        {"profile": {"supply_pa": 50e6}},
        "config: [profile] supply_pa = 5e+07 is out of range; allowed 100000 to 3.5e+07 Pa",
    )


def test_below_lower_bound_only():
    _raises({"plant": {"payload_n": -5}}, "config: [plant] payload_n = -5 must be >= 0 N")


def test_above_upper_bound_only():
    _raises({"plant": {"stroke_m": 4.5}}, "config: [plant] stroke_m = 4.5 must be <= 3 m")


def test_int_field_out_of_range_dimensionless():
    _raises(
        {"plant": {"pistons": 9}},
        "config: [plant] pistons = 9 is out of range; allowed 1 to 8",
    )


def test_wrong_type_string_for_number():
    _raises({"plant": {"bore_m": "big"}}, "config: [plant] bore_m = 'big' must be a number (m)")


def test_bool_is_not_a_number():
    _raises({"plant": {"bore_m": True}}, "config: [plant] bore_m = true must be a number (m)")


def test_non_integral_float_for_int_field():
    _raises({"plant": {"pistons": 2.5}}, "config: [plant] pistons = 2.5 must be an integer")


def test_wrong_type_for_str_and_bool_fields():
    _raises({"profile": {"label": 3}}, "config: [profile] label = 3 must be a string")
    _raises({"plant": {"relief": 1}}, "config: [plant] relief = 1 must be true or false")


def test_not_a_choice_string():
    _raises(
        {"profile": {"ship": "cruiser"}},
        "config: [profile] ship = 'cruiser' is not allowed; "
        "choose one of: carrier, destroyer, frigate",
    )


def test_not_a_choice_int():
    _raises(
        {"plant": {"teeth": 13}},
        "config: [plant] teeth = 13 is not allowed; choose one of: 12, 16, 24",
    )


def test_unknown_key_with_suggestion():
    _raises({"plant": {"bore": 0.1}}, "config: [plant] unknown key 'bore'; did you mean 'bore_m'?")


def test_unknown_key_without_suggestion_lists_valid_keys():
    keys = ", ".join(SCHEMA["profile"])
    _raises(
        {"profile": {"zzzzzzzz": 1}},
        f"config: [profile] unknown key 'zzzzzzzz'; valid keys: {keys}",
    )


def test_unknown_section_with_suggestion():
    _raises({"plnt": {}}, "config: unknown section [plnt]; did you mean [plant]?")


def test_unknown_section_without_suggestion():
    _raises({"xyzzy": {}}, "config: unknown section [xyzzy]; valid sections: plant, profile")


def test_section_not_a_table():
    _raises({"plant": 3}, "config: [plant] must be a table of keys")


@pytest.mark.parametrize(
    ("value", "text"), [(math.nan, "nan"), (math.inf, "inf"), (-math.inf, "-inf")]
)
def test_non_finite_numbers_rejected(value, text):
    _raises(
        {"plant": {"bore_m": value}},
        f"config: [plant] bore_m = {text} must be a finite number (m)",
    )


def test_source_is_used_as_prefix():
    _raises({"plnt": {}}, "run.toml: unknown section [plnt]; did you mean [plant]?", "run.toml")


def test_top_level_not_a_table():
    with pytest.raises(ConfigError, match=re.escape("config: top level")):
        validate([1, 2], SCHEMA)


def test_lossy_g_format_falls_back_to_repr():
    _raises(
        {"plant": {"bore_m": 0.3000001}},
        "config: [plant] bore_m = 0.3000001 is out of range; allowed 0.03 to 0.3 m",
    )


# --------------------------------------------------------------------------
# collecting several problems
# --------------------------------------------------------------------------


def test_all_problems_collected_one_per_line():
    data = {
        "plant": {"bore_m": -0.1, "bore": 1, "payload_n": "x", "pistons": 2},
        "plnt": {},
        "profile": {"ship": "cruiser"},
    }
    with pytest.raises(ConfigError) as info:
        validate(data, SCHEMA)
    lines = str(info.value).split("\n")
    assert lines == [
        "config: [plant] bore_m = -0.1 is out of range; allowed 0.03 to 0.3 m",
        "config: [plant] unknown key 'bore'; did you mean 'bore_m'?",
        "config: [plant] payload_n = 'x' must be a number (N)",
        "config: unknown section [plnt]; did you mean [plant]?",
        "config: [profile] ship = 'cruiser' is not allowed; "
        "choose one of: carrier, destroyer, frigate",
    ]
    assert info.value.problems == lines
    assert isinstance(info.value, ValueError)


# --------------------------------------------------------------------------
# load_config
# --------------------------------------------------------------------------


def test_load_config_real_file(tmp_path):
    path = tmp_path / "run.toml"
    path.write_text(
        '[plant]\nbore_m = 0.05\npayload_n = 2000\npistons = 2\nrelief = false\n\n'
        '[profile]\nship = "frigate"\nsupply_pa = 2.1e7\n',
        encoding="utf-8",
    )
    out = load_config(path, SCHEMA)
    assert out == {
        "plant": {"bore_m": 0.05, "payload_n": 2000.0, "pistons": 2, "relief": False},
        "profile": {"ship": "frigate", "supply_pa": 2.1e7},
    }
    assert type(out["plant"]["payload_n"]) is float
    assert load_config(str(path), SCHEMA) == out


def test_load_config_prefixes_problems_with_path(tmp_path):
    path = tmp_path / "bad.toml"
    path.write_text("[plant]\nbore_m = 1.0\n", encoding="utf-8")
    expected = f"{path}: [plant] bore_m = 1 is out of range; allowed 0.03 to 0.3 m"
    with pytest.raises(ConfigError, match="^" + re.escape(expected) + "$"):
        load_config(path, SCHEMA)


def test_load_config_missing_file(tmp_path):
    path = tmp_path / "nope.toml"
    with pytest.raises(ConfigError, match="^" + re.escape(f"{path}: no such file") + "$"):
        load_config(path, SCHEMA)


def test_load_config_bad_toml_is_one_line(tmp_path):
    path = tmp_path / "broken.toml"
    path.write_text("[plant\nbore_m = = 1\n", encoding="utf-8")
    with pytest.raises(ConfigError, match="^" + re.escape(f"{path}: not valid TOML: ")) as info:
        load_config(path, SCHEMA)
    assert "\n" not in str(info.value)
    assert len(str(info.value)) > len(f"{path}: not valid TOML: ")


def test_load_config_not_utf8(tmp_path):
    path = tmp_path / "latin1.toml"
    path.write_bytes(b'[profile]\nlabel = "caf\xe9"\n')
    with pytest.raises(ConfigError, match=re.escape(f"{path}: not valid TOML: ")):
        load_config(path, SCHEMA)


def test_load_config_directory_is_config_error(tmp_path):
    with pytest.raises(ConfigError, match=re.escape(f"{tmp_path}: ")):
        load_config(tmp_path, SCHEMA)


# --------------------------------------------------------------------------
# describe and Field
# --------------------------------------------------------------------------


def test_describe_mentions_every_section_key_unit_and_description():
    text = describe(SCHEMA)
    for section, fields in SCHEMA.items():
        assert f"[{section}]" in text
        for key, field in fields.items():
            row = next(line for line in text.splitlines() if line.split()[:1] == [key])
            if field.unit:
                assert f" {field.unit} " in row
            assert field.description in row
    assert "0.03 to 0.3" in text
    assert ">= 0" in text and "<= 3" in text
    assert "one of: carrier, destroyer, frigate" in text


def test_describe_columns_aligned():
    rows = [line for line in describe(SCHEMA).splitlines() if not line.startswith("[")]
    starts = {line.index(line.split()[1], len(line.split()[0]) + 2) for line in rows}
    assert len(starts) == 1


def test_field_rejects_unsupported_kind():
    with pytest.raises(TypeError):
        Field("x", "", list)


# --------------------------------------------------------------------------
# fuzz
# --------------------------------------------------------------------------

_VALUES = [
    0, 1, -1, 2.5, 0.05, 3.0, 1e300, -1e-300, math.nan, math.inf, -math.inf,
    True, False, "", "big", "carrier", "frigate", None, [], [1, 2], {}, {"a": 1},
    (1,), 12, 16, 2**70, object(),
]
_SECTIONS = [*SCHEMA, "plnt", "zzz", "", 7]


def _random_key(rng: random.Random, section: object) -> object:
    """Pick a valid key for ``section`` most of the time, else a bad one."""
    keys = list(SCHEMA.get(section, {"bore_m": None}))
    choice = rng.random()
    if choice < 0.6:
        return rng.choice(keys)
    if choice < 0.8:
        return rng.choice(keys)[:-1]
    return rng.choice(["", "x", "BORE_M", 3, "payload"])


def _random_config(rng: random.Random) -> dict:
    """Build a random configuration mixing valid and invalid content."""
    data: dict = {}
    for _ in range(rng.randint(0, 4)):
        section = rng.choice(_SECTIONS)
        if rng.random() < 0.1:
            data[section] = rng.choice(_VALUES)
            continue
        table = data.get(section)
        if not isinstance(table, dict):
            table = {}
        for _ in range(rng.randint(0, 5)):
            table[_random_key(rng, section)] = rng.choice(_VALUES)
        data[section] = table
    return data


def test_fuzz_validate_only_returns_or_raises_config_error():
    rng = random.Random(20240607)
    outcomes = {"ok": 0, "error": 0}
    for _ in range(200):
        data = _random_config(rng)
        try:
            out = validate(data, SCHEMA)
        except ConfigError as exc:
            outcomes["error"] += 1
            assert str(exc) and all(line.startswith("config: ") for line in str(exc).split("\n"))
        else:
            outcomes["ok"] += 1
            assert set(out) <= set(SCHEMA)
    assert outcomes["ok"] >= 10 and outcomes["error"] >= 10


# --------------------------------------------------------------------------
# edge cases: huge integers, odd section names, lenient string choices
# --------------------------------------------------------------------------


def test_integer_beyond_float_range_for_a_float_field():
    _raises(
        {"plant": {"bore_m": 10**400}},
        "config: [plant] bore_m = 10000...000 (401 digits) is out of range; allowed 0.03 to 0.3 m",
    )


def test_integer_beyond_float_range_for_an_unbounded_float_field():
    _raises(
        {"plant": {"gain": -(10**400)}},
        "config: [plant] gain = -10000...000 (401 digits) is beyond the float range; must be a finite number",
    )


def test_one_sided_bound_met_but_beyond_float_range():
    _raises(
        {"plant": {"payload_n": 10**309}},
        "config: [plant] payload_n = 10000...000 (310 digits) is beyond the float range; "
        "must be a finite number (N)",
    )


def test_long_integer_for_an_int_field_is_abbreviated():
    _raises(
        {"plant": {"pistons": 2**70}},
        "config: [plant] pistons = 11805...424 (22 digits) is out of range; allowed 1 to 8",
    )


def test_unknown_section_name_that_is_not_a_bare_key_uses_repr():
    _raises({"pl\nant": {}}, "config: unknown section ['pl\\nant']; did you mean [plant]?")
    _raises({"": {}}, "config: unknown section ['']; valid sections: plant, profile")


@pytest.mark.parametrize("given", ["Frigate", " frigate ", "FRIGATE\t"])
def test_string_choice_matched_stripped_and_case_insensitively(given):
    assert validate({"profile": {"ship": given}}, SCHEMA) == {"profile": {"ship": "frigate"}}


def test_free_text_string_is_not_changed():
    assert validate({"profile": {"label": " Run 1 "}}, SCHEMA) == {"profile": {"label": " Run 1 "}}


def test_load_config_integer_past_the_digit_limit(tmp_path):
    path = tmp_path / "long.toml"
    path.write_text("[plant]\nbore_m = " + "9" * 5000 + "\n", encoding="utf-8")
    with pytest.raises(ConfigError, match="^" + re.escape(f"{path}: not valid TOML: an integer has more than ")):
        load_config(path, SCHEMA)
