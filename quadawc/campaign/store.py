"""A sweep's results folder: its layout, atomic writes, the lock, resuming, and reading the rows back.

The folder ``OUT`` holds ``campaign.json`` (name, spec path, fingerprint, size, axes),
``spec.toml`` (a copy of the spec as it was when the sweep began), ``runs/part-*.parquet``
(one part per batch, named by its first run id, see :mod:`quadawc.campaign.rows`) and
``timeseries/run-*.parquet``. Every file is written to a temporary name, synced and
renamed, so that a killed sweep leaves whole parts only; a resumed sweep must match the
campaign's fingerprint and skips the runs its parts hold.
"""

from __future__ import annotations

import fcntl
import hashlib
import json
import math
import os
import re
import stat
from pathlib import Path
from typing import IO, Any, Callable, Sequence

from quadawc import __version__
from quadawc.campaign.spec import RunSpec, SweepError, SweepSpec
from quadawc.scenario.config import read_text
from quadawc.validate import integer, shown, string

__all__ = ["read_results", "read_campaign", "arrival_table", "fingerprint", "check_out", "lock_results", "resume",
           "atomic_write_table", "part_path", "runs_dir", "timeseries_path", "check_not_in_results",
           "FINGERPRINT_KEY"]


# ----------------------------------------------------------------------------- the folder

def runs_dir(out: Path) -> Path:
    """The folder of the Parquet parts, one per batch."""
    return out / "runs"


def part_path(out: Path, first_run_id: int) -> Path:
    """The Parquet part of the batch that starts at ``first_run_id``."""
    return runs_dir(out) / f"part-{first_run_id:08d}.parquet"


def timeseries_path(out: Path, run_id: int) -> Path:
    """The time series of run ``run_id``."""
    return out / "timeseries" / f"run-{run_id:08d}.parquet"


def _part_files(out: Path) -> list[Path]:
    """The Parquet parts in ``out``, in run order."""
    runs = runs_dir(out)
    return sorted(runs.glob("part-*.parquet")) if runs.is_dir() else []


def check_not_in_results(out: str | Path, name: str = "--out") -> None:
    """Refuse an output folder ``out`` inside a results folder's ``runs/`` or ``timeseries/``.

    Those folders hold only the campaign's Parquet files (``pandas.read_parquet(OUT / "runs")``
    reads every file there), so nothing else may be written into them. A results folder is
    one whose ``campaign.json`` exists; ``out`` is compared as given and with its links resolved.

    Raises
    ------
    SweepError
        Naming ``name`` (the option or argument that gave ``out``).
    """
    given = Path(out)
    for candidate in (given.absolute(), given.resolve()):
        for folder in (candidate, *candidate.parents):
            if folder.name in ("runs", "timeseries") and (folder.parent / "campaign.json").exists():
                raise SweepError(f"{name}: {out} is inside {folder}, the {folder.name}/ folder of the sweep "
                                 f"results {folder.parent}, which holds only the campaign's Parquet files; "
                                 "give a folder outside it")


# ----------------------------------------------------------------------------- atomic writes

def _fsync_dir(path: Path) -> None:
    """Sync the folder ``path``, so that a rename into it survives a crash."""
    try:
        fd = os.open(path, os.O_RDONLY)
    except OSError:  # pragma: no cover
        return
    try:
        os.fsync(fd)
    except OSError:  # pragma: no cover
        pass
    finally:
        os.close(fd)


def _atomic_write(path: Path, write: Callable[[IO[bytes]], None]) -> None:
    """``write(handle)`` into a temporary file beside ``path``, synced, then renamed to ``path``.

    The temporary file is created afresh (a link or file left at its name is removed first,
    never followed), so that nothing outside the folder is written.
    """
    tmp = path.with_name(f".{path.name}.tmp-{os.getpid()}")
    try:
        tmp.unlink()  # a link is removed, not its target
    except FileNotFoundError:
        pass
    fd = os.open(tmp, os.O_WRONLY | os.O_CREAT | os.O_EXCL | os.O_NOFOLLOW | os.O_CLOEXEC, 0o644)
    with os.fdopen(fd, "wb") as handle:
        write(handle)
        handle.flush()
        os.fsync(handle.fileno())
    os.replace(tmp, path)
    _fsync_dir(path.parent)


def _atomic_write_bytes(path: Path, data: bytes) -> None:
    _atomic_write(path, lambda handle: handle.write(data))


