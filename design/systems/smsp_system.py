"""The ship motion simulation platform (SMSP) on the system contract (seeds/000): ``hyde optimize smsp``.

Two heave/pitch masts with their accumulator, pump and Cartesian controller, co-designed for a
sea-state duty.  The model is :mod:`design.systems.smsp` (its defaults are the paper's), the NLP's
rows are :mod:`design.systems.smsp_design`, the nonlinear checks :mod:`design.systems.smsp_checks`;
this module declares the inputs and joins them to the contract (design.contract.system):

* Parameters: the masts' hardware (design.systems.smsp.SMSPParams, the paper's values); the
  hardware the co-design sizes starts from these;
* Requirements: the paper's tracking, robustness and pressure requirements
  (smsp_design.SMSPRequirements), the reserves the optimiser keeps beyond them
  (smsp_design.DesignMargins) and the choices: controller structure, objective, supply setting;
* Duty: the sea-state records (design.profiles.seastate): sea state, ship and time scale, the
  records' lengths, and the training records whose mean supply demand sizes the pump.

The one path's hooks: the margin grid is refined where the exact linear margins fall short
between its frequencies (:meth:`SMSPSystem.refined_case`), and a failed certification tightens
the reserves its failed checks call for (:meth:`SMSPSystem.reserved_case`,
design.systems.smsp_reserves.tightened_margins).
"""
from __future__ import annotations

import math
from dataclasses import dataclass, fields, replace
from functools import lru_cache

import numpy as np

from design.contract.schema import DIMENSIONLESS
from design.contract.system import Declared, DutyRecords, Model, Objective, Sweep, System, Trace, quantity
from design.control.cartesian import STRUCTURES, WITH_FEEDFORWARD
from design.profiles.seastate import SEA_STATES, SHIPS
from design.systems import smsp_checks
from design.systems.smsp import LPM, SMSPParams
from design.systems.smsp_design import (
    DEFAULT_DEMAND_QUANTILE, DEFAULT_DEMAND_RECORDS, GRID_REFINEMENTS, HARDWARE_VARIABLES, MAX_DEMAND_RECORDS,
    MAX_DESIGN_RECORDS,
    MAX_VERIFY_RECORDS, OBJECTIVES, PRECHARGE_RESERVE_PA, SUPPLY_RESERVE_PA, DesignMargins, SMSPDuty, SMSPProblem,
    SMSPRequirements, margins_short_off_the_grid, split_values,
)
from design.systems.smsp_reserves import tightened_margins

DESCRIPTION = "ship motion simulation platform: heave/pitch masts, accumulator, Cartesian control (seeds/000)"
OBJECTIVE_SCALE = 10.0
"""The solver sees the objective over this (kW / 10 for the pump power; :meth:`SMSPSystem.objective_scale`):
the scale the SMSP's SLSQP solves were tuned and measured with (57 iterations to the demo's optimum)."""
PER_PAYLOAD, ONE_SETTING = "per_payload", "one"
SUPPLY_SETTINGS = (PER_PAYLOAD, ONE_SETTING)
_P, _R, _D, _M = SMSPParams(), SMSPRequirements(), SMSPDuty(), DesignMargins()


