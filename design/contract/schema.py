"""Validation of TOML configuration files against a small declarative schema.

The command line of hyde lets the user override model parameters and
requirements from a TOML file.  This module checks such a file against a
:data:`Schema` (section -> key -> :class:`Field`) and reports *every*
problem at once, one line per problem, in a form a user can act on.

It depends only on the standard library (``tomllib``; ``tomli`` on 3.10).

Examples
--------
>>> schema = {"plant": {"bore_m": Field("bore_m", "m", float, 0.03, 0.3)}}
>>> validate({"plant": {"bore_m": 0.05}}, schema)
{'plant': {'bore_m': 0.05}}
"""

from __future__ import annotations

import difflib
import math
import numbers
import pathlib
import re
import sys
from dataclasses import dataclass

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover - exercised on Python 3.10 only
    import tomli as tomllib

__all__ = ["Field", "Schema", "ConfigError", "validate", "load_config", "describe", "check_value",
           "format_value", "DIMENSIONLESS", "ON_BOUND", "allowed_values", "shown_unit", "snap_to_range"]

_KINDS = (float, int, str, bool)

DIMENSIONLESS = "1"
"""The unit of a dimensionless number (a ratio, a count, a gain), as the SI writes it: a numeric
field must state its unit, and this one says it has none.  Messages and help show no unit for it."""


def shown_unit(unit: str) -> str:
    """The unit as messages print it: nothing for a dimensionless (or unit-less text) field."""
    return "" if unit in ("", DIMENSIONLESS) else unit


ON_BOUND = 1e-9
"""A value this close to a bound, relative to the range's magnitude, is on it: rounding (a scaled
solve's unscaling, a solver's last step), not a design outside or inside its range."""


def snap_to_range(value: float, low: float | None, high: float | None, rel: float = ON_BOUND) -> float:
    """``value``, or the bound it lies on within a relative ``rel`` of the range's magnitude
    (max(|low|, |high|)), e.g. 0.9500000000000001 -> 0.95; a value further out is returned as is,
    for the range check to refuse."""
    bounds = [b for b in (low, high) if b is not None]
    size = max((abs(b) for b in bounds), default=1.0) or 1.0  # a range [0, 0] is measured against 1
    for bound in bounds:
        if abs(value - bound) <= rel * size:
            return bound
    return value


@dataclass(frozen=True)
class Field:
    """Description of one configurable key.

    Parameters
    ----------
    name : str
        Key inside its section, SI-suffixed, e.g. ``"bore_m"``.
    unit : str
        Unit symbol, e.g. ``"m"``, ``"N"``, ``"Pa"``; :data:`DIMENSIONLESS` (``"1"``) for a
        dimensionless number, ``""`` for text and true/false fields.
    kind : type
        One of ``float``, ``int``, ``str`` or ``bool``.
    low, high : float or None, optional
        Inclusive bounds for numeric kinds; ``None`` means unbounded.
    choices : tuple or None, optional
        Allowed values (typically for ``str`` or ``int`` kinds).  Strings are
        matched stripped and case-insensitively and returned in the choice's own
        spelling (``" Frigate "`` -> ``"frigate"``), as the command line does.
    description : str, optional
        One-line human description shown by :func:`describe`.
    """

    name: str
    unit: str
    kind: type
    low: float | None = None
    high: float | None = None
    choices: tuple | None = None
    description: str = ""

    def __post_init__(self) -> None:
        if self.kind not in _KINDS:
            raise TypeError(
                f"Field {self.name!r}: kind must be float, int, str or bool, "
                f"not {self.kind!r}"
            )


Schema = dict[str, dict[str, Field]]


class ConfigError(ValueError):
    """A configuration file or mapping failed validation.

    The message holds one line per problem; several problems are joined by
    newlines.  The individual lines are also available as :attr:`problems`.

    Parameters
    ----------
    message : str or list of str
        A single message, or a list of problem lines.
    """

    def __init__(self, message: str | list[str]) -> None:
        lines = [message] if isinstance(message, str) else list(message)
        self.problems: list[str] = lines
        super().__init__("\n".join(lines))


