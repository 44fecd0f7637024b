"""The one path of a contract system (optimize.system_run.design_and_certify): every case ends
in one of four verdicts, a retry is certified on records it has not seen, and the contract's
checks of what the optimiser assumes; on the toy system (tests/optimize/toy_system.py)."""
import pytest

from design.contract.checks import Check
from design.contract.constraints import ConstraintSet
from design.contract.system import Model
from optimize.solve import SolverOptions
from optimize.system_run import (CANNOT_BE_MET, CERTIFIED, EXIT_CODES, FAILED, NOT_CERTIFIED, ContractError,
                                 check_contract, design_and_certify)
from tests.optimize.toy_system import ToySystem

TOY = ToySystem()


class CappedToy(ToySystem):
    """The toy with a cap on its gain that the effect floor cannot live with above the cap."""

    cap_n = 0.6

    def model(self, case, x):
        model = super().model(case, x)
        model.constraints.add("gain cap", x["gain_n"], upper=self.cap_n, unit="N", checked_by="gain below its cap")
        return model

    def static_checks(self, case, design):
        return super().static_checks(case, design) + [Check.at_most("gain below its cap", design["gain_n"], self.cap_n, "N")]


class UncheckedToy(ToySystem):
    def model(self, case, x):
        cons = ConstraintSet()
        cons.add("effect", x["gain_n"], lower=case.requirements.min_effect, unit="N")  # no checked_by
        return Model(x["gain_n"] ** 2, cons)


class MisnamedToy(ToySystem):
    def model(self, case, x):
        cons = ConstraintSet()
        cons.add("effect", x["gain_n"], lower=case.requirements.min_effect, unit="N", checked_by="effect on a record")
        return Model(x["gain_n"] ** 2, cons)


def test_the_four_verdicts_have_distinct_exit_codes_and_none_is_the_usage_error():
    assert sorted(EXIT_CODES.values()) == [0, 1, 3, 4]
    assert EXIT_CODES[CERTIFIED] == 0


def test_a_design_the_records_certify_is_certified_and_lists_the_seeds_that_shaped_it():
    design = design_and_certify(TOY, TOY.case(), records=29, retries=3)
    assert design.verdict == CERTIFIED and design.exit_code == 0
    assert set(design.shaping_seeds).isdisjoint(design.certification.seeds)
    assert set(TOY.case().duty.design_seeds()) <= set(design.shaping_seeds)


def test_a_retry_is_certified_on_records_not_used_so_far():
    design = design_and_certify(TOY, TOY.case(), records=29, retries=3)
    assert design.reserves["min_effect"] > 0.0  # the design at the floor failed, and was solved again
    used = [s for s in design.shaping_seeds if s not in TOY.case().duty.design_seeds()]
    assert len(used) >= 29  # the first certification's records shaped the retry ...
    assert set(used).isdisjoint(design.certification.seeds)  # ... and never count in the one that certifies it
    assert design.certification.seeds[0] == max(used) + 1


def test_without_retries_a_design_the_records_fail_is_not_certified_naming_the_requirement():
    design = design_and_certify(TOY, TOY.case(), records=29, retries=0)
    assert design.verdict == NOT_CERTIFIED and design.exit_code == 1
    assert "effect" in design.reason and "records" in design.reason


def test_a_requirement_that_cannot_be_met_is_named_with_its_shortfall():
    system = CappedToy()
    design = design_and_certify(system, system.case(), records=29, retries=0)
    assert design.verdict == CANNOT_BE_MET and design.exit_code == 3
    assert set(design.shortfalls) <= {"effect", "gain cap"} and {u for _, u in design.shortfalls.values()} == {"N"}
    # both groups were violated, so both are relaxed: together they fall short by floor - cap
    assert sum(v for v, _ in design.shortfalls.values()) == pytest.approx(1.0 - system.cap_n, rel=1e-3)
    assert all(f"{name} short by {v:.4g} N" in design.reason for name, (v, _) in design.shortfalls.items())
    assert design.certification is None