@dataclass(frozen=True)
class Parameters(Declared):
    """The masts' hardware (design.systems.smsp.SMSPParams cites each default: the paper's design
    where it gives one, seeds/000 sec. 2.1-2.4).  The co-design sizes the bore, the supply, the
    accumulator, the pump, the valve and the empty table's setting, starting from these."""

    bore_m: float = quantity(_P.bore_m, "m", 0.02, 0.3, "cylinder bore (sec. 2.2: 8.3 cm)")
    rod_to_bore: float = quantity(_P.rod_to_bore, DIMENSIONLESS, 0.2, 0.9, "rod diameter / bore (sec. 2.2: 5.1 / 8.3)")
    stroke_m: float = quantity(_P.stroke_m, "m", 0.5, 10.0, "cylinder stroke (sec. 2.2: 2 x 1.68 m)")
    dead_volume_m3: float = quantity(_P.dead_volume_m3, "m^3", 0.0, 0.05, "oil between valve and piston per mast")
    mast_spacing_m: float = quantity(_P.mast_spacing_m, "m", 0.5, 10.0, "distance between the two masts")
    table_mass_kg: float = quantity(_P.table_mass_kg, "kg", 10.0, 1e5, "table mass (sec. 4: 22 kN)")
    radius_of_gyration_m: float = quantity(_P.radius_of_gyration_m, "m", 0.05, 5.0,
                                           "pitch radius of gyration of table and payload")
    viscous_friction_ns_m: float = quantity(_P.viscous_friction_ns_m, "N s/m", 0.0, 1e6, "viscous friction per mast")
    bulk_modulus_pa: float = quantity(_P.bulk_modulus_pa, "Pa", 1e8, 2.5e9, "effective bulk modulus")
    density_kg_m3: float = quantity(_P.density_kg_m3, "kg/m^3", 700.0, 1100.0, "oil density")
    valve_rated_flow_m3_s: float = quantity(_P.valve_rated_flow_m3_s, "m^3/s", 1e-5, 0.1,
                                            "valve flow per land at the rated drop (sec. 2.4: 379 L/min)")
    valve_rated_drop_pa: float = quantity(_P.valve_rated_drop_pa, "Pa", 1e5, 2e7, "valve rated drop per land")
    valve_leakage_m3_s_pa: float = quantity(_P.valve_leakage_m3_s_pa, "m^3/(s Pa)", 0.0, 1e-8, "land leakage at centre")
    valve_bandwidth_hz: float = quantity(_P.valve_bandwidth_hz, "Hz", 1.0, 1000.0, "spool bandwidth at the reference flow")
    valve_reference_flow_m3_s: float = quantity(_P.valve_reference_flow_m3_s, "m^3/s", 1e-5, 0.1,
                                                "flow at which the bandwidth holds")
    supply_pressure_pa: float = quantity(_P.supply_pressure_pa, "Pa", 1e6, 4.2e7, "compensator setting (sec. 2.4: 13.8 MPa)")
    accumulator_volume_m3: float = quantity(_P.accumulator_volume_m3, "m^3", 1e-4, 2.0,
                                            "accumulator nominal volume (sec. 2.4: 114 L)")
    accumulator_precharge_pa: float = quantity(_P.accumulator_precharge_pa, "Pa", 1e5, 4e7, "accumulator pre-charge")
    polytropic_index: float = quantity(_P.polytropic_index, DIMENSIONLESS, 1.0, 1.67, "gas polytropic index")
    pump_power_w: float = quantity(_P.pump_power_w, "W", 1e3, 2e6, "installed hydraulic pump power (sec. 2.4: 90 kW)")
    compensator_band_pa: float = quantity(_P.compensator_band_pa, "Pa", 1e4, 5e6, "compensator pressure band")
    empty_table_supply_fraction: float = quantity(_P.empty_table_supply_fraction, DIMENSIONLESS, 0.1, 1.0,
                                                  "compensator setting with no payload / setting at the rated payload")
    rated_payload_kg: float = quantity(_P.rated_payload_kg, "kg", 1.0, 1e5, "payload the supply setting is for (sec. 4)")

    def hardware(self) -> SMSPParams:
        """These fields as the model's SMSPParams."""
        return SMSPParams(**{f.name: getattr(self, f.name) for f in fields(SMSPParams)})