# ---------------------------------------------------------------------------
# formatting helpers
# ---------------------------------------------------------------------------


def _fmt_number(value: float) -> str:
    """Format a number ``%g``-style, falling back to ``repr`` if lossy.

    Parameters
    ----------
    value : float or int
        Number to format.

    Returns
    -------
    str
        ``format(value, "g")`` when it round-trips, else ``repr(value)``.
    """
    if isinstance(value, numbers.Integral):
        return _fmt_int(int(value))
    value = float(value)
    short = format(value, "g")
    if math.isfinite(value) and float(short) != value:
        return repr(value)
    return short


_MAX_SHOWN_DIGITS = 20


def _fmt_int(value: int) -> str:
    """Format an integer, abbreviated past 20 digits (``99999...999 (400 digits)``).

    Integers beyond Python's str-conversion limit (4300 digits by default) are described by
    their approximate length instead, since ``str`` refuses them.
    """
    try:
        text = str(value)
    except ValueError:  # beyond sys.get_int_max_str_digits()
        sign = "-" if value < 0 else ""
        return f"{sign}(an integer of about {int(abs(value).bit_length() * math.log10(2)) + 1} digits)"
    digits = text.lstrip("-")
    if len(digits) <= _MAX_SHOWN_DIGITS:
        return text
    sign = text[: len(text) - len(digits)]
    return f"{sign}{digits[:5]}...{digits[-3:]} ({len(digits)} digits)"


def _fmt(value: object) -> str:
    """Format a value for an error message.

    Parameters
    ----------
    value : object
        Value as found in the configuration.

    Returns
    -------
    str
        ``repr`` for strings, TOML spelling for booleans, ``%g``-style for
        numbers and ``repr`` for anything else.
    """
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, numbers.Real):
        return _fmt_number(value)
    return repr(value)


def _with_unit(text: str, unit: str) -> str:
    """Append ``unit`` to ``text`` with a space, if there is a unit."""
    unit = shown_unit(unit)
    return f"{text} {unit}" if unit else text


def _paren_unit(unit: str) -> str:
    """Return ``" (unit)"`` or ``""`` for dimensionless fields."""
    unit = shown_unit(unit)
    return f" ({unit})" if unit else ""


def _suggest(word: str, options: list[str], what: str, wrap: str = "{}") -> str:
    """Build the "did you mean" / "valid ..." tail of an unknown-name message.

    Parameters
    ----------
    word : str
        The unknown name.
    options : list of str
        Valid names.
    what : str
        Plural noun for the fallback list, e.g. ``"keys"``.
    wrap : str, optional
        Format applied to a suggested name, e.g. ``"[{}]"``.

    Returns
    -------
    str
        E.g. ``"did you mean 'bore_m'?"`` or ``"valid keys: a, b"``.
    """
    close = difflib.get_close_matches(word, options, n=1)
    if close:
        return f"did you mean {wrap.format(close[0])}?"
    if not options:
        return f"there are no valid {what}"
    return f"valid {what}: " + ", ".join(options)


# ---------------------------------------------------------------------------
# per-value checks
# ---------------------------------------------------------------------------


