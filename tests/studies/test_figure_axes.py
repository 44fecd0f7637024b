"""Figures read at a glance: plain tick labels, a flat front drawn flat, units on the labels."""
import math

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pytest  # noqa: E402

from studies import pareto_plots, plots  # noqa: E402
from studies.axes import RESOLUTION, engineering_axis, unit_of, with_unit  # noqa: E402

FLAT_KW = [30.26973, 30.269735, 30.26975]  # pump power of a quick smsp-pareto run: a flat front


@pytest.fixture
def figure():
    fig, ax = plt.subplots()
    yield fig, ax
    plt.close(fig)


def _tick_texts(axis):
    return [t.get_text() for t in axis.get_ticklabels() if t.get_text()]


def _number(text: str) -> float:
    return float(text.replace("\u2212", "-"))


def test_matplotlib_alone_draws_the_flat_front_with_an_offset(figure):
    """The case the helper exists for (if matplotlib stops doing this, the helper is moot, not wrong)."""
    fig, ax = figure
    ax.plot([114.0, 48.0, 32.0], FLAT_KW, "o-")
    fig.canvas.draw()
    assert ax.yaxis.get_offset_text().get_text() != ""
    assert np.ptp(ax.get_ylim()) < 1e-3


def test_flat_front_is_drawn_flat_without_offset(figure):
    fig, ax = figure
    ax.plot([114.0, 48.0, 32.0], FLAT_KW, "o-")
    limits = engineering_axis(ax, "y", label="installed pump power [kW]")
    fig.canvas.draw()
    assert ax.yaxis.get_offset_text().get_text() == ""
    lo, hi = ax.get_ylim()
    assert (lo, hi) == pytest.approx(limits)
    assert hi - lo >= RESOLUTION["kW"] - 1e-12  # at least the 1 kW an engineer reads off a pump power axis
    assert 0.5 * (lo + hi) == pytest.approx(0.5 * (FLAT_KW[0] + FLAT_KW[-1]))  # widened symmetrically
    texts = _tick_texts(ax.yaxis)
    assert texts and not any("e" in t.lower() for t in texts)
    assert all(29.0 < _number(t) < 31.5 for t in texts)  # plain values in kW, no multiplier
    assert ax.get_ylabel() == "installed pump power [kW]"


def test_caller_minimum_span_and_values(figure):
    fig, ax = figure
    ax.plot([0.0, 1.0], [5.0, 5.0])
    engineering_axis(ax, "y", label="supply pressure", unit="MPa", values=[5.0, 5.02], min_span=2.0)
    lo, hi = ax.get_ylim()
    assert hi - lo == pytest.approx(2.0)
    assert lo < 5.0 and hi > 5.02
    assert ax.get_ylabel() == "supply pressure [MPa]"


def test_relative_span_without_a_unit(figure):
    fig, ax = figure
    ax.plot([0.0, 1.0], [1000.0, 1000.5])
    engineering_axis(ax, "y", label="sea state")
    fig.canvas.draw()
    assert np.ptp(ax.get_ylim()) == pytest.approx(0.01 * 1000.5, rel=1e-3)
    assert ax.yaxis.get_offset_text().get_text() == ""


def test_normal_data_keep_their_own_limits(figure):
    fig, ax = figure
    ax.plot([114.0, 48.0, 24.0, 8.0], [62.0, 66.5, 71.0, 90.3], "o-")
    before_x, before_y = ax.get_xlim(), ax.get_ylim()
    assert engineering_axis(ax, "y", label="installed pump power [kW]") == before_y
    assert engineering_axis(ax, "x", label="accumulator volume allowed [L]") == before_x
    fig.canvas.draw()
    assert ax.get_ylim() == before_y and ax.get_xlim() == before_x
    assert ax.get_autoscaley_on()  # not even fixed: later artists may still extend it
    assert ax.yaxis.get_offset_text().get_text() == ""


def test_large_values_are_plain_not_scientific(figure):
    fig, ax = figure
    ax.plot([0.0, 1.0], [1.0e6, 3.0e6])
    engineering_axis(ax, "y", label="energy [J]")
    fig.canvas.draw()
    assert ax.yaxis.get_offset_text().get_text() == ""
    assert all(_number(t.replace(",", "")) >= 0.0 for t in _tick_texts(ax.yaxis))
    assert any(_number(t) >= 1.0e6 for t in _tick_texts(ax.yaxis))


