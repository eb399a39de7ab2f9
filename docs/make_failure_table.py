"""The motor-failure table of docs/rotors.md: `python docs/make_failure_table.py [layout] [time_s]`.

The paper's Case 3 mission (60 s at most) on the paper's vehicle with the given rotor layout
(default hexa-x), each rotor failing in turn at ``time_s`` (default 2 and 5 s), under each
strategy; a cell is how the flight ended and when.
"""

import dataclasses
import sys

import quadawc
from quadawc.scenario.scenario import MotorFailure

STRATEGIES = ("clip", "paper-static", "dynamic", "px4", "px4-airmode1", "px4-airmode2")


def table(layout: str, time_s: float) -> str:
    base = quadawc.scenarios.paper(3, duration_s=60.0)
    vehicle = dataclasses.replace(base.vehicle, rotor_layout=layout)
    lines = [f"| {layout}, failure at {time_s:g} s | " + " | ".join(f"`{s}`" for s in STRATEGIES) + " |",
             "|---" * (len(STRATEGIES) + 1) + "|"]
    healthy = [quadawc.simulate(dataclasses.replace(base, vehicle=vehicle, strategy=s), log="summary")
               for s in STRATEGIES]
    lines.append("| no failure | " + " | ".join(f"{r.termination.label} {r.duration_s:.1f} s" for r in healthy) + " |")
    for rotor in range(1, vehicle.rotors + 1):
        cells = []
        for strategy in STRATEGIES:
            scenario = dataclasses.replace(base, vehicle=vehicle, strategy=strategy,
                                           motor_failures=(MotorFailure(rotor, time_s),))
            r = quadawc.simulate(scenario, log="summary")
            cells.append(f"{r.termination.label} {r.duration_s:.1f} s")
        lines.append(f"| rotor {rotor} | " + " | ".join(cells) + " |")
    return "\n".join(lines)


if __name__ == "__main__":
    layout = sys.argv[1] if len(sys.argv) > 1 else "hexa-x"
    times = [float(sys.argv[2])] if len(sys.argv) > 2 else [2.0, 5.0]
    for t in times:
        print(table(layout, t), end="\n\n")