def atomic_write_table(path: Path, table) -> None:
    """Write the Arrow ``table`` as the Parquet file ``path``, atomically."""
    import pyarrow.parquet as pq

    _atomic_write(path, lambda handle: pq.write_table(table, handle))


def _clean_tmp(folder: Path) -> None:
    """Remove the temporary files that a killed sweep left in ``folder``."""
    if folder.is_dir():
        for path in folder.glob(".*.tmp-*"):
            try:
                path.unlink()
            except OSError:  # pragma: no cover
                pass


# ----------------------------------------------------------------------------- the spec's copy

def _toml_value(value: Any) -> str:
    """One TOML value (a number, string, array or inline table)."""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, int):
        return str(value)
    if isinstance(value, float):
        if math.isnan(value):
            return "nan"
        if math.isinf(value):
            return "inf" if value > 0 else "-inf"
        return repr(value)
    if isinstance(value, str):
        return json.dumps(value)
    if isinstance(value, (list, tuple)):
        return "[" + ", ".join(_toml_value(v) for v in value) + "]"
    if isinstance(value, dict):
        return "{" + ", ".join(f"{json.dumps(k)} = {_toml_value(v)}" for k, v in value.items()) + "}"
    raise TypeError(f"cannot write {value!r} as TOML")


def _to_toml(data: dict, prefix: str = "") -> str:
    """A TOML text for parsed TOML ``data`` (the copy of a spec given as a dict)."""
    lines, tables, arrays = [], [], []
    for key, value in data.items():
        name = json.dumps(key) if not re.fullmatch(r"[A-Za-z0-9_-]+", key) else key
        if isinstance(value, dict):
            tables.append((name, value))
        elif isinstance(value, list) and value and all(isinstance(v, dict) for v in value):
            arrays.append((name, value))
        else:
            lines.append(f"{name} = {_toml_value(value)}")
    text = "\n".join(lines) + ("\n" if lines else "")
    for name, value in tables:
        full = f"{prefix}{name}"
        text += f"\n[{full}]\n" + _to_toml(value, full + ".")
    for name, items in arrays:
        full = f"{prefix}{name}"
        for item in items:
            text += f"\n[[{full}]]\n" + _to_toml(item, full + ".")
    return text


# ----------------------------------------------------------------------------- the campaign

#: The key of a Parquet part's schema metadata that holds its campaign's fingerprint.
FINGERPRINT_KEY = b"quadawc.fingerprint"


def fingerprint(runs: Sequence[RunSpec], spec: SweepSpec) -> str:
    """A hash of everything that shapes a row or a file: the campaign's size, seed, repeats and
    ``random_per``, its world and time-series settings, each axis (fields, label, kind, values,
    names, distribution and its parameters, relative), and each run's id, scenario key,
    replicate, parameters (names, values and their types, in column order) and time-series
    choice. A resumed sweep must match it (the campaign's name and description may change:
    they shape no row; the name is the spec file's name unless the spec gives one)."""
    digest = hashlib.blake2b(digest_size=16)

    def add(*items: Any) -> None:
        digest.update(repr(items).encode())
        digest.update(b";")

    world = None if spec.world is None else (spec.world.generator, spec.world.mode,
                                             sorted((k, repr(v)) for k, v in spec.world.parameters.items()))
    add("campaign 3", len(runs), spec.seed, spec.repeats, spec.random_per, world, spec.timeseries)
    for axis in spec.axes:
        add(axis.index, axis.fields, axis.label, axis.kind, axis.values, axis.names, axis.distribution,
            sorted((k, repr(v)) for k, v in axis.parameters.items()), axis.relative)
    for run in runs:
        parameters = [(name, type(value).__name__, repr(value)) for name, value in run.parameters.items()]
        add(run.run_id, run.key, run.replicate, bool(run.timeseries), parameters)
    return digest.hexdigest()


def read_campaign(out: str | Path) -> dict:
    """The ``campaign.json`` of a results folder: spec, axes, size, fingerprint.

    Raises
    ------
    SweepError
        If it is missing, unreadable, not JSON, or not shaped as :func:`run_sweep` writes it
        (naming the key at fault).
    """
    path = Path(out) / "campaign.json"
    if not path.exists() and not path.is_symlink():
        raise SweepError(f"{out}: not a sweep results folder (no campaign.json)")
    text = read_text(path, SweepError, "a campaign.json")
    try:
        record = json.loads(text)
    except (ValueError, RecursionError) as error:
        raise SweepError(f"{path}: cannot read: {type(error).__name__}: {error}") from None
    _check_record(record, path)
    return record


