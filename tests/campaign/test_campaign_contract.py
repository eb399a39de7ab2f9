"""The contract for bad input to ``quadawc sweep`` and ``quadawc report``: exit status 2 and one line naming the
file and the field, no RuntimeWarning, never rows of two campaigns, never a file written outside the results folder."""

import shutil
import textwrap
import tomllib
from pathlib import Path

import pandas as pd
import pyarrow.parquet as pq
import pytest

from quadawc.campaign import SweepError, expand, read_results, run_sweep, spec_from_dict
from quadawc.campaign.store import FINGERPRINT_KEY, fingerprint
from quadawc.cli import main

TINY = 'base = "paper"\nset = { "simulation.duration_s" = 0.05 }\n'
HUGE = "1" + "0" * 400  # a TOML integer no float holds


def one_line(capsys, *pieces: str) -> str:
    """The one line on standard error, which holds every piece, and no warning."""
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1, err
    for piece in pieces:
        assert piece in err[0], err
    assert "warning" not in err[0] and "Traceback" not in err[0] and len(err[0]) < 500, err
    return err[0]


def sweep(tmp_path: Path, text: str, out: Path, *options: str, name: str = "spec.toml") -> int:
    spec = tmp_path / name
    spec.write_text(textwrap.dedent(text))
    return main(["sweep", str(spec), "--out", str(out), "--quiet", *options])


@pytest.fixture(scope="module")
def results(tmp_path_factory):
    """Two small campaigns of 4 runs each (one part per 2 runs): A, and B that differs from it in a label only."""
    folder = tmp_path_factory.mktemp("contract")
    axis = '[[axis]]\nfield = "wind[0].magnitude_n"\nvalues = [1.0, 2.0, 3.0, 4.0]\n'
    assert sweep(folder, TINY + axis, folder / "A", "--batch-size", "2", name="a.toml") == 0
    assert sweep(folder, TINY + axis + 'label = "gust (N)"\n', folder / "B", "--batch-size", "2", name="b.toml") == 0
    return folder


def copy_of(results: Path, tmp_path: Path, name: str = "A", to: str | None = None) -> Path:
    copy = tmp_path / (to or name)
    shutil.copytree(results / name, copy)
    return copy


# ----------------------------------------------------------------------------- 1. the fingerprint (#13)

def spec_of(text: str):
    return spec_from_dict(tomllib.loads(TINY + textwrap.dedent(text)), "spec.toml")


BASE = """
seed = 1
repeats = 2
[world]
generator = "forest"
count = 2
[[axis]]
field = "wind[0].magnitude_n"
values = [1.0, 2.0]
[[axis]]
field = "gains.k_A"
distribution = "uniform"
low = 1.0
high = 2.0
[timeseries]
runs = [0]
"""


@pytest.mark.parametrize("old, new", [
    ("repeats = 2", "repeats = 1"),  # the replicate column
    ("seed = 1", "seed = 2"),
    ("repeats = 2", 'repeats = 2\nrandom_per = "run"'),
    ("count = 2", "count = 3"),  # a world parameter
    ("values = [1.0, 2.0]", "values = [1, 2]"),  # integers, not floats: another column type
    ("values = [1.0, 2.0]", 'values = [1.0, 2.0]\nnames = ["a", "b"]'),
    ("high = 2.0", "high = 3.0"),
    ("runs = [0]", "runs = [1]"),
    ("runs = [0]", 'runs = [0]\ncolumns = ["time"]'),
])
def test_the_fingerprint_covers_every_setting_that_shapes_a_row(old, new):
    assert old in BASE
    spec, changed = spec_of(BASE), spec_of(BASE.replace(old, new, 1))
    assert fingerprint(expand(spec), spec) != fingerprint(expand(changed), changed)
    again = spec_of(BASE)
    assert fingerprint(expand(again), again) == fingerprint(expand(spec), spec)


def test_a_resume_with_other_repeats_is_refused_and_rows_are_never_mixed(tmp_path, capsys):
    """The audit's reproducer: 2 grid values x 2 repeats, then 4 grid values x 1 repeat (the same run keys)."""
    a = TINY + 'repeats = 2\n[[axis]]\nfield = "wind[0].magnitude_n"\nvalues = [1.0, 1.0]\n'
    b = TINY + 'repeats = 1\n[[axis]]\nfield = "wind[0].magnitude_n"\nvalues = [1.0, 1.0, 1.0, 1.0]\n'
    out = tmp_path / "R"
    assert sweep(tmp_path, a, out, "--batch-size", "2") == 0
    (out / "runs" / "part-00000002.parquet").unlink()
    capsys.readouterr()
    assert sweep(tmp_path, b, out, "--batch-size", "2") == 2
    one_line(capsys, str(out), "different campaign")
    assert sorted(p.name for p in (out / "runs").iterdir()) == ["part-00000000.parquet"]


