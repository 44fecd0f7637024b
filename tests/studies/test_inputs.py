"""Inputs are checked before any compute (issue 23, item 6): bad command-line values, an output
folder that cannot be written, too few records for the target, a study folder in use and a
damaged point file each get one line (exit 2 on the command line), and nothing is solved."""
from __future__ import annotations

import argparse
import json
import math
import os

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from studies import console, runner
from studies.cli import main
from studies.runner import Chain, FolderInUse, Point, run_study


def _tripwire(*args, **kwargs):
    raise AssertionError("compute started for an input that should have been refused")


@pytest.fixture
def no_compute(monkeypatch):
    """The solve and the study's points raise if reached (and every command prints its banner
    only after its checks: _refused sees nothing on stdout)."""
    import studies.system_app
    import studies.system_study

    monkeypatch.setattr(studies.system_app, "design_and_certify", _tripwire)
    monkeypatch.setattr(studies.system_app, "certify_design", _tripwire)
    monkeypatch.setattr(studies.system_study, "run_study", _tripwire)


def _refused(capsys, argv, banner_first: bool = False) -> str:
    """Run hyde; it must exit 2 with one line, the error, and print nothing before it unless
    ``banner_first`` (the tripwires still show nothing was computed)."""
    code = main(argv)
    captured = capsys.readouterr()
    assert code == 2, (code, captured.out, captured.err)
    assert banner_first or captured.out == ""  # refused before the banner: nothing was built
    assert "Traceback" not in captured.err
    lines = captured.err.rstrip("\n").splitlines()
    error = [line for line in lines if ": error: " in line]
    assert len(error) == 1, lines
    assert lines == error, lines
    return error[0]


@pytest.mark.parametrize("argv, message", [
    # the four accepted silently, and its three tracebacks
    (["study", "servo", "--quick", "--records", "0"], "argument --records: 0 is out of range; allowed 1 to 100000"),
    (["demo", "--workers", "0"], "argument --workers: 0 is out of range; allowed 1 to 10000"),
    (["demo", "--max-time", "-5"], "argument --max-time: -5 is out of range; allowed above 0 to 1000000 s"),
    (["optimize", "servo", "--max-time", "-1"], "argument --max-time: -1 is out of range; allowed above 0 to 1000000 s"),
    (["optimize", "servo", "--margin-retries", "-1"], "argument --margin-retries: -1 is out of range; allowed 0 to 20"),
    (["optimize", "servo", "--records", "1000000000000"],
     "argument --records: 1000000000000 is out of range; allowed 1 to 100000"),
    (["study", "servo", "--records", "-4"], "argument --records: -4 is out of range; allowed 1 to 100000"),
    # the rest of the family
    (["demo", "--records", "1e12"], "argument --records: 1e12 is out of range; allowed 1 to 100000"),
    (["demo", "--max-time", "nan"], "argument --max-time: nan is not a finite number; allowed above 0 to 1000000 s"),
    (["optimize", "servo", "--max-time", "0"], "argument --max-time: 0 is out of range; allowed above 0 to 1000000 s"),
    (["optimize", "servo", "--max-time", "inf"], "argument --max-time: inf is not a finite number; allowed above 0 to 1000000 s"),
    (["optimize", "servo", "--max-iterations", "0"], "argument --max-iterations: 0 is out of range; allowed 1 to 1000000"),
    (["optimize", "servo", "--records", "2.5"], "argument --records: '2.5' is not a whole number; allowed 1 to 100000"),
    (["optimize", "servo", "--workers", "-3"], "argument --workers: -3 is out of range; allowed 1 to 10000"),
    (["optimize", "servo", "--workers", "1000000"], "argument --workers: 1000000 is out of range; allowed 1 to 10000"),
    (["optimize", "servo", "--target", "1"], "argument --target: 1 is out of range; allowed above 0 and below 1"),
    (["optimize", "servo", "--target", "0"], "argument --target: 0 is out of range; allowed above 0 and below 1"),
    (["optimize", "servo", "--target", "nan"], "argument --target: nan is not a finite number; allowed above 0 and below 1"),
    (["study", "servo", "--workers", "0"], "argument --workers: 0 is out of range; allowed 1 to 10000"),
    (["study", "servo", "--target", "-0.5"], "argument --target: -0.5 is out of range; allowed above 0 and below 1"),
    # the options generated from the servo's declarations check the declared range as they are parsed
    (["optimize", "servo", "--bandwidth-hz", "-1"], "argument --bandwidth-hz: -1 is out of range; allowed 0.1 to 100 Hz"),
    (["optimize", "servo", "--bandwidth-hz", "nan"],
     "argument --bandwidth-hz: nan must be a finite number (Hz); allowed 0.1 to 100 Hz"),
    (["optimize", "servo", "--design-records", "1"], "argument --design-records: 1 is out of range; allowed 2 to 1000"),
    (["optimize", "servo", "--supply-sag", "x"], "argument --supply-sag: 'x' is not a number; allowed 0.01 to 0.6"),
])
def test_bad_values_are_refused_in_one_line_with_the_range(capsys, no_compute, argv, message):
    assert _refused(capsys, argv).endswith(message)