def _check_record(record: Any, path: Path) -> None:
    """Refuse a ``campaign.json`` whose keys are not of the types :func:`_campaign_record` writes."""
    if not isinstance(record, dict):
        raise SweepError(f"{path}: expected a JSON object, got {type(record).__name__}")
    for key in ("name", "description", "fingerprint"):
        if key in record:
            string(f"{path}: {key}", record[key], error=SweepError)
    if record.get("total_runs") is not None:
        integer(f"{path}: total_runs", record["total_runs"], minimum=0, error=SweepError)
    axes = record.get("axes", [])
    if not isinstance(axes, list) or not all(isinstance(axis, dict) for axis in axes):
        raise SweepError(f"{path}: axes: expected an array of objects, got {axes!r}"[:300])
    for i, axis in enumerate(axes):
        fields = axis.get("fields", [])
        if not isinstance(fields, list) or not all(isinstance(f, str) for f in fields):
            raise SweepError(f"{path}: axes[{i}].fields: expected an array of field names, got {fields!r}"[:300])
        if axis.get("label") is not None:
            string(f"{path}: axes[{i}].label", axis["label"], error=SweepError)


def _campaign_record(spec: SweepSpec, runs: Sequence[RunSpec], fingerprint: str) -> dict:
    """What ``campaign.json`` says of the campaign."""
    return {
        "name": spec.name,
        "description": spec.description,
        "spec": str(Path(spec.source).resolve()) if spec.source != "<sweep>" else spec.source,
        "fingerprint": fingerprint,
        "total_runs": len(runs),
        "seed": spec.seed,
        "repeats": spec.repeats,
        "random_per": spec.random_per,
        "axes": [
            {"index": a.index, "fields": list(a.fields), "label": a.label, "kind": a.kind,
             "distribution": a.distribution, "relative": a.relative,
             "size": len(a.values) if a.kind == "grid" else None}
            for a in spec.axes
        ],
        "world": None if spec.world is None else {"generator": spec.world.generator, "mode": spec.world.mode},
        "quadawc_version": __version__,
    }


def _refuse_another_campaign(out: Path, fingerprint: str) -> None:
    """Refuse a folder whose ``campaign.json`` has another fingerprint."""
    existing = read_campaign(out)
    if existing.get("fingerprint") != fingerprint:
        raise SweepError(
            f"{out}: holds the results of a different campaign ({existing.get('name')!r}, "
            f"{existing.get('total_runs')} runs); the spec or its base changed since; use another --out")


def check_out(out: Path, fingerprint: str) -> None:
    """Refuse a results folder ``out`` that is a file, lies in another's ``runs/`` or ``timeseries/``, holds
    other files, or another campaign's results."""
    check_not_in_results(out)
    if out.exists() and not out.is_dir():
        raise SweepError(f"{out}: exists and is not a folder")
    if out.is_dir() and not (out / "campaign.json").exists():
        stray = [p.name for p in out.iterdir() if p.name != ".lock" and not p.name.startswith(".campaign.json.tmp")]
        if stray:
            raise SweepError(f"{out}: exists and is not a sweep results folder (it holds {', '.join(stray[:5])}); "
                             "use an empty or new folder")
    if (out / "campaign.json").exists():
        _refuse_another_campaign(out, fingerprint)


def _prepare_out(out: Path, spec: SweepSpec, runs: Sequence[RunSpec], fingerprint: str) -> None:
    """``campaign.json`` and ``spec.toml``, written unless a resumed sweep's folder has them."""
    campaign = _campaign_record(spec, runs, fingerprint)
    path = out / "campaign.json"
    if path.exists():
        _refuse_another_campaign(out, fingerprint)
    else:
        _atomic_write_bytes(path, (json.dumps(campaign, indent=2) + "\n").encode())
    if (out / "spec.toml").exists():
        return
    text = spec.text if spec.text is not None else _to_toml(spec.data)
    header = f"# Copy of {campaign['spec']} as it was when this sweep began (quadawc {__version__}).\n"
    _atomic_write_bytes(out / "spec.toml", (header + text).encode())


