"""Campaigns: many shakes over a record suite, and the fragility they give.

``crane-mj campaign`` runs every record of a suite (the 44 FEMA P695
far-field components, or N seeded Kanai-Tajimi synthetics) at many
intensities and fits a lognormal fragility for one limit state
(:mod:`crane_mj.seismic.fragility`):

- ``--method ida``: incremental dynamic analysis, hunt-and-fill per record
  (:class:`crane_mj.fragility.HuntFill`), the capacity of each record being the
  lowest intensity found to reach the limit state, to ``--resolution``; fit by
  the IDA maximum likelihood (censored where a record never reaches it up to
  ``--im-max``).
- ``--method stripes``: multiple-stripe analysis, every record at every
  ``--levels`` intensity; fit by the binomial maximum likelihood.

Intensity measures, both in g: ``pga``, the design PGA exactly as
``crane-mj shake --pga`` takes it (the horizontal motion's PGA; a record
driving the vertical is scaled by 0.90, see :mod:`crane_mj.seismic.shake`); ``sa-t1``,
the 5 %-damped pseudo-spectral acceleration at the linear lumped model's first
period T1 = 1 / f1 (0.51 s, :func:`crane_mj.reference.natural_frequencies_hz`)
of the motion that drives the rig (the vertical one for ``vertical`` and
``both``, the horizontal one for ``horizontal``), over the whole simulated
duration. A run at intensity x scales the baseline-corrected motion linearly,
so its IM is exactly proportional to the scale; the CSV records both the
target ``im_g`` and the IM measured on the applied motion, ``im_applied_g``.

Limit states: ``uplift:MM``, the trolley lifts off the bridge by at least MM
mm (``uplift_count > 0`` and ``max_uplift_mm >= MM``); ``slack``, the cord
goes slack at least once; ``strain:UE``, the peak gauge strain (static part
included, about 600 microstrain at rest) reaches UE microstrain.

One run is one shake (:func:`crane_mj.shake.shake`) of one record at one
intensity: a pure function of its inputs (:func:`run_one`), executed in a
worker process (MuJoCo's Python callbacks are global per process, so
processes, not threads): a local :class:`concurrent.futures.ProcessPoolExecutor`
(``--workers``, default the number of cores) or a Dask distributed cluster
(``--scheduler tcp://HOST:PORT``, workers started with ``--nthreads 1`` for
speed; correct with more threads, since the callback reads its law from the
model it is called with and each thread builds its own rig).

Files under ``--out``:

- ``manifest.json``: the campaign's defining arguments (not how it is
  executed). A directory holding a different manifest is refused.
- ``runs.csv``: the journal, one row per run in completion order, appended,
  flushed and fsynced run by run. Restarting the same command reads it and
  repeats no finished run (a torn last line from a kill is dropped and that
  run redone); hunt-and-fill replays its deterministic sequence through it.
- ``results.csv``, ``fragility.json``, ``fragility.png``: written atomically
  when the campaign completes; rows sorted by suite order and intensity, so
  they are the same whatever the number of workers or interruptions. Every
  column except ``wall_time_s`` is a function of the inputs only.
"""

from __future__ import annotations

import concurrent.futures as cf
import csv
import functools
import io
import json
import logging
import math
import multiprocessing
import os
import sys
import threading
import time
from collections.abc import Callable, Iterable
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any, TextIO

import numpy as np

from crane_mj.common import outputs
from crane_mj.common.errors import CraneError
from crane_mj.paper import reference
from crane_mj.rig.compiled import Rig, make_rig
from crane_mj.seismic import fragility, shake, spectra
from crane_mj.seismic import groundmotion as gm

IMS: tuple[str, ...] = ("pga", "sa-t1")
"""Intensity measures (both in g)."""

METHODS: tuple[str, ...] = ("ida", "stripes")

SA_DAMPING = 0.05
"""Damping ratio of the Sa(T1) intensity measure."""

MANIFEST = "manifest.json"
JOURNAL = "runs.csv"
RESULTS = "results.csv"
FRAGILITY_JSON = "fragility.json"
FRAGILITY_PNG = "fragility.png"
OUR_FILES = (MANIFEST, JOURNAL, RESULTS, FRAGILITY_JSON, FRAGILITY_PNG)

MANIFEST_SCHEMA = 1
"""Version of the manifest and journal layout."""

