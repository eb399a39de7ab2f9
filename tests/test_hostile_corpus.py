"""A generated corpus of hostile input (hypothesis): scenario files, sweep specs, command lines, results folders.

Each case runs the command line in this process, through :func:`quadawc.cli.main`, and must
end with exit status 0 or 2; on status 2, standard error is exactly one line,
``quadawc COMMAND: error: ...``, that names the file (for a file) and the key or option at
fault; never a traceback, never a warning beside the error; within :data:`SECONDS` and
:data:`MEMORY_BYTES`. The corpus derives every case from a fixed seed (``derandomize``), so
that a failure here is the same failure everywhere.

Flights stay short: the generated files start from bases that fly 0.05 s, and the
generated values are either refused or small. Commands whose valid runs are long by design
(``paper``, ``design``) run their checks and stop where the flights or the solver would
begin (:class:`Accepted`); figures of ``run`` and ``compare`` are not drawn (their content
is tested in tests/test_cli.py), those of ``report`` are.
"""

from __future__ import annotations

import contextlib
import copy
import io
import math
import os
import re
import resource
import signal
import time
import tomllib
import tracemalloc
import warnings
from pathlib import Path

import pandas as pd
import pytest
from hypothesis import HealthCheck, event, given, settings, strategies as st

from quadawc.cli import main
from quadawc.scenario.scenario import STRATEGIES

#: The AWC's other readings and loops, beside :data:`STRATEGIES`: every kernel the corpus may fly.
READINGS = ("paper-static:propeller", "paper-static:box:delayed", "paper-static:propeller:open")

ROOT = Path(__file__).resolve().parents[1]
EXAMPLES = ROOT / "examples"

#: The longest one case may take (s), once the kernels are compiled; a valid ``report`` takes 1 to 2 s.
SECONDS = 10.0
#: The most one case may allocate through Python and NumPy (bytes, traced by tracemalloc).
MEMORY_BYTES = 1024**3
#: The most the whole corpus may grow this process's peak resident size (bytes): the kernels of
#: every strategy family and controller compiled by the warm-up take about 1.1 GiB at their
#: peak (Numba and LLVM), so an input that allocated gigabytes would still show.
RESIDENT_GROWTH_BYTES = 3 * 1024**3 // 2

CORPUS = settings(deadline=None, derandomize=True, database=None, print_blob=False,
                  suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large,
                                         HealthCheck.filter_too_much, HealthCheck.large_base_example])
#: Examples per class; QUADAWC_CORPUS_SCALE=10 runs ten times as many (the same first ones, then more).
COUNTS = {name: max(1, round(count * float(os.environ.get("QUADAWC_CORPUS_SCALE", "1")))) for name, count in
          {"scenario": 150, "files": 45, "sweep": 90, "resume": 60, "cli": 140, "report": 12}.items()}


class Accepted(Exception):
    """Raised by a stand-in where a long flight or a solve would begin: every check before it passed."""


# ----------------------------------------------------------------------------- TOML text

class Raw(str):
    """TOML text written as it is: deep nesting, dates."""


def _toml_string(text: str) -> str:
    escaped = []
    for ch in text:
        if ch in '"\\':
            escaped.append("\\" + ch)
        elif ord(ch) < 0x20 or ord(ch) == 0x7F:
            escaped.append(f"\\u{ord(ch):04x}")
        else:
            escaped.append(ch)
    return '"' + "".join(escaped) + '"'


def _toml_key(key: str) -> str:
    return key if re.fullmatch(r"[A-Za-z0-9_-]+", key) else _toml_string(key)


def toml_value(value) -> str:
    """``value`` as a TOML value: arrays and tables inline."""
    if isinstance(value, Raw):
        return str(value)
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, int):
        return str(value)
    if isinstance(value, float):
        return "nan" if math.isnan(value) else ("inf" if value > 0 else "-inf") if math.isinf(value) else repr(value)
    if isinstance(value, str):
        return _toml_string(value)
    if isinstance(value, list):
        return "[" + ", ".join(toml_value(v) for v in value) + "]"
    if isinstance(value, dict):
        return "{" + ", ".join(f"{_toml_key(k)} = {toml_value(v)}" for k, v in value.items()) + "}"
    raise TypeError(value)  # pragma: no cover


def toml_text(document: dict) -> str:
    """A TOML file of ``document``: one line per top-level key."""
    return "".join(f"{_toml_key(k)} = {toml_value(v)}\n" for k, v in document.items())


# ----------------------------------------------------------------------------- hostile values

NUMBERS = st.sampled_from([0, -1, -0.0, 0.5, 1, 3, 1e-300, 5e-324, 1e-9, 1e9, 1e200, 1e308, -1e308, 2**63 - 1,
                           2**63, -(2**63) - 1, 10**30, math.inf, -math.inf, math.nan])
