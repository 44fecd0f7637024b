"""The SMSP's configuration schema: what ``--config FILE.toml`` may override, with ranges."""
from __future__ import annotations

from dataclasses import replace

from design.profiles.seastate import SEA_STATES, SHIPS
from design.systems.smsp import GRAVITY_M_S2, SMSPParams
from design.systems.smsp_design import MAX_DEMAND_RECORDS, MAX_DESIGN_RECORDS, MAX_VERIFY_RECORDS, SMSPDuty, SMSPRequirements
from design.contract.schema import Field, Schema, load_config

_PARAMS = {
    "bore_m": ("m", 0.02, 0.3, "cylinder bore"),
    "rod_to_bore": ("", 0.2, 0.9, "rod diameter / bore"),
    "stroke_m": ("m", 0.5, 10.0, "cylinder stroke"),
    "dead_volume_m3": ("m^3", 0.0, 0.05, "oil between valve and piston per mast"),
    "mast_spacing_m": ("m", 0.5, 10.0, "distance between the two masts"),
    "table_mass_kg": ("kg", 10.0, 1e5, "table mass"),
    "radius_of_gyration_m": ("m", 0.05, 5.0, "pitch radius of gyration of table and payload"),
    "viscous_friction_ns_m": ("N s/m", 0.0, 1e6, "viscous friction per mast"),
    "bulk_modulus_pa": ("Pa", 1e8, 2.5e9, "effective bulk modulus"),
    "density_kg_m3": ("kg/m^3", 700.0, 1100.0, "oil density"),
    "valve_rated_flow_m3_s": ("m^3/s", 1e-5, 0.1, "valve flow per land at the rated drop"),
    "valve_rated_drop_pa": ("Pa", 1e5, 2e7, "valve rated drop per land"),
    "valve_leakage_m3_s_pa": ("m^3/(s Pa)", 0.0, 1e-8, "land leakage at centre"),
    "valve_bandwidth_hz": ("Hz", 1.0, 1000.0, "spool bandwidth at the reference flow"),
    "valve_reference_flow_m3_s": ("m^3/s", 1e-5, 0.1, "flow at which the bandwidth holds"),
    "supply_pressure_pa": ("Pa", 1e6, 4.2e7, "compensator setting"),
    "accumulator_volume_m3": ("m^3", 1e-4, 2.0, "accumulator nominal volume"),
    "accumulator_precharge_pa": ("Pa", 1e5, 4e7, "accumulator pre-charge"),
    "polytropic_index": ("", 1.0, 1.67, "gas polytropic index"),
    "pump_power_w": ("W", 1e3, 2e6, "installed hydraulic pump power"),
    "compensator_band_pa": ("Pa", 1e4, 5e6, "compensator pressure band"),
    "empty_table_supply_fraction": ("", 0.1, 1.0, "compensator setting with no payload / setting at the rated payload"),
    "rated_payload_kg": ("kg", 1.0, 1e5, "payload the supply setting is for"),
}
_REQUIREMENTS = {
    "heave_tolerance_m": ("m", 1e-5, 0.5, "peak heave tracking error"),
    "pitch_tolerance_rad": ("rad", 1e-6, 0.1, "peak pitch tracking error"),
    "gain_margin_db": ("dB", 1.0, 30.0, "gain margin, every plant"),
    "phase_margin_deg": ("deg", 10.0, 60.0, "phase margin, every plant"),
    "damping": ("", 0.05, 2.0, "damping with acceleration feedback (eq. 1)"),
    "spool_headroom": ("", 0.3, 1.0, "spool fraction the duty may use"),
    "min_load_pressure_fraction": ("", 0.0, 0.5, "load pressure above this fraction of Ps"),
    "heave_travel_m": ("m", 0.1, 10.0, "usable heave travel"),
    "max_supply_pressure_pa": ("Pa", 4e6, 4.2e7, "upper bound on the supply setting"),
    "max_accumulator_volume_m3": ("m^3", 0.005, 2.0, "upper bound on the accumulator"),
    "accumulator_weight_kw_per_l": ("kW/L", 0.0, 10.0, "objective weight on accumulator volume"),
    "payload_kg": ("kg", 0.0, 1e5, "largest payload of the plant family (the smallest is 0)"),
    "bulk_modulus_low_pa": ("Pa", 1e8, 2.5e9, "softest oil the plant family must hold for"),
    "bulk_modulus_high_pa": ("Pa", 1e8, 2.5e9, "stiffest oil the plant family must hold for"),
    "friction_factor_low": ("", 0.0, 10.0, "lowest multiple of the viscous friction the family must hold for"),
    "friction_factor_high": ("", 0.0, 10.0, "highest multiple of the viscous friction the family must hold for"),
}
_DUTY = {
    "time_scale": ("", 0.1, 2.0, "time scaling of the sea-state motion (0.5 doubles every frequency)"),
    "design_duration_s": ("s", 10.0, 7200.0, "design record length (time-scaled)"),
    "verify_duration_s": ("s", 5.0, 7200.0, "verification record length (time-scaled)"),
}