@pytest.mark.parametrize("argv", [["optimize", "servo", "--workers", "1000"], ["demo", "--workers", "65"],
                                  ["optimize", "servo", "--workers", "65"]])
def test_more_local_workers_than_allowed_are_refused_without_a_scheduler(capsys, no_compute, tmp_path, argv):
    # hyde optimize servo checks the worker count as it starts the one path, after its banner
    line = _refused(capsys, argv + ["--out", str(tmp_path / "out")], banner_first=argv[0] == "optimize")
    assert line == (f"hyde: error: --workers = {argv[-1]} local processes is too many; allowed 1 to 64 (more with "
                    f"--scheduler, on a cluster)")
    assert console.check_workers(65, "tcp://cluster:8786") == 65


def test_too_few_records_for_the_target_are_refused_before_the_solve(capsys, no_compute, tmp_path):
    line = _refused(capsys, ["optimize", "servo", "--records", "10", "--out", str(tmp_path / "out")])
    assert line == ("hyde: error: records = 10 cannot certify a pass probability of 0.9 at 95% confidence even if "
                    "all pass; allowed: at least 29 records")
    line = _refused(capsys, ["demo", "--records", "20", "--out", str(tmp_path / "demo")])
    assert "records = 20 cannot certify" in line


def test_an_output_folder_that_cannot_be_written_is_refused_before_the_solve(capsys, no_compute, tmp_path):
    blocker = tmp_path / "a-file"
    blocker.write_text("not a folder")
    line = _refused(capsys, ["optimize", "servo", "--out", str(blocker / "out")])
    assert line.startswith(f"hyde: error: --out {blocker / 'out'} is not a writable folder (")
    line = _refused(capsys, ["demo", "--out", str(blocker)])
    assert line.startswith(f"hyde: error: --out {blocker} is not a writable folder (")


def test_preflight_creates_the_folder_and_leaves_nothing_in_it(tmp_path):
    console.preflight(tmp_path / "new" / "out", 50, 0.94)
    assert list((tmp_path / "new" / "out").iterdir()) == []
    console.preflight(None, 29, 0.9)
    with pytest.raises(ValueError, match=r"^records = 28 cannot certify a pass probability of 0.9"):
        console.preflight(tmp_path, 28, 0.9)


# --------------------------------------------------------------------------- the study runner


def evaluate(spec, previous):
    """A point's row: its value doubled (module level: the runner may pickle it)."""
    return {"x": spec["x"], "y": 2 * spec["x"]}


def _chains():
    return [Chain((Point("a", {"x": 1}), Point("b", {"x": 2})))]


def test_a_second_study_on_a_folder_in_use_is_refused_naming_the_pid(tmp_path):
    (tmp_path / "points").mkdir()
    with runner._locked(tmp_path.resolve()):
        with pytest.raises(FolderInUse) as info:
            run_study(tmp_path, _chains(), evaluate, progress=lambda line: None)
    message = str(info.value)
    assert message == (f"{tmp_path.resolve()} is in use by another running study (pid {os.getpid()}); wait for it "
                       f"to finish, stop it, or give another --out")
    assert not (tmp_path / runner.PID_FILE).exists()  # released with the lock
    assert run_study(tmp_path, _chains(), evaluate, progress=lambda line: None)[1] == {"x": 2, "y": 4}


def test_a_study_on_a_folder_in_use_ends_in_one_line_on_the_command_line(capsys, tmp_path):
    out = tmp_path / "study"
    (out / "points").mkdir(parents=True)
    with runner._locked(out.resolve()):
        line = _refused(capsys, ["study", "servo", "--quick", "--out", str(out)])
    assert line == f"hyde: error: {out.resolve()} is in use by another running study (pid {os.getpid()}); wait " \
                   f"for it to finish, stop it, or give another --out"


@pytest.mark.parametrize("content", [
    b'{"spec": {"x": 2}, "row": {}}',  # the issue's `row: {}`
    b"row: {}",
    b"\xff\xfe garbage \x00",  # not UTF-8
    b'{"spec": {"x": 2}, "row": {"x": 2}}',  # lacks a key every row holds
    b"[" * 100000,  # nested past the parser
])
def test_a_damaged_point_file_is_recomputed_with_one_line(tmp_path, content):
    points = tmp_path / "points"
    points.mkdir()
    (points / "b.json").write_bytes(content)
    lines = []
    rows = run_study(tmp_path, _chains(), evaluate, progress=lines.append, row_keys=("x", "y"))
    assert rows == [{"x": 1, "y": 2}, {"x": 2, "y": 4}]
    assert "[study] point 'b': stored file is unreadable, recomputing" in lines
    assert json.loads((points / "b.json").read_text())["row"] == {"x": 2, "y": 4}


