"""Property-based robustness tests (issue 5): the TOML loader, the command line, component physics.

Three families, each drawn by hypothesis with modest example counts (the folder runs in
about two minutes on a shared 2-core machine):

* the TOML configuration loader of the SMSP's declarations (``design.contract.schema.load_config``
  with ``design.systems.smsp_system``'s tables, as ``hyde optimize smsp --config`` reads them): whatever the
  file holds, the only exception is :class:`design.contract.schema.ConfigError`, every line of its
  message starts with the file's path and names the offending field (or says the file is
  not TOML), and near-miss keys and sections get a "did you mean" suggestion;
* the command line (``studies.cli.main``): argument lists that must be rejected before any
  solving give exit code 2 and a one-line message, never a traceback.  The solver and the
  verification are replaced by tripwires, so no example can start a real optimisation;
* physical invariants of the components and of the SMSP linearisation: orifice flow
  monotone in opening and pressure drop, accumulator volume and energy balance over a
  charge/discharge cycle, positive oil-column stiffness, and the hydraulic natural
  frequency's dependence on payload and mast position.
"""
from __future__ import annotations

import contextlib
import datetime
import difflib
import io
import json
import math
import re
import string
from pathlib import Path
from unittest import mock

import numpy as np
import pytest
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st
from scipy.integrate import quad

from design.components.accumulator import GasAccumulator
from design.components.cylinder import TensionCylinder
from design.components.fluid import Fluid
from design.components.valve import ThreeWayServoValve
from design.control.cartesian import STRUCTURES
from design.profiles.seastate import SEA_STATES, SHIPS
from design.systems.smsp import (
    GRAVITY_M_S2,
    SMSPParams,
    axis_plants,
    hydraulic_mode,
    linearization_function,
)
from design.systems.smsp_system import SYSTEM
from studies import cli, system_app
from studies.cli import SYSTEMS
from design.contract.schema import ON_BOUND, ConfigError, load_config, shown_unit

SCHEMA = {"parameters": SYSTEM.Parameters.fields(), "requirements": SYSTEM.Requirements.fields(),
          "duty": SYSTEM.Duty.fields()}
DURATIONS = ("design_duration_s", "verify_duration_s")  # 0 (the duty's own length) or 5 s to 7200 s


def load_smsp_config(path):
    """The Case of a TOML file of the SMSP's tables, over the defaults (hyde optimize smsp --config)."""
    return SYSTEM.case_from_tables(load_config(path, SCHEMA), str(path))

FAST = settings(max_examples=75, deadline=None, suppress_health_check=[HealthCheck.too_slow])
FEW = settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])
BASELINE_RESULT = Path(__file__).parents[1] / "data" / "smsp_demo_optimum.json"  # hyde demo's optimum, 29 records

# TOML 1.0: "Arbitrary 64-bit signed integers ... should be accepted and handled losslessly.
# If an integer cannot be represented losslessly, an error must be thrown."  Integers outside
# that range are what tomllib accepts beyond the spec; see the tests at the end of the
# loader section for what hyde does with them.
INT64 = st.integers(-(2**63), 2**63 - 1)


# =========================================================================================
# a small TOML writer (tomli_w is not installed), enough for the values drawn below
# =========================================================================================
def toml_string(text: str) -> str:
    # JSON's escapes (\" \\ \n \t \b \f \r \uXXXX) are TOML's; DEL must be escaped in TOML
    return json.dumps(text, ensure_ascii=False).replace("\x7f", "\\u007f")


def toml_key(key: str) -> str:
    return key if re.fullmatch(r"[A-Za-z0-9_-]+", key) else toml_string(key)


def toml_value(value) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, int):
        return str(value)
    if isinstance(value, float):
        if math.isnan(value):
            return "nan"
        if math.isinf(value):
            return "inf" if value > 0 else "-inf"
        return repr(value)
    if isinstance(value, str):
        return toml_string(value)
    if isinstance(value, (datetime.date, datetime.datetime)):
        return value.isoformat()
    if isinstance(value, list):
        return "[" + ", ".join(toml_value(v) for v in value) + "]"
    if isinstance(value, dict):
        return "{" + ", ".join(f"{toml_key(k)} = {toml_value(v)}" for k, v in value.items()) + "}"
    raise TypeError(value)


def toml_document(data: dict) -> str:
    out = []
    for section, table in data.items():
        out.append(f"[{toml_key(section)}]")
        out += [f"{toml_key(k)} = {toml_value(v)}" for k, v in table.items()]
    return "\n".join(out) + "\n"


@pytest.fixture(scope="module")
def workdir(tmp_path_factory):
    return tmp_path_factory.mktemp("robustness")


def _load(workdir, text: str | bytes):
    path = workdir / "config.toml"
    path.write_bytes(text if isinstance(text, bytes) else text.encode("utf-8"))
    return path, lambda: load_smsp_config(path)


def _config_error(workdir, text) -> tuple[str, list[str]]:
    """Load ``text``; it must raise ConfigError and nothing else.  Returns (path, lines)."""
    path, load = _load(workdir, text)
    with pytest.raises(ConfigError) as info:
        load()
    lines = info.value.problems
    assert str(info.value) == "\n".join(lines)
    assert lines and all(line.startswith(f"{path}: ") for line in lines), lines
    return str(path), lines


FIELDS = [(section, key, f) for section, table in SCHEMA.items() for key, f in table.items()
          if f.kind is not str or f.choices is not None]  # free text (the refined grid's frequencies) aside
NUMERIC = [(s, k, f) for s, k, f in FIELDS if f.kind in (float, int)]
BOUNDED = [(s, k, f) for s, k, f in NUMERIC if f.low is not None and f.high is not None and f.choices is None]


def _paren_unit(f) -> str:
    unit = shown_unit(f.unit)  # a dimensionless field ("1") shows none
    return f" ({unit})" if unit else ""


def in_range(f):
    """A value ``f`` accepts."""
    if f.choices is not None:
        return st.sampled_from(f.choices)
    if f.name in DURATIONS:
        return st.one_of(st.just(0.0), st.floats(5.0, f.high, allow_nan=False))
    if f.kind is float:
        return st.floats(f.low, f.high, allow_nan=False)
    return st.integers(int(f.low), int(f.high))


not_a_number = st.one_of(
    st.text(max_size=6), st.booleans(), st.lists(st.integers(-3, 3), max_size=3),
    st.dictionaries(st.sampled_from("abc"), st.integers(0, 3), max_size=2), st.dates())
not_a_string = st.one_of(INT64, st.floats(allow_nan=False), st.booleans(), st.lists(st.text(max_size=3), max_size=2),
                         st.dates())


