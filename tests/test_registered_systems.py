"""Every contract system of the registry (optimize.registry.SYSTEMS) keeps the contract: its
declarations load, every constraint group names the check that re-verifies it, and the checks of
its static loops and of one record report every requirement those groups name.  The list comes
from the registry, so a fifth system is tested by its registry line alone."""
from __future__ import annotations

import pytest

from optimize.system_run import check_contract, load_system, unchecked_assumptions
from studies.cli import is_contract_system
from optimize.registry import SYSTEMS

CONTRACT = [name for name, module in SYSTEMS.items() if is_contract_system(module)]


def test_every_registered_system_is_on_the_contract():
    assert CONTRACT == list(SYSTEMS) and {"smsp", "flexjoint", "cabin", "servo"} <= set(CONTRACT)


@pytest.mark.parametrize("name", CONTRACT)
def test_every_constraint_group_is_re_verified_by_a_check_the_system_reports(name):
    system = load_system(SYSTEMS[name])
    case = system.case()
    groups = check_contract(system, case)
    start = system.initial_guess(case)
    checks = system.static_checks(case, start) + system.record_checks(case, start, case.duty.verify_seeds(1)[0])
    assert unchecked_assumptions(groups, checks) == []