def test_a_solve_stopped_by_its_iteration_limit_with_nothing_short_is_failed_with_the_reason():
    class Slow(ToySystem):
        def initial_guess(self, case):
            return {"gain_n": 90.0}

    design = design_and_certify(Slow(), Slow().case(), SolverOptions(max_iterations=1), records=29)
    assert design.verdict == FAILED and design.exit_code == 4
    assert "Maximum_Iterations_Exceeded" in design.reason


def test_a_constraint_group_no_check_re_verifies_is_refused_before_any_solve():
    with pytest.raises(ContractError, match="system toy: constraint group 'effect' names no check that re-verifies it"):
        check_contract(UncheckedToy(), UncheckedToy().case())


def test_a_group_whose_check_no_record_reports_is_refused_in_one_line():
    with pytest.raises(ContractError, match=r"no check reports the requirement that re-verifies effect -> effect on a record"):
        design_and_certify(MisnamedToy(), MisnamedToy().case(), records=29)


def test_verify_certifies_on_other_seeds_when_asked_and_lists_both_seed_sets(tmp_path, capsys):
    import json

    from optimize.result_file import write_json_atomic
    from optimize.system_run import result_data
    from studies import cli

    design = design_and_certify(TOY, TOY.case(), records=29, retries=3)
    data = result_data(TOY, design)
    assert data["verdict"]["verdict"] == CERTIFIED
    assert data["verdict"]["certification_seeds"] == design.certification.seeds
    assert set(data["verdict"]["shaping_seeds"]).isdisjoint(data["verdict"]["certification_seeds"])
    path = tmp_path / "result.json"
    write_json_atomic(path, json.loads(json.dumps(data)))
    from unittest import mock
    from studies import registry
    with mock.patch.dict(registry.SYSTEMS, {"toy": "tests.optimize.toy_system"}):
        code = cli.main(["verify", str(path), "--records", "29", "--workers", "1", "--verify-seed", "7001"])
        out = capsys.readouterr().out
        assert code in (0, 1) and "verdict:" in out
        import re
        assert re.search(r"on record 70[0-2]\d", out)  # the worst of records 7001-7029, not of the file's 1001-
        assert cli.main(["verify", str(path), "--records", "29", "--workers", "1", "--verify-seed", "1"]) == 2
        assert "reuses design records" in capsys.readouterr().err


def test_a_solve_is_refined_where_the_system_asks_and_the_finer_case_stays_for_the_retries():
    class Refining(ToySystem):
        refinements = 3
        calls = []

        def refined_case(self, case, design):
            self.calls.append(design["gain_n"])
            if len(self.calls) > 1:
                return None
            return case.__class__(case.parameters, type(case.requirements)(min_effect=case.requirements.min_effect + 0.5),
                                  case.duty)

    system = Refining()
    design = design_and_certify(system, system.case(), records=29, retries=3)
    assert design.verdict == CERTIFIED
    assert "refined samples" in design.attempts
    assert system.calls[0] == pytest.approx(1.0, rel=1e-6) and system.calls[1] == pytest.approx(1.5, rel=1e-6)
    assert design.case == system.case()  # certified against the case asked for
    assert design.values["gain_n"] >= 1.5 - 1e-6  # the refined solve's design, and the retries built on it


def test_requirements_shown_impossible_before_any_solve_are_cannot_be_met_with_the_reason():
    from design.contract.system import CannotBeMet

    class Impossible(ToySystem):
        def model(self, case, x):
            raise CannotBeMet("travel: the record moves the load 2.7 m against 1.5 m of stroke")

    design = design_and_certify(Impossible(), Impossible().case(), records=29)
    assert design.verdict == CANNOT_BE_MET and design.exit_code == 3 and design.solve is None
    assert design.reason == "shown before any solve: travel: the record moves the load 2.7 m against 1.5 m of stroke"