SCHEDULER_TIMEOUT_S = 3.0
"""How long to try to reach a Dask scheduler before giving up [s]."""

PEAK_KEYS: tuple[str, ...] = (
    "pga_g",
    "vertical_pga_g",
    "horizontal_pga_g",
    "duration_s",
    "peak_bridge_mm",
    "peak_bridge_dynamic_mm",
    "peak_strain_ue",
    "peak_trolley_acc_m_s2",
    "peak_weight_acc_m_s2",
    "peak_trolley_acc_unfiltered_m_s2",
    "peak_weight_acc_unfiltered_m_s2",
    "uplift_count",
    "uplift_total_s",
    "max_uplift_mm",
    "slack_count",
    "peak_cord_tension_n",
    "weight_swing_deg",
)
"""The shake summary's peaks and counts kept per run (:func:`crane_mj.shake.summary`;
the linear variant's response-spectrum estimates are left out, the record,
component and variant are in the manifest)."""

COLUMNS: tuple[str, ...] = (
    "record_key", "record", "im_g", "im_applied_g", "scale_factor", *PEAK_KEYS,
    "exceeded", "wall_time_s",
)
"""The journal's and results' columns. ``record_key``: the suite entry
(``fema:INDEX`` or ``synthetic:SEED``); ``im_g``: the target intensity;
``im_applied_g``: the IM of the applied motion; ``scale_factor``: the applied
motion over the record's baseline-corrected motion as recorded or generated;
``exceeded``: 1 if the run reached the limit state; ``wall_time_s``: the
shake's wall time (the only column that is not a function of the inputs)."""


# --- definitions -----------------------------------------------------------------


@dataclass(frozen=True)
class LimitState:
    """A limit state on a shake's summary: ``kind`` uplift, slack or strain;
    ``threshold`` in mm (uplift) or microstrain (strain), 0 for slack.
    """

    kind: str
    threshold: float = 0.0

    @property
    def label(self) -> str:
        return "slack" if self.kind == "slack" else f"{self.kind}:{self.threshold:g}"

    def describe(self) -> str:
        if self.kind == "uplift":
            return f"trolley uplift >= {self.threshold:g} mm"
        if self.kind == "strain":
            return f"peak strain >= {self.threshold:g} microstrain"
        return "cord slack"

    def reached(self, doc: dict[str, Any]) -> bool:
        """Whether the shake summary ``doc`` reaches this limit state."""
        if self.kind == "uplift":
            return doc["uplift_count"] > 0 and doc["max_uplift_mm"] >= self.threshold
        if self.kind == "strain":
            return doc["peak_strain_ue"] >= self.threshold
        return doc["slack_count"] > 0


def parse_limit_state(text: str) -> LimitState:
    """``uplift:MM`` (MM >= 0), ``slack`` or ``strain:UE`` (UE > 0); CraneError otherwise."""
    kind, _, value = text.strip().partition(":")
    if kind == "slack" and not value:
        return LimitState("slack")
    if kind in ("uplift", "strain") and value:
        try:
            threshold = float(value)
        except ValueError:
            threshold = float("nan")
        ok = math.isfinite(threshold) and (threshold > 0 or (kind == "uplift" and threshold == 0))
        if ok:
            return LimitState(kind, threshold)
    raise CraneError(f"unknown limit state {text!r}; allowed: uplift:MM (MM >= 0 mm), slack, "
                     "strain:UE (UE > 0 microstrain)")


@dataclass(frozen=True)
class RecordRef:
    """One suite entry: ``key`` (``fema:INDEX`` or ``synthetic:SEED``) and its source."""

    key: str
    source: shake.Source


def parse_suite(text: str) -> list[RecordRef]:
    """``fema-farfield`` (44 components) or ``synthetic:N`` (seeds 0..N-1)."""
    text = text.strip()
    if text == "fema-farfield":
        try:
            names = gm.fema_names("far-field")
        except ImportError as exc:
            raise CraneError(str(exc)) from None
        return [RecordRef(f"fema:{i}", shake.Source(fema=str(i))) for i in range(len(names))]
    kind, _, count = text.partition(":")
    if kind == "synthetic" and count.strip().isdigit() and int(count) > 0:
        return [RecordRef(f"synthetic:{s}", shake.Source(synthetic=s)) for s in range(int(count))]
    raise CraneError(f"unknown suite {text!r}; allowed: fema-farfield, synthetic:N (N >= 1)")


