import dataclasses
import math
import json
import os
import subprocess
import sys

import numpy as np
import pytest

import quadawc
from quadawc import ConstantWind, Scenario, Simulation, Sphere, Termination, simulate
from quadawc.scenario.paper import paper


@pytest.fixture(scope="module")
def paper_results():
    return {case: simulate(paper(case, duration_s=60.0)) for case in (1, 2, 3)}


def test_a_vertical_hop_never_tilts_and_ends_in_hover_at_the_papers_speed():
    # 0.5 m straight up (k down) in free air: the command is along b3 only, so no torque
    # arises, and once there the propellers hold m g / 4: sqrt(1.01 * 9.81 / (4 * 7.5e-6))
    # = 574.69 rad/s, the paper's hover speed.
    hop = Scenario(start_m=(0, 0, -2), destination_m=(0, 0, -2.5),
                   simulation=Simulation(duration_s=8.0, goal_tolerance_m=1e-12))
    r = simulate(hop, log="full")
    assert r.termination is Termination.TIMED_OUT  # a goal of 1e-12 m is never met: it flies the whole 8 s
    for angle in ("phi", "theta", "psi", "omega1", "omega2", "omega3", "x", "y", "U", "V"):
        assert np.all(r.column(angle) == 0.0), angle
    z = r.column("z")
    assert z.min() > -2.5 - 0.05 and abs(z[-1] + 2.5) < 1e-3  # it rises 0.5 m, overshooting < 5 cm, and settles
    speeds = r.columns_of("w1", "w2", "w3", "w4")
    assert np.all(speeds == speeds[:, :1])  # four equal propellers at every step
    assert speeds[:, 0].max() > 600.0  # it climbs with more than hover thrust
    assert speeds[-1, 0] == pytest.approx(np.sqrt(1.01 * 9.81 / (4 * 7.5e-6)), abs=0.05)
    assert speeds[-1, 0] == pytest.approx(574.69, abs=0.06)


def test_reaches_a_destination_in_free_space():
    scenario = Scenario(start_m=(0, 0, -2), destination_m=(3, 1, -2.5), strategy="clip",
                        simulation=Simulation(duration_s=15.0))
    r = simulate(scenario)
    assert r.termination is Termination.REACHED
    assert r.final_distance_m <= 0.05
    straight = np.linalg.norm(np.subtract((3, 1, -2.5), (0, 0, -2)))
    assert straight <= r.path_length_m < 1.2 * straight


def test_every_termination_reason():
    base = Scenario(start_m=(0, 0, 0), destination_m=(5, 0, 0), strategy="clip", simulation=Simulation(duration_s=0.5))
    assert simulate(base).termination is Termination.TIMED_OUT
    # A wall straight ahead with no repulsion: collided.
    blind = dataclasses.replace(base, obstacles=(Sphere((2.0, 0, 0), 0.5),),
                                guidance=dataclasses.replace(base.guidance, max_potential_m_s=1e-9),
                                simulation=Simulation(duration_s=10.0))
    r = simulate(blind)
    assert r.termination is Termination.COLLIDED
    assert r.column("clearance")[-1] <= 0.0
    # A sideways force far beyond the propellers' authority tips the vehicle over.
    storm = dataclasses.replace(base, wind=(ConstantWind((0.0, 40.0, 0.0)),), simulation=Simulation(duration_s=5.0))
    assert simulate(storm).termination is Termination.TIPPED_OVER
    # A force that overflows the state: diverged, and the result still holds what came before.
    blowup = dataclasses.replace(base, wind=(ConstantWind((0.0, 0.0, 1e308)),), saturation=False,
                                 simulation=Simulation(duration_s=5.0))
    r = simulate(blowup)
    assert r.termination is Termination.DIVERGED
    assert len(r.time) >= 2 and np.isfinite(r.columns_of(*quadawc.COLUMNS[1:13])[0]).all()


def test_paper_case_1_commands_beyond_the_limit_and_2_3_deliver_within(paper_results):
    assert paper_results[1].max_commanded_propeller_speed_rad_s > 630.0
    for case in (2, 3):
        assert paper_results[case].max_delivered_propeller_speed_rad_s <= 630.0 + 1e-9
        assert paper_results[case].max_commanded_propeller_speed_rad_s > 630.0


def test_paper_cases_1_and_2_arrive(paper_results):
    r1, r2 = paper_results[1], paper_results[2]
    assert r1.termination is Termination.REACHED and r1.duration_s <= 15.0
    assert r2.termination is Termination.REACHED
    assert r1.path_length_m < r2.path_length_m
    assert r1.final_distance_m <= 0.05 and r2.final_distance_m <= 0.05


def test_awc_loop_residual_is_logged_and_tiny(paper_results):
    r3 = paper_results[3]
    residual = r3.column("awc_residual")
    assert np.all(np.isfinite(residual))
    assert residual.max() < 1e-9
    assert np.abs(r3.columns_of("T_A", "tau_A1", "tau_A2", "tau_A3")).max() > 0  # it did act
    assert np.all(paper_results[2].columns_of("T_A", "tau_A1") == 0.0)