# --- one mistake at a time: the line names the section and the key, and says what is wrong --
@FAST
@given(st.sampled_from(FIELDS), st.data())
def test_wrong_type_names_the_field(workdir, entry, data):
    section, key, f = entry
    value = data.draw(not_a_string if f.kind is str else not_a_number)
    _, lines = _config_error(workdir, toml_document({section: {key: value}}))
    assert len(lines) == 1
    assert f": [{section}] {key} = " in lines[0]
    expected = {float: f"must be a number{_paren_unit(f)}", int: f"must be an integer{_paren_unit(f)}",
                str: "must be a string"}[f.kind]
    assert lines[0].endswith(expected), lines[0]


@FAST
@given(st.sampled_from(NUMERIC), st.sampled_from([math.nan, math.inf, -math.inf]))
def test_nonfinite_number_names_the_field(workdir, entry, value):
    section, key, f = entry
    _, lines = _config_error(workdir, toml_document({section: {key: value}}))
    assert lines == [lines[0]] and f": [{section}] {key} = " in lines[0]
    assert lines[0].endswith(f"must be a finite number{_paren_unit(f)}"), lines[0]


@FAST
@given(st.sampled_from(BOUNDED), st.data())
def test_out_of_range_names_the_field_and_the_range(workdir, entry, data):
    section, key, f = entry
    if f.kind is float:
        value = data.draw(st.one_of(st.floats(max_value=f.low, exclude_max=True, allow_nan=False, allow_infinity=False),
                                    st.floats(min_value=f.high, exclude_min=True, allow_nan=False, allow_infinity=False)))
    else:
        value = data.draw(st.one_of(st.integers(-(2**63), int(f.low) - 1), st.integers(int(f.high) + 1, 2**63 - 1)))
    _, lines = _config_error(workdir, toml_document({section: {key: value}}))
    assert len(lines) == 1 and f": [{section}] {key} = " in lines[0]
    m = re.search(r"is out of range; allowed (\S+) to (\S+)(.*)$", lines[0])
    assert m, lines[0]
    assert float(m.group(1)) == pytest.approx(f.low, rel=1e-5) and float(m.group(2)) == pytest.approx(f.high, rel=1e-5)
    assert m.group(3) == (f" {shown_unit(f.unit)}" if shown_unit(f.unit) else "")


@FAST
@given(st.sampled_from([(s, k, f) for s, k, f in FIELDS if f.choices is not None]), st.data())
def test_value_not_among_the_choices_lists_them(workdir, entry, data):
    section, key, f = entry
    # strings are matched stripped and case-insensitively, as the command line's --ship is
    folded = {c.lower() for c in f.choices if isinstance(c, str)}
    strategy = st.text(max_size=10).filter(lambda v: v.strip().lower() not in folded) if f.kind is str else INT64
    value = data.draw(strategy.filter(lambda v: v not in f.choices))
    _, lines = _config_error(workdir, toml_document({section: {key: value}}))
    assert len(lines) == 1 and f": [{section}] {key} = " in lines[0]
    assert lines[0].endswith("is not allowed; choose one of: " + ", ".join(str(c) for c in f.choices)), lines[0]


# --- unknown keys and sections: a suggestion for near misses ---------------------------------
NAME_CHARS = string.ascii_lowercase + string.digits + "_"


@st.composite
def near_miss(draw, words):
    """One edit (delete, insert, replace, transpose) of one of ``words``: (original, edited)."""
    word = draw(st.sampled_from(sorted(words)))
    i = draw(st.integers(0, len(word) - 1))
    op = draw(st.sampled_from(["delete", "insert", "replace", "swap"]))
    c = draw(st.sampled_from(NAME_CHARS))
    edited = {"delete": word[:i] + word[i + 1:], "insert": word[:i] + c + word[i:],
              "replace": word[:i] + c + word[i + 1:],
              "swap": word[:i] + word[i + 1:i + 2] + word[i:i + 1] + word[i + 2:]}[op]
    assume(edited and edited not in words)
    return word, edited


def _ratio(a, b):
    return difflib.SequenceMatcher(None, a, b).ratio()


@FAST
@given(st.sampled_from(sorted(SCHEMA)), st.data())
def test_near_miss_key_gets_a_suggestion(workdir, section, data):
    original, typo = data.draw(near_miss(set(SCHEMA[section])))
    _, lines = _config_error(workdir, toml_document({section: {typo: 1.0}}))
    assert len(lines) == 1
    m = re.search(rf"\[{section}\] unknown key '{re.escape(typo)}'; did you mean '([^']+)'\?$", lines[0])
    assert m, lines[0]
    # the suggestion is a real key, and at least as close as the key that was misspelt
    assert m.group(1) in SCHEMA[section]
    assert m.group(1) == original or _ratio(typo, m.group(1)) >= _ratio(typo, original)


@FAST
@given(near_miss(set(SCHEMA)))
def test_near_miss_section_gets_a_suggestion(workdir, pair):
    original, typo = pair
    _, lines = _config_error(workdir, toml_document({typo: {"x": 1}}))
    m = re.search(rf"unknown section \[{re.escape(typo)}\]; did you mean \[([^\]]+)\]\?$", lines[0])
    assert len(lines) == 1 and m, lines
    assert m.group(1) == original or _ratio(typo, m.group(1)) >= _ratio(typo, original)


@FAST
@given(st.sampled_from(sorted(SCHEMA)), st.text(alphabet=NAME_CHARS, min_size=1, max_size=12))
def test_unknown_key_always_gets_a_suggestion_or_the_list(workdir, section, key):
    assume(key not in SCHEMA[section])
    _, lines = _config_error(workdir, toml_document({section: {key: 0}}))
    assert len(lines) == 1 and f"[{section}] unknown key {key!r}; " in lines[0]
    tail = lines[0].split("; ", 1)[1]
    assert tail.startswith("did you mean '") or tail == "valid keys: " + ", ".join(SCHEMA[section])


# --- several mistakes: one line per mistake, all reported at once ----------------------------
@FEW
@given(st.lists(st.sampled_from(BOUNDED), min_size=2, max_size=5, unique_by=lambda e: (e[0], e[1])), st.data())
def test_every_mistake_gets_its_own_line(workdir, entries, data):
    doc = {}
    for section, key, f in entries:
        doc.setdefault(section, {})[key] = data.draw(st.sampled_from([math.nan, "text", True, [1], f.high * 10 + 1]))
    _, lines = _config_error(workdir, toml_document(doc))
    assert len(lines) == len(entries)
    for section, key, _ in entries:
        assert sum(f": [{section}] {key} = " in line for line in lines) == 1


# --- valid configurations load and land in the right dataclass field -------------------------
@FAST
@given(st.data())
def test_valid_values_load_into_the_dataclasses(workdir, data):
    chosen = data.draw(st.lists(st.sampled_from(FIELDS), min_size=1, max_size=6, unique_by=lambda e: (e[0], e[1])))
    doc = {}
    for section, key, f in chosen:
        doc.setdefault(section, {})[key] = data.draw(in_range(f))
    _, load = _load(workdir, toml_document(doc))
    case = load()
    for section, table in doc.items():
        for key, value in table.items():
            assert getattr(getattr(case, section), key) == value
    if "payload_kg" in doc.get("requirements", {}):
        assert max(case.requirements.smsp(case.parameters.hardware()).payloads_kg) == doc["requirements"]["payload_kg"]