@dataclass(frozen=True)
class RunSpec:
    """Everything one run depends on (see :func:`run_one`)."""

    record: RecordRef
    im: str
    level_g: float
    component: str
    variant: str
    duration_s: float | None
    limit_state: LimitState


@dataclass(frozen=True)
class Campaign:
    """A campaign's definition (its manifest) and its records."""

    suite: str
    records: tuple[RecordRef, ...]
    im: str
    limit_state: LimitState
    method: str
    levels: tuple[float, ...] | None
    hunt: fragility.HuntParams | None
    variant: str
    component: str
    duration_s: float | None
    timestep_s: float

    def manifest(self) -> dict[str, Any]:
        return {
            "schema": MANIFEST_SCHEMA,
            "suite": self.suite,
            "records": [r.key for r in self.records],
            "im": self.im,
            "im_unit": "g",
            "limit_state": self.limit_state.label,
            "method": self.method,
            "levels_g": list(self.levels) if self.levels is not None else None,
            "hunt": asdict(self.hunt) if self.hunt is not None else None,
            "variant": self.variant,
            "component": self.component,
            "duration_s": self.duration_s,
            "timestep_s": self.timestep_s,
            "model_sha256": model_digest(),
        }

    def spec(self, record: RecordRef, level: float) -> RunSpec:
        return RunSpec(record, self.im, level, self.component, self.variant, self.duration_s,
                       self.limit_state)


@functools.cache
def model_digest() -> str:
    """SHA-256 of the rig's model file: a campaign resumes only on the same model
    (a changed solver, step or parameter is a different campaign).
    """
    import hashlib

    from crane_mj.rig import generator

    return hashlib.sha256(generator.MODEL_PATH.read_bytes()).hexdigest()


# --- one run (in a worker process) ---------------------------------------------------


_local = threading.local()


def _rig(variant: str) -> Rig:
    """This thread's rig of ``variant`` (built once; each shake resets it)."""
    rigs = _local.__dict__.setdefault("rigs", {})
    if variant not in rigs:
        rigs[variant] = make_rig(variant=variant)
    return rigs[variant]


@functools.lru_cache(maxsize=8)
def _loaded(source: shake.Source, dt_s: float, duration_s: float | None) -> shake.Loaded:
    return shake.load_motion(source, dt_s, duration_s)


@functools.cache
def first_period_s() -> float:
    """T1 of the linear lumped model [s], the period of the sa-t1 intensity measure."""
    return 1.0 / float(reference.natural_frequencies_hz()[0])


def intensity_g(base: shake.BaseMotion, im: str) -> float:
    """The intensity measure ``im`` of an applied base motion [g]."""
    if im == "pga":
        return base.pga_g
    acc = base.horizontal_m_s2 if base.component == "horizontal" else base.vertical_m_s2
    psa = spectra.response_spectrum(acc, base.dt_s, np.array([first_period_s()]), SA_DAMPING)
    return float(psa[0]) / gm.STANDARD_GRAVITY_M_S2


def run_one(spec: RunSpec) -> dict[str, Any]:
    """One shake: ``spec.record`` scaled to intensity ``spec.level_g``; its CSV row.

    The record is loaded and baseline-corrected as ``crane-mj shake`` does
    (:func:`crane_mj.shake.load_motion`, :func:`crane_mj.shake.base_motion`),
    its IM measured unscaled, and the motion scaled by level / IM (the IM of
    a linearly scaled motion scales with it), then shaken on the variant's rig
    at the model's timestep.
    """
    the_rig = _rig(spec.variant)
    dt = float(the_rig.model.opt.timestep)
    loaded = _loaded(spec.record.source, dt, spec.duration_s)

    def base(pga: float | None) -> shake.BaseMotion:
        return shake.base_motion(loaded.motion, spec.component, loaded.duration_s, dt, pga,
                                 loaded.vertical_ratio, loaded.baseline)

    unit = base(None)
    scale = spec.level_g / intensity_g(unit, spec.im)
    applied = base(scale * unit.pga_g)
    result = shake.shake(the_rig, applied)
    doc = shake.summary(the_rig, result)
    row: dict[str, Any] = {
        "record_key": spec.record.key,
        "record": doc["record"],
        "im_g": spec.level_g,
        "im_applied_g": intensity_g(applied, spec.im),
        "scale_factor": applied.pga_g / unit.pga_g,
    }
    row.update({k: doc[k] for k in PEAK_KEYS})
    row["exceeded"] = int(spec.limit_state.reached(doc))
    row["wall_time_s"] = doc["wall_time_s"]
    return row


