"""quadawc compare (quadawc.analysis.compare): entries, the gust sweep's bisection, the tables."""

import dataclasses
from types import SimpleNamespace

import pytest

from quadawc import simulate
from quadawc.analysis import compare
from quadawc.analysis.compare import (DEFAULT_ENTRIES, _with_strategy, compare_strategies, format_layout_gusts, gust_sweep,
                             largest_gust)
from quadawc.design import saturation_designed_gains
from quadawc.scenario.paper import paper


def test_an_entry_names_a_strategy_and_the_awcs_reading():
    base = paper(3)
    s = _with_strategy(base, "paper-static:propeller:delayed")
    assert (s.strategy, s.awc_deadzone, s.awc_loop, s.gains) == ("paper-static", "propeller", "delayed", base.gains)
    designed = _with_strategy(base, "paper-static:propeller:designed")
    assert designed.gains == saturation_designed_gains(deadzone="propeller")[0]
    assert _with_strategy(paper(1), "clip").saturation is True
    with pytest.raises(ValueError, match="strategy 'paper-static:late': unknown option 'late'"):
        _with_strategy(base, "paper-static:late")
    with pytest.raises(ValueError, match="strategy: expected one of clip"):
        _with_strategy(base, "airmode:box")
    assert {"paper-static:box", "paper-static:propeller:designed", "clip", "px4"} <= set(DEFAULT_ENTRIES)


def test_an_entry_names_the_controller():
    base = paper(3)
    cascade = _with_strategy(base, "px4:px4-cascade")
    assert (cascade.strategy, cascade.controller, cascade.controller_options.saturation_freeze) == ("px4", "px4", True)
    free = _with_strategy(base, "px4:no-freeze:px4-cascade")
    assert free.controller == "px4"
    assert (free.controller_options.saturation_freeze, free.controller_options.velocity_anti_windup) == (False, False)
    assert _with_strategy(cascade, "paper-static:paper-controller").controller == "paper"
    assert _with_strategy(cascade, "px4").controller == "px4"  # without an option: the scenario's own
    assert {"paper-static", "px4", "px4:px4-cascade", "px4:px4-cascade:no-freeze"} <= set(DEFAULT_ENTRIES)


def test_compared_flights_are_the_flights_of_simulate():
    base = paper(3, duration_s=2.0)
    results = compare_strategies(base, ["clip", "paper-static:propeller"])
    for entry, result in results.items():
        alone = simulate(_with_strategy(base, entry), log="full")
        assert result.path_length_m == alone.path_length_m and result.termination is alone.termination


def test_the_bisection_finds_a_known_threshold(monkeypatch):
    # A stand-in for the simulator whose flights arrive exactly below 2.345 N (clip) and 7.1 N (px4).
    thresholds = {"clip": 2.345, "px4": 7.1}

    def fly(scenarios, log):
        return [SimpleNamespace(reached=s.wind[0].magnitude_n < thresholds[s.strategy], path_length_m=1.0,
                                duration_s=1.0, termination=SimpleNamespace(label="reached"))
                for s in scenarios]

    monkeypatch.setattr(compare, "simulate_batch", fly)
    base = paper(3)
    sweep = gust_sweep(base, ["clip", "px4"], [0.0, 1.0, 2.0, 3.0, 4.0])
    largest = largest_gust(base, ["clip", "px4"], sweep, tolerance_n=0.01)
    assert 2.345 - 0.01 <= largest["clip"] < 2.345
    assert largest["px4"] == 4.0  # every magnitude of the sweep arrived: the largest swept
    assert any(r.get("refined") for r in sweep)


def test_the_layout_table_puts_layouts_in_columns():
    tables = {"default": {"strategies": {"clip": {"largest_gust_survived_n": 3.84},
                                         "px4": {"largest_gust_survived_n": None}}},
              "wall": {"strategies": {"clip": {"largest_gust_survived_n": 6.72}}}}
    assert format_layout_gusts(tables).splitlines() == [
        "| strategy | default | wall |", "|---|---|---|", "| clip | 3.84 | 6.72 |", "| px4 | - | - |"]