def test_explicit_limits_wider_than_the_span_are_kept(figure):
    fig, ax = figure
    ax.plot([0.0, 1.0], [13.8, 13.8])
    ax.set_ylim(-25.6, 25.6)
    engineering_axis(ax, "y", label="heave error [mm]")
    assert ax.get_ylim() == (-25.6, 25.6)


def test_inverted_axis_stays_inverted(figure):
    fig, ax = figure
    ax.plot([0.0, 1.0], FLAT_KW[:2])
    ax.invert_yaxis()
    engineering_axis(ax, "y", label="pump power [kW]")
    lo, hi = ax.get_ylim()
    assert lo > hi and lo - hi == pytest.approx(1.0)


def test_log_and_categorical_axes_get_the_label_only(figure):
    fig, ax = figure
    ax.bar([0, 1], [30.26973, 30.26975])
    ax.set_xticks([0, 1], ["paper", "hyde"])
    ax.set_yscale("log")
    before = ax.get_xlim(), ax.get_ylim()
    formatters = type(ax.xaxis.get_major_formatter()), type(ax.yaxis.get_major_formatter())
    engineering_axis(ax, "x", label="design")
    engineering_axis(ax, "y", label="installed pump power [kW] (log scale)")
    assert (ax.get_xlim(), ax.get_ylim()) == before
    assert (type(ax.xaxis.get_major_formatter()), type(ax.yaxis.get_major_formatter())) == formatters
    assert ax.get_ylabel() == "installed pump power [kW] (log scale)"


def test_units_on_labels():
    assert unit_of("installed pump power [kW] (log scale)") == "kW"
    assert unit_of("hydraulic energy drawn [kWh per h]") == "kWh per h"
    assert unit_of("sea state") is None
    assert with_unit("pump power", "kW") == "pump power [kW]"
    assert with_unit("pump power [kW]", "kW") == "pump power [kW]"
    assert with_unit("sea state", None) == "sea state"
    with pytest.raises(ValueError, match="which = 'z'"):
        engineering_axis(None, "z")


def _captured(monkeypatch):
    """The figures the studies close (their axes stay readable after plt.close)."""
    figures = []
    close = plt.close
    monkeypatch.setattr(plt, "close", lambda fig=None: (figures.append(fig), close(fig)))
    return figures


def _plain(fig):
    """No axis of ``fig`` draws an offset or a multiplier."""
    fig.canvas.draw()
    for ax in fig.axes:
        for axis, label in ((ax.xaxis, ax.get_xlabel()), (ax.yaxis, ax.get_ylabel())):
            assert axis.get_offset_text().get_text() == "", (ax.get_title(), label)


def test_pareto_front_figure_draws_a_flat_front_flat(monkeypatch, tmp_path):
    from studies.smsp_pareto import FRONTS

    front = FRONTS[0]  # installed pump power [kW] against accumulator volume allowed [L]
    rows = [{"x": x, "y": y, "point": "on front", "slope": 0.0} for x, y in zip((114.0, 48.0), FLAT_KW[::2])]
    figures = _captured(monkeypatch)
    pareto_plots.front_figure(front, rows, tmp_path / "front")
    assert (tmp_path / "front.png").exists()
    (fig,) = figures
    ax = fig.axes[0]
    fig.canvas.draw()
    assert ax.yaxis.get_offset_text().get_text() == ""
    assert ax.xaxis.get_offset_text().get_text() == ""
    assert np.ptp(ax.get_ylim()) >= 1.0 - 1e-12
    assert ax.get_ylabel() == front.objective_label and ax.get_xlabel() == front.epsilon_label
    assert ax.get_xlim()[0] < 48.0 and ax.get_xlim()[1] > 114.0  # the volume axis keeps its own span


class _Trace:
    """What tracking_figure reads of a Trace: an accumulator holding the supply pressure to 0.2 kPa."""

    def __init__(self):
        self.t_s = np.linspace(0.0, 60.0, 601)
        self.heave_ref_m = 0.8 * np.sin(0.5 * self.t_s)
        self.heave_error_m = 2e-3 * np.sin(0.5 * self.t_s + 0.3)
        self.pitch_error_rad = 1e-4 * np.cos(0.5 * self.t_s)
        self.supply_pressure_pa = 13.8e6 + 200.0 * np.sin(0.1 * self.t_s)


