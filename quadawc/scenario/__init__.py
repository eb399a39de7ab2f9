"""What to fly: scenarios, the paper's cases, config files and generated worlds.

* :mod:`.scenario` — :class:`~.scenario.Scenario` and its parts, the one table of the paper's cases;
* :mod:`.paper` — the paper's scenario and obstacle layouts (public as ``quadawc.scenarios``);
* :mod:`.config` — TOML scenario and vehicle files;
* :mod:`.random_worlds` — random forests and rooms.
"""
