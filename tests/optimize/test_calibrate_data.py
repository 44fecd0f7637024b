"""Strict rig data (issue 25, item 4): every bad measurement file `hyde calibrate` is given gets one
line naming the file, the line and the column, exit 2, and nothing written.

The cases are the issue's 25 bad CSVs as far as it lists them (a damping with no unit, 5000 %, a
duplicated column, a 1-row file, a negative or zero amplitude, a header with no rows, a file that
is not UTF-8) and the brief's (too few rows, a sigma <= 0, a cell that is not a number), with the
neighbours of each (other units, NaN, ragged rows)."""
import re

import pytest

from studies import cli

CABIN_HEADER = "frequency [Hz],amplitude [deg],damping [%],sigma [%]"
CABIN_ROWS = ["0.5,6,63,3", "1.0,4,48,3", "1.5,2,19,3", "2.0,2,-6,3"]


def cabin(header=CABIN_HEADER, rows=None, replace=None):
    """A cabin CSV: the shipped points, with row ``replace[0]`` (0-based) swapped for ``replace[1]``."""
    rows = list(CABIN_ROWS if rows is None else rows)
    if replace is not None:
        rows[replace[0]] = replace[1]
    return ("\n".join([header, *rows]) + "\n").encode("utf-8")


CABIN_CASES = {
    # the issue's: read silently, or read with an unclear message, before
    "damping with no unit": (cabin("frequency [Hz],amplitude [deg],damping,sigma [%]"),
                             r"line 1, column 'damping': no unit in brackets; .*'\[-\]' or '\[%\]'"),
    "damping of 5000 %": (cabin(replace=(1, "1.0,4,5000,3")),
                          r"line 3, column 'damping': 5000 \[%\] is out of range; allowed: at least -100 and at most 100 %"),
    "duplicated column": (cabin(CABIN_HEADER + ",damping [%]", [r + ",50" for r in CABIN_ROWS]),
                          r"line 1, column 'damping': named twice \(columns 3 and 5\)"),
    "a 1-row file": (cabin(rows=CABIN_ROWS[:1]), r": 1 data row; calibrating cabin fits 3 parameters and needs at least 4"),
    "negative amplitude": (cabin(replace=(2, "1.5,-2,19,3")),
                           r"line 4, column 'amplitude': -2 \[deg\] is out of range; allowed: above 0 and at most 30 deg"),
    "amplitude of 0": (cabin(replace=(0, "0.5,0,63,3")), r"line 2, column 'amplitude': 0 \[deg\] is out of range"),
    "header with no rows": (cabin(rows=[]), r"line 1: the header has no data rows below it"),
    "not UTF-8 in the header": (cabin("frequency [Hz],amplitude [deg],damping [%],sigma [%]").replace(b"[deg]", b"[\xb0]"),
                                r"line 1, column 2: byte 0xb0 is not UTF-8 text"),
    # the brief's
    "too few rows": (cabin(rows=CABIN_ROWS[:3]), r": 3 data rows; calibrating cabin fits 3 parameters and needs at least 4"),
    "sigma of 0": (cabin(replace=(3, "2.0,2,-6,0")), r"line 5, column 'sigma': 0 \[%\] is out of range; allowed: above 0 %"),
    "negative sigma": (cabin(replace=(0, "0.5,6,63,-3")), r"line 2, column 'sigma': -3 \[%\] is out of range"),
    "a word for a number": (cabin(replace=(1, "1.0,four,48,3")), r"line 3, column 'amplitude': 'four' is not a number"),
    # their neighbours
    "empty brackets": (cabin("frequency [Hz],amplitude [deg],damping [],sigma [%]"),
                       r"line 1, column 'damping': no unit in brackets"),
    "a damping below -100 %": (cabin(replace=(3, "2.0,2,-150,3")), r"line 5, column 'damping': -150 \[%\] is out of range"),
    "a damping fraction beyond 1": (cabin("frequency [Hz],amplitude [deg],damping [-],sigma [-]",
                                          ["0.5,6,0.63,0.03", "1.0,4,48,0.03", "1.5,2,0.19,0.03", "2.0,2,-0.06,0.03"]),
                                    r"line 3, column 'damping': 48 \[-\] is out of range; allowed: at least -1 and at most 1 \("),
    "an amplitude of 45 deg": (cabin(replace=(0, "0.5,45,63,3")), r"line 2, column 'amplitude': 45 \[deg\] is out of range"),
    "a frequency beyond the rig's": (cabin(replace=(3, "20,2,-6,3")),
                                     r"line 5, column 'frequency': 20 \[Hz\] is out of range; allowed: at least 0.05 and at most 5 Hz"),
    "NaN": (cabin(replace=(1, "1.0,4,nan,3")), r"line 3, column 'damping': nan is not a finite number"),
    "infinity": (cabin(replace=(1, "1.0,4,48,inf")), r"line 3, column 'sigma': inf is not a finite number"),
    "an empty cell": (cabin(replace=(2, "1.5,,19,3")), r"line 4, column 'amplitude': '' is not a number"),
    "a short row": (cabin(replace=(2, "1.5,2,19")), r"line 4, column 4: 3 cells, the header has 4"),
    "a long row": (cabin(replace=(2, "1.5,2,19,3,7")), r"line 4, column 5: 5 cells, the header has 4"),
    "a missing column": (cabin("frequency [Hz],amplitude [deg],damping [%]", [r.rsplit(",", 1)[0] for r in CABIN_ROWS]),
                         r"line 1: missing column 'sigma \[-\]'"),
    "a unit of the wrong kind": (cabin("frequency [s],amplitude [deg],damping [%],sigma [%]"),
                                 r"line 1, column 'frequency': unit \[s\] does not parse as a frequency; allowed: Hz"),
    "a header cell with no name": (cabin(CABIN_HEADER + ",[Hz]", [r + ",1" for r in CABIN_ROWS]),
                                   r"line 1, column 5: the header cell '\[Hz\]' names no column"),
    "not UTF-8 in a row": (cabin(replace=(2, "1.5,2,19,3")).replace(b"1.5,2,19", b"1.5,2,1\xe9"),
                           r"line 4, column 3: byte 0xe9 is not UTF-8 text"),
}

