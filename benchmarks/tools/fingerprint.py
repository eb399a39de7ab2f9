"""Bit-for-bit fingerprints of a set of flights: one SHA-256 of each flight's full time series and metrics.

Run: ``python benchmarks/tools/fingerprint.py [--out FILE]`` in each tree (``PYTHONPATH=TREE
python -P ...`` for a copy) and compare the two outputs: a change meant to leave the
results unchanged must give the same digests. The 25 flights: the paper's four (Cases 1,
2, 3 under both readings, 60 s as ``quadawc paper`` flies them); on Case 3, every strategy
of :data:`quadawc.strategies.STRATEGIES`, the AWC's other loops (delayed, open) under both
readings, five strategies on a vehicle with motor lag and a rate limit, two substeps and
Dryden turbulence; Case 2 above a ground plane.
"""

from __future__ import annotations

import argparse
import dataclasses
import hashlib
import json
import numpy as np

import quadawc
from quadawc.strategies import STRATEGIES


def flights() -> dict:
    paper = quadawc.scenarios.paper
    out = {f"case {c}": paper(c, duration_s=60.0) for c in (1, 2, 3)}
    case3 = paper(3)
    out["case 3 propeller"] = dataclasses.replace(paper(3, duration_s=60.0), awc_deadzone="propeller")
    for name in STRATEGIES:
        out[f"case 3 {name}"] = dataclasses.replace(case3, strategy=name)
    for loop in ("delayed", "open"):
        for deadzone in ("box", "propeller"):
            out[f"case 3 {deadzone} {loop}"] = dataclasses.replace(case3, awc_loop=loop, awc_deadzone=deadzone)
    slow = dataclasses.replace(case3.vehicle, motor_time_constant_s=0.02, max_propeller_acceleration_rad_s2=3.0e4)
    for name in ("clip", "paper-static-rate", "dynamic", "px4", "betaflight"):
        out[f"lagging {name}"] = dataclasses.replace(case3, vehicle=slow, strategy=name)
    out["two substeps"] = dataclasses.replace(
        case3, simulation=dataclasses.replace(case3.simulation, integration_substeps=2))
    from quadawc.model.wind import DrydenTurbulence

    out["dryden"] = dataclasses.replace(case3, wind=case3.wind + (DrydenTurbulence(altitude_m=3.0,
                                                                                   wind_speed_20ft_m_s=8.0),))
    out["ground"] = dataclasses.replace(paper(2), ground_z_m=3.5)
    return out


def digest(result) -> str:
    h = hashlib.sha256(np.ascontiguousarray(result.data).tobytes())
    h.update(repr((result.termination, result.duration_s, result.path_length_m,
                   sorted((k, repr(v)) for k, v in result.metrics.items()))).encode())
    return h.hexdigest()[:16]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out")
    args = parser.parse_args()
    digests = {}
    for name, scenario in flights().items():
        result = quadawc.simulate(scenario, log="full")
        digests[name] = [digest(result), repr(result.path_length_m)]
    text = json.dumps(digests, indent=1)
    if args.out:
        with open(args.out, "w") as f:
            f.write(text + "\n")
    print(text)


if __name__ == "__main__":
    main()