# --- anything at all in the file: ConfigError naming the file, or a successful load ----------
TOMLISH = "[]=\"'.#,{}\n\t -+_:eE0123456789abcxyz_mTZ" + "".join(sorted({k[0] for s in SCHEMA.values() for k in s}))


@FAST
@given(st.one_of(
    st.binary(max_size=200),
    st.text(alphabet=TOMLISH, max_size=200).map(str.encode),
    # a valid document with one byte changed: the error is usually deep inside the file
    st.tuples(st.sampled_from(FIELDS), st.integers(0, 10_000), st.binary(min_size=1, max_size=1)),
))
def test_arbitrary_file_content_gives_config_error_or_loads(workdir, content):
    if isinstance(content, tuple):
        (section, key, f), where, byte = content
        good = toml_document({section: {key: f.low if f.low is not None else (f.choices or ("destroyer",))[0]}}).encode()
        where %= len(good)
        content = good[:where] + byte + good[where + 1:]
    path, load = _load(workdir, content)
    try:
        load()
    except ConfigError as exc:
        lines = exc.problems
        assert all(line.startswith(f"{path}: ") for line in lines), lines
        if any("not valid TOML" in line or "no such file" in line for line in lines):
            assert len(lines) == 1  # a syntax error stops at the first problem, on one line
        else:
            # validation problems name a section, and a key unless the section itself is wrong
            assert all(re.match(rf"{re.escape(str(path))}: (\[|unknown section \[|top level)", line) for line in lines), lines


def test_missing_file_names_the_file(workdir):
    path = workdir / "no_such.toml"
    with pytest.raises(ConfigError, match=f"^{re.escape(str(path))}: no such file$"):
        load_smsp_config(path)


def test_integer_beyond_float_range_is_a_config_error(workdir):
    """Was a bug: float(int) raised OverflowError (a traceback from hyde optimize --config).
    The line names the field, the value abbreviated, and the range."""
    path, lines = _config_error(workdir, "[parameters]\nbore_m = " + "9" * 400 + "\n")
    assert lines == [f"{path}: [parameters] bore_m = 99999...999 (400 digits) is out of range; allowed 0.02 to 0.3 m"]


def test_integer_beyond_the_str_digit_limit_is_a_config_error(workdir):
    """Was a bug: tomllib's plain ValueError (int() past the 4300-digit limit) escaped."""
    path, lines = _config_error(workdir, "[parameters]\nbore_m = " + "9" * 5000 + "\n")
    assert len(lines) == 1 and lines[0].startswith(f"{path}: not valid TOML: an integer has more than ")


def test_nesting_too_deep_is_a_config_error(workdir):
    """tomllib recurses per nested array: RecursionError, not a TOMLDecodeError."""
    path, lines = _config_error(workdir, "[parameters]\nbore_m = " + "[" * 5000 + "\n")
    assert lines == [f"{path}: not valid TOML: arrays or tables nested too deeply"]


def test_unknown_section_with_a_newline_is_one_line(workdir):
    """Was a bug: the name was printed raw; now a name that is not a bare TOML key is shown by repr."""
    path, lines = _config_error(workdir, '["param\\neters"]\nbore_m = 0.1\n')
    assert len(lines) == 1 and "\n" not in lines[0]
    assert lines[0] == f"{path}: unknown section ['param\\neters']; did you mean [parameters]?"


@FAST
@given(st.sampled_from(sorted(SHIPS)), st.sampled_from([str.upper, str.title, str.lower]), st.sampled_from(["", " ", "\t"]))
def test_ship_is_matched_like_the_command_line(workdir, ship, case, pad):
    """--ship " Frigate " is accepted by the command line; the configuration accepts it too,
    and stores the canonical name."""
    _, load = _load(workdir, toml_document({"duty": {"ship": pad + case(ship) + pad}}))
    assert load().duty.ship == ship


# =========================================================================================
# the command line: rejected before solving, exit 2, one line, no traceback
# =========================================================================================
def _tripwire(*args, **kwargs):
    raise AssertionError("the command reached the solver or the verification: not a fail-fast input")


def run_cli(argv):
    """(exit code, stdout, stderr) of ``studies.cli.main(argv)`` with the solver and the
    verification replaced by tripwires."""
    out, err = io.StringIO(), io.StringIO()
    with mock.patch.object(system_app, "design_and_certify", _tripwire), \
            mock.patch.object(system_app, "certify_design", _tripwire), \
            contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        try:
            code = cli.main(argv)
        except SystemExit as exc:  # argparse
            code = exc.code
    return code, out.getvalue(), err.getvalue()


ARGPARSE_ERROR = re.compile(r"^hyde( \w+)*: error: \S")
VALID_TIME_SCALE = (0.1, 2.0)


def bad_time_scale():
    lo, hi = VALID_TIME_SCALE
    return st.one_of(
        st.floats(allow_nan=True).filter(lambda v: not (lo <= v <= hi)).map(repr),
        st.sampled_from(["nan", "inf", "-inf", "", "0,5", "half", "1e999"]))


def bad_option():
    """The argv fragment of one option that must be refused (by argparse or by main)."""
    return st.one_of(
        st.integers(-10**6, 10**6).filter(lambda s: s not in SEA_STATES).map(lambda s: ["--sea-state", str(s)]),
        # a declared whole number takes "5.0" (studies.console.declared_type), never "5.5"
        st.sampled_from(["5.5", "five", "", "0x5", "4 5"]).map(lambda s: ["--sea-state", s]),
        # the command line accepts a ship name in any case, with spaces around it
        st.text(min_size=0, max_size=10).filter(lambda s: s.strip().lower() not in SHIPS).map(lambda s: ["--ship", s]),
        bad_time_scale().map(lambda s: ["--time-scale", s]),
        # a declared choice is matched stripped and case-insensitively, as the ship is
        st.text(max_size=10).filter(lambda s: s.strip().lower() not in STRUCTURES).map(lambda s: ["--structure", s]),
        st.sampled_from(["--max-time", "--max-iterations"]).flatmap(
            lambda o: st.sampled_from(["x", "", "1.5.2"]).map(lambda v: [o, v])),
        st.sampled_from(["--frobnicate", "--sea-state", "--ship"]).map(lambda o: [o]),  # unknown / missing value
    )


def _optimize_switches() -> list[str]:
    """The on/off flags of ``hyde optimize`` (read from the parser: they change, --lbfgs became
    --exact-hessian)."""
    import argparse

    return sorted(opt for a in system_app.build_parser(SYSTEM, "hyde optimize smsp")._actions
                  if isinstance(a, argparse._StoreTrueAction)
                  for opt in a.option_strings if opt.startswith("--"))


