"""Gas-charged (bladder) accumulator with a polytropic gas law, absolute pressures; once
empty, the supply line's oil decompresses instead (the gas law is not extrapolated)."""
from __future__ import annotations

from dataclasses import dataclass

import casadi as ca

from design.smooth import positive_part


@dataclass(frozen=True)
class GasAccumulator:
    """Parameters
    ----------
    volume_m3 : nominal (gas) volume V0 [m^3]
    precharge_pa : gas pre-charge p0 at V0 [Pa]
    polytropic_index : n; 1.0 isothermal (slow cycles), 1.4 adiabatic (fast cycles).
        The SMSP cycles in seconds, so 1.4 is the default.
    line_volume_m3 : oil in the supply line between the accumulator's poppet and the valves
        [m^3]; once the bladder is fully expanded (oil volume 0) the poppet closes and only
        this oil is left to give, by decompressing.  5 L: some metres of 1.5-inch line plus
        the manifold.
    line_bulk_modulus_pa : effective bulk modulus of that line oil, hose compliance included [Pa]
    empty_floor_pa : absolute pressure the empty line cannot fall below [Pa]: about
        atmospheric, where the oil would cavitate and release its air.
    """

    volume_m3: float
    precharge_pa: float
    polytropic_index: float = 1.4
    line_volume_m3: float = 0.005
    line_bulk_modulus_pa: float = 1.0e9
    empty_floor_pa: float = 0.1e6

    def pressure_pa(self, oil_volume_m3, width=0.0):
        """Oil pressure [Pa] with ``oil_volume_m3`` of oil inside.

        Oil >= 0: the gas law p0 (V0 / V_gas)^n.  Oil < 0 is a deficit the gas cannot make up
        (the bladder is fully expanded and the poppet has closed): the supply line's oil
        decompresses, p0 + oil K_line / V_line, floored at ``empty_floor_pa``; ``width`` [Pa]
        smooths the floor (0: exact).  Continuous at oil = 0, where both laws give p0; the
        gas law is used unchanged for every oil >= 0, not extrapolated past empty.
        """
        gas = self._gas_pressure_pa(ca.fmax(oil_volume_m3, 0.0))
        return gas - self._line_decompression_pa(ca.fmax(-oil_volume_m3, 0.0), width)

    def oil_volume_m3(self, pressure_pa):
        """Oil volume [m^3] held at ``pressure_pa``: the inverse of :meth:`pressure_pa`.

        At or above the pre-charge the gas law's V0 (1 - (p0/p)^(1/n)); below it the (negative)
        deficit of the supply line, (p - p0) V_line / K_line, which inverts :meth:`pressure_pa`
        down to its floor.
        """
        gas = self.volume_m3 * (1.0 - (self.precharge_pa / ca.fmax(pressure_pa, self.precharge_pa))
                                ** (1.0 / self.polytropic_index))
        line = ca.fmin(pressure_pa - self.precharge_pa, 0.0) * self.line_volume_m3 / self.line_bulk_modulus_pa
        return gas + line

    def _gas_pressure_pa(self, oil_volume_m3):
        """The polytropic gas law, p0 (V0 / (V0 - oil))^n, for oil >= 0 [Pa]."""
        gas = self.volume_m3 - oil_volume_m3
        return self.precharge_pa * (self.volume_m3 / gas) ** self.polytropic_index

    def _line_decompression_pa(self, deficit_m3, width):
        """Pressure the supply line loses below p0 when ``deficit_m3`` (>= 0) more oil is drawn
        than the accumulator holds: K_line deficit / V_line, at most p0 - floor [Pa]."""
        drop = deficit_m3 * self.line_bulk_modulus_pa / self.line_volume_m3
        most = ca.fmax(self.precharge_pa - self.empty_floor_pa, 0.0)
        return drop - positive_part(drop - most, width)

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