# --- the journal ------------------------------------------------------------------------


def _cell(value: Any) -> str:
    """A CSV cell that reads back exactly: repr for floats, '' for None."""
    if value is None:
        return ""
    if isinstance(value, bool):
        return str(int(value))
    if isinstance(value, float):
        return repr(value)
    return str(value)


def _parse_cell(name: str, text: str) -> Any:
    if name in ("record_key", "record"):
        return text
    if text == "":
        return None
    if name in ("uplift_count", "slack_count", "exceeded"):
        return int(text)
    return float(text)


def _line(row: dict[str, Any]) -> str:
    buf = io.StringIO()
    csv.writer(buf, lineterminator="\n").writerow([_cell(row[c]) for c in COLUMNS])
    return buf.getvalue()


def run_key(record_key: str, level: float) -> tuple[str, str]:
    """A run's identity in the journal: the suite entry and the exact intensity."""
    return record_key, repr(float(level))


class Journal:
    """``runs.csv``: append one row per finished run, flushed and fsynced."""

    def __init__(self, path: Path) -> None:
        self.path = path
        self.rows: dict[tuple[str, str], dict[str, Any]] = {}
        if path.exists():
            self._read()
        self._handle: TextIO | None = None

    def _read(self) -> None:
        raw = self.path.read_bytes()
        complete = raw[: raw.rfind(b"\n") + 1]
        if len(complete) != len(raw):  # a torn last line: the run is redone
            with open(self.path, "r+b") as handle:
                handle.truncate(len(complete))
        lines = complete.decode().splitlines()
        if not lines:
            return
        reader = csv.reader(lines)
        header = next(reader)
        if tuple(header) != COLUMNS:
            raise CraneError(f"{self.path}: not this version's journal (other columns)")
        for number, cells in enumerate(reader, start=2):
            if len(cells) != len(COLUMNS):
                raise CraneError(f"{self.path}: line {number}: {len(cells)} fields, "
                                 f"expected {len(COLUMNS)}")
            row = {c: _parse_cell(c, v) for c, v in zip(COLUMNS, cells, strict=True)}
            self.rows[run_key(row["record_key"], row["im_g"])] = row

    def append(self, row: dict[str, Any]) -> None:
        if self._handle is None:
            new = not self.path.exists() or self.path.stat().st_size == 0
            self._handle = open(self.path, "a", newline="")
            if new:
                self._handle.write(",".join(COLUMNS) + "\n")
        self._handle.write(_line(row))
        self._handle.flush()
        os.fsync(self._handle.fileno())
        self.rows[run_key(row["record_key"], row["im_g"])] = row

    def close(self) -> None:
        if self._handle is not None:
            self._handle.close()
            self._handle = None


# --- executors -------------------------------------------------------------------------


class _Executor:
    """Submit runs and wait for any: a local process pool or a Dask client."""

    workers: int

    def submit(self, spec: RunSpec) -> Any:
        raise NotImplementedError

    def wait_any(self, futures: Iterable[Any]) -> set[Any]:
        raise NotImplementedError

    def close(self) -> None:
        raise NotImplementedError


class _Pool(_Executor):
    def __init__(self, workers: int) -> None:
        methods = multiprocessing.get_all_start_methods()
        ctx = multiprocessing.get_context("forkserver" if "forkserver" in methods else "spawn")
        self.workers = workers
        self._pool = cf.ProcessPoolExecutor(max_workers=workers, mp_context=ctx)

    def submit(self, spec: RunSpec) -> cf.Future:
        return self._pool.submit(run_one, spec)

    def wait_any(self, futures: Iterable[Any]) -> set[Any]:
        return set(cf.wait(list(futures), return_when=cf.FIRST_COMPLETED).done)

    def close(self) -> None:
        self._pool.shutdown(wait=True, cancel_futures=True)