def good_option():
    return st.one_of(
        st.sampled_from(SEA_STATES).map(lambda s: ["--sea-state", str(s)]),
        st.sampled_from(sorted(SHIPS)).map(lambda s: ["--ship", s]),
        st.floats(*VALID_TIME_SCALE).map(lambda v: ["--time-scale", repr(v)]),
        st.sampled_from(STRUCTURES).map(lambda s: ["--structure", s]),
        st.sampled_from([[flag] for flag in _optimize_switches()] + [["--max-time", "5"], ["--max-iterations", "3"]]),
    )


def _assert_rejected(code, out, err, config=None):
    assert "Traceback" not in err and "Traceback" not in out
    assert code == 2, (code, out, err)
    assert out == ""  # refused before the banner: nothing was built
    lines = err.rstrip("\n").splitlines()
    assert lines, "no message"
    if lines[0].startswith("hyde: error: "):
        if config is not None and len(lines) > 1:  # a config file: one line per problem, each naming the file
            assert all(line.startswith(f"{config}: ") for line in lines[1:]), lines
        else:
            assert len(lines) == 1, lines
    else:  # argparse: usage, then one error line
        assert len(lines) == 1 and ARGPARSE_ERROR.match(lines[0]), lines  # one line, no usage above it


@FAST
@given(st.lists(good_option(), max_size=3), st.lists(bad_option(), min_size=1, max_size=2), st.randoms())
def test_optimize_refuses_bad_options_before_solving(workdir, good, bad, rnd):
    # a later valid --ship would override an earlier bad one: keep the flags apart
    assume(not {part[0] for part in good} & {part[0] for part in bad})
    parts = good + bad
    rnd.shuffle(parts)
    argv = ["optimize", "smsp", "--out", str(workdir / "out")] + [a for part in parts for a in part]
    _assert_rejected(*run_cli(argv))
    assert not (workdir / "out").exists()


@FAST
@given(st.text(max_size=12).filter(lambda s: s not in SYSTEMS and not s.startswith("-")), st.lists(good_option(), max_size=2))
def test_optimize_refuses_unknown_system(system, good):
    code, out, err = run_cli(["optimize", system] + [a for part in good for a in part])
    _assert_rejected(code, out, err)
    assert err == f"hyde: error: system = {system!r} is not available; choose one of: {', '.join(SYSTEMS)}\n"


@FEW
@given(st.one_of(
    st.just("missing"), st.just("directory"),
    st.binary(max_size=100).map(lambda b: ("bytes", b)),
    st.tuples(st.sampled_from(FIELDS), st.sampled_from([math.nan, "text", -1e300])).map(lambda t: ("bad", t)),
), st.lists(good_option(), max_size=2))
def test_optimize_refuses_missing_or_bad_config(workdir, config, good):
    if config == "missing":
        path = workdir / "missing" / "config.toml"
    elif config == "directory":
        path = workdir
    else:
        path = workdir / "cli_config.toml"
        if config[0] == "bytes":
            path.write_bytes(b"[parameters]\nbore_m = \x00" + config[1])  # never valid TOML
        else:
            (section, key, _), value = config[1]
            path.write_text(toml_document({section: {key: value}}))
    argv = ["optimize", "smsp", "--config", str(path)] + [a for part in good for a in part]
    code, out, err = run_cli(argv)
    _assert_rejected(code, out, err, config=path)
    assert err.startswith(f"hyde: error: {path}: ")


def _baseline_text() -> str:
    return BASELINE_RESULT.read_text()


REQUIRED = ("format", "parameters", "requirements", "duty", "design")


@st.composite
def corrupt_result(draw):
    """A damaged result file that ``load_result`` must refuse: (kind, bytes)."""
    text = _baseline_text()
    kind = draw(st.sampled_from(["truncated", "bytes", "top level", "drop field", "field type", "design value",
                                 "design missing", "format"]))
    if kind == "truncated":
        return kind, text[: draw(st.integers(0, len(text) - 2))].encode()
    if kind == "bytes":
        return kind, draw(st.binary(max_size=200))
    if kind == "top level":
        return kind, json.dumps(draw(st.one_of(st.none(), st.integers(), st.text(max_size=5),
                                               st.lists(st.integers(), max_size=3)))).encode()
    data = json.loads(text)
    if kind == "drop field":
        data.pop(draw(st.sampled_from(REQUIRED)))
    elif kind == "field type":
        key = draw(st.sampled_from(["parameters", "requirements", "duty", "design"]))
        data[key] = draw(st.one_of(st.integers(), st.lists(st.integers(), max_size=2), st.none()))
    elif kind == "design value":
        name = draw(st.sampled_from(sorted(data["design"])))
        entry = data["design"][name]
        entry["value"] = draw(st.one_of(
            st.text(max_size=4), st.booleans(), st.none(), st.lists(st.integers(), max_size=2),
            # beyond rounding: a value within schema.ON_BOUND of the range of a bound is put on it
            st.floats(max_value=entry["lower"] - 2 * ON_BOUND * (entry["upper"] - entry["lower"]),
                      allow_nan=False, allow_infinity=False),
            st.floats(min_value=entry["upper"] + 2 * ON_BOUND * (entry["upper"] - entry["lower"]),
                      allow_nan=False, allow_infinity=False)))
    elif kind == "design missing":
        data["design"].pop(draw(st.sampled_from(sorted(data["design"]))))
    else:
        data["format"] = draw(st.one_of(st.none(), st.integers(), st.text(max_size=12).filter(
            lambda s: s != "hyde-result/1")))
    return kind, json.dumps(data).encode()


@FAST
@given(st.one_of(st.just(("missing", None)), st.just(("directory", None)), corrupt_result()))
def test_verify_refuses_missing_or_corrupt_result(workdir, case):
    kind, content = case
    if kind == "missing":
        path = workdir / "nothere" / "result.json"
    elif kind == "directory":
        path = workdir
    else:
        path = workdir / "result.json"
        path.write_bytes(content)
    code, out, err = run_cli(["verify", str(path)])
    _assert_rejected(code, out, err)
    assert err.startswith(f"hyde: error: {path}: "), err


# Damage inside the tables.  load_result used to check only the design values' types and ranges,
# call float() on "params" and pass "requirements" and "duty" to the dataclasses as they were,
# so these files loaded and failed later (the last column), with a traceback or as a failed
# verification; now each is refused on load, naming the file and the field.
# (The SMSP's own result format had "params" and a tuple of payloads; the rows name the same damage
# in the contract's format, which hyde verify smsp reads now.)
FIELD_DAMAGE = [
    ("requirements", "payload_kg", [5], "TypeError in design/systems/smsp.py plant_family: 'int' object is not iterable"),
    ("requirements", "damping", "x", "TypeError in optimize/smsp_verify.py linear_checks: '>=' between float and str"),
    ("duty", "time_scale", None, "TypeError in studies/cli.py run_verify: f'{duty.time_scale:g}' of None"),
    ("parameters", "mast_spacing_m", 0, "ZeroDivisionError in design/systems/smsp.py cartesian_transform"),
    ("parameters", "viscous_friction_ns_m", "nan", "float('nan') accepted; numpy.roots in verify then gives 'hyde: error: Array must not contain infs or NaNs': exit 2, naming neither file nor field"),
]


