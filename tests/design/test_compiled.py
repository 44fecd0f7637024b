"""design.compiled: the compiled accumulator step gives the virtual machine's numbers, bit for bit,
and a machine that cannot compile falls back to the virtual machine."""
import os
import stat

import casadi as ca
import numpy as np
import pytest

from design import compiled
from design.systems.smsp import N_PARAMS, SMSPParams
from design.systems.smsp_design import _accumulator_record


@pytest.fixture
def fresh_probe():
    """Forget this process's answer to "can we compile?" before and after the test."""
    compiled._directory_of_process.cache_clear()
    yield
    compiled._directory_of_process.cache_clear()


def _record_and_jacobian(is_compiled: bool, steps: int = 120):
    """The supply's oil along ``steps`` intervals of a 0.4 Hz heave at 0.25 m/s, and its Jacobian
    in the design parameters and the start volume, for the default design."""
    trajectory = _accumulator_record(0.1, 1.0, 4, steps, is_compiled)
    p = SMSPParams()
    t = np.arange(steps + 1) * 0.1
    velocity = 0.25 * np.sin(2 * np.pi * 0.4 * t)
    flows = p.area_m2 * np.vstack([velocity[:-1], -velocity[:-1], velocity[1:], -velocity[1:]])
    loads = 9e6 + 1e6 * np.vstack([np.cos(t[:-1]), np.sin(t[:-1]), np.cos(t[1:]), np.sin(t[1:])])
    pv, oil0 = ca.MX.sym("params", N_PARAMS), ca.MX.sym("oil0")
    oil = trajectory(oil0, ca.DM(flows), ca.DM(loads), ca.repmat(pv, 1, steps))
    fn = ca.Function("f", [oil0, pv], [oil, ca.jacobian(oil, ca.vertcat(oil0, pv))])
    start = p.accumulator().oil_volume_m3(p.supply_pressure_pa)
    value, jacobian = fn(start, ca.DM(p.to_list()))
    return np.asarray(value), np.asarray(ca.densify(jacobian))


def test_the_compiled_step_is_the_virtual_machine_bit_for_bit():
    if not compiled.is_compiling():
        pytest.skip("no working C compiler on this machine: the virtual machine alone runs here")
    value, jacobian = _record_and_jacobian(True)
    reference_value, reference_jacobian = _record_and_jacobian(False)
    assert np.ptp(value) > 1e-4  # the record moves the oil (m^3): the comparison is not of constants
    assert np.count_nonzero(jacobian) > 100
    assert np.array_equal(value, reference_value)
    assert np.array_equal(jacobian, reference_jacobian)


def test_hyde_compile_0_switches_compilation_off(fresh_probe, monkeypatch):
    monkeypatch.setenv(compiled.ENVIRONMENT_SWITCH, "0")
    assert compiled.compiled_options() == {}
    assert not compiled.is_compiling()


def test_no_compiler_on_the_path_means_the_virtual_machine(fresh_probe, monkeypatch, tmp_path):
    monkeypatch.setenv("PATH", str(tmp_path))
    assert compiled.compiled_options() == {}


def test_a_compiler_that_fails_means_the_virtual_machine(fresh_probe, monkeypatch, tmp_path):
    broken = tmp_path / "cc"
    broken.write_text("#!/bin/sh\necho 'cc: broken on purpose' >&2\nexit 1\n")
    broken.chmod(broken.stat().st_mode | stat.S_IEXEC)
    monkeypatch.setenv("PATH", f"{tmp_path}{os.pathsep}{os.environ['PATH']}")
    assert compiled.compiled_options() == {}


def test_the_directories_of_processes_that_ended_are_removed(fresh_probe, monkeypatch, tmp_path):
    import subprocess
    import sys

    monkeypatch.setattr(compiled.tempfile, "gettempdir", lambda: str(tmp_path))
    ended = subprocess.run([sys.executable, "-c", "import os; print(os.getpid())"], capture_output=True, text=True)
    parent = tmp_path / f"hyde-compiled-{os.getuid()}"
    (parent / ended.stdout.strip()).mkdir(parents=True)
    (parent / ended.stdout.strip() / "hyde_jit_left.c").write_text("/* left behind */")
    (parent / str(os.getppid())).mkdir()  # a process that still runs
    assert compiled._user_directory() == str(parent)
    assert not (parent / ended.stdout.strip()).exists() and (parent / str(os.getppid())).exists()