def lock_results(out: Path) -> IO:
    """An exclusive lock on the results folder ``out``, held until the handle is closed.

    ``OUT/.lock`` is opened without following a link and never truncated: a lock that is a
    link, or not a regular file, is refused (nothing outside the folder is opened for writing).
    """
    path = out / ".lock"
    flags = os.O_RDWR | os.O_CREAT | os.O_NOFOLLOW | os.O_NONBLOCK | os.O_CLOEXEC
    try:
        fd = os.open(path, flags, 0o644)
    except OSError as error:
        if path.is_symlink():
            raise SweepError(f"{path}: is a symbolic link; a results folder's lock must be a regular file "
                             "(remove it)") from None
        raise SweepError(f"{path}: cannot open the lock: {error.strerror or error}") from None
    if not stat.S_ISREG(os.fstat(fd).st_mode):
        os.close(fd)
        raise SweepError(f"{path}: is not a regular file; a results folder's lock must be one (remove it)")
    handle = os.fdopen(fd, "r+b", buffering=0)
    try:
        fcntl.flock(handle, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except OSError:
        handle.close()
        raise SweepError(f"{out}: another sweep is writing into this folder") from None
    return handle


def _done_runs(out: Path) -> tuple[dict[int, str], dict[Path, str | None]]:
    """Run id -> run key of every run that the parts in ``out`` hold, and each part's fingerprint (None if none)."""
    done: dict[int, str] = {}
    stamps: dict[Path, str | None] = {}
    for path in _part_files(out):
        table = _read_part(path, ("run_id", "run_key"))
        stamps[path] = _stamp(table)
        for run_id, key in zip(table.column("run_id").to_pylist(), table.column("run_key").to_pylist()):
            if run_id in done:
                raise SweepError(f"{out}: run {run_id} appears in two parts")
            done[run_id] = key
    return done, stamps


def resume(out: Path, spec: SweepSpec, runs: Sequence[RunSpec], fingerprint: str) -> list[RunSpec]:
    """Make the locked folder ``out`` ready for the campaign, and return the runs it does not hold yet.

    Raises
    ------
    SweepError
        If ``out`` holds another campaign, a run whose scenario differs from the campaign's,
        or a part without the campaign's fingerprint.
    """
    _prepare_out(out, spec, runs, fingerprint)
    runs_dir(out).mkdir(exist_ok=True)
    for folder in (out, runs_dir(out), out / "timeseries"):
        _clean_tmp(folder)
    done, stamps = _done_runs(out)
    by_id = {r.run_id: r for r in runs}
    for run_id, key in done.items():
        if run_id not in by_id or by_id[run_id].key != key:
            raise SweepError(f"{out}: run {run_id} on disk differs from the campaign's; use another --out")
    for path, stamp in stamps.items():
        if stamp != fingerprint:
            raise SweepError(f"{path}: {_foreign(stamp)}; remove it or use another --out")
    return [r for r in runs if r.run_id not in done]


# ----------------------------------------------------------------------------- reading

def _read_part(path: Path, columns: Sequence[str] | None = None):
    """The Arrow table of one Parquet part (only ``columns`` if given), refused unless it is one of sweep results.

    Every part holds ``run_id`` (integers), ``run_key``, ``strategy``, ``termination``
    (strings) and ``reached`` (booleans); a file without them is not one.
    """
    import pyarrow as pa
    import pyarrow.parquet as pq

    if not path.is_file():  # a folder, a device: never read
        raise SweepError(f"{path}: not a regular file, expected a Parquet part of sweep results")
    try:
        schema = pq.read_schema(path)
        types = {"run_id": (pa.types.is_integer, "integers"), "run_key": (pa.types.is_string, "strings"),
                 "strategy": (pa.types.is_string, "strings"), "termination": (pa.types.is_string, "strings"),
                 "reached": (pa.types.is_boolean, "booleans")}
        for column in columns or types:
            is_type, kind = types[column]
            if column not in schema.names or not is_type(schema.field(column).type):
                found = f"of type {schema.field(column).type}" if column in schema.names else "missing"
                raise SweepError(f"{path}: not a part of sweep results: column {column!r} ({kind}) is {found}")
        return pq.read_table(path, columns=list(columns) if columns else None)
    except (OSError, pa.ArrowException) as error:
        raise SweepError(f"{path}: cannot read: {error}") from None


def _stamp(table) -> str | None:
    """The campaign fingerprint in the schema metadata of a part's Arrow ``table`` (None if it has none)."""
    value = (table.schema.metadata or {}).get(FINGERPRINT_KEY)
    return value.decode("utf-8", "replace") if value is not None else None


def _foreign(stamp: str | None) -> str:
    """Why a part whose fingerprint ``stamp`` is not its campaign's cannot be read with it."""
    if stamp is None:
        return "has no campaign fingerprint (copied in from elsewhere?) while this campaign's parts carry one"
    return f"is a part of another campaign (fingerprint {shown(stamp, 40)}, not this campaign's)"


def _check_parts(out: Path, parts: list[tuple[Path, Any]], campaign: dict | None) -> None:
    """Refuse parts that cannot all belong to the campaign of ``out``.

    A part written by quadawc carries its campaign's fingerprint; each must be the one in
    ``campaign.json`` (or, where that cannot be read, the same in every part). Parts without
    one (written before quadawc kept it) are read only where no part carries one. Every
    ``run_id`` lies in ``[0, total_runs)`` and the first names its part.
    """
    expected = campaign.get("fingerprint") if campaign else None
    stamps = {path: _stamp(table) for path, table in parts}
    if any(stamp is not None for stamp in stamps.values()):
        reference = expected if expected is not None else next(s for s in stamps.values() if s is not None)
        for path, stamp in stamps.items():
            if stamp != reference:
                raise SweepError(f"{path}: {_foreign(stamp)}; remove it to read the others")
    total = campaign.get("total_runs") if campaign else None
    for path, table in parts:
        ids = table.column("run_id").to_pylist()
        bad = [i for i in ids if i is None or i < 0 or (total is not None and i >= total)]
        if bad:
            limit = f"[0, {total})" if total is not None else ">= 0"
            raise SweepError(f"{path}: run_id {bad[0]} is not a run of this campaign (run ids are {limit})")
        match = re.fullmatch(r"part-(\d+)\.parquet", path.name)
        if ids and match and int(match.group(1)) != ids[0]:
            raise SweepError(f"{path}: begins with run {ids[0]}, not with the run its name gives (copied in or "
                             "renamed?)")


def read_results(out: str | Path):
    """All finished runs of a sweep as one :class:`pandas.DataFrame`, sorted by ``run_id``.

    ``pandas.read_parquet(OUT / "runs")`` reads the same rows (in part order).

    Raises
    ------
    SweepError
        If ``out`` holds no sweep results, a run appears twice or is not one of the
        campaign's, or a part belongs to another campaign (see :func:`_check_parts`).
    """
    import pandas as pd
    import pyarrow as pa

    out = Path(out)
    if out.name == "runs" and not (out / "runs").is_dir():
        out = out.parent
    if not out.is_dir():
        raise SweepError(f"{out}: no such results folder")
    files = _part_files(out)
    if not files:
        if not (out / "campaign.json").exists():
            raise SweepError(f"{out}: not a sweep results folder (no campaign.json, no runs/part-*.parquet)")
        return pd.DataFrame(columns=["run_id"])
    try:
        campaign = read_campaign(out)
    except SweepError:  # missing or damaged: the parts are checked against each other only
        campaign = None
    parts = [(path, _read_part(path)) for path in files]
    _check_parts(out, parts, campaign)
    try:
        frame = pa.concat_tables([table for _, table in parts], promote_options="default").to_pandas()
    except pa.ArrowException as error:
        raise SweepError(f"{out}: parts of different schemas (a part of another campaign?): {error}") from None
    frame = frame.sort_values("run_id", kind="stable").reset_index(drop=True)
    duplicated = frame["run_id"].duplicated()
    if duplicated.any():
        raise SweepError(f"{out}: run(s) {frame['run_id'][duplicated].tolist()[:10]} appear more than once")
    return frame


def arrival_table(out: Path) -> str:
    """Runs and arrival rate per strategy of the results in ``out``, as plain text (what ``quadawc sweep`` prints)."""
    frame = read_results(out)
    if frame.empty:
        return ""
    table = frame.groupby("strategy")["reached"].agg(["size", "mean"])
    lines = ["strategy               runs  arrival rate"]
    for strategy, row in table.iterrows():
        lines.append(f"{strategy:<22} {int(row['size']):>5}  {100.0 * row['mean']:5.1f} %")
    return "\n".join(lines)