@pytest.mark.parametrize("section, key, value, before", FIELD_DAMAGE, ids=[f"{s}.{k}" for s, k, *_ in FIELD_DAMAGE])
def test_verify_refuses_damaged_field_values(workdir, section, key, value, before):
    """Exit 2 with one line naming the file and the field, like the damage load_result always
    caught.  ``before`` records what happened before load_result checked the tables against
    the TOML schema's ranges.  The simulation is stubbed out (a SimulationError at t = 0), so
    a file that wrongly loaded would cost only the linear checks."""
    import design.systems.smsp_checks as verify_module
    from design.systems.smsp_simulate import SimulationError

    data = json.loads(_baseline_text())
    data[section][key] = value
    path = workdir / "damaged.json"
    path.write_text(json.dumps(data))

    def no_simulation(*args, **kwargs):
        raise SimulationError("stubbed out by the test", 0.0)

    out, err = io.StringIO(), io.StringIO()
    with mock.patch.object(verify_module, "simulate", no_simulation), contextlib.redirect_stdout(out), \
            contextlib.redirect_stderr(err):
        code = cli.main(["verify", str(path)])
    assert code == 2 and err.getvalue().startswith(f"hyde: error: {path}: ") and key in err.getvalue()
    assert out.getvalue() == "" and len(err.getvalue().splitlines()) == 1, err.getvalue()


# =========================================================================================
# component physics
# =========================================================================================
positive_drop = st.floats(1e2, 4e7)
opening = st.floats(0.0, 1.0)
laminar = st.sampled_from([0.0, 1e-3, 1e-2])
valves = st.builds(ThreeWayServoValve, st.floats(1e-4, 2e-2), st.floats(1e5, 2e7))


@FAST
@given(valves, st.lists(opening, min_size=2, max_size=2, unique=True), positive_drop, laminar)
def test_orifice_flow_grows_with_opening(valve, openings, drop, width):
    """Q = Q_r x_v sqrt(dp / dp_r): strictly more flow through a wider land at the same drop."""
    lo, hi = sorted(openings)
    q_lo, q_hi = (float(valve.land_flow(o, drop, width)) for o in (lo, hi))
    assert 0.0 <= q_lo <= q_hi
    if hi - lo > 1e-9:
        assert q_lo < q_hi


@FAST
@given(valves, st.floats(1e-3, 1.0), st.lists(st.floats(-4e7, 4e7), min_size=2, max_size=2, unique=True), laminar)
def test_orifice_flow_grows_with_pressure_drop(valve, x_v, drops, width):
    """Through a fixed opening the flow is an odd, strictly increasing function of the drop,
    turbulent (sqrt) or with the laminar region near zero."""
    lo, hi = sorted(drops)
    q_lo, q_hi = (float(valve.land_flow(x_v, d, width)) for d in (lo, hi))
    assert q_lo < q_hi or (hi - lo) < 1e-6 * max(1.0, abs(hi))
    assert float(valve.land_flow(x_v, -hi, width)) == pytest.approx(-q_hi, rel=1e-12, abs=1e-300)


@FAST
@given(valves, st.floats(4e6, 4e7), st.floats(0.04, 0.96), st.lists(st.floats(-1.0, 1.0), min_size=2, max_size=2,
                                                                     unique=True), st.sampled_from([0.0, 1e-5, 2e-3]))
def test_valve_net_flow_grows_with_spool(valve, ps, load_fraction, spools, spool_width):
    """Net flow into the cylinder (supply land minus tank land, leakage included) never falls as
    the spool opens.

    With the exact land switch this holds for any load below the supply.  With the smoothed
    switch (tanh over ``spool_width``) the two lands' flows are blended near centre, and the
    slope is at least min(a, b) - 0.224 |a - b| with a, b the lands' full-opening flows
    (0.224 = max of u sech^2(u) / 2): it stays positive while each land's drop is above about
    3.4 % of the supply.  The load fraction is drawn inside that, 4 % to 96 % of Ps;
    ``test_smoothed_land_switch_is_not_monotone_at_the_supply`` shows the edge.
    """
    lo, hi = sorted(spools)
    p = load_fraction * ps

    def net(s):
        q_in, q_out = valve.flows(s, ps, p, spool_width=spool_width, laminar_width=1e-3)
        return float(q_in) - float(q_out)

    assert net(lo) <= net(hi) + 1e-15


def test_smoothed_land_switch_is_not_monotone_at_the_supply():
    """Documents the edge of the property above: with the load at 99.9 % of the supply the
    smoothed switch (the optimiser's 2e-3, and the verification's 1e-5) blends in the large
    tank-land flow as the spool crosses centre, and the net flow dips (by about 10 % of the
    supply land's gain, over a few switch widths).  Physically irrelevant (it needs a starved
    supply and a spool within microns of centre), but it is why the property is stated for
    loads inside 4-96 % of Ps."""
    valve = ThreeWayServoValve(6e-3, 3.5e6)
    ps = 21e6
    for width in (2e-3, 1e-5):
        s = np.linspace(-5 * width, 5 * width, 2001)
        q = np.array([float(a) - float(b) for a, b in (valve.flows(x, ps, 0.999 * ps, spool_width=width,
                                                                    laminar_width=1e-3) for x in s)])
        assert np.min(np.diff(q)) < 0.0
        q_exact = np.array([float(a) - float(b) for a, b in (valve.flows(x, ps, 0.999 * ps, spool_width=0.0,
                                                                          laminar_width=1e-3) for x in s)])
        assert np.all(np.diff(q_exact) >= 0.0)


@FAST
@given(valves, st.floats(1e-6, 1.0), st.floats(1e-7, 2e-2))
def test_drop_needed_inverts_the_orifice_law(valve, x_v, q):
    drop = valve.drop_needed(q, x_v)
    assert float(valve.land_flow(x_v, drop, 0.0)) == pytest.approx(q, rel=1e-9)


# --- accumulator -------------------------------------------------------------------------
@st.composite
def accumulator_cycle(draw):
    """An accumulator and the pressures of one charge/discharge cycle, p0 <= p_low < p_high."""
    n = draw(st.one_of(st.just(1.0), st.just(1.4), st.floats(1.0, 1.67), st.floats(1.0, 1.0 + 1e-6)))
    acc = GasAccumulator(draw(st.floats(1e-3, 2.0)), draw(st.floats(1e5, 2e7)), n)
    p_low = acc.precharge_pa * draw(st.floats(1.0, 3.0))
    p_high = p_low * draw(st.floats(1.01, 4.0))
    return acc, p_low, p_high