FLEXJOINT_HEADER = "frequency [Hz],damping [-],compensator_zero [1/s],mse [V^2],sigma [V^2]"
FLEXJOINT_ROWS = ["5,0.1,0,0.162,0.015", "5,0.1,4,0.169,0.015", "10,0.1,0,0.253,0.015", "10,0.1,4,0.310,0.015",
                  "15,0.1,0,0.238,0.015"]


def flexjoint(row: int, text: str):
    rows = list(FLEXJOINT_ROWS)
    rows[row] = text
    return ("\n".join([FLEXJOINT_HEADER, *rows]) + "\n").encode("utf-8")


FLEXJOINT_CASES = {
    "a damping ratio of 0": (flexjoint(1, "5,0,4,0.169,0.015"), r"line 3, column 'damping': 0 \[-\] is out of range; "
                                                               r"allowed: above 0 and below 1 \("),
    "a damping ratio of 1.2": (flexjoint(2, "10,1.2,0,0.253,0.015"), r"line 4, column 'damping': 1.2 \[-\] is out of range"),
    "a negative compensator zero": (flexjoint(3, "10,0.1,-4,0.310,0.015"),
                                    r"line 5, column 'compensator_zero': -4 \[1/s\] is out of range; allowed: at least 0 1/s"),
    "an MSE of 0": (flexjoint(4, "15,0.1,0,0,0.015"), r"line 6, column 'mse': 0 \[V\^2\] is out of range"),
    "a sigma of 0": (flexjoint(0, "5,0.1,0,0.162,0"), r"line 2, column 'sigma': 0 \[V\^2\] is out of range"),
}


def run_bad(tmp_path, capsys, name, content):
    path = tmp_path / "bad.csv"
    path.write_bytes(content)
    out = tmp_path / "out"
    code = cli.main(["calibrate", name, str(path), "--out", str(out)])
    captured = capsys.readouterr()
    return code, captured, path, out


@pytest.mark.parametrize("case", list(CABIN_CASES))
def test_a_bad_cabin_file_is_one_line_exit_2_and_nothing_written(tmp_path, capsys, case):
    content, message = CABIN_CASES[case]
    code, captured, path, out = run_bad(tmp_path, capsys, "cabin", content)
    assert code == 2
    assert captured.out == ""  # refused before the banner: nothing computed
    lines = captured.err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith(f"hyde: error: {path}: ")
    assert re.search(message, lines[0]), lines[0]
    assert not out.exists()


@pytest.mark.parametrize("case", list(FLEXJOINT_CASES))
def test_a_bad_flexjoint_file_is_one_line_exit_2_and_nothing_written(tmp_path, capsys, case):
    content, message = FLEXJOINT_CASES[case]
    code, captured, path, out = run_bad(tmp_path, capsys, "flexjoint", content)
    assert code == 2 and captured.out == ""
    lines = captured.err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith(f"hyde: error: {path}: ")
    assert re.search(message, lines[0]), lines[0]
    assert not out.exists()


def test_comments_a_byte_order_mark_and_blank_lines_are_read(tmp_path):
    """What a spreadsheet writes is read: a UTF-8 byte-order mark, comment lines (line numbers count
    them), blank lines, spaces around the cells."""
    import numpy as np

    from optimize import cabin_calibration

    path = tmp_path / "ok.csv"
    path.write_bytes(b"\xef\xbb\xbf# source: the thesis\n" + cabin().replace(b"1.0,4,48,3", b" 1.0 , 4 ,48, 3\n"))
    data = cabin_calibration.load(path)
    assert np.allclose(data["damping"], [0.63, 0.48, 0.19, -0.06]) and np.allclose(np.degrees(data["amplitude"]), [6, 4, 2, 2])
    bad = tmp_path / "bad.csv"
    bad.write_bytes(b"# source\n# assumption\n" + cabin(replace=(1, "1.0,4,48,0")))
    with pytest.raises(ValueError, match=r"line 5, column 'sigma'"):  # two comment lines, the header, two rows
        cabin_calibration.load(bad)


@pytest.mark.parametrize("starts", ["0", "-3", "101"])
def test_a_start_count_out_of_range_is_one_line(tmp_path, capsys, starts):
    assert cli.main(["calibrate", "cabin", "--starts", starts, "--out", str(tmp_path / "out")]) == 2
    assert capsys.readouterr().err.strip() == f"hyde: error: --starts = {starts} is out of range; allowed: 1 to 100"
    assert not (tmp_path / "out").exists()