def _convert(value: object, field: Field) -> tuple[object, str | None]:
    """Check the type of ``value`` and convert it to ``field.kind``.

    Parameters
    ----------
    value : object
        Raw value.
    field : Field
        Field it must satisfy.

    Returns
    -------
    converted : object
        Converted value (meaningless if there is a problem).
    problem : str or None
        Message tail such as ``"must be a number (m)"``, or ``None``.
    """
    unit = _paren_unit(field.unit)
    if field.kind is bool:
        ok = isinstance(value, bool)
        return value, None if ok else "must be true or false"
    if field.kind is str:
        ok = isinstance(value, str)
        return value, None if ok else "must be a string"
    if isinstance(value, bool) or not isinstance(value, numbers.Real):
        noun = "a number" if field.kind is float else "an integer"
        return value, f"must be {noun}{unit}"
    if isinstance(value, numbers.Integral):
        if field.kind is int:
            return int(value), None
        try:
            return float(value), None
        except OverflowError:  # an integer literal beyond the float range (about 1.8e308)
            return value, _check_range(value, field) or f"is beyond the float range; must be a finite number{unit}"
    value = float(value)
    if not math.isfinite(value):
        return value, f"must be a finite number{unit}"
    if field.kind is int:
        if not value.is_integer():
            return value, f"must be an integer{unit}"
        return int(value), None
    return value, None


def _check_range(value: float, field: Field) -> str | None:
    """Check ``value`` against the inclusive bounds of ``field``.

    Parameters
    ----------
    value : float or int
        Converted numeric value.
    field : Field
        Field carrying ``low`` / ``high``.

    Returns
    -------
    str or None
        Message tail, or ``None`` if within bounds.
    """
    low, high = field.low, field.high
    too_low = low is not None and value < low
    too_high = high is not None and value > high
    if not (too_low or too_high):
        return None
    if low is not None and high is not None:
        span = f"{_fmt_number(low)} to {_fmt_number(high)}"
        return "is out of range; allowed " + _with_unit(span, field.unit)
    if too_low:
        return "must be >= " + _with_unit(_fmt_number(low), field.unit)
    return "must be <= " + _with_unit(_fmt_number(high), field.unit)


def _check_choice(value: object, field: Field) -> str | None:
    """Check ``value`` against ``field.choices``.

    Parameters
    ----------
    value : object
        Converted value.
    field : Field
        Field carrying ``choices``.

    Returns
    -------
    str or None
        Message tail, or ``None`` if allowed (or no choices are defined).
    """
    if field.choices is None or value in field.choices:
        return None
    allowed = ", ".join(_fmt_choice(c) for c in field.choices)
    return f"is not allowed; choose one of: {allowed}"


def _fmt_choice(choice: object) -> str:
    """Format a choice for listing: strings bare, others like values."""
    return choice if isinstance(choice, str) else _fmt(choice)


def _check_value(value: object, field: Field) -> tuple[object, str | None]:
    """Run type, finiteness, range and choice checks on one value.

    Parameters
    ----------
    value : object
        Raw value.
    field : Field
        Field it must satisfy.

    Returns
    -------
    converted : object
        Converted value.
    problem : str or None
        First problem found as a message tail, or ``None``.
    """
    converted, problem = _convert(value, field)
    if problem is None and field.kind in (float, int):
        problem = _check_range(converted, field)
    if problem is None and field.kind is str:
        converted = _canonical_choice(converted, field)
    if problem is None:
        problem = _check_choice(converted, field)
    return converted, problem


def check_value(value: object, field: Field) -> tuple[object, str | None]:
    """Check one value against ``field``: the public face of the per-value checks.

    Parameters
    ----------
    value : object
        Raw value (as parsed from TOML or JSON).
    field : Field
        Field it must satisfy.

    Returns
    -------
    converted : object
        Converted value (ints to float for float fields, a string choice in its
        canonical spelling); meaningless if there is a problem.
    problem : str or None
        Message tail such as ``"is out of range; allowed 0.02 to 0.3 m"``, or ``None``.
    """
    return _check_value(value, field)


def format_value(value: object) -> str:
    """Format a value for an error message as :func:`validate` does (see ``_fmt``)."""
    return _fmt(value)


def _canonical_choice(value: str, field: Field) -> str:
    """The choice ``value`` names, compared stripped and case-insensitively (``str.lower``, as
    :func:`design.profiles.seastate.ship_response` does).

    The command line accepts ``--ship " Frigate "``, so a configuration does too: a string
    that matches exactly one choice that way is replaced by that choice's own spelling.
    Anything else is returned unchanged (and :func:`_check_choice` reports it).
    """
    if field.choices is None or value in field.choices:
        return value
    key = value.strip().lower()
    hits = [c for c in field.choices if isinstance(c, str) and c.strip().lower() == key]
    return hits[0] if len(hits) == 1 else value