COUNTS_HOSTILE = st.sampled_from([0, -1, 1, 2, 10**7, 10**9, 2**63 - 1, 2**63, 10**30, 1e9, 2.5, math.inf, math.nan,
                                  "3", True])
TEXT = st.text(st.characters(codec="utf-8", exclude_categories=("Cs",)), max_size=12)
STRINGS = st.one_of(st.sampled_from(["", " ", "inf", "nan", "1.0", "sphere", "box", "cylinder", "constant",
                                     "dryden", "paper", "design", "clip", "propeller", "uniform", "choice",
                                     "x" * 300, "\x00", "a\nb", "$\\frac{$", "vehicle.mass_kg", "wind[0]",
                                     "wind[99].magnitude_n", "../../etc/passwd"]), TEXT)
DEEP = st.sampled_from([Raw("[" * 60 + "]" * 60), Raw("[" * 3000 + "]" * 3000), Raw("[" * 100_000 + "]" * 100_000),
                        Raw("{a = " * 200 + "1" + "}" * 200), Raw("{a = " * 5000 + "1" + "}" * 5000)])
DATES = st.sampled_from([Raw("1979-05-27T07:32:00Z"), Raw("1979-05-27"), Raw("07:32:00")])
SCALARS = st.one_of(NUMBERS, STRINGS, st.booleans(), DATES)
VALUES = st.one_of(
    SCALARS,
    st.lists(st.one_of(NUMBERS, st.sampled_from(["a", ""])), max_size=5),
    st.lists(st.lists(NUMBERS, max_size=4), max_size=4),
    st.dictionaries(st.sampled_from(["type", "a", "mass_kg", "radius_m", ""]), SCALARS, max_size=3),
    st.just([1e308] * 3), st.just([math.nan] * 3), st.just(list(range(4000))),
    DEEP,
)
FACTORS = st.sampled_from([-1.0, 0.0, 1e-300, 1e300, 1e3, 1e-3, 1.0 + 1e-12])


def _paths(node, prefix=()):
    """Every path into ``node``: keys of tables, indices of arrays."""
    if isinstance(node, dict):
        for key, value in node.items():
            yield prefix + (key,)
            yield from _paths(value, prefix + (key,))
    elif isinstance(node, list) and not isinstance(node, Raw):
        for index, value in enumerate(node):
            yield prefix + (index,)
            yield from _paths(value, prefix + (index,))


def _tables(node, prefix=()):
    """The paths of the tables in ``node`` (the root is ``()``)."""
    if isinstance(node, dict):
        yield prefix
    for path in _paths(node, prefix):
        value = _at(node, path[len(prefix):])
        if isinstance(value, dict):
            yield path


def _at(node, path):
    for step in path:
        node = node[step]
    return node


def _names(path) -> set[str]:
    return {step for step in path if isinstance(step, str)}


@st.composite
def mutations(draw, base: dict, extra: dict | None = None):
    """``base`` with 1 to 3 hostile changes, and the key names they touch.

    ``extra``: op name -> strategy of ``(path, value)`` pairs, changes that the kind of file
    makes likely to matter (a sweep's ``repeats``, an axis's ``num``).
    """
    document = copy.deepcopy(base)
    touched: set[str] = set()
    ops = ["set", "set", "set", "scale", "delete", "unknown", "empty", "nest"] + list(extra or {}) * 3
    for _ in range(draw(st.integers(1, 3))):
        op = draw(st.sampled_from(ops))
        paths = [p for p in _paths(document) if not isinstance(_at(document, p[:-1]), Raw)]
        if extra and op in extra:
            path, value = draw(extra[op])
            value = copy.deepcopy(value)  # a value of st.just() is one object for every case
            try:
                parent = _at(document, path[:-1])
            except (KeyError, IndexError, TypeError):
                continue
            if isinstance(parent, dict) and isinstance(path[-1], str):
                parent[path[-1]] = value
            elif isinstance(parent, list) and isinstance(path[-1], int) and path[-1] < len(parent):
                parent[path[-1]] = value
            else:
                continue
            touched |= _names(path)
            continue
        if op == "unknown" or op == "empty":
            tables = list(_tables(document))
            where = draw(st.sampled_from(tables))
            table = _at(document, where)
            if op == "unknown":
                key = draw(st.one_of(st.sampled_from(["bogus", "Mass_kg", "type", "", "é", "a.b"]), TEXT))
                if key in table:
                    continue
                table[key] = copy.deepcopy(draw(VALUES))
                touched |= _names(where) | {key}
            elif where:
                _at(document, where[:-1])[where[-1]] = {}
                touched |= _names(where)
            continue
        if not paths:
            continue
        path = draw(st.sampled_from(paths))
        parent = _at(document, path[:-1])
        touched |= _names(path)
        if op == "delete":
            del parent[path[-1]]
        elif op == "scale":
            value = parent[path[-1]]
            if isinstance(value, bool) or not isinstance(value, (int, float)):
                continue
            parent[path[-1]] = value * draw(FACTORS)
        elif op == "nest":
            parent[path[-1]] = draw(DEEP)
        else:
            parent[path[-1]] = copy.deepcopy(draw(VALUES))
    return document, touched