def _fields(table) -> dict[str, Field]:
    return {k: Field(k, unit, float, lo, hi, description=d) for k, (unit, lo, hi, d) in table.items()}


SCHEMA: Schema = {
    "params": _fields(_PARAMS),
    "requirements": _fields(_REQUIREMENTS),
    "duty": {
        **_fields(_DUTY),
        "sea_state": Field("sea_state", "", int, choices=tuple(SEA_STATES), description="sea state of Table 1"),
        "ship": Field("ship", "", str, choices=tuple(sorted(SHIPS)), description="ship preset"),
        "design_seed": Field("design_seed", "", int, 0, 2**31 - 1, description="seed of the first design record"),
        "design_records": Field("design_records", "", int, 1, MAX_DESIGN_RECORDS,
                                description="records the optimiser designs on at once (scenarios)"),
        "verify_seed": Field("verify_seed", "", int, 0, 2**31 - 1,
                             description="seed of the first unseen record of the certification"),
        "verify_records": Field("verify_records", "", int, 1, MAX_VERIFY_RECORDS,
                                description="unseen records the certification runs"),
        "n_components": Field("n_components", "", int, 4, 400, description="components per axis of the record"),
        "demand_seed": Field("demand_seed", "", int, 0, 2**31 - 1,
                             description="seed of the first record whose mean supply demand sizes the pump"),
        "demand_records": Field("demand_records", "", int, 0, MAX_DEMAND_RECORDS,
                                description="training records whose mean supply demand sizes the pump"),
        "demand_quantile": Field("demand_quantile", "", float, 0.5, 0.9999,
                                 description="quantile of a record's mean supply demand the pump sustains"),
    },
}


def apply_config(values: dict, params=None, req=None, duty=None):
    """Defaults overridden by validated config values: (params, requirements, duty)."""
    params = replace(params or SMSPParams(), **values.get("params", {}))
    r = dict(values.get("requirements", {}))
    if "payload_kg" in r:
        if "rated_payload_kg" not in values.get("params", {}):  # the full supply setting is the largest payload's
            params = replace(params, rated_payload_kg=max(r["payload_kg"], 1.0))
        r["payloads_kg"] = (0.0, r.pop("payload_kg"))
    beta = (r.pop("bulk_modulus_low_pa", None), r.pop("bulk_modulus_high_pa", None))
    if any(b is not None for b in beta):
        r["bulk_moduli_pa"] = tuple(b if b is not None else params.bulk_modulus_pa for b in beta)
    friction = (r.pop("friction_factor_low", None), r.pop("friction_factor_high", None))
    if any(f is not None for f in friction):
        r["friction_factors"] = tuple(f if f is not None else 1.0 for f in friction)
    req = replace(req or SMSPRequirements(), **r)
    duty = replace(duty or SMSPDuty(), **values.get("duty", {}))
    return params, req, duty


def load_smsp_config(path):
    """(params, requirements, duty) of a TOML file checked against :data:`SCHEMA`, over the defaults;
    ``design.contract.schema.ConfigError`` names what is wrong."""
    return apply_config(load_config(path, SCHEMA))


__all__ = ["SCHEMA", "apply_config", "load_smsp_config", "GRAVITY_M_S2"]