# ---------------------------------------------------------------------------
# public API
# ---------------------------------------------------------------------------


def _validate_section(
    section: str, table: object, fields: dict[str, Field], source: str
) -> tuple[dict[str, object], list[str]]:
    """Validate the keys of one section.

    Parameters
    ----------
    section : str
        Section name.
    table : object
        The value found for the section (should be a mapping).
    fields : dict of str to Field
        Schema of the section.
    source : str
        Prefix for messages.

    Returns
    -------
    values : dict
        Converted values of the valid keys.
    problems : list of str
        One message per problem.
    """
    if not isinstance(table, dict):
        return {}, [f"{source}: [{section}] must be a table of keys"]
    values: dict[str, object] = {}
    problems: list[str] = []
    for raw_key, value in table.items():
        key = str(raw_key)
        field = fields.get(key)
        if field is None:
            tail = _suggest(key, list(fields), "keys", "'{}'")
            problems.append(f"{source}: [{section}] unknown key {key!r}; {tail}")
            continue
        converted, problem = _check_value(value, field)
        if problem is None:
            values[key] = converted
        else:
            problems.append(f"{source}: [{section}] {key} = {_fmt(value)} {problem}")
    return values, problems


def _section_label(section: str) -> str:
    """``[name]`` for a bare TOML name, ``['na\\nme']`` (``repr``) for anything else.

    ``repr`` escapes newlines and every other non-printable character, so a quoted header
    such as ``["par\\nams"]`` still gives a one-line message.
    """
    if re.fullmatch(r"[A-Za-z0-9_-]+", section):
        return f"[{section}]"
    return f"[{section!r}]"


def validate(
    data: dict, schema: Schema, source: str = "config"
) -> dict[str, dict[str, object]]:
    """Validate a parsed configuration against ``schema``.

    Every section and key is checked and all problems are collected before
    raising, so the user sees the complete list at once.

    Parameters
    ----------
    data : dict
        Parsed configuration, section -> key -> value.
    schema : Schema
        Section -> key -> :class:`Field`.
    source : str, optional
        Name used as the prefix of every message (usually the file path).

    Returns
    -------
    dict of str to dict of str to object
        Converted values for the sections and keys that were given
        (ints converted to float for float fields, and so on).

    Raises
    ------
    ConfigError
        If anything is wrong; the message has one line per problem.
    """
    if not isinstance(data, dict):
        raise ConfigError(f"{source}: top level must be a table of sections")
    result: dict[str, dict[str, object]] = {}
    problems: list[str] = []
    for raw_section, table in data.items():
        section = str(raw_section)
        if section not in schema:
            tail = _suggest(section, list(schema), "sections", "[{}]")
            problems.append(f"{source}: unknown section {_section_label(section)}; {tail}")
            continue
        values, found = _validate_section(section, table, schema[section], source)
        result[section] = values
        problems.extend(found)
    if problems:
        raise ConfigError(problems)
    return result