def _trapezoid_bound(acc, v_gas, h):
    """Bound on the composite trapezoid error of int p dV_gas over [v_gas.min, v_gas.max] with
    node spacing at most ``h``: (b - a) h^2 max|p''| / 12, p'' = n (n + 1) p0 V0^n V^(-n-2)
    largest at the smallest gas volume."""
    n, p0, v0 = acc.polytropic_index, acc.precharge_pa, acc.volume_m3
    d2 = n * (n + 1.0) * p0 * v0**n * float(np.min(v_gas)) ** (-n - 2.0)
    return (float(np.max(v_gas)) - float(np.min(v_gas))) * h * h * d2 / 12.0


def _closed_form_rounding(acc, p_low, p_high) -> float:
    """Relative rounding error of ``stored_energy_j``'s closed form (p_h V_h - p_l V_l) / (n - 1).

    Near n = 1 its numerator cancels: it is p0 V0 (n - 1) ln(V_l / V_h) to first order, so a
    rounding of a few eps p_h V_h in each product grows to ~ 4 eps / ((n - 1) ln(V_l / V_h))
    relative (taken twice here).  Below |n - 1| = 1e-9 the isothermal formula takes over, off
    by at most (n - 1) ln(V_l / V_h) relative.  Plus 1e-12 for everything else.
    """
    n, p0, v0 = acc.polytropic_index, acc.precharge_pa, acc.volume_m3
    v_h = v0 - float(acc.oil_volume_m3(p_high))
    v_l = v0 - float(acc.oil_volume_m3(p_low))
    log_ratio = math.log(v_l / v_h)
    if abs(n - 1.0) < 1e-9:
        return abs(n - 1.0) * log_ratio + 1e-12
    eps = np.finfo(float).eps
    return 1e-12 + 8 * eps / (abs(n - 1.0) * log_ratio) * (p_high * v_h) / (p0 * v0)


@FAST
@given(accumulator_cycle())
def test_accumulator_cycle_balances_volume_and_energy(cycle):
    """Charge from p_low to p_high and discharge back, following the oil volume along a smooth
    path V_oil(t) = V_low + dV sin^2(pi t / T):

    * volume: the oil taken in on the charge, the integral of the inflow, is the usable volume
      between the two pressures, and the same oil comes out on the discharge;
    * state: the polytropic gas law has no memory (no heat exchange in this model), so the
      end state is the start state: same oil volume, same pressure;
    * energy: the work done on the gas on the charge, the integral of p dV, equals the energy
      stored between the pressures (``stored_energy_j``) and the gas gives all of it back on
      the discharge.

    Tolerance: the integrals are composite trapezoids over 4000 nodes per stroke, checked to
    the trapezoid rule's own error bound (``_trapezoid_bound``, computed from p'' of the gas
    law), plus the closed form's own rounding (``_closed_form_rounding``: it grows as n -> 1)
    and 1e-9 relative for the pressures summed in the trapezoids.
    """
    acc, p_low, p_high = cycle
    v_low, v_high = float(acc.oil_volume_m3(p_low)), float(acc.oil_volume_m3(p_high))
    usable = float(acc.usable_volume_m3(p_low, p_high))
    assert usable == pytest.approx(v_high - v_low, rel=1e-12) and usable > 0
    t = np.linspace(0.0, 1.0, 8001)  # one cycle, T = 1
    oil = v_low + (v_high - v_low) * np.sin(np.pi * t) ** 2
    inflow = (v_high - v_low) * np.pi * np.sin(2 * np.pi * t)  # d oil / dt
    p = np.array([float(acc.pressure_pa(v)) for v in oil])
    half = 4000
    charged = np.trapezoid(inflow[: half + 1], t[: half + 1])
    discharged = -np.trapezoid(inflow[half:], t[half:])
    assert charged == pytest.approx(usable, rel=1e-6) and discharged == pytest.approx(usable, rel=1e-6)
    assert oil[-1] == pytest.approx(oil[0], rel=1e-12)
    assert p[-1] == pytest.approx(p_low, rel=1e-9) and p[0] == pytest.approx(p_low, rel=1e-9)
    assert p[half] == pytest.approx(p_high, rel=1e-9)

    stored = float(acc.stored_energy_j(p_low, p_high))
    work_in = np.trapezoid(p[: half + 1], oil[: half + 1])  # oil in = gas compressed: work on the gas
    work_out = -np.trapezoid(p[half:], oil[half:])
    gas = acc.volume_m3 - oil
    bound = _trapezoid_bound(acc, gas, float(np.max(np.abs(np.diff(oil)))))
    assert stored > 0
    for work in (work_in, work_out):
        assert abs(work - stored) <= bound + (1e-9 + _closed_form_rounding(acc, p_low, p_high)) * stored
    assert abs(work_in - work_out) <= 2 * bound + 1e-9 * stored


@FAST
@given(accumulator_cycle())
def test_stored_energy_is_the_integral_of_p_dv(cycle):
    """``stored_energy_j`` against adaptive quadrature of p dV_gas.

    Tolerance: quad's own error estimate (epsrel 1e-13), plus the closed form's rounding
    (``_closed_form_rounding``), which is what limits it as n -> 1.
    """
    acc, p_low, p_high = cycle
    n, p0, v0 = acc.polytropic_index, acc.precharge_pa, acc.volume_m3
    v_h = v0 - float(acc.oil_volume_m3(p_high))
    v_l = v0 - float(acc.oil_volume_m3(p_low))
    exact, err = quad(lambda v: p0 * (v0 / v) ** n, v_h, v_l, epsabs=0.0, epsrel=1e-13, limit=200)
    stored = float(acc.stored_energy_j(p_low, p_high))
    rel = _closed_form_rounding(acc, p_low, p_high)
    assert abs(stored - exact) <= err + rel * exact


@FAST
@given(accumulator_cycle(), st.floats(0.0, 1.0))
def test_accumulator_state_is_a_function_of_oil_volume(cycle, s):
    """pressure_pa and oil_volume_m3 are inverse, and pressure rises with the oil held."""
    acc, p_low, p_high = cycle
    p = p_low + s * (p_high - p_low)
    assert float(acc.pressure_pa(acc.oil_volume_m3(p))) == pytest.approx(p, rel=1e-10)
    assert float(acc.oil_volume_m3(p_low)) <= float(acc.oil_volume_m3(p)) <= float(acc.oil_volume_m3(p_high))


# --- cylinder stiffness ------------------------------------------------------------------
@FAST
@given(st.floats(0.02, 0.3), st.floats(0.0, 0.95), st.floats(0.5, 10.0), st.floats(0.0, 0.05), st.floats(0.0, 1.0),
       st.floats(1e8, 2.5e9))