# ----------------------------------------------------------------------------- running the command line

_RESIDENT_AT_START = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024


class TooSlow(AssertionError):
    """A case still running at the alarm: a hang, reported instead of waited for."""


def _interrupt(signum, frame):
    raise TooSlow(f"still running after {4 * SECONDS:g} s")


@contextlib.contextmanager
def _bounded():
    """An alarm at 4 x SECONDS, and an address space of at most 4 x MEMORY_BYTES more than now."""
    previous = signal.signal(signal.SIGALRM, _interrupt)
    soft, hard = resource.getrlimit(resource.RLIMIT_AS)
    size = int(re.search(r"VmSize:\s+(\d+) kB", Path("/proc/self/status").read_text()).group(1)) * 1024
    limit = size + 4 * MEMORY_BYTES
    resource.setrlimit(resource.RLIMIT_AS, (limit if hard == resource.RLIM_INFINITY else min(limit, hard), hard))
    signal.setitimer(signal.ITIMER_REAL, 4 * SECONDS)
    try:
        yield
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGALRM, previous)
        resource.setrlimit(resource.RLIMIT_AS, (soft, hard))


def run_cli(argv: list[str]) -> tuple[int, str, str]:
    """``quadawc ARGV`` in this process: (exit status, stdout, stderr); an :class:`Accepted` stand-in gives 0."""
    out, err = io.StringIO(), io.StringIO()
    tracemalloc.start()
    start = time.perf_counter()
    try:
        with _bounded(), contextlib.redirect_stdout(out), contextlib.redirect_stderr(err), \
                warnings.catch_warnings():
            warnings.simplefilter("always")  # every warning of every case reaches standard error
            try:
                code = main(argv)
            except SystemExit as stop:  # argparse: a malformed command line
                code = stop.code
            except Accepted:
                code = 0
        elapsed = time.perf_counter() - start
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    assert elapsed < SECONDS, f"{argv!r} took {elapsed:.1f} s"
    assert peak < MEMORY_BYTES, f"{argv!r} allocated {peak / 1024**2:.0f} MiB"
    return code, out.getvalue(), err.getvalue()


def _spelled(name: str) -> set[str]:
    """The ways a message may name the key ``name``: as it is, escaped, with spaces, or without its unit."""
    forms = {name, repr(name)[1:-1], name.replace("_", " "), name.replace("-", "_"), re.sub("ies$", "y", name)}
    stem = re.sub(r"_(m|s|n|hz|kg|deg|rad|m_s|m_s2|kg_m2|rad_s|rad_s2|n_s_m)$", "", name)
    return forms | {stem, stem.replace("_", " ")} if len(stem) > 1 else forms


def check(argv: list[str], code, err: str, *, names: set[str] = frozenset(), files: set[str] = frozenset()) -> None:
    """Exit 0 or 2, no traceback; on 2, one line ``quadawc CMD: error: ...`` naming a file or a key if any are given."""
    assert code in (0, 2), (argv, code, err)
    event(f"exit {code}")
    assert "Traceback" not in err, err
    if code != 2:
        return
    lines = err.strip().splitlines()
    assert len(lines) == 1, f"{argv!r}: {len(lines)} lines on standard error:\n{err}"
    line = lines[0]
    assert line.startswith(f"quadawc {argv[0]}: error: "), line
    if files:
        assert any(f in line for f in files), f"{line!r} names none of the files {sorted(files)}"
    if names and "invalid TOML" not in line:  # a file that does not parse is named with the line, not a key
        assert any(form in line for n in names for form in _spelled(n)), f"{line!r} names none of {sorted(names)}"


# ----------------------------------------------------------------------------- fixtures


def _quick_scenario() -> dict:
    document = tomllib.loads((EXAMPLES / "paper.toml").read_text())
    document["simulation"]["duration_s"] = 0.05
    return document


def _shrunk(spec: dict) -> dict:
    """An example sweep spec that flies a few runs of 0.05 s: repeats 1, grids of 2 values."""
    spec = copy.deepcopy(spec)
    spec["repeats"] = 1
    spec.setdefault("set", {})["simulation"] = {"duration_s": 0.05}
    for axis in spec.get("axis", []):
        if "num" in axis:
            axis["num"] = 2
        for key in ("values", "names"):
            if key in axis:
                axis[key] = axis[key][:2]
    return spec


