"""What every ``hyde`` command prints and returns."""
from __future__ import annotations

EXIT_OK, EXIT_FAILED, EXIT_USAGE = 0, 1, 2


def say(msg: str = ""):
    print(msg, flush=True)


def print_verification(v, indent="  "):
    for c in v.checks:
        say(indent + c.line())
    say(f"{indent}verification: {'PASSED' if v.passed else 'FAILED (' + str(len(v.failed)) + ' requirements)'}")