def _read_toml(path: pathlib.Path) -> dict:
    """Read and parse a TOML file, turning every failure into ConfigError.

    Parameters
    ----------
    path : pathlib.Path
        File to read.

    Returns
    -------
    dict
        Parsed document.

    Raises
    ------
    ConfigError
        If the file is missing, unreadable, not UTF-8 or not valid TOML (including
        integers too long for Python to convert and nesting too deep to parse).
    """
    try:
        raw = path.read_bytes()
    except FileNotFoundError:
        raise ConfigError(f"{path}: no such file") from None
    except OSError as exc:
        raise ConfigError(f"{path}: cannot read: {exc.strerror or exc}") from None
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError:
        raise ConfigError(f"{path}: not valid TOML: file is not UTF-8 text") from None
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        message = " ".join(str(exc).split())
        raise ConfigError(f"{path}: not valid TOML: {message}") from None
    except ValueError as exc:
        # tomllib lets int() raise on a literal beyond Python's str-conversion limit
        # (sys.get_int_max_str_digits(), 4300 digits by default): not a TOMLDecodeError
        if "digits" in str(exc):
            limit = sys.get_int_max_str_digits() if hasattr(sys, "get_int_max_str_digits") else 4300
            raise ConfigError(f"{path}: not valid TOML: an integer has more than {limit} digits") from None
        message = " ".join(str(exc).split())
        raise ConfigError(f"{path}: not valid TOML: {message}") from None
    except RecursionError:
        raise ConfigError(f"{path}: not valid TOML: arrays or tables nested too deeply") from None


def load_config(
    path: str | pathlib.Path, schema: Schema
) -> dict[str, dict[str, object]]:
    """Read a TOML file and validate it against ``schema``.

    Parameters
    ----------
    path : str or pathlib.Path
        TOML file to read.
    schema : Schema
        Section -> key -> :class:`Field`.

    Returns
    -------
    dict of str to dict of str to object
        Validated, converted values (see :func:`validate`).

    Raises
    ------
    ConfigError
        If the file is missing, is not valid TOML, or fails validation.
        Messages are prefixed with ``path``.
    """
    path = pathlib.Path(path)
    return validate(_read_toml(path), schema, source=str(path))


def _describe_allowed(field: Field) -> str:
    """Summarise the allowed values of ``field`` for :func:`describe`."""
    if field.choices is not None:
        return "one of: " + ", ".join(_fmt_choice(c) for c in field.choices)
    if field.kind is bool:
        return "true or false"
    if field.kind is str:
        return "any text"
    low, high = field.low, field.high
    if low is not None and high is not None:
        return f"{_fmt_number(low)} to {_fmt_number(high)}"
    if low is not None:
        return f">= {_fmt_number(low)}"
    if high is not None:
        return f"<= {_fmt_number(high)}"
    return "any finite number" if field.kind is float else "any integer"


def allowed_values(field: Field) -> str:
    """The allowed values of ``field`` in a few words, with its unit: ``"0.1 to 100 Hz"``."""
    text = _describe_allowed(field)
    return _with_unit(text, field.unit) if field.kind in (int, float) and field.choices is None else text


def _describe_row(key: str, field: Field) -> tuple[str, ...]:
    """Return the table cells (key, unit, type, allowed, description)."""
    unit = shown_unit(field.unit) or "-"
    kind = field.kind.__name__
    return (key, unit, kind, _describe_allowed(field), field.description)


def _table_line(cells: tuple[str, ...], widths: list[int]) -> str:
    """Pad the first four cells to ``widths`` and append the last one."""
    padded = [cell.ljust(width) for cell, width in zip(cells[:4], widths)]
    return ("  " + "  ".join(padded) + "  " + cells[4]).rstrip()


def describe(schema: Schema) -> str:
    """Render a readable table of every section and key of ``schema``.

    Parameters
    ----------
    schema : Schema
        Section -> key -> :class:`Field`.

    Returns
    -------
    str
        One block per section headed ``[section]``, one row per key with
        columns key, unit (``-`` if dimensionless), type, allowed values
        and description.
    """
    header = ("key", "unit", "type", "allowed", "description")
    blocks = [
        (section, [_describe_row(key, f) for key, f in fields.items()])
        for section, fields in schema.items()
    ]
    rows = [header, *(row for _, block in blocks for row in block)]
    widths = [max(len(row[i]) for row in rows) for i in range(4)]
    out = [_table_line(header, widths)]
    for section, block in blocks:
        out.append(f"[{section}]")
        out.extend(_table_line(row, widths) for row in block)
    return "\n".join(out)