def test_oil_column_stiffness_is_positive(bore, rod_ratio, stroke, dead, where, beta):
    cyl = TensionCylinder(bore, rod_ratio * bore, stroke, dead)
    x = where * stroke
    assume(cyl.chamber_volume_m3(x) > 1e-9)  # a millilitre is 1e-6; 0 is the empty column (k = inf)
    k = cyl.stiffness_n_m(x, Fluid(beta))
    assert k > 0 and math.isfinite(k)
    assert k == pytest.approx(beta * cyl.area_m2**2 / (dead + cyl.area_m2 * x), rel=1e-12)
    if dead == 0.0 and x > 0:
        assert k == pytest.approx(beta * cyl.area_m2 / x, rel=1e-12)  # A beta / L


# --- SMSP hydraulic mode over the plant family -------------------------------------------
def _axis_blocks(p: SMSPParams, payload_kg, position_m, branch, scheduled):
    """{axis: (velocity/pressure 2x2 block, w [rad/s], zeta)} of the linearisation at rest."""
    a, b = linearization_function(scheduled)(p.to_list(), payload_kg, position_m, branch)
    out = {}
    for axis, (a4, _) in axis_plants(a, b, p.mast_spacing_m).items():
        w, zeta = (float(v) for v in hydraulic_mode(a4))
        out[axis] = (np.array(a4)[1:3, 1:3], w, zeta)
    return out


def _static_fraction(p: SMSPParams, payload_kg):
    return (p.table_mass_kg + payload_kg) * GRAVITY_M_S2 / (2.0 * p.area_m2) / p.supply_pressure_pa


@st.composite
def smsp_params(draw, wide=False):
    """Hardware over the optimiser's box (bore, supply, valve) and plausible other values;
    ``wide``: every non-decision parameter over its full configuration range."""
    values = {
        "bore_m": draw(st.floats(0.05, 0.16)),
        "supply_pressure_pa": draw(st.floats(4e6, 21e6)),
        "valve_rated_flow_m3_s": draw(st.floats(50 / 6e4, 1000 / 6e4)),
    }
    if wide:
        values.update(viscous_friction_ns_m=draw(st.floats(0.0, 1e6)), valve_leakage_m3_s_pa=draw(st.floats(0.0, 1e-8)),
                      dead_volume_m3=draw(st.floats(1e-5, 0.05)), mast_spacing_m=draw(st.floats(0.5, 10.0)),
                      radius_of_gyration_m=draw(st.floats(0.05, 5.0)), table_mass_kg=draw(st.floats(10.0, 1e4)),
                      bulk_modulus_pa=draw(st.floats(1e8, 2.5e9)))
    else:
        values.update(viscous_friction_ns_m=draw(st.floats(0.0, 2e4)), valve_leakage_m3_s_pa=draw(st.floats(0.0, 1e-10)),
                      dead_volume_m3=draw(st.floats(2e-4, 1e-2)), mast_spacing_m=draw(st.floats(1.0, 4.0)),
                      radius_of_gyration_m=draw(st.floats(0.1, 2.0)), table_mass_kg=draw(st.floats(500.0, 5000.0)),
                      bulk_modulus_pa=draw(st.floats(3e8, 1.5e9)))
    return SMSPParams().with_values(**values)


branches = st.sampled_from([0.0, 1.0])
scheduling = st.booleans()


@FAST
@given(smsp_params(wide=True), st.floats(0.0, 5000.0), st.floats(0.0, 1.0), branches, scheduling)
def test_hydraulic_mode_is_the_oil_column_on_the_table(p, payload, where, branch, scheduled):
    """The linearisation's velocity/pressure block is the hand physics of each axis, exactly.

    Heave: m dv/dt = 2 A p - 2 b v, (V / beta) dp/dt = -A v - K_c p, so the block is
    [[-2b/m, 2A/m], [-beta A / V, -beta K_c / V]]; pitch (theta = (x1 - x2)/L, the pressure
    state (p1 - p2)/L) the same with m -> J / (L/2)^2.
    Hence w^2 = 2 beta (A^2 + b K_c) / (m V): positive (a positive oil-column stiffness
    k = beta A^2 / V on a positive mass), and w_pitch / w_heave = (L/2) / r_g exactly, the
    relation SMSPParams' radius of gyration was chosen by.  K_c >= 0 is the flow-pressure
    coefficient (land leakage and the rest-open land), read back from the block.
    """
    assume(_static_fraction(p, payload) < 0.95)
    x = where * p.stroke_m
    m, j = p.masses(payload)
    area, beta, b = p.area_m2, p.bulk_modulus_pa, p.viscous_friction_ns_m
    volume = p.dead_volume_m3 + area * x
    modes = _axis_blocks(p, payload, x, branch, scheduled)
    half = p.mast_spacing_m / 2.0
    for axis, mass in (("heave", m), ("pitch", j / half**2)):
        blk, w, _ = modes[axis]
        assert blk[0, 0] == pytest.approx(-2.0 * b / mass, rel=1e-9, abs=1e-12)
        assert blk[0, 1] == pytest.approx(2.0 * area / mass, rel=1e-9)
        assert blk[1, 0] == pytest.approx(-beta * area / volume, rel=1e-9)
        k_c = -blk[1, 1] * volume / beta
        assert k_c >= -1e-20
        stiffness = -blk[1, 0] * area  # beta A^2 / V per mast
        assert stiffness > 0
        det = blk[0, 0] * blk[1, 1] - blk[0, 1] * blk[1, 0]
        assert det > 0 and w == pytest.approx(math.sqrt(det), rel=1e-12)
        assert w**2 == pytest.approx(2.0 * beta * (area**2 + b * k_c) / (mass * volume), rel=1e-9)
    assert modes["pitch"][1] / modes["heave"][1] == pytest.approx(half / p.radius_of_gyration_m, rel=1e-9)


@FAST
@given(smsp_params(wide=True), st.floats(0.0, 5000.0), st.lists(st.floats(0.0, 1.0), min_size=2, max_size=2, unique=True),
       branches, scheduling)