@dataclass(frozen=True)
class Requirements(Declared):
    """What the masts must do (seeds/000 sec. 2.1, 3.2, 4; design.systems.smsp_design.SMSPRequirements),
    the reserves the optimiser keeps beyond them (smsp_design.DesignMargins: the optimum is found on
    smooth, linear and quasi-static models of a few records and certified on unseen ones in the
    nonlinear loop), and the choices of the design."""

    heave_tolerance_m: float = quantity(_R.heave_tolerance_m, "m", 1e-5, 0.5, "peak heave tracking error (sec. 2.1: 6.4 mm)")
    pitch_tolerance_rad: float = quantity(_R.pitch_tolerance_rad, "rad", 1e-6, 0.1,
                                          "peak pitch tracking error (sec. 2.1: 0.1 deg)")
    gain_margin_db: float = quantity(_R.gain_margin_db, "dB", 1.0, 30.0, "gain margin, every plant (sec. 3.2)")
    phase_margin_deg: float = quantity(_R.phase_margin_deg, "deg", 10.0, 60.0, "phase margin, every plant (sec. 3.2)")
    damping: float = quantity(_R.damping, DIMENSIONLESS, 0.05, 2.0, "damping with acceleration feedback (eq. 1)")
    spool_headroom: float = quantity(_R.spool_headroom, DIMENSIONLESS, 0.3, 1.0, "spool fraction the duty may use")
    min_load_pressure_fraction: float = quantity(_R.min_load_pressure_fraction, DIMENSIONLESS, 0.0, 0.5,
                                                 "load pressure above this fraction of Ps (sec. 4: Ps/6)")
    heave_travel_m: float = quantity(_R.heave_travel_m, "m", 0.1, 10.0, "usable heave travel (sec. 2.1)")
    max_supply_pressure_pa: float = quantity(_R.max_supply_pressure_pa, "Pa", 4e6, 4.2e7,
                                             "upper bound on the supply setting (servo-valve rating)")
    max_accumulator_volume_m3: float = quantity(_R.max_accumulator_volume_m3, "m^3", 0.005, 2.0,
                                                "upper bound on the accumulator (the paper's 114 L)")
    accumulator_weight_kw_per_l: float = quantity(_R.accumulator_weight_kw_per_l, "kW/L", 0.0, 10.0,
                                                  "objective weight on accumulator volume")
    payload_kg: float = quantity(max(_R.payloads_kg), "kg", 0.0, 1e5,
                                 "largest payload of the plant family; the smallest is none (sec. 4: 22 kN)")
    plant_offset_m: float = quantity(max(_R.plant_offsets_m), "m", 0.0, 5.0,
                                     "the plant family's table positions: mid stroke and this either side of it")
    bulk_modulus_low_pa: float = quantity(0.0, "Pa", 0.0, 2.5e9, "softest oil the plant family must also hold for "
                                          "(0: the design's own bulk modulus only)")
    bulk_modulus_high_pa: float = quantity(0.0, "Pa", 0.0, 2.5e9, "stiffest oil the plant family must also hold for "
                                           "(0: the design's own bulk modulus only)")
    friction_factor_low: float = quantity(1.0, DIMENSIONLESS, 0.0, 10.0,
                                          "lowest multiple of the viscous friction the family must hold for")
    friction_factor_high: float = quantity(1.0, DIMENSIONLESS, 0.0, 10.0,
                                           "highest multiple of the viscous friction the family must hold for")
    structure: str = quantity(WITH_FEEDFORWARD, "", kind=str, choices=STRUCTURES,
                              description="controller: feedforward (hyde's, valve inversion and feedforward) or "
                                          "feedback (eq. 11's loops alone)")
    objective: str = quantity("pump_power", "", kind=str, choices=OBJECTIVES,
                              description="minimised: installed pump power, energy per hour of duty, or the "
                                          "smallest accumulator or supply pressure")
    supply_setting: str = quantity(PER_PAYLOAD, "", kind=str, choices=SUPPLY_SETTINGS,
                                   description="per_payload: the compensator is set to the payload before each run "
                                               "(sec. 4), the empty table's setting designed; one: one setting")
    tracking_fraction: float = quantity(_M.tracking_fraction, DIMENSIONLESS, 0.05, 1.0,
                                        "reserve: the model designs to this fraction of each tracking tolerance")
    pressure_reserve_pa: float = quantity(_M.pressure_reserve_pa, "Pa", 0.0, 1e7,
                                          "reserve on the tank-side and Ps/6 pressure margins")
    supply_reserve_pa: float = quantity(SUPPLY_RESERVE_PA, "Pa", 0.0, 1e7, "reserve on the supply pressure margins")
    precharge_reserve_pa: float = quantity(PRECHARGE_RESERVE_PA, "Pa", 0.0, 1e7,
                                           "reserve on the pre-charge below the working pressure")
    damping_reserve: float = quantity(_M.damping_reserve, DIMENSIONLESS, 0.0, 1.0, "reserve on eq. 1's damping")
    gain_margin_reserve_db: float = quantity(_M.gain_margin_reserve_db, "dB", 0.0, 20.0, "reserve on the gain margin")
    spool_reserve: float = quantity(_M.spool_reserve, DIMENSIONLESS, 0.0, 0.9,
                                    "taken off the spool headroom for the duty's feedforward")
    pump_reserve_m3_s: float = quantity(_M.pump_reserve_m3_s, "m^3/s", 0.0, 0.1,
                                        "added to the mean supply demand of the pump capacity rows")
    coincident_peaks: str = quantity("no", "", kind=str, choices=("no", "yes"),
                                     description="yes: hold the supply above the record's highest load at every sample")
    fixed_hardware: str = quantity("", "", kind=str,
                                   description="hardware variables held at their Parameters values, comma separated "
                                               "(a catalogue part, a front's supply pressure)")
    margin_grid_refined_at_hz: str = quantity("", "", kind=str,
                                              description="frequencies [Hz], comma separated, where the margin grid is "
                                                          "refined (the one path adds where the margins fell short)")

    def __post_init__(self):
        super().__post_init__()
        self.refined_at_hz()  # refuses text that is no list of frequencies
        self.fixed()

    def fixed(self) -> tuple[str, ...]:
        """``fixed_hardware`` as variable names; refuses a name that is no hardware variable."""
        names = tuple(n.strip() for n in self.fixed_hardware.split(",") if n.strip())
        unknown = [n for n in names if n not in HARDWARE_VARIABLES]
        if unknown:
            raise ValueError(f"Requirements.fixed_hardware = {self.fixed_hardware!r}: {unknown[0]!r} is no hardware "
                             f"variable; choose from: {', '.join(HARDWARE_VARIABLES)}")
        return names

    def refined_at_hz(self) -> tuple[float, ...]:
        """``margin_grid_refined_at_hz`` as frequencies [Hz]."""
        out = []
        for part in (p.strip() for p in self.margin_grid_refined_at_hz.split(",")):
            try:
                value = float(part) if part else None
            except ValueError:
                value = math.nan
            if value is not None and not (math.isfinite(value) and value > 0):
                raise ValueError(f"Requirements.margin_grid_refined_at_hz = {self.margin_grid_refined_at_hz!r}: {part!r} "
                                 f"is no frequency; allowed: positive frequencies [Hz], comma separated")
            if value is not None:
                out.append(value)
        return tuple(out)

    def margins(self) -> DesignMargins:
        """The reserves as the model's DesignMargins."""
        return DesignMargins(tracking_fraction=self.tracking_fraction, pressure_reserve_pa=self.pressure_reserve_pa,
                             supply_reserve_pa=self.supply_reserve_pa, precharge_reserve_pa=self.precharge_reserve_pa,
                             damping_reserve=self.damping_reserve, gain_margin_reserve_db=self.gain_margin_reserve_db,
                             spool_reserve=self.spool_reserve, margin_grid_refined_at_hz=self.refined_at_hz(),
                             pump_reserve_m3_s=self.pump_reserve_m3_s, coincident_peaks=self.coincident_peaks == "yes")

    def with_margins(self, margins: DesignMargins) -> "Requirements":
        """These requirements with the reserves of ``margins``."""
        supply = margins.pressure_reserve_pa if margins.supply_reserve_pa is None else margins.supply_reserve_pa
        return replace(self, tracking_fraction=margins.tracking_fraction, pressure_reserve_pa=margins.pressure_reserve_pa,
                       supply_reserve_pa=supply, precharge_reserve_pa=margins.precharge_reserve_pa,
                       damping_reserve=margins.damping_reserve, gain_margin_reserve_db=margins.gain_margin_reserve_db,
                       spool_reserve=margins.spool_reserve, pump_reserve_m3_s=margins.pump_reserve_m3_s,
                       coincident_peaks="yes" if margins.coincident_peaks else "no",
                       margin_grid_refined_at_hz=", ".join(f"{f:.6g}" for f in margins.margin_grid_refined_at_hz))

    def smsp(self, hardware: SMSPParams) -> SMSPRequirements:
        """The model's SMSPRequirements (its plant family from the payload, offset, oil and friction fields)."""
        offsets = tuple(sorted({-self.plant_offset_m, 0.0, self.plant_offset_m}))
        bulk = (self.bulk_modulus_low_pa, self.bulk_modulus_high_pa)
        moduli = () if not any(bulk) else tuple(sorted({b or hardware.bulk_modulus_pa for b in bulk}))
        return SMSPRequirements(
            heave_tolerance_m=self.heave_tolerance_m, pitch_tolerance_rad=self.pitch_tolerance_rad,
            gain_margin_db=self.gain_margin_db, phase_margin_deg=self.phase_margin_deg, damping=self.damping,
            spool_headroom=self.spool_headroom, min_load_pressure_fraction=self.min_load_pressure_fraction,
            heave_travel_m=self.heave_travel_m, max_supply_pressure_pa=self.max_supply_pressure_pa,
            max_accumulator_volume_m3=self.max_accumulator_volume_m3,
            accumulator_weight_kw_per_l=self.accumulator_weight_kw_per_l, payloads_kg=(0.0, self.payload_kg),
            plant_offsets_m=offsets, bulk_moduli_pa=moduli,
            friction_factors=tuple(sorted({self.friction_factor_low, self.friction_factor_high})))


