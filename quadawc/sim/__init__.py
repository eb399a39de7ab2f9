"""The closed loop and its entry points.

* :mod:`.kernel` — the compiled closed loop of one flight, and what it logs (:class:`~.kernel.Result`);
* :mod:`.runner` — :func:`~.runner.simulate` and :func:`~.runner.simulate_batch`;
* :mod:`.warmup` — splits a cold compile between two processes.
"""