# ----------------------------------------------------------------------------- 2. the read side (#14)

def test_every_part_carries_the_campaign_fingerprint(results):
    import json

    stamp = json.loads((results / "A" / "campaign.json").read_text())["fingerprint"]
    for path in (results / "A" / "runs").iterdir():
        assert pq.read_schema(path).metadata[FINGERPRINT_KEY] == stamp.encode()
    assert len(pd.read_parquet(results / "A" / "runs")) == 4  # pandas alone reads them as before


@pytest.mark.parametrize("command", ["report", "sweep"])
def test_a_part_of_another_campaign_is_refused(results, tmp_path, capsys, command):
    # B's runs have the same ids and scenario keys as A's: only the fingerprint tells them apart.
    copy = copy_of(results, tmp_path)
    shutil.copy(results / "B" / "runs" / "part-00000002.parquet", copy / "runs" / "part-00000002.parquet")
    if command == "report":
        assert main(["report", str(copy), "--out", str(tmp_path / "report")]) == 2
        assert not (tmp_path / "report").exists()
    else:
        assert main(["sweep", str(results / "a.toml"), "--out", str(copy), "--quiet"]) == 2
    one_line(capsys, "part-00000002.parquet", "another campaign")
    with pytest.raises(SweepError, match="another campaign"):
        read_results(copy)


def _strip(path: Path, **changes) -> None:
    """Rewrite a part without its fingerprint (as quadawc wrote parts before it kept one), with ``changes``."""
    import pyarrow as pa

    table = pq.read_table(path)
    for column, values in changes.items():
        index = table.schema.get_field_index(column)
        table = table.set_column(index, table.schema.field(index), pa.array(values, table.schema.field(index).type))
    pq.write_table(table.replace_schema_metadata(None), path)


def test_parts_without_a_fingerprint_are_read_alone_and_their_run_ids_checked(results, tmp_path, capsys):
    copy = copy_of(results, tmp_path)
    for path in (copy / "runs").iterdir():
        _strip(path)
    assert list(read_results(copy)["run_id"]) == [0, 1, 2, 3]  # a folder of an older quadawc
    _strip(copy / "runs" / "part-00000002.parquet", run_id=[4, 5])  # runs the campaign does not have
    shutil.move(copy / "runs" / "part-00000002.parquet", copy / "runs" / "part-00000004.parquet")
    assert main(["report", str(copy), "--out", str(tmp_path / "report")]) == 2
    one_line(capsys, "part-00000004.parquet", "run_id 4 is not a run of this campaign", "[0, 4)")
    mixed = copy_of(results, tmp_path, "B")
    _strip(mixed / "runs" / "part-00000002.parquet")
    with pytest.raises(SweepError, match="has no campaign fingerprint"):
        read_results(mixed)


# ----------------------------------------------------------------------------- 3. the lock (#16)

def test_a_lock_that_is_a_link_is_refused_and_its_target_left_alone(results, tmp_path, capsys):
    copy = copy_of(results, tmp_path)
    precious = tmp_path / "precious.txt"
    precious.write_text("keep me")
    (copy / ".lock").unlink(missing_ok=True)
    (copy / ".lock").symlink_to(precious)
    assert main(["sweep", str(results / "a.toml"), "--out", str(copy), "--quiet"]) == 2
    one_line(capsys, f"{copy}/.lock: is a symbolic link")
    assert precious.read_text() == "keep me"


def test_a_lock_left_by_an_earlier_sweep_is_reused(results, tmp_path):
    copy = copy_of(results, tmp_path)
    (copy / ".lock").write_text("a note")
    assert run_sweep(results / "a.toml", copy, progress=False).skipped_runs == 4
    assert (copy / ".lock").read_text() == "a note"  # opened, never truncated


# ----------------------------------------------------------------------------- 4.-6., 8. specs refused when read