class _Dask(_Executor):
    def __init__(self, address: str) -> None:
        try:
            import distributed
        except ImportError:
            raise CraneError("--scheduler needs Dask distributed: pip install "
                             "'crane_mj[cluster]'") from None
        self._distributed = distributed
        quiet = [logging.getLogger(n) for n in ("distributed", "tornado", "asyncio")]
        levels = [q.level for q in quiet]
        for q in quiet:
            q.setLevel(logging.CRITICAL)
        try:
            self._client = distributed.Client(address, timeout=SCHEDULER_TIMEOUT_S)
        except Exception as exc:  # unreachable, refused, malformed: all one line
            detail = " ".join(str(exc).split()) or type(exc).__name__
            raise CraneError(f"cannot reach Dask scheduler {address}: {detail}") from None
        finally:
            for q, level in zip(quiet, levels, strict=True):
                q.setLevel(level)
        self.workers = max(1, sum(self._client.nthreads().values()))

    def submit(self, spec: RunSpec) -> Any:
        return self._client.submit(run_one, spec, pure=False)

    def wait_any(self, futures: Iterable[Any]) -> set[Any]:
        return set(self._distributed.wait(list(futures), return_when="FIRST_COMPLETED").done)

    def close(self) -> None:
        self._client.close()


# --- progress ----------------------------------------------------------------------------


class Progress:
    """A progress line on a stream (stderr): runs done [/ total], ETA, current record.

    Redrawn in place on a terminal; elsewhere (a log file) one line at most
    every :attr:`interval_s` and at the end.
    """

    def __init__(self, total: int | None, stream: TextIO, cached: int) -> None:
        self.total = total
        self.stream = stream
        self.cached = cached
        self.done = cached
        self.start = time.monotonic()
        self.tty = stream.isatty()
        self.interval_s = 0.1 if self.tty else 5.0
        self._last = -math.inf

    def update(self, current: str, remaining_estimate: float | None = None,
               final: bool = False) -> None:
        """Count one more run done (unless ``final``), ``current``: its record."""
        if not final:
            self.done += 1
        now = time.monotonic()
        if not final and now - self._last < self.interval_s:
            return
        self._last = now
        fresh = self.done - self.cached
        rate = fresh / (now - self.start) if fresh and now > self.start else None
        left = (self.total - self.done) if self.total is not None else remaining_estimate
        eta = "--:--" if rate is None or left is None else _clock(left / rate)
        if self.total:
            width = 24
            fill = round(width * self.done / self.total)
            head = f"[{'#' * fill}{'.' * (width - fill)}] {self.done}/{self.total} runs"
        else:
            head = f"{self.done} runs" + (f" (~{remaining_estimate:.0f} to go)"
                                          if remaining_estimate is not None else "")
        text = f"campaign {head}  ETA {eta}  {current}"
        if self.tty:
            self.stream.write("\r\x1b[2K" + text + ("\n" if final else ""))
        else:
            self.stream.write(text + "\n")
        self.stream.flush()


def _clock(seconds: float) -> str:
    s = int(round(seconds))
    return f"{s // 3600}:{s // 60 % 60:02d}:{s % 60:02d}"


# --- the driver --------------------------------------------------------------------------


def _open_out(out: Path, manifest: dict[str, Any], create: bool = True) -> None:
    """Check that ``out`` is new or holds this campaign (refuse another's); if
    ``create``, make it and write the manifest when missing.
    """
    if out.exists() and not out.is_dir():
        raise CraneError(f"{out}: not a directory")
    path = out / MANIFEST
    if path.exists():
        try:
            found = json.loads(path.read_text())
        except (OSError, ValueError):
            raise CraneError(f"{path}: unreadable campaign manifest; not overwriting") from None
        if found != manifest:
            diff = sorted(k for k in set(found) | set(manifest) if found.get(k) != manifest.get(k))
            raise CraneError(f"{out} holds a different campaign (differs in {', '.join(diff)}); "
                             "use another --out")
        return
    stray = [n for n in OUR_FILES if (out / n).exists()]
    if stray:
        raise CraneError(f"{out} holds campaign files ({', '.join(stray)}) but no manifest; "
                         "not overwriting")
    if not create:
        return
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise CraneError(f"{out}: cannot create: {exc.strerror}") from None
    if not os.access(out, os.W_OK):
        raise CraneError(f"{out}: cannot write: permission denied")
    outputs.write_json(path, manifest)


