import dataclasses

import numpy as np
import pytest

import quadawc
from quadawc import ConstantWind, RectangularGust, Sphere, Termination, simulate, simulate_batch
from quadawc.scenario.paper import paper


def varied_scenarios():
    base = paper(3, duration_s=4.0)
    r = dataclasses.replace
    return [
        base,
        paper(1, duration_s=3.0),
        paper(2, duration_s=5.0, layout="wall"),
        r(base, strategy="clip", wind=(RectangularGust(3.0, (1.0, 0.5, 0.0), 0.5, 1.5),)),
        r(base, vehicle=r(base.vehicle, mass_kg=1.2), gains=r(base.gains, k_a=(1.0, 1.0, 1.0), k_A=7.0)),
        r(paper(2, duration_s=3.0), start_m=(0.0, 0.0, 2.0), destination_m=(1.0, 1.0, 2.0), obstacles=()),
        r(paper(2, duration_s=3.0, layout="staggered"), sensor=r(base.sensor, range_noise_std_m=0.05, seed=3)),
        # Diverges: a force that overflows the state.
        r(paper(1, duration_s=3.0), wind=(ConstantWind((0.0, 0.0, 1e308)),)),
        # Collides: blind guidance towards a sphere.
        r(paper(2, duration_s=6.0), obstacles=(Sphere((1.0, 1.5, 2.6), 0.4),),
          guidance=r(base.guidance, max_potential_m_s=1e-9)),
        r(base, simulation=r(base.simulation, duration_s=0.5, control_rate_hz=500.0, integration_substeps=2)),
    ]


@pytest.fixture(scope="module")
def scenarios():
    return varied_scenarios()


@pytest.mark.parametrize("log", ["full", 7])
def test_batch_equals_the_loop_of_single_runs(scenarios, log):
    batch = simulate_batch(scenarios, log=log, chunk_size=4)
    assert [r.scenario for r in batch] == scenarios
    terminations = {r.termination for r in batch}
    assert Termination.DIVERGED in terminations and Termination.COLLIDED in terminations
    for scenario, result in zip(scenarios, batch):
        single = simulate(scenario, log=log)
        assert result.termination is single.termination
        assert result.data.shape == single.data.shape
        np.testing.assert_allclose(result.data, single.data, rtol=1e-12, atol=1e-12, equal_nan=True)
        for name in quadawc.METRICS:
            a, b = result.metrics[name], single.metrics[name]
            assert a == b or (np.isnan(a) and np.isnan(b)) or abs(a - b) <= 1e-12 * max(1.0, abs(b)), name


def test_summary_mode_keeps_metrics_only(scenarios):
    summary = simulate_batch(scenarios, log="summary", workers=1)
    full = simulate_batch(scenarios, log="full")
    for s, f in zip(summary, full):
        assert s.data.shape == (0, len(quadawc.COLUMNS))
        assert s.metrics["rows"] == 0
        for name in quadawc.METRICS:
            if name != "rows":
                assert s.metrics[name] == f.metrics[name] or (np.isnan(s.metrics[name]) and np.isnan(f.metrics[name]))
        assert s.termination is f.termination
    # The metrics agree with the logged series they summarise.
    f = full[0]
    assert f.metrics["max_commanded_propeller_speed_rad_s"] == np.nanmax(f.columns_of("w1_cmd", "w2_cmd", "w3_cmd", "w4_cmd"))
    assert f.metrics["final_distance_m"] == f.column("distance_to_goal")[-1]
    assert f.metrics["min_clearance_m"] == np.min(f.column("clearance"))


def test_progress_and_bad_arguments(scenarios):
    calls = []
    simulate_batch(scenarios[:3], chunk_size=2, progress=lambda done, total: calls.append((done, total)))
    assert calls == [(2, 3), (3, 3)]
    with pytest.raises(TypeError, match=r"scenarios\[1\]"):
        simulate_batch([scenarios[0], "not a scenario"])
    with pytest.raises(ValueError, match="log"):
        simulate_batch(scenarios[:1], log="everything")
    with pytest.raises(ValueError, match="workers"):
        simulate_batch(scenarios[:1], workers=0)
    assert simulate_batch([]) == []