@dataclass(frozen=True)
class Duty(DutyRecords):
    """The sea-state duty (design.systems.smsp_design.SMSPDuty): a record is one draw of Table 1's
    motion for the sea state and ship, time-scaled; the optimiser designs on ``design_records`` of
    them and sizes the pump for the mean supply demand at ``demand_quantile`` over
    ``demand_records`` training records; the certification runs unseen ones."""

    design_records: int = quantity(_D.design_records, DIMENSIONLESS, 1, MAX_DESIGN_RECORDS,
                                   "records the optimiser designs on at once (scenarios)", kind=int)
    verify_records: int = quantity(_D.verify_records, DIMENSIONLESS, 1, MAX_VERIFY_RECORDS,
                                   "unseen records the design is certified on", kind=int)
    sea_state: int = quantity(_D.sea_state, DIMENSIONLESS, kind=int, choices=SEA_STATES,
                              description="sea state of Table 1")
    ship: str = quantity(_D.ship, "", kind=str, choices=tuple(sorted(SHIPS)), description="ship preset")
    time_scale: float = quantity(_D.time_scale, DIMENSIONLESS, 0.1, 2.0,
                                 "time scaling of the sea-state motion (0.5 doubles every frequency)")
    design_duration_s: float = quantity(0.0, "s", 0.0, 7200.0, "design record length, time-scaled (0: 300 s of ship "
                                        "time x the time scale)")
    verify_duration_s: float = quantity(0.0, "s", 0.0, 7200.0, "certification record length, time-scaled (0: 300 s of "
                                        "ship time x the time scale)")
    n_components: int = quantity(_D.n_components, DIMENSIONLESS, 4, 400, "components per axis of a record", kind=int)
    demand_seed: int = quantity(_D.demand_seed, DIMENSIONLESS, 0, 10**9,
                                "first training record whose mean supply demand sizes the pump", kind=int)
    demand_records: int = quantity(DEFAULT_DEMAND_RECORDS, DIMENSIONLESS, 0, MAX_DEMAND_RECORDS,
                                   "training records whose mean supply demand sizes the pump", kind=int)
    demand_quantile: float = quantity(DEFAULT_DEMAND_QUANTILE, DIMENSIONLESS, 0.5, 0.9999,
                                      "quantile of a record's mean supply demand the pump sustains")

    def __post_init__(self):
        super().__post_init__()
        for name in ("design_duration_s", "verify_duration_s"):
            value = getattr(self, name)
            if value and value < 5.0:
                raise ValueError(f"Duty.{name} = {value!r} is too short; allowed 0 (the default length) or 5 to 7200 s")

    def smsp(self) -> SMSPDuty:
        """The model's SMSPDuty."""
        return SMSPDuty(sea_state=self.sea_state, ship=self.ship, time_scale=self.time_scale,
                        design_seed=self.design_seed, verify_seed=self.verify_seed,
                        design_duration_s=self.design_duration_s or None, verify_duration_s=self.verify_duration_s or None,
                        n_components=self.n_components, design_records=self.design_records,
                        verify_records=self.verify_records, demand_seed=self.demand_seed,
                        demand_records=self.demand_records, demand_quantile=self.demand_quantile)

    def verify_seeds(self, records: int | None = None) -> list[int]:
        """The unseen records' seeds, refused where they overlap the design or the pump's training records."""
        seeds = super().verify_seeds(records)
        self.smsp().verify_seeds(len(seeds))
        return seeds


