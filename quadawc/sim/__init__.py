"""The closed loop and its entry points.

* :mod:`.layout` — what a flight writes: its time series' columns, its metrics, why it ended;
* :mod:`.stages` — the loop's stages, one compiled function each, in the order a step runs them;
* :mod:`.kernel` — the compiled closed loop of one flight: its workspace, then the stages each step;
* :mod:`.pack` — a scenario as the kernel's arguments, and the size of what it logs;
* :mod:`.result` — :class:`~.result.Result`, the outcome of one flight;
* :mod:`.runner` — :func:`~.runner.simulate` and :func:`~.runner.simulate_batch`;
* :mod:`.warmup` — splits a cold compile between two processes.
"""
