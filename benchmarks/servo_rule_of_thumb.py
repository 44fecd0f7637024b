"""hyde's co-designed servo against the rule-of-thumb sizing an engineer would do by hand.

The baseline (Merritt-style hand sizing, the mission's "rules of thumb, controller tuned
afterwards") for the default servo duty, measured in the same run on the same unseen records:

* supply 21 MPa (the usual industrial setting);
* bore from the 2/3 rule: the rod side carries the peak force (mass x peak acceleration +
  friction at peak speed + load) at 2/3 of the supply;
* valve rated to pass A1 x peak speed at a land drop of P_s / 3 (the 2/3 rule's remainder);
* pump for the peak flow A1 x peak speed, a 1 L accumulator for the pressure ripple;
* gains: velocity constant K_v = 2 pi x the required bandwidth (a type-1 loop's bandwidth is
  about K_v), checked against the textbook stability limit K_v < 2 zeta_h omega_h with the
  "typical" zeta_h = 0.2 (lowered to that limit if it exceeds it), no force feedback.

Both designs are certified on the same ``--records`` unseen records; the script prints pump power,
hardware, records passed and the ratio rule / hyde.

    .venv/bin/python benchmarks/servo_rule_of_thumb.py [--records 50]
"""
from __future__ import annotations

import argparse
import math
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from design.components.cylinder import annulus_area_m2, chamber_volume_m3, oil_stiffness_n_m, piston_area_m2  # noqa: E402
from design.components.valve import orifice_rated_flow_m3_s  # noqa: E402
from design.systems import merritt_servo as servo  # noqa: E402
from optimize.result_file import write_json_atomic  # noqa: E402
from optimize.system_run import certify_design, design_and_certify  # noqa: E402

OUT = Path("results/benchmarks/servo_rule_of_thumb.json")


def rule_of_thumb(case) -> dict:
    """The hand sizing of the module docstring, in the servo's decision variables [SI]."""
    p = case.parameters
    v_max, a_max, load = servo.duty_peaks(case.duty)
    supply = 21e6
    force = p.mass_kg * a_max + p.friction_n_s_m * v_max + load
    bore = math.sqrt(force / (2 / 3 * supply) / (math.pi / 4 * (1 - p.rod_to_bore ** 2)))
    a1, a2 = piston_area_m2(bore), annulus_area_m2(bore, p.rod_to_bore * bore)
    valve = orifice_rated_flow_m3_s(a1 * v_max, 1.0, supply / 3, p.valve_rated_drop_pa)
    half = p.stroke_m / 2
    w_h = min(math.sqrt((oil_stiffness_n_m(p.bulk_modulus_pa, a1, chamber_volume_m3(p.dead_volume_m3, a1, half + x))
                         + oil_stiffness_n_m(p.bulk_modulus_pa, a2, chamber_volume_m3(p.dead_volume_m3, a2, half - x)))
                        / p.mass_kg) for x in (-0.4 * half, 0.0, 0.4 * half))
    flow_gain = valve * math.sqrt(supply / 2 / p.valve_rated_drop_pa)  # per unit spool at null, P_s / 2 per land
    kv = min(2 * math.pi * case.requirements.bandwidth_hz, 2 * 0.2 * w_h)
    return {"bore_m": bore, "valve_rated_flow_m3_s": valve, "supply_pressure_pa": supply, "pump_flow_m3_s": a1 * v_max,
            "accumulator_volume_m3": 1e-3, "position_gain_1_m": kv * a1 / flow_gain, "force_feedback": 0.0}


def oil_column_damping(case, values) -> float:
    """zeta_h of the oil-column pair of the plant without feedback (gains zero), at mid-stroke."""
    import numpy as np

    closed, _, _, _ = servo.linear_loops(case, {**values, "position_gain_1_m": 0.0, "force_feedback": 0.0}, 0.0)
    lam = np.linalg.eigvals(np.array(closed))
    pair = lam[np.argmax(np.abs(lam.imag))]
    return float(-pair.real / abs(pair))


def row(name, values, cert, seconds):
    """One line of the table, and its JSON."""
    power = values["pump_flow_m3_s"] * values["supply_pressure_pa"]
    failed = sorted({t.requirement for t in cert.tallies if t.passed < t.records} |
                    {c.requirement for c in cert.static if not c.passed})
    print(f"{name:14s} pump {power / 1e3:6.3f} kW | bore {values['bore_m'] * 1e3:5.1f} mm | supply "
          f"{values['supply_pressure_pa'] / 1e6:5.2f} MPa | pump {values['pump_flow_m3_s'] * 6e4:5.2f} L/min | "
          f"accumulator {values['accumulator_volume_m3'] * 1e3:5.1f} L | {cert.every.passed}/{cert.every.records} records "
          f"(P >= {cert.every.lower_bound:.3f}{', stopped early' if cert.stopped_early else ''}) {'CERTIFIED' if cert.passed else 'not certified: ' + ', '.join(failed)}"
          f" | {seconds:.1f} s", flush=True)
    return {"pump_power_w": power, "values": values, "passed": cert.every.passed, "records": cert.every.records,
            "lower_bound": cert.every.lower_bound, "certified": cert.passed, "failed": failed, "seconds": seconds}


def main(argv=None) -> int:
    """Certify both designs on the same records and print the ratio."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--records", type=int, default=50)
    args = parser.parse_args(argv)
    system = servo.SYSTEM
    case = system.case()
    t0 = time.perf_counter()
    hand = rule_of_thumb(case)
    baseline = row("rule of thumb", hand, certify_design(system, case, hand, args.records), time.perf_counter() - t0)
    t0 = time.perf_counter()
    design = design_and_certify(system, case, records=args.records)
    hyde = row("hyde", design.values, design.certification, time.perf_counter() - t0)
    ratio = baseline["pump_power_w"] / hyde["pump_power_w"]
    zeta = oil_column_damping(case, hand)
    print(f"the rule of thumb assumed zeta_h = 0.2; its plant has zeta_h = {zeta:.3f} (leakage and friction only)")
    print(f"pump power, rule of thumb / hyde: {ratio:.2f}x", flush=True)
    write_json_atomic(OUT, {"records": args.records, "rule_of_thumb": baseline, "hyde": hyde, "ratio": ratio,
                            "rule_of_thumb_zeta_h": zeta})
    return 0


if __name__ == "__main__":
    sys.exit(main())
