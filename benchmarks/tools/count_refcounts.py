"""Count Numba's atomic reference-count updates per call site for one flight, under gdb.

Run: ``gdb -batch -x benchmarks/tools/count_refcounts.gdb --args python benchmarks/tools/count_refcounts.py [CASE] [DURATION_S]``

Numba increments and decrements reference counts (``NRT_incref``/``NRT_decref``, each an
atomic instruction) for the arrays that functions with loops take; its pruning removes
most pairs, not all. In a 1 kHz loop a few pairs per step cost as much as the physics.
This driver loads the kernel, writes the addresses of the two runtime functions and of
the kernel to ``refcount_addresses.json`` (current folder), stops at a SIGTRAP for gdb to
set breakpoints, then flies the paper's case CASE (default 2) for DURATION_S (default
0.2 s). The gdb script prints the hottest call sites as offsets from the kernel's entry
(match them with ``objdump -d`` of the object code in the kernel's Numba cache file) and
the totals; divide by the steps printed.
"""

import json
import os
import signal
import sys

from numba.core.runtime import rtsys

import quadawc
from quadawc.sim import kernel as simulator
from quadawc.scenario.paper import paper

case = int(sys.argv[1]) if len(sys.argv) > 1 else 2
duration = float(sys.argv[2]) if len(sys.argv) > 2 else 0.2
scenario = paper(case, duration_s=duration)
quadawc.simulate(scenario, log="summary")  # load the compiled kernel
base = None
compiled = getattr(simulator.run_kernel, "overloads", None) and simulator.run_kernel or simulator.fly_steps
for cres in compiled.overloads.values():
    base = cres.library.get_pointer_to_function(cres.fndesc.llvm_func_name)
with open("refcount_addresses.json", "w") as f:
    json.dump({"incref": rtsys.library.get_pointer_to_function("NRT_incref"),
               "decref": rtsys.library.get_pointer_to_function("NRT_decref"), "base": base}, f)
os.kill(os.getpid(), signal.SIGTRAP)
result = quadawc.simulate(scenario, log="summary")
print("steps", round(result.duration_s / result.scenario.simulation.control_step_s) + 1)