SCENARIO = _quick_scenario()
SWEEPS = [_shrunk(tomllib.loads(p.read_text())) for p in sorted(EXAMPLES.glob("sweep-*.toml"))] + [{
    "name": "corpus", "base": "paper", "case": 3, "seed": 7, "repeats": 2,
    "set": {"simulation": {"duration_s": 0.05}, "gains": {"k_A": 1.5}},
    "axis": [
        {"field": "wind[0].magnitude_n", "start": 0.0, "stop": 2.0, "step": 2.0},
        {"field": "vehicle.mass_kg", "distribution": "uniform", "low": 0.95, "high": 1.05},
        {"field": "gains.k_a", "distribution": "choice", "values": [5.0, 7.0], "weights": [1, 1]},
        {"field": "sensor.range_m", "distribution": "normal", "mean": 5.0, "std": 0.1, "low": 4.0, "high": 6.0},
        {"field": "guidance.desired_speed_m_s", "relative": True, "values": [1.0]},
        {"field": "sensor.seed", "distribution": "randint", "low": 0, "high": 9},
        {"field": "wind[0].direction", "distribution": "direction_3d"},
    ],
    "world": {"generator": "forest", "count": 3, "mode": "add"},
    "timeseries": {"runs": [0], "log_every": 5, "columns": ["time", "x"]},
}, {
    "base": SCENARIO, "seed": 1,
    "axis": [{"field": "world.clutter", "values": [0, 1]}],
    "world": {"generator": "rooms", "rooms": [2, 1], "clutter": 1},
}]


@pytest.fixture(scope="module")
def folder(tmp_path_factory):
    """A folder for the corpus's files, the kernels compiled, and stand-ins for the long work.

    ``run`` and ``compare`` draw no figures; ``paper`` and ``design`` stop where they would
    fly or solve (:class:`Accepted`).
    """
    import quadawc.analysis.compare
    import quadawc.analysis.reproduce
    import quadawc.design
    import quadawc.plots.figures

    def not_drawn(*args, **kwargs):
        return None

    def dry(solver_argument):
        def stand_in(*args, **kwargs):
            solver = kwargs.get("solver", args[solver_argument] if len(args) > solver_argument else None)
            quadawc.design.check_solver(solver or "CLARABEL")
            raise Accepted

        return stand_in

    def no_flight(*args, **kwargs):
        raise Accepted

    root = tmp_path_factory.mktemp("corpus")
    with pytest.MonkeyPatch.context() as patch:
        for name in dir(quadawc.plots.figures):
            if name.startswith("plot_"):
                patch.setattr(quadawc.plots.figures, name, not_drawn)
        patch.setattr(quadawc.analysis.reproduce, "simulate", no_flight)  # the paper's cases, built and checked
        patch.setattr(quadawc.design, "main_design", dry(1))
        patch.setattr(quadawc.design, "saturation_designed_gains", dry(2))
        (root / "scenario.toml").write_text(toml_text(SCENARIO))
        (root / "sweep.toml").write_text(toml_text(SWEEPS[-2]))
        # The kernels compile or load once here, outside the timed cases.
        assert main(["run", str(root / "scenario.toml"), "--out", str(root / "warm-run")]) == 0
        assert main(["sweep", str(root / "sweep.toml"), "--out", str(root / "results"), "--quiet"]) == 0
        assert main(["report", str(root / "results"), "--out", str(root / "warm-report"), "--heatmap",
                     "path_length_m", "final_distance_m"]) == 0
        assert main(["compare", "--scenario", str(root / "scenario.toml"), "--out", str(root / "warm-compare"),
                     "--gust-max", "0", "--strategies", ",".join(STRATEGIES + READINGS)]) == 0
        yield root
    grown = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024 - _RESIDENT_AT_START
    assert grown < RESIDENT_GROWTH_BYTES, f"the corpus grew the peak resident size by {grown / 1024**2:.0f} MiB"


_COUNTER = iter(range(10**9))


def fresh(folder: Path, name: str) -> Path:
    """A new path in ``folder``, one per case."""
    return folder / f"{name}-{next(_COUNTER)}"


# ----------------------------------------------------------------------------- (a) scenario files

MODEL_TABLES = st.fixed_dictionaries(
    {"type": st.sampled_from(["sphere", "box", "cylinder", "constant", "rectangular_gust", "one_minus_cosine",
                              "dryden", "Sphere", "", "cone"])},
    optional={key: st.one_of(NUMBERS, st.lists(NUMBERS, min_size=2, max_size=3), STRINGS) for key in (
        "center_m", "radius_m", "size_m", "z_range_m", "force_n", "magnitude_n", "direction", "start_s", "end_s",
        "duration_s", "sample_rate_hz", "altitude_m", "magnitude_propeller_thrusts", "length_m", "seed")})