SPEC_ERRORS = [
    ('[timeseries]\nruns = [0]\ncolumns = ["time", "time"]\n', "timeseries.columns: column(s) ['time'] given more"),
    ('[[axis]]\nfield = "wind[0].magnitude_n"\nstart = -1e308\nstop = 1e308\nstep = 1e308\n',
     "axis[0] (wind[0].magnitude_n).stop: stop - start must be a finite number"),
    ('[[axis]]\nfield = "wind[0].magnitude_n"\nstart = -1e308\nstop = 1e308\nnum = 3\n',
     "axis[0] (wind[0].magnitude_n).stop: stop - start must be a finite number"),
    ('[[axis]]\nfield = "wind[0].magnitude_n"\nstart = 0.0\nstop = 1e308\nstep = 1e-300\n',
     "axis[0] (wind[0].magnitude_n).step: gives inf values"),
    ('[[axis]]\nfield = "wind[0].direction"\ndistribution = "uniform"\nlow = [0, 0]\nhigh = [1, 1, 1]\n',
     "axis[0] (wind[0].direction).high: expected a number or as many values as the other parameters"),
    ('[[axis]]\nfield = "wind[0].direction"\ndistribution = "normal"\nmean = [0, 0, 1]\nstd = [1, 1]\n',
     "axis[0] (wind[0].direction).std: expected a number or as many values"),
    ('[[axis]]\nfield = "wind[0].magnitude_n"\ndistribution = "uniform"\nlow = 0\nhigh = 1\nsamples = 10000000\n',
     "axis[0] (wind[0].magnitude_n).samples: 10000000 draws give more than the 250000 runs"),
    (f'[[axis]]\nfield = "wind[0].magnitude_n"\nvalues = [{HUGE}]\n', "wind[0].magnitude_n: expected a number, got 1000"),
    (f'base = "paper"\n[set]\n"vehicle.mass_kg" = {HUGE}\n', "set.vehicle.mass_kg: expected a number, got 1000"),
    (f'[[axis]]\nfield = "wind[0].magnitude_n"\nstart = 0\nstop = {HUGE}\nnum = 2\n', ".stop: expected a number"),
    (f'[[axis]]\nfield = "strategy"\ndistribution = "choice"\nvalues = ["clip", "px4"]\nweights = [1, {HUGE}]\n',
     "axis[0] (strategy).weights"),
    (f'[world]\ngenerator = "forest"\n[[axis]]\nfield = "world.count"\nvalues = [{HUGE}]\n', "world.count=1000"),
]


class _no_runtime_warning:
    def __enter__(self):
        import warnings

        self._catch = warnings.catch_warnings(record=True)
        self.seen = self._catch.__enter__()
        warnings.simplefilter("always")

    def __exit__(self, *exc):
        self._catch.__exit__(*exc)
        assert not [w for w in self.seen if issubclass(w.category, RuntimeWarning)], self.seen


@pytest.mark.parametrize("text, message", SPEC_ERRORS)
def test_a_spec_error_is_one_line_before_anything_is_written(text, message, tmp_path, capsys, monkeypatch):
    import quadawc.campaign.axes

    def no_draw(*args):
        raise AssertionError("drew a value of a spec that is refused by its size")

    if "samples" in text:
        monkeypatch.setattr(quadawc.campaign.axes, "draw", no_draw)  # the count is checked first
    out = tmp_path / "out"
    with _no_runtime_warning():
        assert sweep(tmp_path, text if text.startswith("base") else TINY + text, out) == 2
    one_line(capsys, str(tmp_path / "spec.toml"), message)
    assert not out.exists()


def test_choice_weights_of_1e308_draw_as_equal_weights(tmp_path):
    spec = spec_from_dict(tomllib.loads(TINY + '[[axis]]\nfield = "strategy"\ndistribution = "choice"\n'
                                               'values = ["clip", "px4"]\nweights = [1e308, 1e308]\nsamples = 40\n'),
                          "spec.toml")
    drawn = [run.scenario.strategy for run in expand(spec)]
    assert set(drawn) == {"clip", "px4"}


# ----------------------------------------------------------------------------- 7. output folders (#15)

@pytest.mark.parametrize("argv, message", [
    (["report", "R", "--out", "R/runs"], "--out: R/runs is inside"),
    (["report", "R", "--out", "R/timeseries/x"], "--out: R/timeseries/x is inside"),
    (["report", "R/runs"], None),  # RESULTS/runs names RESULTS: the default --out is RESULTS/report
    (["report", "R", "--out", "R/campaign.json"], "--out: R/campaign.json exists and is not a folder"),
    (["run", "SCENARIO", "--out", "R/runs"], "--out: R/runs is inside"),
    (["sweep", "SPEC", "--out", "R/runs/sub"], "--out: R/runs/sub is inside"),
])
def test_an_output_folder_inside_the_runs_of_results_is_refused(argv, message, results, tmp_path, capsys,
                                                                monkeypatch):
    copy = copy_of(results, tmp_path, to="R")
    (copy / "timeseries").mkdir(exist_ok=True)
    scenario = tmp_path / "scenario.toml"
    scenario.write_text("case = 3\n[simulation]\nduration_s = 0.05\n")
    monkeypatch.chdir(tmp_path)
    argv = [{"SCENARIO": str(scenario), "SPEC": str(results / "a.toml")}.get(a, a) for a in argv]
    before = sorted(str(p) for p in copy.rglob("*"))
    if message is None:
        assert main(argv) == 0
        assert (copy / "report" / "summary.json").exists() and not (copy / "runs" / "report").exists()
        return
    assert main(argv) == 2
    one_line(capsys, message)
    assert sorted(str(p) for p in copy.rglob("*")) == before
    assert len(pd.read_parquet(copy / "runs")) == 4