def test_tracking_figure_plain_axes(monkeypatch, tmp_path):
    figures = _captured(monkeypatch)
    plots.tracking_figure({"hyde": _Trace()}, 6.4e-3, math.radians(0.1), tmp_path / "tracking.png")
    assert (tmp_path / "tracking.png").exists()
    (fig,) = figures
    fig.canvas.draw()
    heave, heave_err, pitch_err, pressure = fig.axes
    assert [ax.get_ylabel() for ax in fig.axes] == ["heave [m]", "heave error [mm]", "pitch error [deg]",
                                                   "supply pressure [MPa]"]
    assert pressure.get_xlabel() == "time [s]"
    assert all(ax.yaxis.get_offset_text().get_text() == "" for ax in fig.axes)
    assert np.ptp(pressure.get_ylim()) >= 0.01 * 13.8  # 0.2 kPa of ripple is drawn as the flat line it is
    assert heave_err.get_ylim() == pytest.approx((-25.6, 25.6))  # the 4 x tolerance window stays


def test_batch_figure(monkeypatch, tmp_path):
    from studies.smsp_batch import SHIPS, batch_figure

    rows = [{"time_scale": ts, "ship": ship, "sea_state": 5, "outcome": "verified", "pump_power_kw": 30.26973}
            for ts in (1.0, 0.5) for ship in SHIPS]
    rows.append({"time_scale": 1.0, "ship": SHIPS[0], "sea_state": 6, "outcome": "cannot be met", "pump_power_kw": None})
    figures = _captured(monkeypatch)
    batch_figure(rows, tmp_path / "batch")
    (fig,) = figures
    _plain(fig)
    assert fig.axes[0].get_ylabel() == "installed pump power of the verified optimum [kW]"
    assert all(ax.get_xlabel() == "sea state" for ax in fig.axes)


def test_designs_figure(monkeypatch, tmp_path):
    from studies.smsp_design import designs_figure

    paper = {"pump_power_kw": 90.0, "accumulator_volume_l": 114.0, "verified": False}
    best = {"pump_power_kw": 30.26973, "accumulator_volume_l": 114.0, "verified": True}
    figures = _captured(monkeypatch)
    designs_figure(paper, best, dict(best, pump_power_kw=30.26975), [], tmp_path / "designs")
    (fig,) = figures
    _plain(fig)
    assert [ax.get_ylabel() for ax in fig.axes] == ["installed pump power [kW]", "accumulator volume [L]"]


def test_cabin_figures_read_flat_fronts_flat(monkeypatch, tmp_path):
    from studies import cabin_study

    damping = {f"damping_{f:g}_hz": d for f, d in zip(cabin_study.FREQUENCIES_HZ, (0.7, 0.56, 0.3, 0.1))}
    designs = [{"design": "thesis", "verified": True, **damping,
                "trace": {"t_s": [0.0, 1.0, 2.0], "lower_roll_rate_rad_s": [0.0, 0.1, 0.0],
                          "upper_roll_rate_rad_s": [0.0, 0.05, 0.0]}}]
    flow = [{"point": "on front", "x": 0.5393553794531907, "y": 76.29426442785764},
            {"point": "on front", "x": 0.6029237428300429, "y": 76.29426442785766}]
    delay = [{"compensator": "none", "point": "on front", "x": 80.0, "y": 0.55},
             {"compensator": "feedforward", "point": "on front", "x": 80.0, "y": 0.6}]
    figures = _captured(monkeypatch)
    cabin_study.figures(tmp_path, [], designs, flow, delay)
    assert len(figures) == 4
    for fig in figures:
        _plain(fig)
    flow_ax = figures[1].axes[0]
    assert flow_ax.get_ylabel() == "valve rated flow [L/min]"
    assert np.ptp(flow_ax.get_ylim()) >= 1.0 - 1e-12  # 1e-14 L/min apart: one flow, drawn flat
    assert [round(v) for v in figures[0].axes[0].get_xlim()] == [0, 2]  # a spread axis keeps its own limits


def test_flexjoint_figures(monkeypatch, tmp_path):
    from design.systems.flexjoint_system import Duty, Requirements
    from studies import flexjoint_study

    figures = _captured(monkeypatch)
    flexjoint_study.bode_figure({}, Requirements(), tmp_path / "bode")
    flexjoint_study.traces_figure({}, Duty(), 1.3e5, tmp_path / "traces")
    bode, traces = figures
    for fig in figures:
        _plain(fig)
    assert bode.axes[1].get_xscale() == "log" and bode.axes[1].get_xlabel() == "frequency [Hz]"
    assert bode.axes[0].get_ylim() == (-15.0, 10.0)  # the figure's own window stays
    assert traces.axes[-1].get_xlabel() == "time [s]"
    assert [ax.get_ylabel() for ax in traces.axes] == [f"{f:g} Hz [V]" for f in flexjoint_study.TABLE_5_1_FREQUENCIES_HZ]