SCENARIO_CHANGES = {
    "model": st.tuples(st.sampled_from([("obstacles", 0), ("obstacles", 1), ("wind", 0)]), MODEL_TABLES),
    "section": st.tuples(st.sampled_from([(k,) for k in ("vehicle", "gains", "guidance", "sensor", "simulation",
                                                         "obstacles", "wind", "start_m", "name", "case")]),
                         st.one_of(SCALARS, st.just([]), st.just({}), st.just([{}]), st.just("design"))),
}


@settings(CORPUS, max_examples=COUNTS["scenario"])
@given(case=mutations(SCENARIO, SCENARIO_CHANGES), command=st.sampled_from(["run", "run", "run", "compare",
                                                                            "design"]))
def test_a_hostile_scenario_file_ends_cleanly(folder, case, command):
    document, touched = case
    path = fresh(folder, "scenario") .with_suffix(".toml")
    try:
        path.write_text(toml_text(document))
    except UnicodeEncodeError:  # pragma: no cover - the alphabet excludes surrogates
        return
    out = str(fresh(folder, "out"))
    argv = {"run": ["run", str(path), "--out", out],
            "compare": ["compare", "--scenario", str(path), "--out", out, "--strategies", "clip", "--gust-max", "0"],
            "design": ["design", "--vehicle", str(path)]}[command]
    code, _, err = run_cli(argv)
    check(argv, code, err, names=touched | {"vehicle"} if command == "design" else touched, files={str(path)})


BAD_FILES = ["missing", "directory", "/dev/null", "/dev/zero", "empty", "not utf-8", "binary", "truncated",
             "dangling link"]


