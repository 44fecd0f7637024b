"""Gas-charged (bladder) accumulator with a polytropic gas law, absolute pressures."""
from __future__ import annotations

from dataclasses import dataclass

import casadi as ca


@dataclass(frozen=True)
class GasAccumulator:
    """Parameters
    ----------
    volume_m3 : nominal (gas) volume V0 [m^3]
    precharge_pa : gas pre-charge p0 at V0 [Pa]
    polytropic_index : n; 1.0 isothermal (slow cycles), 1.4 adiabatic (fast cycles).
        The SMSP cycles in seconds, so 1.4 is the default.
    """

    volume_m3: float
    precharge_pa: float
    polytropic_index: float = 1.4

    def pressure_pa(self, oil_volume_m3):
        """Gas (= oil) pressure [Pa] with ``oil_volume_m3`` of oil inside: p0 (V0 / V_gas)^n."""
        gas = self.volume_m3 - oil_volume_m3
        return self.precharge_pa * (self.volume_m3 / gas) ** self.polytropic_index

    def oil_volume_m3(self, pressure_pa):
        """Oil volume [m^3] held at ``pressure_pa`` (>= pre-charge): V0 (1 - (p0/p)^(1/n))."""
        return self.volume_m3 * (1.0 - (self.precharge_pa / pressure_pa) ** (1.0 / self.polytropic_index))

    def usable_volume_m3(self, low_pa, high_pa):
        """Oil delivered between ``high_pa`` and ``low_pa`` [m^3]."""
        return self.oil_volume_m3(high_pa) - self.oil_volume_m3(low_pa)

    def stored_energy_j(self, low_pa, high_pa):
        """Work the gas gives back expanding from ``high_pa`` to ``low_pa`` [J].

        Integral of p dV for p V^n = const: (p_h V_h - p_l V_l) / (n - 1) (n -> 1: p V ln).
        """
        n = self.polytropic_index
        v_high = self.volume_m3 - self.oil_volume_m3(high_pa)
        v_low = self.volume_m3 - self.oil_volume_m3(low_pa)
        if isinstance(n, (int, float)) and abs(n - 1.0) < 1e-9:
            return high_pa * v_high * ca.log(v_low / v_high)
        return (high_pa * v_high - low_pa * v_low) / (n - 1.0)
