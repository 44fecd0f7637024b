"""Every level of the hyde command line answers --help: exit 0, a usage naming the command, and
the choices (systems, studies) one line each; a missing choice is exit 2 with the list, no traceback."""
import importlib
import os
import subprocess
import sys
from pathlib import Path

import pytest

from studies import cli
from studies.cli import STUDIES, SYSTEMS, all_studies, describe, main


@pytest.fixture(autouse=True)
def wide_terminal(monkeypatch):
    monkeypatch.setenv("COLUMNS", "200")  # one row per choice, whatever the terminal running the tests


def _run(capsys, *argv):
    code = main(list(argv))
    out = capsys.readouterr()
    return code, out.out, out.err


def _flat(text: str) -> str:
    return " ".join(text.split())


HELP_LEVELS = ([(["--help"], "hyde"), (["optimize", "--help"], "hyde optimize"), (["verify", "--help"], "hyde verify"),
                (["study", "--help"], "hyde study"), (["demo", "--help"], "hyde demo")]
               + [(["optimize", name, "--help"], f"hyde optimize {name}") for name in SYSTEMS]
               + [(["study", name, "--help"], f"hyde study {name}") for name in all_studies()])


@pytest.mark.parametrize("argv, prog", HELP_LEVELS, ids=[" ".join(a) for a, _ in HELP_LEVELS])
def test_every_level_answers_help(capsys, argv, prog):
    code, out, err = _run(capsys, *argv)
    assert code == 0, err
    assert err == ""
    assert out.startswith(f"usage: {prog} "), out.splitlines()[0]
    assert "-h, --help" in out
    assert "python -m" not in out  # a study's parser is named as hyde calls it


def test_short_help_flag_reaches_the_system_and_the_study(capsys):
    code, out, _ = _run(capsys, "optimize", "cabin", "-h")
    assert code == 0 and out.startswith("usage: hyde optimize cabin ")
    code, out, _ = _run(capsys, "study", "smsp-circuits", "-h")
    assert code == 0 and out.startswith("usage: hyde study smsp-circuits ")


def test_descriptions_are_the_modules_own():
    """cli reads them from the source (no import); they are what the modules say."""
    for name, module in SYSTEMS.items():
        assert describe(module) == importlib.import_module(module).DESCRIPTION
    for name, module in STUDIES.items():
        doc = importlib.import_module(module).__doc__
        assert describe(module) == doc.strip().splitlines()[0]
        assert describe(module)


@pytest.mark.parametrize("command, title, table", [("optimize", "systems", SYSTEMS), ("study", "studies", all_studies())])
def test_help_lists_the_choices_one_line_each(capsys, command, title, table):
    code, out, _ = _run(capsys, command, "--help")
    assert code == 0
    lines = out.splitlines()
    start = lines.index(f"{title}:")
    rows = lines[start + 1:start + 1 + len(table)]
    assert [row.split()[0] for row in rows] == list(table)
    for row, (name, module) in zip(rows, table.items()):
        assert _flat(row) == f"{name} {_flat(describe(module))}"
    assert f"hyde {command} {'SYSTEM' if command == 'optimize' else 'NAME'} --help" in out


def test_top_level_help_lists_the_commands(capsys):
    _, out, _ = _run(capsys, "--help")
    for command in ("optimize", "verify", "study", "demo"):
        assert f"\n    {command} " in out
    for name in SYSTEMS:
        assert name in out


@pytest.mark.parametrize("command, what, title, table", [
    ("optimize", "system to optimize", "systems", SYSTEMS),
    ("study", "study to run", "studies", all_studies()),
])
def test_missing_choice_lists_the_choices_and_exits_2(capsys, command, what, title, table):
    code, out, err = _run(capsys, command)
    assert code == 2
    assert out == ""
    assert "Traceback" not in err
    lines = err.splitlines()
    assert lines[0].startswith(f"usage: hyde {command} ")
    assert lines[1] == f"hyde: error: name the {what}; choose one of: {', '.join(table)}"
    assert f"{title}:" in lines
    for name, module in table.items():
        assert any(_flat(line) == f"{name} {_flat(describe(module))}" for line in lines), name


def test_unknown_choices_keep_their_one_line(capsys):
    code, _, err = _run(capsys, "study", "smsp-paretto")
    assert code == 2
    assert err.strip() == f"hyde: error: study = 'smsp-paretto' is not known; choose one of: {', '.join(all_studies())}"


def test_a_studys_usage_error_names_hyde(capsys):
    code, out, err = _run(capsys, "study", "smsp-circuits", "--bogus")
    assert code == 2 and out == ""
    assert err.splitlines() == ["hyde study smsp-circuits: error: unrecognized arguments: --bogus"]  # one line


def test_missing_command_is_a_usage_error(capsys):
    code, _, err = _run(capsys)
    assert code == 2
    assert err.splitlines() == ["hyde: error: the following arguments are required: COMMAND"]
    assert cli.build_parser().prog == "hyde"


def _hyde():
    exe = Path(sys.executable).with_name("hyde")
    return [str(exe)] if exe.exists() else [sys.executable, "-m", "studies.cli"]


@pytest.mark.parametrize("argv, code", [(["optimize", "smsp", "--help"], 0), (["study", "smsp-pareto", "--help"], 0),
                                        (["optimize"], 2)])
def test_the_installed_command_exits_with_the_code(argv, code):
    proc = subprocess.run(_hyde() + argv, capture_output=True, text=True, timeout=120,
                          env={**os.environ, "COLUMNS": "200"}, cwd=Path(__file__).parents[2])
    assert proc.returncode == code, proc.stderr
    assert "Traceback" not in proc.stderr
    assert (proc.stdout if code == 0 else proc.stderr).startswith(f"usage: hyde {argv[0]}")