@pytest.mark.parametrize("case", [1, 2, 3])
def test_halving_the_steps_changes_path_length_by_under_half_a_percent(paper_results, case):
    base = paper(case, duration_s=60.0)
    fine = dataclasses.replace(base, simulation=dataclasses.replace(base.simulation, control_rate_hz=2000.0))
    reference = paper_results[case].path_length_m
    assert abs(simulate(fine).path_length_m - reference) < 0.005 * reference


def test_result_table_round_trips(tmp_path, paper_results):
    r = paper_results[1]
    frame = r.to_dataframe()
    assert list(frame.columns) == list(quadawc.COLUMNS)
    assert len(frame) == len(r.time)
    import pandas as pd

    r.save(tmp_path / "a.parquet")
    r.save(tmp_path / "a.csv")
    pd.testing.assert_frame_equal(pd.read_parquet(tmp_path / "a.parquet"), frame)
    np.testing.assert_allclose(pd.read_csv(tmp_path / "a.csv").to_numpy(), frame.to_numpy(), rtol=1e-12)
    with pytest.raises(ValueError, match="csv or .parquet"):
        r.save(tmp_path / "a.txt")


def test_log_every_keeps_every_kth_sample():
    s = paper(1, duration_s=1.0)
    full = simulate(s)
    sparse = simulate(dataclasses.replace(s, simulation=dataclasses.replace(s.simulation, log_every=10)))
    np.testing.assert_array_equal(sparse.data[:-1], full.data[:-1:10][: len(sparse.data) - 1])
    assert sparse.path_length_m == full.path_length_m


PURE_PYTHON = """
import json, sys, numpy as np
import quadawc
from quadawc.scenario.paper import paper
out = {}
for case in (1, 2, 3):
    r = quadawc.simulate(paper(case, duration_s=0.25))
    out[case] = r.data.tolist()
batch = quadawc.simulate_batch([paper(case, duration_s=0.25) for case in (1, 2, 3)], log="full")
out["batch"] = [r.data.tolist() for r in batch]
json.dump(out, sys.stdout)
"""


def test_pure_python_execution_agrees_with_the_compiled_kernel():
    env = dict(os.environ, NUMBA_DISABLE_JIT="1")
    proc = subprocess.run([sys.executable, "-c", PURE_PYTHON], env=env, capture_output=True, text=True, timeout=600)
    assert proc.returncode == 0, proc.stderr
    pure = json.loads(proc.stdout)
    for case in (1, 2, 3):
        compiled = simulate(paper(case, duration_s=0.25)).data
        np.testing.assert_allclose(np.array(pure[str(case)]), compiled, rtol=1e-9, atol=1e-9)
        np.testing.assert_allclose(np.array(pure["batch"][case - 1]), compiled, rtol=1e-9, atol=1e-9)


def test_a_vehicle_that_cannot_lift_falls_onto_the_ground_and_collides():
    # Propellers limited to 400 rad/s lift 4 k w^2 = 4.8 N < m g = 9.9 N: from rest, the
    # vehicle falls with at least (m g - 4.8 N) / m = 5.06 m/s^2 and reaches the ground 1.8 m
    # below its sphere (z = 2, ground at 4, radius 0.2) within sqrt(2 * 1.8 / 5.06) = 0.84 s.
    vehicle = quadawc.Vehicle(max_propeller_speed_rad_s=400.0)
    base = Scenario(vehicle=vehicle, start_m=(0, 0, 2), destination_m=(0, 0, 1),
                    simulation=Simulation(duration_s=5.0))
    grounded = simulate(dataclasses.replace(base, ground_z_m=4.0), log="full")
    assert grounded.termination is Termination.COLLIDED
    assert 0.5 < grounded.duration_s < 0.85
    z = grounded.column("z")
    assert z[-1] + 0.2 == pytest.approx(4.0, abs=0.02)  # the sphere touches the ground
    # The logged clearance is the ground's (the nearest solid here), and at the start 1.8 m.
    np.testing.assert_allclose(grounded.column("clearance"), 4.0 - z - 0.2, rtol=0, atol=1e-12)
    # Without a ground the same vehicle falls through until the flight times out.
    free = simulate(base, log="summary")
    assert free.termination is Termination.TIMED_OUT
    assert free.metrics["min_clearance_m"] == math.inf


def test_the_start_must_be_above_the_ground():
    with pytest.raises(ValueError, match=r"start_m: z = 3.9 m is not above the ground at ground_z_m = 4.0 m"):
        Scenario(start_m=(0, 0, 3.9), destination_m=(1, 0, 2), ground_z_m=4.0)
    with pytest.raises(ValueError, match="ground_z_m: "):
        Scenario(ground_z_m=float("nan"))


def test_a_log_step_beyond_the_flight_keeps_the_first_and_last_rows():
    # A 0.25 s flight at 500 Hz has 125 steps: k = 1000 and k = 10**30 log step 0 and the last.
    short = paper(1, duration_s=0.25)
    huge = simulate(short, log=10**30)
    beyond = simulate(short, log=1000)
    assert huge.data.shape[0] == beyond.data.shape[0] == 2
    np.testing.assert_array_equal(huge.data, beyond.data)
    assert huge.time[0] == 0.0 and huge.time[-1] == pytest.approx(huge.duration_s)
