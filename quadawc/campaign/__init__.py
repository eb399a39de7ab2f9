"""Monte Carlo campaigns: ``quadawc sweep`` over any scenario field, resumable, results in Parquet.

A sweep specification (TOML, ``docs/sweep.md``) is a base scenario, fixed changes to it,
axes over any field of the :class:`~quadawc.scenario.scenario.Scenario`, a number of
repeats and optionally a random world; :func:`expand` turns it into one run per flight,
:func:`run_sweep` flies the runs in batches into a results folder, and :func:`read_results`
gives the dataset, one row per run.

* :mod:`.paths` — field paths (``wind[0].magnitude_n``): parsing, reading and setting them in a Scenario;
* :mod:`.spec` — what a campaign is: :class:`SweepSpec`, its axes, world and time series, one :class:`RunSpec`;
* :mod:`.distributions` — the random distributions of an axis, their checks, seeded streams and draws;
* :mod:`.axes` — one ``[[axis]]`` table made into an :class:`Axis`;
* :mod:`.parse` — a sweep TOML file made into a :class:`SweepSpec` (:func:`load_spec`, :func:`spec_from_dict`);
* :mod:`.expand` — a spec expanded into its runs, each with its Scenario built (the determinism rules);
* :mod:`.store` — the results folder: atomic writes, fingerprint, lock, resuming, :func:`read_results`;
* :mod:`.rows` — the row of a run and the Parquet part of a batch;
* :mod:`.cluster` — the Dask cluster: a LocalCluster, or a scheduler probed before connecting;
* :mod:`.execute` — :func:`run_sweep`: batches on this machine or on Dask, progress, Ctrl-C.
"""

from quadawc.campaign.distributions import DISTRIBUTIONS
from quadawc.campaign.execute import DEFAULT_BATCH_SIZE, SweepInterrupted, SweepSummary, run_sweep
from quadawc.campaign.expand import expand
from quadawc.campaign.parse import load_spec, spec_from_dict
from quadawc.campaign.rows import RESULT_COLUMNS
from quadawc.campaign.spec import Axis, RunSpec, SweepError, SweepSpec, TimeSeriesSpec, WorldSpec
from quadawc.campaign.store import arrival_table, read_campaign, read_results

__all__ = [
    "SweepError",
    "SweepInterrupted",
    "Axis",
    "WorldSpec",
    "TimeSeriesSpec",
    "SweepSpec",
    "RunSpec",
    "SweepSummary",
    "load_spec",
    "spec_from_dict",
    "expand",
    "run_sweep",
    "read_results",
    "read_campaign",
    "arrival_table",
    "DISTRIBUTIONS",
    "RESULT_COLUMNS",
    "DEFAULT_BATCH_SIZE",
]
