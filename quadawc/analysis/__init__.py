"""Results made into tables: the paper's Table 1, strategy comparisons and campaign reports.

* :mod:`.reproduce` — the paper's three cases and Table 1;
* :mod:`.compare` — strategies side by side, gust sweeps, the largest gust survived;
* :mod:`.report` — a campaign's results folder made into tables and figures.
"""