def case_of(params: SMSPParams, req: SMSPRequirements, duty: SMSPDuty, structure: str = WITH_FEEDFORWARD, *,
            margins: DesignMargins | None = None, objective: str = "pump_power", supply_setting: str = PER_PAYLOAD,
            fixed: tuple = ()):
    """The Case of the model's own objects (the SMSP's road before the contract: its result files,
    configurations and studies); refuses a plant family the declarations cannot state (payloads
    other than none and one, offsets other than symmetric about mid stroke, more than two oils or
    frictions), naming the field."""
    payloads, offsets = tuple(req.payloads_kg), sorted(float(o) for o in req.plant_offsets_m)
    if len(payloads) != 2 or payloads[0] != 0.0:
        raise ValueError(f"payloads_kg = {payloads!r} cannot be declared; allowed: (0, payload_kg)")
    if offsets not in ([0.0], [-offsets[-1], 0.0, offsets[-1]]):
        raise ValueError(f"plant_offsets_m = {tuple(req.plant_offsets_m)!r} cannot be declared; allowed: "
                         f"(-plant_offset_m, 0, plant_offset_m)")
    for name in ("bulk_moduli_pa", "friction_factors"):
        if len(getattr(req, name)) > 2:
            raise ValueError(f"{name} = {getattr(req, name)!r} cannot be declared; allowed: at most two values")
    moduli = tuple(req.bulk_moduli_pa) or (0.0,)
    friction = tuple(req.friction_factors) or (1.0,)
    margins = margins or DesignMargins()
    requirements = Requirements(
        **{k: getattr(req, k) for k in ("heave_tolerance_m", "pitch_tolerance_rad", "gain_margin_db", "phase_margin_deg",
                                        "damping", "spool_headroom", "min_load_pressure_fraction", "heave_travel_m",
                                        "max_supply_pressure_pa", "max_accumulator_volume_m3",
                                        "accumulator_weight_kw_per_l")},
        payload_kg=payloads[1], plant_offset_m=offsets[-1], bulk_modulus_low_pa=min(moduli),
        bulk_modulus_high_pa=max(moduli), friction_factor_low=min(friction), friction_factor_high=max(friction),
        structure=structure, objective=objective, supply_setting=supply_setting,
        fixed_hardware=", ".join(fixed)).with_margins(margins)
    parameters = Parameters(**{f.name: getattr(params, f.name) for f in fields(SMSPParams)})
    duty_table = {k: getattr(duty, k) for k in ("sea_state", "ship", "time_scale", "design_seed", "verify_seed",
                                                "n_components", "design_records", "verify_records", "demand_seed",
                                                "demand_records", "demand_quantile")}
    return SYSTEM.case(parameters, requirements, Duty(**duty_table, design_duration_s=duty.design_duration_s or 0.0,
                                                      verify_duration_s=duty.verify_duration_s or 0.0))