def execute(campaign: Campaign, out: Path, executor_factory: Callable[[], _Executor],
            stream: TextIO | None = None) -> dict[tuple[str, str], dict[str, Any]]:
    """Run (or resume) ``campaign`` into ``out``; the rows of every planned run.

    Progress goes to ``stream`` (default stderr). The journal's finished runs
    are not repeated. Stripes submit every
    missing (record, level); IDA keeps one run in flight per unfinished record,
    replaying each hunt through the journal first. Rows are journalled as they
    complete.
    """
    _open_out(out, campaign.manifest(), create=False)
    journal = Journal(out / JOURNAL)
    cached = journal.rows
    planned: list[tuple[str, str]] = []
    hunts: dict[str, fragility.HuntFill] = {}
    todo: list[RunSpec] = []
    if campaign.method == "stripes":
        assert campaign.levels is not None
        for rec in campaign.records:
            for level in campaign.levels:
                planned.append(run_key(rec.key, level))
                if planned[-1] not in cached:
                    todo.append(campaign.spec(rec, level))
        total: int | None = len(planned)
    else:
        assert campaign.hunt is not None
        for rec in campaign.records:
            hunts[rec.key] = fragility.HuntFill(campaign.hunt)
        total = None
    by_key = {r.key: r for r in campaign.records}

    def advance(key: str) -> RunSpec | None:
        """Replay a hunt through the journal; the next run to submit, if any."""
        state = hunts[key]
        while (level := state.next_im()) is not None:
            rk = run_key(key, level)
            if rk not in cached:
                return campaign.spec(by_key[key], level)
            planned.append(rk)
            state.tell(level, bool(cached[rk]["exceeded"]))
        return None

    if hunts:
        todo = [s for s in (advance(k) for k in hunts) if s is not None]

    def ida_left() -> float:
        finished = [len(h.evaluations) for h in hunts.values() if h.done]
        typical = float(np.mean(finished)) if finished else 10.0
        return sum(max(typical - len(h.evaluations), 1.0) for h in hunts.values() if not h.done)

    progress = Progress(total, sys.stderr if stream is None else stream,
                        sum(1 for k in planned if k in cached))
    if not todo:
        journal.close()
        return {k: cached[k] for k in planned}
    executor = executor_factory()  # a scheduler that cannot be reached stops here
    try:
        _open_out(out, campaign.manifest())
    except BaseException:
        executor.close()
        raise
    pending: dict[Any, RunSpec] = {}
    try:
        for spec in todo:
            pending[executor.submit(spec)] = spec
        while pending:
            for fut in executor.wait_any(pending):
                spec = pending.pop(fut)
                try:
                    row = fut.result()
                except CraneError as exc:
                    raise CraneError(f"{spec.record.key} at {spec.im} {spec.level_g:g} g: "
                                     f"{exc}") from None
                except Exception as exc:
                    if type(exc).__name__ not in ("BrokenProcessPool", "KilledWorker"):
                        raise
                    raise CraneError(f"a worker process died running {spec.record.key} at "
                                     f"{spec.level_g:g} g ({type(exc).__name__}); finished "
                                     "runs are kept: rerun the same command to resume") from None
                journal.append(row)
                label = f"{row['record']} ({spec.record.key}) at {spec.level_g:.4g} g"
                if hunts:
                    planned.append(run_key(spec.record.key, spec.level_g))
                    hunts[spec.record.key].tell(spec.level_g, bool(row["exceeded"]))
                    nxt = advance(spec.record.key)
                    if nxt is not None:
                        pending[executor.submit(nxt)] = nxt
                    progress.update(label, ida_left())
                else:
                    progress.update(label)
        progress.update("done", 0.0, final=True)
    finally:
        journal.close()
        executor.close()
    return {k: journal.rows[k] for k in planned}


# --- results -----------------------------------------------------------------------------


def sorted_rows(campaign: Campaign, rows: Iterable[dict[str, Any]]) -> list[dict[str, Any]]:
    """Rows in suite order, then by intensity: independent of execution order."""
    order = {r.key: i for i, r in enumerate(campaign.records)}
    return sorted(rows, key=lambda r: (order[r["record_key"]], r["im_g"]))


