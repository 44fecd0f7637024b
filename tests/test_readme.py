"""The README's figures and defaults are the code's: each one stated in prose is read back here
and compared with the constant it describes, or with the demo transcript the README quotes."""
from __future__ import annotations

import re
from pathlib import Path

from optimize.certify import DEFAULT_RECORDS, DEFAULT_TARGET, QUICK_TARGET, records_needed
from optimize.limits import SAFETY_WALL_TIME_S
from design.systems.smsp_system import SYSTEM
from optimize.system_run import EXIT_CODES
from studies.system_app import build_parser

MARGIN_RETRIES = build_parser(SYSTEM, "hyde optimize smsp").get_default("margin_retries")  # every system's

README = (Path(__file__).resolve().parents[1] / "README.md").read_text(encoding="utf-8")
PROSE = " ".join(README.split())  # line breaks folded: a sentence may wrap anywhere


def test_the_stated_certification_defaults_are_the_code_s():
    assert f"`--target` (default {DEFAULT_TARGET:g}; {QUICK_TARGET:g} on fewer than {records_needed(DEFAULT_TARGET)} records" in PROSE
    assert f"`--records N` (default {DEFAULT_RECORDS})" in PROSE
    assert f"`--margin-retries` times (default {MARGIN_RETRIES})" in PROSE
    assert f"`--max-time S` (default {SAFETY_WALL_TIME_S:g} s)" in PROSE


def test_the_default_optimum_in_prose_is_the_one_in_the_demo_transcript():
    row = re.search(r"^co-designed optimum\s+([\d.]+)\s+([\d.]+)\s+([\d.]+)\s+([\d.]+)\s+(\d+)", README, re.M)
    pump_kw, accumulator_l, supply_mpa, _, valve_l_min = row.groups()
    stated = re.search(r"optimum \(([\d.]+) kW, ([\d.]+) L, (\d+) L/min, ([\d.]+) MPa", PROSE).groups()
    assert float(stated[0]) == float(pump_kw)
    assert float(stated[1]) == round(float(accumulator_l))
    assert stated[2] == valve_l_min
    assert float(stated[3]) == round(float(supply_mpa), 1)


def test_every_verdict_s_exit_code_is_listed():
    for verdict, code in EXIT_CODES.items():
        assert re.search(rf"\|\s*{code}\s*\|\s*{verdict}\b", README), f"README lacks the row '| {code} | {verdict} ...'"
    assert re.search(r"\|\s*2\s*\|\s*bad input", README)