def hostile_file(folder: Path, kind: str, good: Path) -> str:
    """A file that is not a TOML file of quadawc's: missing, a folder, a device, empty, garbage."""
    if kind == "good":
        return str(good)
    if kind in ("/dev/null", "/dev/zero"):
        return kind
    path = fresh(folder, kind.replace(" ", "-")).with_suffix(".toml")
    if kind == "directory":
        path.mkdir()
    elif kind == "empty":
        path.write_text("")
    elif kind == "not utf-8":
        path.write_bytes(b"name = \"\xff\xfe\"\n")
    elif kind == "binary":
        path.write_bytes(bytes(range(256)) * 4)
    elif kind == "truncated":
        text = good.read_text()
        path.write_text(text[: len(text) // 2 + 7])
    elif kind == "dangling link":
        path.symlink_to(folder / "nowhere")
    return str(path)


@settings(CORPUS, max_examples=COUNTS["files"])
@given(kind=st.sampled_from(BAD_FILES),
       command=st.sampled_from(["run", "compare", "design", "sweep", "report"]))
def test_a_file_that_is_not_a_toml_file_ends_cleanly(folder, kind, command):
    good = folder / ("sweep.toml" if command == "sweep" else "scenario.toml")
    path = hostile_file(folder, kind, good)
    out = str(fresh(folder, "out"))
    argv = {"run": ["run", path, "--out", out], "compare": ["compare", "--scenario", path, "--out", out],
            "design": ["design", "--vehicle", path], "sweep": ["sweep", path, "--out", out, "--quiet"],
            "report": ["report", path, "--out", out]}[command]
    code, _, err = run_cli(argv)
    assert code == 2
    check(argv, code, err, files={path})


# ----------------------------------------------------------------------------- (b) sweep specs

FIELDS = ["vehicle.mass_kg", "gains.k_A", "gains.k_a", "strategy", "wind[0].magnitude_n", "wind[0].direction",
          "start_m", "obstacles", "obstacles[0].radius_m", "simulation.duration_s", "sensor.rate_hz", "wind",
          "world.count", "vehicle", "nope.x", "wind[7].magnitude_n", "gains.k_a[1]", "start_m[2]", "", "a..b"]
AXIS = st.fixed_dictionaries(
    {"field": st.sampled_from(FIELDS)},
    optional={"values": st.one_of(st.lists(SCALARS, max_size=3), st.lists(st.lists(NUMBERS, max_size=3),
                                                                         max_size=3), SCALARS),
              "distribution": st.sampled_from(["uniform", "normal", "choice", "randint", "direction_xy",
                                               "direction_3d", "cauchy", "", "Uniform"]),
              "low": NUMBERS, "high": NUMBERS, "mean": NUMBERS, "std": NUMBERS, "start": NUMBERS, "stop": NUMBERS,
              "num": COUNTS_HOSTILE, "step": NUMBERS, "samples": COUNTS_HOSTILE, "relative": st.booleans(),
              "weights": st.lists(NUMBERS, max_size=3), "azimuth_deg": st.lists(NUMBERS, max_size=3),
              "names": st.lists(STRINGS, max_size=3)})
SET_TABLES = st.dictionaries(st.sampled_from(["vehicle", "gains", "simulation", "wind", "obstacles", "strategy",
                                              "start_m", "sensor", "bogus", "vehicle.mass_kg", "wind[0]"]),
                             st.one_of(SCALARS, st.lists(NUMBERS, max_size=3),
                                       st.dictionaries(st.sampled_from(["mass_kg", "k_A", "duration_s", "nope"]),
                                                       SCALARS, max_size=2)), max_size=3)
WORLD = st.fixed_dictionaries(
    {"generator": st.sampled_from(["forest", "rooms", "maze", ""])},
    optional={"count": COUNTS_HOSTILE, "max_tries": COUNTS_HOSTILE, "clutter": COUNTS_HOSTILE,
              "rooms": st.lists(COUNTS_HOSTILE, max_size=3), "radius_m": st.lists(NUMBERS, max_size=3),
              "mode": st.sampled_from(["replace", "add", "merge"]), "margin_m": NUMBERS, "min_gap_m": NUMBERS,
              "area_m": st.lists(st.lists(NUMBERS, max_size=2), max_size=2), "padding_m": NUMBERS,
              "door_width_m": NUMBERS, "z_range_m": st.lists(NUMBERS, max_size=2)})
TIMESERIES = st.fixed_dictionaries({}, optional={
    "runs": st.lists(COUNTS_HOSTILE, max_size=3), "every": COUNTS_HOSTILE, "log_every": COUNTS_HOSTILE,
    "columns": st.one_of(st.lists(st.sampled_from(["time", "x", "nope", ""]), max_size=3), SCALARS)})

SWEEP_CHANGES = {
    "counts": st.tuples(st.sampled_from([("repeats",), ("seed",), ("axis", 0, "num"), ("axis", 0, "samples")]),
                        COUNTS_HOSTILE),
    "grid": st.tuples(st.sampled_from([("axis", i, key) for i in range(3) for key in ("start", "stop", "step")]),
                      NUMBERS),
    "axis": st.tuples(st.sampled_from([("axis", i) for i in range(4)]), AXIS),
    "set": st.tuples(st.just(("set",)), SET_TABLES),
    "world": st.tuples(st.just(("world",)), WORLD),
    "timeseries": st.tuples(st.just(("timeseries",)), TIMESERIES),
    "base": st.tuples(st.sampled_from([("base",), ("case",), ("layout",), ("random_per",)]),
                      st.one_of(SCALARS, st.sampled_from(["paper", "scenario.toml", "missing.toml", "default",
                                                          "wall", "run", "replicate"]))),
}


@pytest.mark.parametrize("index", range(len(SWEEPS)))
def test_the_sweep_specs_the_corpus_mutates_fly(folder, index):
    spec = fresh(folder, "spec").with_suffix(".toml")
    spec.write_text(toml_text(SWEEPS[index]))
    argv = ["sweep", str(spec), "--out", str(fresh(folder, "results")), "--quiet"]
    code, _, err = run_cli(argv)
    assert code == 0, err


@settings(CORPUS, max_examples=COUNTS["sweep"])
@given(case=st.sampled_from(SWEEPS).flatmap(lambda spec: mutations(spec, SWEEP_CHANGES)))
def test_a_hostile_sweep_spec_ends_cleanly(folder, case):
    document, touched = case
    spec = fresh(folder, "spec").with_suffix(".toml")
    spec.write_text(toml_text(document))
    argv = ["sweep", str(spec), "--out", str(fresh(folder, "results")), "--quiet"]
    try:
        code, _, err = run_cli(argv)
    except AssertionError as error:
        raise AssertionError(f"{error}\n{spec.read_text()}") from None
    check(argv, code, err, names=touched | {"base", "axis", "world", "set"}, files={str(spec)})


@settings(CORPUS, max_examples=COUNTS["resume"])
@given(case=mutations(SWEEPS[-2], SWEEP_CHANGES))
def test_resuming_with_a_changed_spec_never_mixes_rows(folder, case):
    """A sweep into the results of another spec is refused, or its rows are those the changed spec flies alone."""
    import shutil

    from quadawc.campaign.store import read_results

    document, _ = case
    results = fresh(folder, "resumed")
    shutil.copytree(folder / "results", results)
    spec = fresh(folder, "spec").with_suffix(".toml")
    spec.write_text(toml_text(document))
    argv = ["sweep", str(spec), "--out", str(results), "--quiet"]
    code, _, err = run_cli(argv)
    check(argv, code, err, files={str(spec), str(results)})
    if code == 0:
        alone = fresh(folder, "alone")
        assert run_cli(["sweep", str(spec), "--out", str(alone), "--quiet"])[0] == 0
        pd.testing.assert_frame_equal(read_results(results), read_results(alone))


# ----------------------------------------------------------------------------- (c) command lines

NUMBER_TEXT = st.sampled_from(["", " ", "-1", "0", "-0", "inf", "-inf", "nan", "1e308", "-1e308", "1e-308",
                               "5e-324", "99999999999999999999", "1e9", "abc", "1,2", "0x10", "ünï", "--", "1_0"])
SMALL = st.sampled_from(["0.01", "1e-300"])
WORDS = st.one_of(st.sampled_from(["", " ", ",", "clip", "clip,,px4", "paper-static:box:exact", "paper-static:nope",
                                   "clip:box", " , ", "x" * 1000, "all", "default", "wall", "nope", "none",
                                   "CLARABEL", "SCS", "clarabel", "ECOS", "BOGUS", "\x00", "-x"]), TEXT)


def _option(name: str, values) -> st.SearchStrategy:
    return st.one_of(st.just([]), values.map(lambda v: [name, v]))


@st.composite
def command_lines(draw, folder: Path) -> tuple[list[str], set[str]]:
    """A command line of random options, most of them hostile, and the options and files it names."""
    command = draw(st.sampled_from(["paper", "run", "compare", "sweep", "report", "design"]))
    files = st.sampled_from(["good", "good", *BAD_FILES])
    outs = st.sampled_from(["fresh", "fresh", "fresh", "", "a file", "/dev/null", "/proc/version"])

    def out_path(kind: str) -> str:
        if kind == "fresh":
            return str(fresh(folder, "out"))
        if kind == "a file":
            path = fresh(folder, "file")
            path.write_text("x")
            return str(path)
        return kind

    parts: list[list[str]] = []
    if command == "paper":
        parts += [["--max-duration", draw(st.one_of(NUMBER_TEXT, SMALL))], draw(_option("--format", WORDS)),
                  draw(_option("--objective", st.one_of(WORDS, st.sampled_from(["saturation", "max_margin"])))),
                  draw(_option("--solver", WORDS)), draw(st.sampled_from([[], ["--design"]])),
                  draw(st.sampled_from([[], ["--layouts"]]))]
    elif command == "run":
        parts += [[hostile_file(folder, draw(files), folder / "scenario.toml")], draw(_option("--format", WORDS))]
    elif command == "compare":
        parts += [["--duration", draw(st.one_of(NUMBER_TEXT, SMALL))],
                  ["--gust-max", draw(st.one_of(NUMBER_TEXT, st.just("1")))],
                  ["--gust-step", draw(st.one_of(NUMBER_TEXT, st.just("1")))],
                  draw(_option("--strategies", WORDS)), draw(_option("--layout", WORDS))]
        if draw(st.booleans()):
            parts.append(["--scenario", hostile_file(folder, draw(files), folder / "scenario.toml")])
        if ["--layout", "all"] in parts and not any(p[:1] == ["--strategies"] for p in parts):
            parts.append(["--strategies", "clip"])  # five layouts of every strategy: more than seconds
    elif command == "sweep":
        dask = draw(_option("--dask", st.sampled_from(["", " ", "local", "tcp://127.0.0.1:1", "127.0.0.1",
                                                       "tcp://[::1", "udp://127.0.0.1:1", "tcp://127.0.0.1:99999",
                                                       "tcp://:80", "::::"])))
        parts += [[hostile_file(folder, draw(files), folder / "sweep.toml")], dask,
                  draw(_option("--dask-timeout", st.one_of(NUMBER_TEXT, st.just("0.5")))),
                  draw(_option("--batch-size", NUMBER_TEXT)),
                  ["--workers", draw(st.sampled_from(["0", "-1", "", "abc", "1.5"]))] if dask[1:] == ["local"]
                  else draw(_option("--workers", NUMBER_TEXT)),  # a LocalCluster would start worker processes
                  draw(st.sampled_from([["--quiet"], ["--quiet"], []]))]
    elif command == "report":
        results = draw(st.sampled_from(["results", "results", *[k for k in BAD_FILES if k != "truncated"]]))
        columns = st.one_of(st.sampled_from(["strategy", "wind[0].magnitude_n", "path_length_m", "reached", "nope",
                                             "final_distance_m", "wind[0].direction[0]", "run_id"]), WORDS)
        parts += [[str(folder / "results") if results == "results" else hostile_file(folder, results, folder)],
                  draw(st.one_of(st.just([]), st.tuples(columns, columns).map(lambda pair: ["--heatmap", *pair])))]
    else:
        parts += [draw(_option("--vehicle", st.sampled_from(["good", *BAD_FILES]).map(
                      lambda kind: hostile_file(folder, kind, folder / "scenario.toml")))),
                  draw(_option("--solver", WORDS)), draw(_option("--deadzone", WORDS)),
                  draw(st.sampled_from([[], ["--json"]])), draw(st.sampled_from([[], ["--awc-gains"]]))]
    if command != "design":
        parts.append(["--out", out_path(draw(outs))])
    order = draw(st.permutations(range(len(parts))))
    argv = [command] + [token for i in order for token in parts[i]]
    named = {token for token in argv[1:] if token.startswith("--") and len(token) > 2} | {
        token for token in argv[1:] if token.startswith("/")}
    return argv, named


@settings(CORPUS, max_examples=COUNTS["cli"])
@given(data=st.data())
def test_a_hostile_command_line_ends_cleanly(folder, data):
    argv, named = data.draw(command_lines(folder))
    code, _, err = run_cli(argv)
    check(argv, code, err, names={n.lstrip("-") for n in named} | named)


# ----------------------------------------------------------------------------- (d) results folders

DAMAGES = {
    "campaign.json": [None, b"", b"\xff\xfe", b"[]", b"{}", b"null", b'{"axes": 5, "fingerprint": 3}',
                      b'{"axes": [{"fields": 7}]}', b"[" * 100_000 + b"]" * 100_000, "folder"],
    "spec.toml": [None, b"\x00", "folder"],
    "runs": [None, "file", "empty"],
    "part": [b"", b"PAR1garbage", "foreign", "no run_id", "nan", "nan metrics", "duplicate", "folder", "/dev/zero"],
    "timeseries": [b"garbage", "folder"],
}


def damage(results: Path, target: str, how) -> None:
    """Break one thing of a results folder: remove it, overwrite it with ``how`` bytes, or as named."""
    import shutil

    import pandas as pd

    parts = sorted((results / "runs").glob("part-*.parquet"))
    path = {"campaign.json": results / "campaign.json", "spec.toml": results / "spec.toml",
            "runs": results / "runs", "part": parts[0] if parts else results / "runs" / "part-00000000.parquet",
            "timeseries": results / "timeseries" / "run-00000000.parquet"}[target]
    if how in ("duplicate", "foreign", "no run_id", "nan", "nan metrics") and not path.is_file():
        return  # the runs folder is gone already
    if how == "duplicate":
        shutil.copy(path, path.with_name("part-99999999.parquet"))
        return
    if how in ("foreign", "no run_id", "nan", "nan metrics"):
        frame = pd.read_parquet(path)
        frame = {"foreign": pd.DataFrame({"a": [1.0, 2.0], "b": ["x", "y"]}),
                 "no run_id": frame.drop(columns=["run_id"]),
                 "nan": frame.assign(**{c: float("nan") for c in frame.columns if c not in ("run_id", "run_key",
                                                                                          "strategy")}),
                 "nan metrics": frame.assign(**{c: float("nan") for c in frame.columns
                                                if frame[c].dtype.kind == "f"})}[how]
        frame.to_parquet(path)
        return
    if not path.parent.is_dir():
        return  # the runs folder is gone already
    if path.is_dir():
        shutil.rmtree(path)
    elif path.exists() or path.is_symlink():
        path.unlink()
    if how == "folder":
        path.mkdir(parents=True)
    elif how == "file":
        path.write_text("x")
    elif how == "empty":
        path.mkdir()
    elif how == "/dev/zero":
        path.symlink_to("/dev/zero")
    elif isinstance(how, bytes):
        path.write_bytes(how)


@settings(CORPUS, max_examples=COUNTS["report"])
@given(damages=st.lists(st.sampled_from([(t, h) for t, hows in DAMAGES.items() for h in hows]), min_size=1,
                        max_size=2, unique_by=lambda d: d[0]),
       command=st.sampled_from(["report", "report", "sweep"]),
       heatmap=st.sampled_from([[], ["--heatmap", "path_length_m", "final_distance_m"],
                                ["--heatmap", "wind[0].magnitude_n", "strategy"]]))
def test_a_damaged_results_folder_ends_cleanly(folder, damages, command, heatmap):
    import shutil

    results = fresh(folder, "damaged")
    shutil.copytree(folder / "results", results, symlinks=True)
    for target, how in damages:
        damage(results, target, how)
    argv = (["report", str(results), "--out", str(fresh(folder, "report")), *heatmap] if command == "report" else
            ["sweep", str(folder / "sweep.toml"), "--out", str(results), "--quiet"])
    code, _, err = run_cli(argv)
    check(argv, code, err, files={str(results)})