def analyse(campaign: Campaign, rows: list[dict[str, Any]]) -> dict[str, Any]:
    """The fragility document: the fit (or why none) and its data points."""
    doc: dict[str, Any] = {
        "method": campaign.method,
        "im": campaign.im,
        "im_unit": "g",
        "limit_state": campaign.limit_state.label,
        "limit_state_description": campaign.limit_state.describe(),
        "suite": campaign.suite,
        "variant": campaign.variant,
        "component": campaign.component,
        "runs": len(rows),
    }
    fit: fragility.Fit | None = None
    try:
        if campaign.method == "stripes":
            assert campaign.levels is not None
            levels = list(campaign.levels)
            n = [sum(1 for r in rows if r["im_g"] == x) for x in levels]
            z = [sum(r["exceeded"] for r in rows if r["im_g"] == x) for x in levels]
            doc["stripes"] = [{"im_g": x, "runs": a, "exceeded": b}
                              for x, a, b in zip(levels, n, z, strict=True)]
            fit = fragility.fit_stripes(levels, n, z)
        else:
            assert campaign.hunt is not None
            caps, censored = [], []
            per_record = []
            for rec in campaign.records:
                state = fragility.HuntFill(campaign.hunt)
                mine = {run_key(rec.key, r["im_g"]): r for r in rows
                        if r["record_key"] == rec.key}
                while (level := state.next_im()) is not None:
                    state.tell(level, bool(mine[run_key(rec.key, level)]["exceeded"]))
                name = next(iter(mine.values()))["record"]
                per_record.append({"record_key": rec.key, "record": name,
                                   "capacity_g": state.capacity,
                                   "censored_above_g": state.lo if state.censored else None,
                                   "runs": len(state.evaluations)})
                if state.censored:
                    censored.append(state.lo)
                else:
                    caps.append(state.capacity)
            doc["resolution_g"] = campaign.hunt.resolution
            doc["records"] = per_record
            fit = fragility.fit_capacities(caps, censored)
    except ValueError as exc:
        doc["fit"] = None
        doc["note"] = f"no lognormal fit: {exc}"
        return doc
    doc["fit"] = {"theta_g": fit.theta, "beta": fit.beta, "n": fit.n, "method": fit.method,
                  "censored": fit.censored, "at_bound": fit.at_bound,
                  "log_likelihood": fit.log_likelihood}
    return doc


def empirical_points(doc: dict[str, Any]) -> tuple[np.ndarray, np.ndarray]:
    """The empirical fragility points of a fragility document."""
    if doc["method"] == "stripes":
        s = doc["stripes"]
        return fragility.empirical_stripes([x["im_g"] for x in s], [x["runs"] for x in s],
                                           [x["exceeded"] for x in s])
    caps = [r["capacity_g"] for r in doc["records"] if r["capacity_g"] is not None]
    return fragility.empirical_ida(caps, len(doc["records"]))


def plot(doc: dict[str, Any], path: Path) -> None:
    """The fitted curve and the empirical points, P(LS) against IM."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    x, p = empirical_points(doc)
    fig, ax = plt.subplots(figsize=(7, 4.5), constrained_layout=True)
    label = ("fraction of records reaching it" if doc["method"] == "stripes"
             else "records' capacities (empirical CDF)")
    ax.plot(x, p, "o", color="tab:red", label=label)
    fit = doc.get("fit")
    top = float(np.max(x)) * 1.3 if x.size else 1.0
    if fit is not None:
        top = max(top, fit["theta_g"] * math.exp(2.5 * fit["beta"]))
        grid = np.linspace(top / 400, top, 400)
        ax.plot(grid, fragility.fragility(grid, fit["theta_g"], fit["beta"]), color="tab:blue",
                label=f"lognormal MLE: theta {fit['theta_g']:.3g} g, beta {fit['beta']:.3g}")
    ax.set(xlim=(0, top), ylim=(-0.02, 1.02), xlabel=f"{doc['im']} [g]",
           ylabel=f"P({doc['limit_state']} | IM)",
           title=f"{doc['limit_state_description']}: {doc['suite']}, {doc['method']}, "
           f"{doc['component']}, variant {doc['variant']}")
    ax.legend(loc="lower right")
    outputs.write_atomic(path, lambda handle: fig.savefig(handle, format="png"), mode="wb")
    plt.close(fig)


def write_results(campaign: Campaign, rows: list[dict[str, Any]], out: Path) -> dict[str, Any]:
    """``results.csv`` (sorted rows), ``fragility.json``, ``fragility.png``; the document."""
    ordered = sorted_rows(campaign, rows)

    def write_csv(handle: Any) -> None:
        handle.write(",".join(COLUMNS) + "\n")
        for r in ordered:
            handle.write(_line(r))

    doc = analyse(campaign, ordered)
    outputs.write_atomic(out / RESULTS, write_csv)
    outputs.write_json(out / FRAGILITY_JSON, doc)
    plot(doc, out / FRAGILITY_PNG)
    return doc
