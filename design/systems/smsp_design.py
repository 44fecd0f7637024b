"""The SMSP co-design problem: size the masts' hardware and tune the Cartesian controller.

Two views of the one model make the NLP (see ``design.systems.smsp``):

* the linear plant family (exact Jacobians of the nonlinear model at payload x mast position
  x stroke direction) gives, per Cartesian axis, the loop L(j w) and the error E(j w): margins
  on a frequency grid, the tracking bound over the design profile, eq. 1's damping;
* the quasi-static duty over the design sea-state record (loads from eq. 2, flows A v, the
  accumulator's gas law and the pump's compensator integrated sample by sample) gives the
  pressure, flow and energy constraints.

Both are CasADi expressions of the scaled decision vector, so the solver gets exact gradients.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from functools import cached_property, lru_cache
from statistics import NormalDist

import casadi as ca
import numpy as np

from design.compiled import compiled_options
from design.components.fluid import hydraulic_power_w
from design.control.cartesian import AXIS_GAIN_FIELDS, STRUCTURES, WITH_FEEDFORWARD, AxisGains, CartesianGains
from design.linear import cabs2
from design.smooth import ks_max, ks_min, positive_part
from design.profiles.seastate import SeaStateProfile, sea_state_profile
from design.systems import smsp as model
from design.systems.smsp import GRAVITY_M_S2, LPM, SMOOTH, N_PARAMS, Plant, SMSPParams, load_pressures, plant_family
from design.systems.smsp_loops import AXES, axis_coefficients, effective_damping, loop_at
from design.contract.constraints import ConstraintSet
from design.contract.system import CannotBeMet, DutyRecords
from design.contract.variables import Variable, VariableSet, narrowed

DEFAULT_RECORDS = DutyRecords().verify_records  # unseen records of a certification (50)


@dataclass(frozen=True)
class SMSPRequirements:
    """What the heave/pitch masts must do (seeds/000 unless noted).

    Parameters
    ----------
    heave_tolerance_m : peak heave tracking error [m]; 6.4 mm (sec. 2.1)
    pitch_tolerance_rad : peak pitch tracking error [rad]; 0.1 deg (sec. 2.1)
    gain_margin_db, phase_margin_deg : for every plant of the family (sec. 3.2)
    damping : hydraulic-mode damping with acceleration feedback, by eq. 1 (sec. 3.2)
    spool_headroom : fraction of full spool the duty may use, the rest is left to feedback
    min_load_pressure_fraction : load pressure stays above this fraction of Ps (sec. 4: Ps/6)
    heave_travel_m : usable heave travel (sec. 2.1)
    max_supply_pressure_pa : upper bound on the supply setting (servo-valve rating)
    max_accumulator_volume_m3 : upper bound on the accumulator (default: the paper's 114 L)
    accumulator_weight_kw_per_l : objective weight on accumulator volume [kW per litre]
    payloads_kg : payloads of the plant family; the first is the lightest
    plant_offsets_m : table positions of the plant family, relative to mid stroke
    bulk_moduli_pa : bulk moduli the family must also hold for (empty: the design's own only)
    friction_factors : multiples of the design's viscous friction the family must hold for
    """

    heave_tolerance_m: float = 6.4e-3
    pitch_tolerance_rad: float = math.radians(0.1)
    gain_margin_db: float = 10.0
    phase_margin_deg: float = 60.0
    damping: float = 0.7
    spool_headroom: float = 0.8
    min_load_pressure_fraction: float = 1.0 / 6.0
    heave_travel_m: float = 3.0
    max_supply_pressure_pa: float = 21e6
    max_accumulator_volume_m3: float = 0.114
    accumulator_weight_kw_per_l: float = 0.0
    payloads_kg: tuple = (0.0, 22.0e3 / GRAVITY_M_S2)
    plant_offsets_m: tuple = (-1.2, 0.0, 1.2)
    bulk_moduli_pa: tuple = ()
    friction_factors: tuple = (1.0,)

    def plants(self) -> tuple[Plant, ...]:
        """The linear plant family: payloads x table positions x stroke directions (x bulk moduli x friction)."""
        return plant_family(self.payloads_kg, self.plant_offsets_m, bulk_moduli_pa=tuple(self.bulk_moduli_pa) or (None,),
                            friction_factors=tuple(self.friction_factors) or (1.0,))


MAX_DESIGN_RECORDS = 8
MAX_VERIFY_RECORDS = 10_000
MAX_DEMAND_RECORDS = 2_000
DEFAULT_DEMAND_RECORDS = 40
DEFAULT_DEMAND_QUANTILE = 0.999
"""The pump is sized for the mean supply demand of a record at this quantile over the sea
state's records (:func:`demand_mean_supply_velocity`): 0.999 makes 50 unseen records all
within it with probability 0.95."""


@dataclass(frozen=True)
class SMSPDuty:
    """The sea-state duty: which motion, which records the optimiser designs on and which
    unseen records certify the design.

    The duty is the sea state, not a record: a record is one draw of Table 1's motion
    (``design.profiles.seastate``), and a design must hold on the records it never saw.  The
    optimiser sees ``design_records`` records, seeds ``design_seed, design_seed + 1, ...``, and
    sizes the pump for the mean supply demand of the sea state's records at ``demand_quantile``,
    estimated from ``demand_records`` more (seeds from ``demand_seed``); the certification (``optimize.certify``) runs ``verify_records`` records ``verify_seed,
    verify_seed + 1, ...``, which must overlap neither.  Every record has the same length, so design and verification
    records are draws of one duty: each record is scaled to its own peaks, so a shorter record
    is a more intense one (docs/sea_state_records.md).  Durations are in (time-scaled)
    simulation time; ``None`` picks 300 s of ship time times the time scale for both.
    """

    sea_state: int = 5
    ship: str = "destroyer"
    time_scale: float = 0.5
    design_seed: int = 1
    verify_seed: int = 1001
    design_duration_s: float | None = None
    verify_duration_s: float | None = None
    n_components: int = 40
    design_records: int = 1
    verify_records: int = DEFAULT_RECORDS
    demand_seed: int = 501
    demand_records: int = DEFAULT_DEMAND_RECORDS
    demand_quantile: float = DEFAULT_DEMAND_QUANTILE

    def __post_init__(self):
        if not (isinstance(self.demand_records, int) and 0 <= self.demand_records <= MAX_DEMAND_RECORDS):
            raise ValueError(f"demand_records = {self.demand_records!r} must be an integer from 0 to "
                             f"{MAX_DEMAND_RECORDS}")
        if not 0.5 <= self.demand_quantile < 1.0:
            raise ValueError(f"demand_quantile = {self.demand_quantile!r} is not allowed; allowed 0.5 to below 1")
        if not (isinstance(self.design_records, int) and 1 <= self.design_records <= MAX_DESIGN_RECORDS):
            raise ValueError(f"design_records = {self.design_records!r} must be an integer from 1 to "
                             f"{MAX_DESIGN_RECORDS}")
        if not (isinstance(self.verify_records, int) and 1 <= self.verify_records <= MAX_VERIFY_RECORDS):
            raise ValueError(f"verify_records = {self.verify_records!r} must be an integer from 1 to "
                             f"{MAX_VERIFY_RECORDS}")

    def profile(self, which: str = "design", seed: int | None = None) -> SeaStateProfile:
        """The first design record, the first verification record, or ``which``'s record of ``seed``."""
        if which not in ("design", "verify"):
            raise ValueError(f"which = {which!r} is not allowed; choose 'design' or 'verify'")
        if seed is None:
            seed = self.design_seed if which == "design" else self.verify_seed
        explicit = self.design_duration_s if which == "design" else self.verify_duration_s
        duration = explicit or 300.0 * self.time_scale
        return sea_state_profile(self.sea_state, self.ship, self.time_scale, seed=seed, duration_s=duration,
                                 n_components=self.n_components)

    def design_seeds_list(self) -> list[int]:
        """Seeds of the records the optimiser designs on."""
        return list(range(self.design_seed, self.design_seed + self.design_records))

    def design_profiles(self) -> tuple[SeaStateProfile, ...]:
        """Every record the optimiser designs on."""
        return tuple(self.profile("design", self.design_seed + i) for i in range(self.design_records))

    def demand_seeds(self) -> list[int]:
        """Seeds of the records whose mean supply demand the pump is sized for
        (:func:`demand_mean_supply_velocity`)."""
        return list(range(self.demand_seed, self.demand_seed + self.demand_records))

    def verify_seeds(self, records: int) -> list[int]:
        """Seeds of ``records`` unseen records; refuses any the optimiser designed on or sized
        the pump for."""
        seeds = list(range(self.verify_seed, self.verify_seed + records))
        design = set(range(self.design_seed, self.design_seed + self.design_records)) | set(self.demand_seeds())
        seen = sorted(design.intersection(seeds))
        if seen:
            raise ValueError(f"verify_seed = {self.verify_seed} with {records} records includes seed {seen[0]}, a "
                             f"record the optimiser saw (design_seed = {self.design_seed}, design_records = "
                             f"{self.design_records}; demand_seed = {self.demand_seed}, demand_records = "
                             f"{self.demand_records}); allowed: verification seeds disjoint from those")
        return seeds

    @property
    def duty_dt_s(self) -> float:
        """Sampling of the duty and of the tracking error: 0.2 s of ship time, about 30 samples
        per heave period, so a sampled peak is within 1 - cos(pi / 30) = 0.5 % of the true one."""
        return 0.2 * self.time_scale


SUPPLY_RESERVE_PA = 2.0e6
"""What the supply margin keeps back on the design record (Ps - load - valve drop, heaviest
payload).  Measured with 0.5 MPa on the 20.1 kW optimum (supply set per payload, pump sized for
the design record's own demand): between its design record and 50 unseen ones the
quasi-static margin spread by 1.4 MPa (0.5 down to -0.9), and the nonlinear
loop's supply sagged 0.4-0.8 MPa below the quasi-static model's; the valves of 16 of the 50
records saturated at 22 kN.  BENCHMARKS.md, "The cost of robustness"."""


PRECHARGE_RESERVE_PA = 1.0e6
"""What the pre-charge rule (p0 <= 0.9 x the lowest working pressure) keeps back on the design
record.  The lowest supply of a record spreads between records: the SS5 / frigate / time-scale-1
optimum sat on the rule at the empty table's setting, and on 32 of 50 unseen records the
quasi-static margin fell below it, by up to 0.51 MPa (the nonlinear loop: 0.40 MPa on record 1001)."""


@dataclass(frozen=True)
class DesignMargins:
    """Reserves the optimiser keeps beyond the requirements.

    The optimum is found on one sea-state record with smooth, linear or quasi-static models,
    and verified on another record with the full nonlinear physics; an optimum that only just
    meets every constraint fails there.  These reserves are what the optimiser keeps back.
    """

    tracking_fraction: float = 0.8  # design to this fraction of each tracking tolerance
    pressure_reserve_pa: float = 0.5e6  # on the supply, tank-side and Ps/6 pressure margins
    supply_reserve_pa: float | None = SUPPLY_RESERVE_PA  # on the supply margins (None: pressure_reserve_pa)
    precharge_reserve_pa: float = PRECHARGE_RESERVE_PA  # on "pre-charge below working pressure"
    damping_reserve: float = 0.01
    gain_margin_reserve_db: float = 0.5
    spool_reserve: float = 0.0  # taken off the requirement's spool headroom for the duty's feedforward
    margin_grid_refined_at_hz: tuple[float, ...] = ()  # where verification found a margin short (MARGIN_REFINEMENT)
    pump_reserve_m3_s: float = 0.0  # added to the mean supply demand of the pump capacity rows
    coincident_peaks: bool = False  # hold the supply above the record's highest load at every sample

    def spool_headroom(self, req: "SMSPRequirements") -> float:
        """Spool fraction the duty's feedforward may use: the requirement's headroom less the reserve."""
        return req.spool_headroom - self.spool_reserve

    def margin_grid_rad_s(self) -> np.ndarray:
        """The frequencies the |S| and |T| bounds are imposed at: MARGIN_GRID_RAD_S, and
        MARGIN_REFINEMENT times each frequency of ``margin_grid_refined_at_hz``."""
        if not self.margin_grid_refined_at_hz:
            return MARGIN_GRID_RAD_S
        centres = np.asarray(self.margin_grid_refined_at_hz, dtype=float)
        if not np.all(np.isfinite(centres) & (centres > 0)):
            raise ValueError(f"margin_grid_refined_at_hz = {self.margin_grid_refined_at_hz}: allowed are positive, "
                             "finite frequencies [Hz]")
        return np.unique(np.concatenate([MARGIN_GRID_RAD_S, 2 * np.pi * np.outer(centres, MARGIN_REFINEMENT).ravel()]))


# --- decision variables -----------------------------------------------------------------
HARDWARE_VARIABLES = ("bore_m", "supply_pressure_pa", "accumulator_volume_m3", "accumulator_precharge_pa",
                      "pump_power_w", "valve_rated_flow_m3_s", "empty_table_supply_fraction")


IMPLIED_BEFORE = {"empty_table_supply_fraction": 1.0}
"""Decision variables added later, with the value a design stored before them implied
(one supply setting for every payload)."""


def decision_variables(req: SMSPRequirements, structure: str = WITH_FEEDFORWARD) -> list[Variable]:
    """Bounds, scales and units of every decision variable."""
    if structure not in STRUCTURES:
        raise ValueError(f"structure = {structure!r} is not allowed; choose one of: {', '.join(STRUCTURES)}")
    out = [
        Variable("bore_m", 0.05, 0.16, 0.08, "cylinder bore (rod = rod_to_bore x bore)", "mm", 1e3),
        Variable("supply_pressure_pa", 4e6, req.max_supply_pressure_pa, 1e7, "pump compensator setting Ps", "MPa", 1e-6),
        Variable("accumulator_volume_m3", 0.005, req.max_accumulator_volume_m3, 0.1, "accumulator nominal volume", "L", 1e3),
        Variable("accumulator_precharge_pa", 1e6, 20e6, 1e7, "accumulator gas pre-charge", "MPa", 1e-6),
        Variable("pump_power_w", 5e3, 300e3, 1e5, "installed hydraulic pump power", "kW", 1e-3),
        Variable("valve_rated_flow_m3_s", 50 * LPM, 1000 * LPM, 400 * LPM, "valve rated flow per land at 35 bar", "L/min", 1 / LPM),
        Variable("empty_table_supply_fraction", 0.3, 1.0, 1.0, "compensator setting with no payload / Ps", "-"),
    ]
    for axis in AXES:
        unit = "m" if axis == "heave" else "rad"
        out += [
            Variable(f"{axis}_velocity_gain_1_s", 0.5, 50.0, 5.0, f"{axis} velocity-loop gain K_v", "1/s"),
            Variable(f"{axis}_lag_pole_rad_s", 1.0, 400.0, 20.0, f"{axis} lag pole w_p", "rad/s"),
            Variable(f"{axis}_accel_feedback_s", 0.0, 0.3, 0.05, f"{axis} acceleration feedback tau_a", "s"),
        ]
        if structure == WITH_FEEDFORWARD:
            out += [
                Variable(f"{axis}_ff_velocity", 0.0, 2.0, 1.0, f"{axis} velocity feedforward k_v ({unit}/s per {unit}/s)", "-"),
                Variable(f"{axis}_ff_accel_s", -0.2, 0.5, 0.05, f"{axis} acceleration feedforward k_a", "s"),
            ]
    return out


def split_values(values: dict, params: SMSPParams, structure: str) -> tuple[SMSPParams, CartesianGains]:
    """Physical design (params and gains) from a dict of decision values."""
    values = {**IMPLIED_BEFORE, **values}
    p = params.with_values(**{k: values[k] for k in HARDWARE_VARIABLES})
    axes = {}
    for axis in AXES:
        g = {f: values.get(f"{axis}_{f}", 0.0) for f in AXIS_GAIN_FIELDS}
        g["accel_error_feedback"] = 1.0 if structure == WITH_FEEDFORWARD else 0.0
        axes[axis] = AxisGains(**g)
    return p, CartesianGains(**axes)


def design_values(params: SMSPParams, gains: CartesianGains) -> dict[str, float]:
    """Decision values {name: SI value} of a physical design (params and gains)."""
    out = {k: float(getattr(params, k)) for k in HARDWARE_VARIABLES}
    for axis in AXES:
        g = getattr(gains, axis)
        for f in AXIS_GAIN_FIELDS:
            out[f"{axis}_{f}"] = float(getattr(g, f))
    return out


# --- frequency-domain constraints -------------------------------------------------------
# denser where the crossovers and the hydraulic modes are (0.3-30 Hz: 5.3 % steps).  A sharp |S|
# peak can fall between two points: on front (b)'s 2.4 mm point, 22 kN / high plant, |S| = 1.54 at
# 1.61 Hz is under 3 % wide and the grid's 1.571 and 1.655 Hz see 1.25 (verification: GM 9.7 dB).
# A grid of 1.3 % steps over 0.8-12 Hz would add about 8000 rows to every solve; instead a design whose
# verified margin falls short is re-solved with points added where it fell short
# (DesignMargins.margin_grid_refined_at_hz, design.systems.smsp_reserves.tightened_margins).
MARGIN_GRID_RAD_S = 2 * np.pi * np.unique(np.concatenate([
    np.logspace(np.log10(0.05), np.log10(0.3), 8), np.logspace(np.log10(0.3), np.log10(30.0), 90),
    np.logspace(np.log10(30.0), np.log10(100.0), 10)]))
# a refinement: 0.5 % steps over +-4 % of where a margin fell short, since that frequency moves a
# little as the re-solve changes the design, and the narrowest |S| peak met so far is about 3 % wide
MARGIN_REFINEMENT = 1.005 ** np.arange(-8, 9)


def margin_bounds(req: SMSPRequirements) -> tuple[float, float]:
    """Peak sensitivity and peak complementary sensitivity that guarantee the margins.

    |S| <= Ms gives GM >= Ms / (Ms - 1); |T| <= Mt gives PM >= 2 asin(1 / (2 Mt))
    (REFERENCE.md, "Stability margins in an optimiser").  An integrating loop has |T| -> 1
    at low frequency, so Mt < 1 (PM above 60 deg) cannot be asked this way.
    """
    if req.phase_margin_deg > 60.0 + 1e-9:
        raise ValueError(f"phase_margin_deg = {req.phase_margin_deg:g} cannot be guaranteed by a |T| bound for an "
                         "integrating loop; allowed 10 to 60")
    g = 10.0 ** (req.gain_margin_db / 20.0)
    ms = g / (g - 1.0)
    mt = 1.0 / (2.0 * math.sin(math.radians(req.phase_margin_deg) / 2.0))
    return ms, mt


def _gains_from_vector(v):
    return AxisGains(*[v[i] for i in range(len(AXIS_GAIN_FIELDS))])


def loop_function(req: SMSPRequirements, profile, scheduled: bool, grid=MARGIN_GRID_RAD_S) -> ca.Function:
    """One plant's frequency-domain constraints as a CasADi Function (built once, mapped).

    Inputs: params, payload, offset, branch, heave gains, pitch gains.  Outputs per axis:
    sensitivity and complementary-sensitivity rows on the grid (>= 0 is satisfied), the
    error response E(j w) at the component frequencies of the design record (``profile``), or of
    each record in turn (a tuple of profiles), and eq. 1's damping.  ``scheduled``: the command
    passes through the inverse of each mast's actual flow gain, so every plant sees K_q0.
    """
    pv = ca.SX.sym("params", N_PARAMS)
    payload, offset, branch = ca.SX.sym("payload"), ca.SX.sym("offset"), ca.SX.sym("branch")
    gv = {a: ca.SX.sym(f"{a}_gains", len(AXIS_GAIN_FIELDS)) for a in AXES}
    ms, mt = margin_bounds(req)
    coeffs = axis_coefficients(SMSPParams.from_vector(pv), payload, offset, branch, scheduled)
    outputs, names = [], []
    for axis in AXES:
        num, den, w_h, zeta_h, ratio = coeffs[axis]
        gains = _gains_from_vector(gv[axis])
        omega = ca.DM(grid)
        loop, _ = loop_at(num, den, gains, ratio, omega)
        one_plus = cabs2((1.0 + loop[0], loop[1]))
        mag = cabs2(loop)
        sens = (ms * ms * one_plus - 1.0) / (1.0 + mag)
        comp = (mt * mt * one_plus - mag) / (1.0 + mag)
        records = profile if isinstance(profile, (tuple, list)) else (profile,)
        omega = np.concatenate([r.components(axis).omega_rad_s for r in records])
        _, err = loop_at(num, den, gains, ratio, ca.DM(omega))
        damping = effective_damping(zeta_h, w_h, ratio, gains)
        outputs += [sens, comp, err[0], err[1], damping]
        names += [f"{axis}_sensitivity", f"{axis}_complementary", f"{axis}_error_re", f"{axis}_error_im", f"{axis}_damping"]
    return ca.Function("smsp_loops", [pv, payload, offset, branch, gv["heave"], gv["pitch"]], outputs,
                       ["params", "payload", "offset", "branch", "heave_gains", "pitch_gains"], names)


# --- the duty over the design record ----------------------------------------------------
@dataclass(frozen=True)
class DutySamples:
    """Mast motions along the design record, in mast coordinates [SI]."""

    t_s: np.ndarray
    position: tuple[np.ndarray, np.ndarray]  # heave offset of each mast from mid stroke [m]
    velocity: tuple[np.ndarray, np.ndarray]
    acceleration: tuple[np.ndarray, np.ndarray]

    @classmethod
    def from_profile(cls, profile: SeaStateProfile, dt_s: float, mast_spacing_m: float) -> "DutySamples":
        """Mast positions, velocities and accelerations of a record sampled every dt_s."""
        t = np.arange(0.0, profile.duration_s + 0.5 * dt_s, dt_s)
        hx, hv, ha = profile.derivatives("heave", t)
        px, pv, pa = profile.derivatives("pitch", t)
        arm = mast_spacing_m / 2.0
        return cls(t, (hx + arm * px, hx - arm * px), (hv + arm * pv, hv - arm * pv), (ha + arm * pa, ha - arm * pa))


def record_mean_supply_velocity(duty: "SMSPDuty", mast_spacing_m: float, seed: int) -> float:
    """One training record's mean supply demand per unit area [m/s]: the masts' upward
    velocities summed, time mean over the design-length record of ``seed``."""
    s = DutySamples.from_profile(duty.profile("design", seed), duty.duty_dt_s, mast_spacing_m)
    return float(np.mean(np.maximum(s.velocity[0], 0.0) + np.maximum(s.velocity[1], 0.0)))


_RECORD_MEANS: dict = {}  # (duty, mast spacing, seed) -> record_mean_supply_velocity, filled by the two below


def prefetch_demand(duty: "SMSPDuty", mast_spacing_m: float, mapper=map):
    """Compute the training records' means that :func:`demand_mean_supply_velocity` will ask for
    with ``mapper(function, *iterables)`` (e.g. on a cluster's workers: 40 records take 7 s on
    one core) and keep them."""
    seeds = [s for s in duty.demand_seeds() if (duty, mast_spacing_m, s) not in _RECORD_MEANS]
    values = mapper(record_mean_supply_velocity, [duty] * len(seeds), [mast_spacing_m] * len(seeds), seeds)
    _RECORD_MEANS.update({(duty, mast_spacing_m, s): float(v) for s, v in zip(seeds, values)})


def demand_mean_supply_velocity(duty: "SMSPDuty", mast_spacing_m: float) -> float:
    """The mean supply demand per unit area [m/s] (the masts' upward velocities summed, time
    mean over a record) at ``duty.demand_quantile`` over the sea state's records of the duty's
    length: mean + z sigma of the ``duty.demand_records`` training records (``demand_seeds``),
    z the normal quantile.  A record's mean demand spreads by a CV of about 0.10 between seeds
    (docs/sea_state_records.md); 0 when ``demand_records`` < 2 (then each design record's own
    mean is all the pump row sees)."""
    seeds = duty.demand_seeds()
    if len(seeds) < 2:
        return 0.0
    prefetch_demand(duty, mast_spacing_m)
    means = [_RECORD_MEANS[(duty, mast_spacing_m, seed)] for seed in seeds]
    return float(np.mean(means) + NormalDist().inv_cdf(duty.demand_quantile) * np.std(means, ddof=1))


ACCUMULATOR_SUBSTEPS = 4  # per duty sample: the supply pressure falls 2 MPa in one 0.1 s sample off a 16 L accumulator


@lru_cache(maxsize=32)
def _accumulator_record(dt_s: float, width: float, substeps: int, steps: int, compiled: bool = True) -> ca.Function:
    """The accumulator's step along ``steps`` duty intervals (``mapaccum``), symbolic in the
    params vector: built once and called for every payload and record of that length.  The step
    is compiled to C where a compiler is at hand (``compiled``; design.compiled): two thirds of
    the SMSP Jacobian's time is this step and its derivatives, 6,000 calls a record."""
    pv, v, q, loads = ca.SX.sym("params", N_PARAMS), ca.SX.sym("oil"), ca.SX.sym("q", 2), ca.SX.sym("loads", 2)
    ps_sym = SMSPParams.from_vector(pv)
    draw = model.supply_draw(ps_sym, q, ps_sym.accumulator().pressure_pa(v), loads, DRAW_WIDTH_M3_S if width else 0.0)
    full = ps_sym.accumulator().oil_volume_m3(ps_sym.supply_pressure_pa + ps_sym.compensator_band_pa)
    rate = model.supply_oil_rate(ps_sym, v, draw, width)
    # Linearly implicit Euler: at the compensator the balance is stiff, d rate / d oil =
    # -(pump flow / band) dPs/dV, and a small accumulator makes h |d rate / d oil| > 2, where
    # explicit Euler's sensitivities grow without bound along the record (1e34 on the 16 L
    # point of front (a), which stopped MUMPS); this step's factor 1 / (1 - h d rate / d oil)
    # stays in (0, 1] and it equals explicit Euler where the accumulator is slow.
    h = dt_s / substeps
    stiffness = ca.jacobian(rate, v)
    euler = v + h * rate / (1.0 - h * ca.fmin(stiffness, 0.0))
    # the compensator caps the charge within a step; the cap is the compensator's own end point
    cap_width = 1e-3 * ps_sym.accumulator_volume_m3 if width else 0.0  # > 0 whatever the pre-charge
    substep = ca.Function("accumulator_substep", [v, q, loads, pv], [euler - positive_part(euler - full, cap_width)])
    q_ends, load_ends = ca.SX.sym("q_ends", 4), ca.SX.sym("load_ends", 4)  # both masts at the start, then at the end
    oil = v
    for j in range(substeps):
        tau = (j + 0.5) / substeps
        oil = substep(oil, (1 - tau) * q_ends[:2] + tau * q_ends[2:], (1 - tau) * load_ends[:2] + tau * load_ends[2:], pv)
    step = ca.Function("accumulator_step", [v, q_ends, load_ends, pv], [oil], compiled_options() if compiled else {})
    # loops of 50 steps nested (CasADi's default is 10): the Jacobian of a 1,500-step record about
    # 15 % cheaper, built as fast; one loop of 1,500 costs 7 s to build
    return step.mapaccum("accumulator_record", steps, {"base": 50})


DRAW_WIDTH_M3_S = 1e-6  # smooths the supply land's switch in the optimiser's supply draw (0.06 L/min)


def accumulator_trajectory(p: SMSPParams, velocity_m_s, load_pressures_pa, dt_s: float, width: float,
                           substeps: int = ACCUMULATOR_SUBSTEPS):
    """Supply pressure along the record from the one supply balance (model.supply_oil_rate).

    ``velocity_m_s`` are the two masts' velocities (signed, per sample) and ``load_pressures_pa``
    their cylinder pressures (columns or arrays); the valves draw ``model.supply_draw`` from the
    supply.  Starts full (at the compensator setting).  Each duty interval takes ``substeps``
    linearly implicit Euler steps, the flows and pressures interpolated linearly between the
    samples.
    """
    n = len(velocity_m_s[0])
    oil0 = p.accumulator().oil_volume_m3(p.supply_pressure_pa)
    trajectory = _accumulator_record(float(dt_s), float(width), int(substeps), n - 1)
    pvec = ca.vertcat(*p.to_list())
    v = [np.asarray(x, dtype=float).ravel() for x in velocity_m_s]
    flows = p.area_m2 * ca.DM(np.vstack([v[0][:-1], v[1][:-1], v[0][1:], v[1][1:]]))
    loads = [ca.reshape(ca.MX(lp) if isinstance(lp, ca.MX) else ca.DM(np.asarray(lp, dtype=float).ravel()), n, 1)
             for lp in load_pressures_pa]
    loads = ca.horzcat(loads[0][:-1], loads[1][:-1], loads[0][1:], loads[1][1:]).T
    oil_rest = trajectory(oil0, flows, loads, ca.repmat(pvec, 1, n - 1))
    oil = ca.horzcat(oil0, oil_rest).T
    return p.accumulator().pressure_pa(oil)


COINCIDENT_PEAK_NOTE = ("Ps(t) >= the record's highest load pressure (heaviest payload): on another record "
                        "the peak load can meet the lowest supply")


def smooth_peak(values_pa, sharpness_per_mpa: float = 20.0):
    """Kreisselmeier-Steinhauser max of a column [Pa], within log(N) / sharpness MPa above the max."""
    return ks_max(values_pa / 1e6, sharpness_per_mpa) * 1e6


LOAD_BELOW_SUPPLY = "load pressure below Ps"
VALVE_RATING = "valve within rating"
LOAD_ABOVE_FRACTION = "load pressure above Ps/6"
"""The requirements of design.systems.smsp_checks that re-verify the duty's rows on every record."""


def add_duty_constraints(cons: ConstraintSet, p: SMSPParams, req: SMSPRequirements, duty: DutySamples, dt_s: float,
                         reserve_pa: float = 0.0, spool_headroom: float | None = None, record: str = "",
                         coincident: bool = False, supply_reserve_pa: float | None = None,
                         demand_mean_velocity_m_s: float = 0.0, precharge_reserve_pa: float = 0.0,
                         pump_reserve_m3_s: float = 0.0):
    """The duty's pressure, pre-charge and pump rows over one record; ``record`` tags their
    labels when the problem has several.  ``coincident`` adds the rows that hold the supply,
    at every sample, above the record's highest load pressure, and the light load above the
    cavitation fraction of the record's highest supply: a record is one draw of the sea state,
    and on the next one its peak load (the trough's upward acceleration) can come when the
    accumulator is lowest (record 1030 of the default duty: 0.15 MPa of valve drop left, 135 mm
    of heave error), or its lightest load when the accumulator is full.  Returns the supply
    pressure along the record at the heaviest and at the lightest payload's setting."""
    light, heavy = min(req.payloads_kg), max(req.payloads_kg)
    area, valve = p.area_m2, p.valve()
    up = [np.maximum(v, 0.0) for v in duty.velocity]
    down = [np.maximum(-v, 0.0) for v in duty.velocity]
    acc = [ca.DM(a) for a in duty.acceleration]
    vel = [ca.DM(v) for v in duty.velocity]
    p_heavy = load_pressures(p, acc, vel, heavy)
    p_light = load_pressures(p, acc, vel, light)
    # each payload runs at its own compensator setting (SMSPParams.at_payload), its supply
    # sagging from there; the land leakage from the supply depends on that payload's loads
    run_heavy, run_light = p.at_payload(heavy), p.at_payload(light)
    ps_heavy = accumulator_trajectory(run_heavy, duty.velocity, p_heavy, dt_s, SMOOTH.pump)
    ps_light = accumulator_trajectory(run_light, duty.velocity, p_light, dt_s, SMOOTH.pump)
    labels = [f"{record}t = {t:.2f} s" for t in duty.t_s]
    h = req.spool_headroom if spool_headroom is None else spool_headroom
    runs = (("heaviest", run_heavy, ps_heavy, p_heavy), ("lightest", run_light, ps_light, p_light))
    for i in range(2):
        need = valve.drop_needed(area * ca.DM(up[i]), h)
        for name, _, ps, loads in runs:
            tag = "" if name == "heaviest" else f" ({name} payload)"
            cons.add(f"supply pressure margin, mast {i + 1}{tag}", ps - loads[i] - need,
                     reserve_pa if supply_reserve_pa is None else supply_reserve_pa, np.inf, "Pa", 1e6,
                     labels, f"Ps - load pressure - valve drop needed at the spool headroom ({name} payload)",
                     along_record=True, checked_by=(LOAD_BELOW_SUPPLY, VALVE_RATING))
        if coincident:
            cons.add(f"supply above the record's highest load pressure, mast {i + 1}", ps_heavy - smooth_peak(p_heavy[i]),
                     reserve_pa, np.inf, "Pa", 1e6, labels, COINCIDENT_PEAK_NOTE, along_record=True, checked_by=LOAD_BELOW_SUPPLY)
        cons.add(f"tank-side pressure margin, mast {i + 1}", p_light[i] - valve.drop_needed(area * ca.DM(down[i]), h),
                 reserve_pa, np.inf, "Pa", 1e6, labels, "load pressure - drop the tank land needs to lower (lightest payload)",
                 along_record=True, checked_by=VALVE_RATING)
        for name, _, ps, loads in runs:
            tag = "" if name == "lightest" else f" ({name} payload)"
            cons.add(f"load pressure above Ps fraction, mast {i + 1}{tag}", loads[i] - req.min_load_pressure_fraction * ps,
                     reserve_pa, np.inf, "Pa", 1e6, labels, f"cavitation guard of sec. 4 ({name} payload, at its setting)",
                     along_record=True, checked_by=LOAD_ABOVE_FRACTION)
        if coincident:
            cons.add(f"load pressure above the record's highest Ps fraction, mast {i + 1}",
                     p_light[i] - req.min_load_pressure_fraction * smooth_peak(ps_light), reserve_pa, np.inf, "Pa", 1e6,
                     labels, "the cavitation guard against the fullest supply of the record (lightest payload)",
                     along_record=True, checked_by=LOAD_ABOVE_FRACTION)
    # a record of the sea state's demand quantile meters more than this one: the difference on top
    quantile_excess = area * max(0.0, demand_mean_velocity_m_s - float(np.mean(up[0] + up[1]))) + pump_reserve_m3_s
    flows = [area * v for v in vel]
    for name, run, ps, loads in runs:
        cons.add(f"pre-charge below working pressure ({name} payload)", 0.9 * ps - p.accumulator_precharge_pa,
                 precharge_reserve_pa, np.inf,
                 "Pa", 1e6, labels, "bladder must not bottom: p0 <= 0.9 p_min", along_record=True,
                 checked_by="pre-charge below the lowest working pressure")
        capacity = run.pump().capacity_m3_s(ps, SMOOTH.pump)
        draw = model.supply_draw(run, flows, ps, loads, DRAW_WIDTH_M3_S)
        cons.add(f"pump capacity over the record ({name} payload)",
                 ca.sum1(capacity - draw) / capacity.numel() - quantile_excess, 0.0, np.inf, "m^3/s", 1e-3,
                 [f"{record}mean"],
                 "mean full-power pump flow >= mean supply draw of the valves over the record, plus what a record "
                 "at the duty's demand quantile meters beyond this one (sustainable duty)",
                 checked_by="pump capacity over the record")
    cons.add("bladder pressure ratio", 4.0 * p.accumulator_precharge_pa - p.supply_pressure_pa, 0.0, np.inf, "Pa", 1e6,
             [f"{record}setting"], "p_max <= 4 p0 for a bladder accumulator",
             checked_by="bladder pressure ratio")
    return ps_heavy, ps_light


def duty_energy_kwh_per_h(p: SMSPParams, req: SMSPRequirements, duty: DutySamples, ps):
    """Hydraulic energy the valves draw from the supply per hour of the duty [kWh].

    Mean over the record of Ps(t) times the valves' supply draw (``model.supply_draw``); over a
    long record the pump delivers this (the accumulator only shifts it in time).  Before pump
    efficiency.
    """
    light = min(req.payloads_kg)
    p_light = load_pressures(p, [ca.DM(a) for a in duty.acceleration], [ca.DM(v) for v in duty.velocity], light)
    draw = model.supply_draw(p, [p.area_m2 * ca.DM(v) for v in duty.velocity], ps, p_light, DRAW_WIDTH_M3_S)
    return ca.sum1(hydraulic_power_w(draw, ps)) / ps.numel() * 3600.0 / 3.6e6


# --- problem ---------------------------------------------------------------------------
def _smooth_min(values_mpa):
    """Kreisselmeier-Steinhauser min of a column [MPa], shifted by its min so exp stays finite."""
    return ks_min(values_mpa, SUPPLY_MIN_SHARPNESS_PER_MPA)


class InfeasibleRequirements(CannotBeMet):
    """The requirements cannot be met whatever the design (e.g. the motion exceeds the travel)."""


def check_travel(req: SMSPRequirements, duty: DutySamples):
    """Raise InfeasibleRequirements when the record moves a mast beyond half the heave travel; returns the largest excursion [m]."""
    worst = max(float(np.max(np.abs(x))) for x in duty.position)
    if worst > req.heave_travel_m / 2.0:
        raise InfeasibleRequirements(
            f"heave travel: the profile moves a mast {worst:.3f} m from mid stroke, beyond the "
            f"+-{req.heave_travel_m / 2:.3f} m of the {req.heave_travel_m:.2f} m travel")
    return worst


PLANT_END_MARGIN_FRACTION = 0.02
"""Plants of the family stay this fraction of the stroke away from either end of it: at the
retracted end the oil column is only the dead volume, and beyond it the linearisation's
volume goes negative (finite, so nothing downstream notices)."""


def check_plant_family(params: SMSPParams, req: SMSPRequirements):
    """Refuse a plant family or heave travel that does not fit the cylinder's stroke.

    Every plant offset must lie within +-(stroke/2 - PLANT_END_MARGIN_FRACTION * stroke) of
    mid stroke, and the heave travel must be at most the stroke.  Raises
    :class:`InfeasibleRequirements` with one line per problem; returns the allowed offset.
    """
    stroke = params.stroke_m
    limit = stroke / 2.0 - PLANT_END_MARGIN_FRACTION * stroke
    problems = []
    outside = [float(o) for o in req.plant_offsets_m if not abs(float(o)) <= limit]
    if outside:
        worst = max(outside, key=abs)
        problems.append(
            f"plant_offsets_m = {worst:g} m puts a plant outside the cylinder (stroke_m = {stroke:g} m); allowed "
            f"-{limit:g} to {limit:g} m from mid stroke (+-stroke/2 less a {PLANT_END_MARGIN_FRACTION * stroke:g} m "
            f"end margin)")
    if not req.heave_travel_m <= stroke:
        problems.append(f"heave_travel_m = {req.heave_travel_m:g} m does not fit the stroke; allowed at most "
                        f"stroke_m = {stroke:g} m")
    if problems:
        raise InfeasibleRequirements("\n".join(problems))
    return limit


OBJECTIVES = ("pump_power", "energy", "accumulator_volume", "supply_pressure")
ENERGY_TIE_BREAK_KWH_PER_KW = 0.01
EXTREME_TIE_BREAK_PER_KW = 0.01  # litre or MPa per kW of pump: the extremes' tie-break
SUPPLY_TIE_BREAK_KW_PER_MPA = 0.01
"""The least pump leaves the accumulator free: above some size it costs no pump power, and the
optimiser stopped at the smallest that held on its design record (13.8 L), whose supply sagged
from 21 to 13.7 MPa and starved the valves on 34 of 50 unseen records.  Of the designs with
the least pump, the pump-power objective therefore takes the one whose lowest supply pressure on
the design records is highest: 1 MPa of it is worth 0.01 kW of pump."""
SUPPLY_MIN_SHARPNESS_PER_MPA = 20.0  # smooth min over the samples: within log(N) / 20 MPa of the true min


@dataclass
class SMSPProblem:
    """The co-design NLP.

    ``objective``: "pump_power" minimises installed pump power [kW] plus
    ``accumulator_weight_kw_per_l`` per litre, less ``supply_tie_break_kw_per_mpa`` per MPa of the
    lowest supply pressure on the design records (:data:`SUPPLY_TIE_BREAK_KW_PER_MPA`); "energy" minimises the hydraulic energy drawn
    per hour of the duty [kWh], with ``ENERGY_TIE_BREAK_KWH_PER_KW`` per kW of installed pump
    so that the pump, which the energy does not see, is not left anywhere in its range.
    "accumulator_volume" [L] and "supply_pressure" [MPa] find the smallest accumulator or supply
    pressure that meets every requirement (where a Pareto front against them ends), with
    ``EXTREME_TIE_BREAK_PER_KW`` per kW of pump for the same reason.
    ``bounds`` narrows decision variables, {name: (lower, upper)} in SI; equal bounds fix one.
    """

    params: SMSPParams
    requirements: SMSPRequirements
    duty: SMSPDuty
    structure: str = WITH_FEEDFORWARD
    margins: DesignMargins = field(default_factory=DesignMargins)
    objective: str = "pump_power"
    bounds: dict = field(default_factory=dict)
    supply_tie_break_kw_per_mpa: float = SUPPLY_TIE_BREAK_KW_PER_MPA
    solver_method: str = "slsqp"  # 17 variables, ~23,000 rows: optimize.slsqp (BENCHMARKS.md, "The solve's cost")

    def variables(self) -> list[Variable]:
        """The decision variables, narrowed by bounds; refuses an unknown objective."""
        if self.objective not in OBJECTIVES:
            raise ValueError(f"objective = {self.objective!r} is not allowed; choose one of: {', '.join(OBJECTIVES)}")
        return narrowed(decision_variables(self.requirements, self.structure), self.bounds)

    @cached_property
    def profiles(self) -> tuple[SeaStateProfile, ...]:
        """The design records (scenarios): every requirement is imposed on each."""
        return self.duty.design_profiles()

    @property
    def profile(self) -> SeaStateProfile:
        """The first design record."""
        return self.profiles[0]

    @cached_property
    def all_samples(self) -> tuple[DutySamples, ...]:
        """Every design record sampled at the duty's rate, mast coordinates."""
        return tuple(DutySamples.from_profile(r, self.duty.duty_dt_s, self.params.mast_spacing_m) for r in self.profiles)

    @property
    def samples(self) -> DutySamples:
        """The first design record's samples."""
        return self.all_samples[0]

    def _record_tag(self, k: int) -> str:
        return f"record {self.profiles[k].seed}, " if len(self.profiles) > 1 else ""

    def build(self):
        """(variables, objective, constraints) of the NLP, CasADi expressions of the scaled decision vector."""
        variables = VariableSet(self.variables())
        objective, cons, self.outputs = self.rows(variables.symbols())
        return variables, objective, cons

    def rows(self, sym: dict):
        """(objective, constraints, outputs) of the NLP as expressions of the decision variables
        ``sym`` ({name: MX}, SI); refuses a plant family or a record the masts cannot hold
        (InfeasibleRequirements) before any row is built."""
        req = self.requirements
        check_plant_family(self.params, req)
        for samples in self.all_samples:
            check_travel(req, samples)
        values = {**design_values(self.params, CartesianGains(AxisGains(0, 1, 0), AxisGains(0, 1, 0))), **sym}
        p, gains = split_values(values, self.params, self.structure)
        cons = ConstraintSet()
        self._add_loop_constraints(cons, p, gains)
        energy, supply = 0.0, []
        for k, samples in enumerate(self.all_samples):
            ps_heavy, ps_light = add_duty_constraints(cons, p, req, samples, self.duty.duty_dt_s,
                                                      self.margins.pressure_reserve_pa, self.margins.spool_headroom(req),
                                                      self._record_tag(k), self.margins.coincident_peaks,
                                                      self.margins.supply_reserve_pa,
                                                      demand_mean_supply_velocity(self.duty, self.params.mast_spacing_m),
                                                      self.margins.precharge_reserve_pa, self.margins.pump_reserve_m3_s)
            energy = energy + duty_energy_kwh_per_h(p, req, samples, ps_light) / len(self.all_samples)
            supply.append(ps_heavy)
        outputs = {"energy_kwh_per_h": energy, "lowest_supply_pressure_mpa": _smooth_min(ca.vertcat(*supply) / 1e6),
                   "pump_power_kw": p.pump_power_w / 1e3, "accumulator_volume_l": p.accumulator_volume_m3 * 1e3}
        if self.objective == "energy":
            objective = outputs["energy_kwh_per_h"] + ENERGY_TIE_BREAK_KWH_PER_KW * p.pump_power_w / 1e3
        elif self.objective in ("accumulator_volume", "supply_pressure"):
            least = p.accumulator_volume_m3 * 1e3 if self.objective == "accumulator_volume" else p.supply_pressure_pa / 1e6
            objective = least + EXTREME_TIE_BREAK_PER_KW * p.pump_power_w / 1e3
        else:
            objective = (p.pump_power_w / 1e3 + req.accumulator_weight_kw_per_l * p.accumulator_volume_m3 * 1e3
                         - self.supply_tie_break_kw_per_mpa * outputs["lowest_supply_pressure_mpa"])
        return objective, cons, outputs

    def _add_loop_constraints(self, cons, p, gains):
        req, plants = self.requirements, self.requirements.plants()
        design_req = replace(req, gain_margin_db=req.gain_margin_db + self.margins.gain_margin_reserve_db)
        grid = self.margins.margin_grid_rad_s()
        fn = loop_function(design_req, self.profiles, self.structure == WITH_FEEDFORWARD, grid).map(len(plants))
        n = len(plants)
        if all(pl.plant_params(p) is p for pl in plants):
            pvec = ca.repmat(ca.vertcat(*p.to_list()), 1, n)
        else:
            pvec = ca.horzcat(*[ca.vertcat(*pl.plant_params(p).to_list()) for pl in plants])
        gh = ca.repmat(ca.vertcat(*[getattr(gains.heave, f) for f in AXIS_GAIN_FIELDS]), 1, n)
        gp = ca.repmat(ca.vertcat(*[getattr(gains.pitch, f) for f in AXIS_GAIN_FIELDS]), 1, n)
        out = fn(pvec, ca.DM([pl.payload_kg for pl in plants]).T, ca.DM([pl.heave_offset_m for pl in plants]).T,
                 ca.DM([pl.branch for pl in plants]).T, gh, gp)
        grid_labels = [f"{pl.name} @ {w / 2 / np.pi:.3g} Hz" for pl in plants for w in grid]
        names = [pl.name for pl in plants]
        dm = self.margins
        ms, mt = margin_bounds(design_req)
        frac = dm.tracking_fraction
        tol = {"heave": (frac * req.heave_tolerance_m, "m"), "pitch": (frac * req.pitch_tolerance_rad, "rad")}
        for k, axis in enumerate(AXES):
            sens, comp, err_re, err_im, damp = out[5 * k: 5 * k + 5]
            bound = self._peak_error(axis, err_re, err_im, tol[axis][0]) * tol[axis][0]
            cons.add(f"{axis} gain margin (|S| <= {ms:.3f})", sens, 0.0, np.inf, "-", 1.0, grid_labels,
                     f"guarantees GM >= {design_req.gain_margin_db:g} dB", checked_by=f"{axis} gain margin, all plants")
            cons.add(f"{axis} phase margin (|T| <= {mt:.3f})", comp, 0.0, np.inf, "-", 1.0, grid_labels,
                     f"guarantees PM >= {design_req.phase_margin_deg:g} deg", checked_by=f"{axis} phase margin, all plants")
            cons.add(f"{axis} tracking error on the design record", bound, -np.inf, tol[axis][0], tol[axis][1], tol[axis][0],
                     names, "peak |e(t)| of the linear loop over the design records (smooth max, per plant)",
                     checked_by=f"{axis} tracking error (")
            cons.add(f"{axis} damping (eq. 1)", damp, req.damping + dm.damping_reserve, np.inf, "-", 1.0, names,
                     "hydraulic-mode damping with acceleration feedback",
                     checked_by=f"{axis} damping with acceleration feedback (eq. 1)")

    TRACKING_SHARPNESS = 100.0

    def _peak_error(self, axis, err_re, err_im, tolerance):
        """Smooth max over the design records' samples of |e(t)| / tolerance for each plant (columns).

        e(t_k) = sum_i a_i [Re E_i cos(w_i t_k + phi_i) - Im E_i sin(w_i t_k + phi_i)] is the
        linear loop's exact error on a record (rows of ``err_re``, ``err_im``: the records'
        components in turn); the Kreisselmeier-Steinhauser max over the samples overestimates
        the true max by at most log(2 N) / sharpness.
        """
        # A Function of the loop's error coefficients (jac_penalty 0: CasADi takes its full Jacobian,
        # one reverse sweep per plant, then applies the seeds) rather than forward sweeps over
        # every sample of the record for each decision variable: 82 -> about 25 ms a Jacobian.
        re_sym, im_sym = ca.MX.sym("err_re", *err_re.shape), ca.MX.sym("err_im", *err_im.shape)
        err_re, err_im, outer = re_sym, im_sym, (err_re, err_im)
        errors, row = [], 0
        for record in self.profiles:
            comps = record.components(axis)
            n = len(comps.omega_rad_s)
            t = np.arange(0.0, record.duration_s, self.duty.duty_dt_s)
            phase = np.outer(t, comps.omega_rad_s) + comps.phase_rad
            c_cos = ca.DM(np.cos(phase) * comps.amplitude / tolerance)
            c_sin = ca.DM(np.sin(phase) * comps.amplitude / tolerance)
            errors.append(ca.mtimes(c_cos, err_re[row:row + n, :]) - ca.mtimes(c_sin, err_im[row:row + n, :]))
            row += n
        e = ca.vertcat(*errors)  # samples x plants
        both = ca.vertcat(e, -e)
        peaks = [ks_max(both[:, j], self.TRACKING_SHARPNESS) for j in range(both.shape[1])]  # per plant
        peak = ca.Function(f"{axis}_peak_error", [re_sym, im_sym], [ca.horzcat(*peaks)], {"jac_penalty": 0})
        return peak(*outer)

    def initial_guess(self, params: SMSPParams | None = None, gains: CartesianGains | None = None) -> dict[str, float]:
        """A starting point near feasibility: the given (default: the paper's) hardware with the
        valve resized for the duty's down stroke, acceleration feedback set by eq. 1 for the
        softest plant, and the textbook feedforward."""
        p = params or self.params
        if gains is None:
            p = p.with_values(valve_rated_flow_m3_s=min(max(p.valve_rated_flow_m3_s, self._valve_for_duty(p)), 1000 * LPM))
            g = self._gains_for_family(p)
        else:
            g = gains
        if self.structure == WITH_FEEDFORWARD and gains is None:
            g = model.with_unit_feedforward(g, p)
        return design_values(p, g)

    def _valve_for_duty(self, p: SMSPParams) -> float:
        """Smallest rating whose tank land lowers the lightest load at the spool headroom."""
        light = min(self.requirements.payloads_kg)
        need = 0.0
        for s, i in ((s, i) for s in self.all_samples for i in range(2)):
            pr = np.asarray(load_pressures(p, s.acceleration, s.velocity, light)[i], dtype=float)
            q = p.area_m2 * np.maximum(-s.velocity[i], 0.0)
            drop = np.maximum(pr - self.margins.pressure_reserve_pa, 0.05 * pr)
            need = max(need, float(np.max(q / (self.margins.spool_headroom(self.requirements) * np.sqrt(drop / p.valve_rated_drop_pa)))))
        return 1.2 * need

    def _gains_for_family(self, p: SMSPParams) -> CartesianGains:
        from design.systems.smsp_loops import numeric_coefficients

        target = self.requirements.damping + self.margins.damping_reserve + 0.05
        tau = {a: 0.0 for a in AXES}
        for plant in self.requirements.plants():
            for axis, (_, _, w_h, zeta_h, ratio) in numeric_coefficients(p, plant, self.structure == WITH_FEEDFORWARD).items():
                tau[axis] = max(tau[axis], 2.0 * (target - zeta_h) / (w_h * ratio))
        return CartesianGains(**{a: AxisGains(4.0, 100.0, tau[a]) for a in AXES})


GRID_REFINEMENTS = 2
"""Warm re-solves of ``optimize.smsp.optimize`` (and of the one path, ``SMSPSystem.refined_case``) with the margin grid refined where the exact linear
analysis of the optimum finds a gain or phase margin short: the |S| and |T| rows hold at the
grid's frequencies only, and a peak between two of them can fall short (one default optimum:
9.93 dB against 10 dB at 1.47 Hz).  The analysis costs no simulation, so every caller (the
demo, ``hyde optimize``, the studies) gets it before any certification."""


def margins_short_off_the_grid(problem: SMSPProblem, p: SMSPParams, gains: CartesianGains) -> list[float]:
    """Frequencies [Hz] where the exact linear analysis (``design.systems.smsp_checks.linear_checks``)
    finds a gain or phase margin short and the margin grid is not refined within 1 % yet."""
    from design.systems.smsp_checks import linear_checks  # it simulates too; the solve needs none of it

    refined, out = list(problem.margins.margin_grid_refined_at_hz), []
    for c in linear_checks(p, gains, problem.structure, problem.requirements):
        if not c.passed and ("gain margin" in c.requirement or "phase margin" in c.requirement) \
                and grid_not_refined_near(refined + out, c.frequency_hz):
            out.append(round(float(c.frequency_hz), 4))
    return out


def grid_not_refined_near(refined, frequency_hz: float | None) -> bool:
    """True if the margin grid is not refined within 1 % of frequency_hz yet (and it is a frequency)."""
    if frequency_hz is None or not math.isfinite(frequency_hz) or frequency_hz <= 0:
        return False
    return not any(abs(f / frequency_hz - 1.0) < 0.01 for f in refined)