def test_natural_frequency_falls_as_the_table_rises(p, payload, wheres, branch, scheduled):
    """Monotone in position, for the reason below, over every parameter's full range.

    The SMSP mast is a single-acting cylinder in tension: one oil column, whose volume
    V(x) = V_dead + A x grows with the extension x (fluid in lifts the table).  Every term of
    the velocity/pressure block's determinant carries beta / V(x), and nothing else in the
    rest state depends on x (the rest pressure and spool are set by the load alone), so
    w^2 V(x) is the same at every position and w falls strictly as the table rises: the
    "high" plants of the family are the softest, the "low" ones the stiffest.  (A
    double-acting cylinder, with two columns in parallel, k = beta A^2 (1/V_A + 1/V_B), is
    softest near mid-stroke instead; there is no such interior minimum here.)
    """
    assume(_static_fraction(p, payload) < 0.95)
    x1, x2 = sorted(w * p.stroke_m for w in wheres)
    assume(x2 - x1 > 1e-6 * p.stroke_m)
    m1, m2 = _axis_blocks(p, payload, x1, branch, scheduled), _axis_blocks(p, payload, x2, branch, scheduled)
    v1, v2 = p.dead_volume_m3 + p.area_m2 * x1, p.dead_volume_m3 + p.area_m2 * x2
    for axis in ("heave", "pitch"):
        w1, w2 = m1[axis][1], m2[axis][1]
        assert w2 < w1
        assert w2**2 * v2 == pytest.approx(w1**2 * v1, rel=1e-9)


@FAST
@given(smsp_params(), st.floats(0.0, 4000.0), st.floats(0.1, 3.0), st.floats(0.0, 1.0), branches, scheduling)
def test_natural_frequency_falls_with_payload(p, payload, extra_fraction, where, branch, scheduled):
    """Heavier payload, lower frequency, wherever the hydraulic mode is the oil-column resonance.

    From the exact block (see above) w^2 = 2 beta (A^2 + b K_c) / (m V).  The mass term falls as
    1/m; K_c (land leakage plus the rest-open land's flow-pressure coefficient) is smallest
    with the load at Ps/2 and grows either side, so the friction-leakage term b K_c can rise
    with the payload.  The oil column dominates when b K_c is a small fraction of A^2: 0.6 %
    for the paper's hardware, but it reaches tens of percent for a 50 mm bore with 7 kN s/m of
    friction, where w becomes flat in the payload (hypothesis found 11.74326 -> 11.74331 rad/s
    for +25 % of mass).  So the property is drawn over realistic hardware and stated where
    b K_c <= 5 % of A^2 at both payloads; the payload step is at least 10 % of the moving mass,
    more than that 5 % can offset.  ``test_frequency_can_rise_with_payload_when_overdamped``
    shows a corner where it fails outright, and why that is no resonance any more.
    """
    m_light = p.table_mass_kg + payload
    heavier = payload + extra_fraction * m_light
    assume(_static_fraction(p, heavier) < 0.95)
    x = where * p.stroke_m
    volume = p.dead_volume_m3 + p.area_m2 * x
    light, heavy = _axis_blocks(p, payload, x, branch, scheduled), _axis_blocks(p, heavier, x, branch, scheduled)
    for modes in (light, heavy):
        k_c = -modes["heave"][0][1, 1] * volume / p.bulk_modulus_pa
        assume(p.viscous_friction_ns_m * k_c <= 0.05 * p.area_m2**2)
    for axis in ("heave", "pitch"):
        assert heavy[axis][1] < light[axis][1]
        # and by the mass term's 1/m, within what b K_c can add
        ratio = (heavy[axis][1] / light[axis][1]) ** 2
        assert ratio <= 1.05 * m_light / (p.table_mass_kg + heavier)


def test_frequency_can_rise_with_payload_when_overdamped():
    """The corner where ``w`` is not monotone in payload: friction 35 kN s/m and land leakage
    7.5e-9 m^3/(s Pa) (both inside the config ranges) make b K_c two hundred times A^2.  Past
    the load Ps/2 the supply land opens at rest and K_c grows with the load, so w rises
    (103 -> 113 rad/s from 2 t to 4 t of payload) -- with a damping ratio of 3-5: an
    overdamped pole pair, not the oil-column resonance whose frequency the requirement is about."""
    p = SMSPParams().with_values(bore_m=0.0618, supply_pressure_pa=20.66e6, viscous_friction_ns_m=34.7e3,
                                 valve_leakage_m3_s_pa=7.48e-9, valve_rated_flow_m3_s=5.88e-3, dead_volume_m3=0.01454,
                                 mast_spacing_m=5.66, radius_of_gyration_m=1.2, table_mass_kg=2452.0)
    w2 = _axis_blocks(p, 2000.0, 1.0, 1.0, False)["heave"]
    w4 = _axis_blocks(p, 4000.0, 1.0, 1.0, False)["heave"]
    assert w4[1] > w2[1]
    assert min(w2[2], w4[2]) > 1.0  # overdamped
    k_c = -w4[0][1, 1] * (p.dead_volume_m3 + p.area_m2) / p.bulk_modulus_pa
    assert p.viscous_friction_ns_m * k_c > 10 * p.area_m2**2


def test_plant_family_outside_the_stroke_is_refused(workdir):
    """Was a bug: [parameters] stroke_m = 0.5 is inside the schema (0.5 to 10 m) but the family's
    offsets are +-1.2 m from mid-stroke, so the 'low' plants sat at x = -0.95 m, a negative oil
    volume; hydraulic_mode's floor returned w = 0.001 rad/s and zeta = -6725, finite, and
    SMSPProblem.build() succeeded.  Now smsp_design.check_plant_family refuses it, naming
    plant_offsets_m, the value and the allowed range, and the heave travel that does not fit."""
    from design.systems.smsp_design import InfeasibleRequirements
    from design.systems.smsp_system import problem

    _, load = _load(workdir, "[parameters]\nstroke_m = 0.5\n")
    with pytest.raises(InfeasibleRequirements, match="stroke") as info:
        problem(load()).build()
    lines = str(info.value).splitlines()
    assert lines == [
        "plant_offsets_m = -1.2 m puts a plant outside the cylinder (stroke_m = 0.5 m); allowed -0.24 to 0.24 m "
        "from mid stroke (+-stroke/2 less a 0.01 m end margin)",
        "heave_travel_m = 3 m does not fit the stroke; allowed at most stroke_m = 0.5 m"]


@FEW
@given(st.floats(0.5, 10.0), st.lists(st.floats(-6.0, 6.0), min_size=1, max_size=4), st.floats(0.1, 10.0))
def test_plant_family_check_matches_its_range(stroke, offsets, travel):
    """check_plant_family passes exactly when every offset is inside +-(stroke/2 - 2 % of the
    stroke) and the travel is at most the stroke."""
    from design.systems.smsp_design import PLANT_END_MARGIN_FRACTION, InfeasibleRequirements, SMSPRequirements, check_plant_family

    p = SMSPParams().with_values(stroke_m=stroke)
    req = SMSPRequirements(plant_offsets_m=tuple(offsets), heave_travel_m=travel)
    limit = stroke / 2 - PLANT_END_MARGIN_FRACTION * stroke
    ok = all(abs(o) <= limit for o in offsets) and travel <= stroke
    if ok:
        assert check_plant_family(p, req) == pytest.approx(limit)
    else:
        with pytest.raises(InfeasibleRequirements) as info:
            check_plant_family(p, req)
        assert all(line.startswith(("plant_offsets_m = ", "heave_travel_m = ")) for line in str(info.value).splitlines())
