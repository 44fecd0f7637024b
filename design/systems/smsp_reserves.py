"""The reserves an SMSP design keeps beyond its requirements (design.systems.smsp_design.DesignMargins),
and how a failed certification tightens them for the margin retry (:func:`tightened_margins`)."""
from __future__ import annotations

from dataclasses import replace

from design.systems.smsp import LPM
from design.systems.smsp_design import DesignMargins, grid_not_refined_near


SPOOL_RESERVE_PER_EXCESS = 2.0
"""Spool reserve added per unit of spool excess on the worst record: the reserve takes headroom off
the duty's feedforward, and the feedback's share of the spool stays, so the excess falls by about
half the reserve (measured on the Pareto study's 24 L point: by 0.57 and 0.44 of it; at 1:1 two
retries left it at 1.037 and then 1.012 of the rating)."""


def tightened_margins(margins: DesignMargins, failed) -> DesignMargins | None:
    """The reserves a failed verification calls for: each tracking error scales the tracking
    fraction by limit / measured (and 0.9 more), a spool command past its rating adds
    :data:`SPOOL_RESERVE_PER_EXCESS` x the excess plus 2 % (at least 5 %) to the spool reserve, a
    load pressure above the supply adds the shortfall plus 0.2 MPa (at least 0.5 MPa) to the supply reserve, one below Ps/6 the same to
    the pressure reserve, a pre-charge above 0.9 x the lowest working pressure the same to the
    pre-charge reserve, a damping check adds 0.02, a pump short over the record adds 1.5 x its
    shortfall (at least 0.5 L/min) to the pump rows' demand.
    A gain- or phase-margin check measured at a frequency the margin grid is not yet refined
    around refines it there (``DesignMargins.margin_grid_refined_at_hz``): the grid missed the
    peak, and no reserve can help then.  At a frequency already refined, a gain margin adds 1 dB
    to its reserve.  None when no failed check has a reserve that could help."""
    changes = {}
    refined = list(margins.margin_grid_refined_at_hz)
    for c in failed:
        r = c.requirement
        if "tracking error" in r and c.measured > 0:
            fraction = changes.get("tracking_fraction", margins.tracking_fraction)
            changes["tracking_fraction"] = min(fraction, margins.tracking_fraction * c.limit / c.measured * 0.9)
        elif r.startswith("valve within rating"):
            changes["spool_reserve"] = max(changes.get("spool_reserve", 0.0),
                                           margins.spool_reserve
                                           + max(0.05, SPOOL_RESERVE_PER_EXCESS * (c.measured - c.limit) + 0.02))
        elif r.startswith("pre-charge below the lowest working pressure"):
            changes["precharge_reserve_pa"] = max(changes.get("precharge_reserve_pa", 0.0), margins.precharge_reserve_pa
                                                  + max(0.5e6, -c.measured * 1e6 + 0.2e6))
        elif r.startswith("load pressure below Ps"):  # the supply ran short of the load: the supply margin's reserve
            supply = margins.pressure_reserve_pa if margins.supply_reserve_pa is None else margins.supply_reserve_pa
            changes["supply_reserve_pa"] = max(changes.get("supply_reserve_pa", 0.0),
                                               supply + max(0.5e6, (c.limit - c.measured) * 1e6 + 0.2e6))
        elif r.startswith("load pressure"):
            changes["pressure_reserve_pa"] = max(changes.get("pressure_reserve_pa", 0.0), margins.pressure_reserve_pa
                                                 + max(0.5e6, (c.limit - c.measured) * 1e6 + 0.2e6))
        elif ("gain margin" in r or "phase margin" in r) and grid_not_refined_near(refined, c.frequency_hz):
            refined.append(round(c.frequency_hz, 4))
        elif "gain margin" in r:
            changes["gain_margin_reserve_db"] = margins.gain_margin_reserve_db + 1.0
        elif "damping" in r:
            changes["damping_reserve"] = margins.damping_reserve + 0.02
        elif r.startswith("pump capacity over the record"):  # the simulation drew more than the rows' demand
            changes["pump_reserve_m3_s"] = max(changes.get("pump_reserve_m3_s", 0.0), margins.pump_reserve_m3_s
                                               + max(0.5, -1.5 * c.measured) * LPM)
    if len(refined) > len(margins.margin_grid_refined_at_hz):
        changes["margin_grid_refined_at_hz"] = tuple(refined)
    return replace(margins, **changes) if changes else None


def describe_margins(m: DesignMargins) -> str:
    """The design margins in one line, for a row's ``margins`` column: tracking fraction, pressure
    and supply reserves [MPa], spool, damping and gain-margin [dB] reserves, and where the margin grid is
    refined [Hz]."""
    supply = m.pressure_reserve_pa if m.supply_reserve_pa is None else m.supply_reserve_pa
    return (f"tracking fraction {m.tracking_fraction:.3g}, pressure reserve {m.pressure_reserve_pa / 1e6:.3g} MPa, "
            f"supply reserve {supply / 1e6:.3g} MPa, pre-charge reserve {m.precharge_reserve_pa / 1e6:.3g} MPa, "
            f"spool reserve {m.spool_reserve:.3g}, damping reserve {m.damping_reserve:.3g}, "
            f"gain-margin reserve {m.gain_margin_reserve_db:.3g} dB"
            + (f", pump reserve {m.pump_reserve_m3_s / LPM:.3g} L/min" if m.pump_reserve_m3_s else "")
            + ("".join(f", margin grid refined at {f:.4g} Hz" for f in m.margin_grid_refined_at_hz)))