def test_a_point_file_that_is_a_directory_is_recomputed(tmp_path):
    (tmp_path / "points" / "b.json").mkdir(parents=True)
    with pytest.raises(OSError):  # the write cannot replace a directory: the failure names the point
        run_study(tmp_path, _chains(), evaluate, progress=lambda line: None)


def test_an_empty_row_is_refused_when_computed(tmp_path):
    with pytest.raises(TypeError, match="evaluate returned an empty dict for point 'a'"):
        run_study(tmp_path, [Chain((Point("a", {"x": 1}),))], _empty, progress=lambda line: None)


def _empty(spec, previous):
    return {}


def test_too_many_local_workers_are_refused_by_the_runner(tmp_path):
    with pytest.raises(ValueError, match="--workers = 65 local processes is too many; allowed 1 to 64"):
        run_study(tmp_path, _chains(), evaluate, workers=65, progress=lambda line: None)


# --------------------------------------------------------------------------- any text at all

NUMBERS = st.one_of(st.floats(allow_nan=True, allow_infinity=True).map(repr), st.integers(-10**30, 10**30).map(str),
                    st.text(max_size=12), st.sampled_from(["1e12", "1e999", "-0", "0x10", " 5 ", "5_0", "9" * 5000]))


@settings(max_examples=300, deadline=None)
@given(NUMBERS, st.sampled_from([(console.record_count, 1, 100000), (console.worker_count, 1, 10000),
                                 (console.time_limit_s, 0.0, 1e6), (console.iteration_limit, 1, 10**6),
                                 (console.retry_count, 0, 20), (console.probability, 0.0, 1.0)]))
def test_any_text_is_a_value_in_range_or_one_line_that_gives_the_range(text, check):
    parse, low, high = check
    try:
        value = parse(text)
    except argparse.ArgumentTypeError as exc:
        message = str(exc)
        assert "\n" not in message and "allowed" in message and len(message) < 120
        return
    assert math.isfinite(value) and low <= value <= high
    if parse in (console.time_limit_s, console.probability):
        assert value > low  # open at the bottom
    if parse is console.probability:
        assert value < high


@pytest.mark.parametrize("extra, message", [
    (["--workers", "100"], "--workers = 100 local processes is too many; allowed 1 to 64"),
    (["--records", "10"], "records = 10 cannot certify a pass probability of 0.9"),
    (["--out", "{blocker}/out"], "--out {blocker}/out is not a writable folder ("),
])
def test_the_smsp_is_refused_before_its_banner(capsys, tmp_path, extra, message):
    blocker = tmp_path / "a-file"
    blocker.write_text("not a folder")
    argv = ["optimize", "smsp", "--out", str(tmp_path / "out")] + [a.format(blocker=blocker) for a in extra]
    code = main(argv)
    captured = capsys.readouterr()
    assert code == 2 and captured.out == ""  # nothing built: the banner comes after the checks
    assert captured.err.startswith("hyde: error: " + message.format(blocker=blocker))
    assert len(captured.err.splitlines()) == 1


def test_a_study_folder_that_cannot_be_made_is_refused_in_one_line(capsys, tmp_path):
    blocker = tmp_path / "a-file"
    blocker.write_text("not a folder")
    with pytest.raises(ValueError, match=r"a-file/study cannot hold the study's points \(Not a directory\); give "
                                         r"another --out$"):
        run_study(blocker / "study", _chains(), evaluate, progress=lambda line: None)
    line = _refused(capsys, ["study", "servo", "--quick", "--out", str(blocker / "study")])
    assert line == f"hyde: error: --out {blocker / 'study'} is not a writable folder (Not a directory)"  # preflight


def test_the_ranges_writing_a_system_gives_are_the_code_s():
    from pathlib import Path

    text = " ".join((Path(__file__).resolve().parents[2] / "docs" / "writing_a_system.md").read_text().split())
    assert f"`--records` 1 to {console.MAX_RECORDS}," in text
    assert f"`--workers` 1 to {console.MAX_LOCAL_WORKERS} local processes" in text
    assert f"`--margin-retries` 0 to {console.MAX_MARGIN_RETRIES}," in text
    assert _refused_text(["optimize", "servo", "--bandwidth-hz", "-1"]) in text


def _refused_text(argv) -> str:
    import contextlib
    import io

    err = io.StringIO()
    with contextlib.redirect_stderr(err), contextlib.redirect_stdout(io.StringIO()):
        assert main(argv) == 2
    return err.getvalue().splitlines()[-1]


def test_a_study_with_too_few_records_for_its_target_is_refused_before_any_point(capsys, no_compute, tmp_path):
    line = _refused(capsys, ["study", "servo", "--records", "10", "--out", str(tmp_path / "study")])
    assert line == ("hyde: error: records = 10 cannot certify a pass probability of 0.9 at 95% confidence even if "
                    "all pass; allowed: at least 29 records")