@lru_cache(maxsize=8)
def problem(case) -> SMSPProblem:
    """The model's problem of a case (kept: its records are sampled once)."""
    req = case.requirements
    hardware = case.parameters.hardware()
    bounds = {name: (getattr(hardware, name),) * 2 for name in req.fixed()}
    if req.supply_setting == ONE_SETTING:
        bounds["empty_table_supply_fraction"] = (1.0, 1.0)
    return SMSPProblem(hardware, req.smsp(hardware), case.duty.smsp(), req.structure, margins=req.margins(),
                       objective=req.objective, bounds=bounds)


def design_parts(case, design: dict):
    """(SMSPParams, CartesianGains) of a design's values."""
    return split_values(design, case.parameters.hardware(), case.requirements.structure)


class SMSPSystem(System):
    """The contract's methods for the SMSP; see the module docstring."""

    name = "smsp"
    description = DESCRIPTION
    Parameters, Requirements, Duty = Parameters, Requirements, Duty
    objective = Objective("installed pump power (Requirements.objective)", "kW", "kW", 1.0)
    solver_method = "slsqp"  # 17 variables against ~23,000 rows (BENCHMARKS.md, "The solve's cost")
    sweep = Sweep("max_accumulator_volume_m3", (0.012, 0.024, 0.048, 0.114), (0.024, 0.114))
    """hyde study smsp: the least pump against the accumulator allowed (smsp-pareto's pump_vs_accumulator;
    the heave tolerance does not bind at the default optimum: 26.69 kW at 6.4 and at 8 mm)."""
    refinements = GRID_REFINEMENTS
    reserves = {"heave tracking error": "tracking_fraction", "pitch tracking error": "tracking_fraction",
                "valve within rating": "spool_reserve", "load pressure below Ps": "supply_reserve_pa",
                "load pressure above Ps/6": "pressure_reserve_pa",
                "pre-charge below the lowest working pressure": "precharge_reserve_pa",
                "pump capacity over the record": "pump_reserve_m3_s", "heave gain margin": "gain_margin_reserve_db",
                "pitch gain margin": "gain_margin_reserve_db", "heave damping": "damping_reserve",
                "pitch damping": "damping_reserve"}
    """Which reserve each failed check moves (the retry's progress line names them); the amounts are
    tightened_margins' rules (:meth:`reserved_case`), not the default's 1.5 x the shortfall."""

    def variables(self, case):
        return problem(case).variables()

    def model(self, case, x):
        objective, cons, outputs = problem(case).rows(x)
        return Model(objective, cons, outputs)

    def objective_scale(self, case):
        return OBJECTIVE_SCALE

    def initial_guess(self, case):
        names = {v.name for v in self.variables(case)}
        return {k: v for k, v in problem(case).initial_guess().items() if k in names}

    def static_checks(self, case, design):
        p, gains = design_parts(case, design)
        return smsp_checks.static_checks(p, gains, case.requirements.structure, problem(case).requirements)

    def simulate_record(self, case, design, seed):
        """(checks, {payload label: design.systems.smsp_simulate.Trace}) of the nonlinear loop on
        record ``seed`` at the lightest and the heaviest payload (smsp_checks.record_checks)."""
        p, gains = design_parts(case, design)
        duty = problem(case).duty
        return smsp_checks.record_checks(p, gains, case.requirements.structure, problem(case).requirements,
                                         duty.profile("verify", seed))

    def record_checks(self, case, design, seed):
        return self.simulate_record(case, design, seed)[0]

    def record_trace(self, case, design, seed):
        req = case.requirements
        traces = self.simulate_record(case, design, seed)[1]
        t = next(iter(traces.values())).t_s if traces else np.zeros(1)
        return Trace(t, [
            ("heave tracking error [mm]", [(k, tr.heave_error_m * 1e3) for k, tr in traces.items()],
             [("tolerance", req.heave_tolerance_m * 1e3), ("", -req.heave_tolerance_m * 1e3)]),
            ("pitch tracking error [deg]", [(k, np.degrees(tr.pitch_error_rad)) for k, tr in traces.items()],
             [("tolerance", math.degrees(req.pitch_tolerance_rad)), ("", -math.degrees(req.pitch_tolerance_rad))]),
            ("supply pressure [MPa]", [(k, tr.supply_pressure_pa / 1e6) for k, tr in traces.items()], []),
            ("spool command [-]", [(f"{k}, mast {i + 1}", tr.spool_command[i]) for k, tr in traces.items()
                                   for i in range(2)], [("rating", 1.0), ("", -1.0)])])

    def design_lines(self, case, design):
        p, _ = design_parts(case, design)
        empty = p.at_payload(0.0).supply_pressure_pa
        return [f"pump {p.pump_power_w / 1e3:.1f} kW | accumulator {p.accumulator_volume_m3 * 1e3:.1f} L, pre-charge "
                f"{p.accumulator_precharge_pa / 1e6:.2f} MPa | supply {p.supply_pressure_pa / 1e6:.2f} MPa"
                + (f" ({empty / 1e6:.2f} MPa for the empty table)" if p.empty_table_supply_fraction != 1.0 else "")
                + f" | bore {p.bore_m * 1e3:.1f} mm, rod {p.bore_m * p.rod_to_bore * 1e3:.1f} mm | valve "
                f"{p.valve_rated_flow_m3_s / LPM:.0f} L/min"] + super().design_lines(case, design)

    def refined_case(self, case, design):
        """The case with the margin grid refined where the optimum's exact gain or phase margin falls
        short between the grid's frequencies (smsp_design.margins_short_off_the_grid); None when none does."""
        p, gains = design_parts(case, design)
        short = margins_short_off_the_grid(problem(case), p, gains)
        if not short:
            return None
        refined = case.requirements.refined_at_hz() + tuple(short)
        return replace(case, requirements=replace(case.requirements, margin_grid_refined_at_hz=", ".join(
            f"{f:.6g}" for f in refined)))

    def reserved_case(self, design_case, certification):
        """The case with the reserves the failed checks of the certification (its static checks and
        its worst record) call for (design.systems.smsp_reserves.tightened_margins); None when none helps."""
        cert = certification
        failed = [c for c in list(cert.static) + list(cert.worst_checks) if not c.passed]
        margins = tightened_margins(design_case.requirements.margins(), failed)
        if margins is None:
            return None
        return replace(design_case, requirements=design_case.requirements.with_margins(margins))


SYSTEM = SMSPSystem()

__all__ = ["SYSTEM", "SMSPSystem", "Parameters", "Requirements", "Duty", "case_of", "problem", "design_parts"]
