"""Pressure-compensated, power-limited pump (the SMSP's constant 90 kW supply)."""
from __future__ import annotations

from dataclasses import dataclass

from design.smooth import clip01, smooth_max


@dataclass(frozen=True)
class CompensatedPump:
    """Parameters
    ----------
    installed_power_w : hydraulic output power limit [W] (shaft power = this / efficiency)
    setting_pa : pressure-compensator setting, the supply pressure Ps [Pa]
    compensator_band_pa : pressure rise over which the compensator takes the flow from full
        to zero [Pa]; real compensators droop by a few bar.
    corner_fraction : the pump reaches full displacement at this fraction of the setting;
        below it the flow stays at P / (corner_fraction Ps) instead of growing without bound.
    """

    installed_power_w: float
    setting_pa: float
    compensator_band_pa: float = 0.3e6
    corner_fraction: float = 0.5

    def flow_m3_s(self, pressure_pa, width=0.0):
        """Delivered flow [m^3/s] at the outlet pressure: constant power, then compensated."""
        corner = self.corner_fraction * self.setting_pa
        full_power_flow = self.installed_power_w / smooth_max(pressure_pa, corner, width * self.setting_pa)
        compensator = clip01((self.setting_pa - pressure_pa) / self.compensator_band_pa, width)
        return full_power_flow * compensator

    def capacity_m3_s(self, pressure_pa, width=0.0):
        """Flow [m^3/s] the pump can give at full power (compensator open)."""
        corner = self.corner_fraction * self.setting_pa
        return self.installed_power_w / smooth_max(pressure_pa, corner, width * self.setting_pa)
