"""Rerun recording of a run: the rig in 3D moving over time, the channels and the events.

Everything is logged in columns (``send_columns``) on one ``sim_time``
timeline: one call per entity, not per sample. The channels are taken at a
chosen rate (a divisor of the run's), the 3D scene at a display rate. The
scene is drawn from the model: every visual geom (group 2: box, cylinder or
sphere) of a moving body, posed by replaying the recorded qpos through
MuJoCo's kinematics; the static geoms (supports, guide ropes) once. The
trolley is coloured red while it bounces. The events
(:mod:`crane_mj.common.events`) are a text log under ``/events`` and markers
on the channel panels.

Units at this edge: scene in metres, strain in microstrain, displacements in
millimetres, accelerations in m/s^2, forces in N. Entry point: :func:`write_run`;
what is in a recording and its size: ``docs/recordings.md``.
"""

from __future__ import annotations

import shutil
import sys
from collections.abc import Sequence
from pathlib import Path

import mujoco
import numpy as np
import rerun as rr
import rerun.blueprint as rrb

from crane_mj.common import stepping
from crane_mj.common.appearance import VISUAL_GROUP, geom_rgba
from crane_mj.common.errors import CraneError
from crane_mj.common.events import Event
from crane_mj.common.runs import Run
from crane_mj.rig.compiled import Rig

SERIES: dict[str, tuple[str, ...]] = {
    "strain": ("strain_gauge_1_ue", "strain_gauge_2_ue"),
    "acceleration": ("trolley_acc_m_s2", "weight_acc_m_s2"),
    "displacement": ("bridge_mm", "trolley_mm", "weight_mm"),
    "force": ("cord_tension_n", "contact_force_n"),
    "bounce": ("bounce",),
}
"""Time-series panels and the channels each shows (CSV names and units)."""

CHANNEL_RATE_HZ = 500.0
"""Default sample rate of a recording's channels [Hz]: every 10th step of the
5 kHz run, ten times the accelerometers' 50 Hz band; a 60 s shake stays under
20 MB (``docs/recordings.md``)."""

SCENE_RATE_HZ = 120.0
"""Frame rate of a recording's 3D scene [Hz]: a display's, whatever the channels'."""

MARKS: dict[str, tuple[str, str]] = {
    "release": ("displacement", "bridge_mm"),
    "liftoff": ("force", "contact_force_n"),
    "landing": ("force", "contact_force_n"),
    "slack": ("force", "cord_tension_n"),
    "retension": ("force", "cord_tension_n"),
    "strike": ("acceleration", "weight_acc_m_s2"),
    "limit": ("displacement", "bridge_mm"),
}
"""The panel and the channel each event kind is marked on (a drop's or a shake's)."""

MARKER_STYLE: dict[str, tuple[tuple[int, int, int, int], str]] = {
    "release": ((40, 40, 40, 255), "Diamond"),
    "liftoff": ((230, 30, 30, 255), "Up"),
    "landing": ((30, 150, 30, 255), "Down"),
    "slack": ((200, 120, 0, 255), "Cross"),
    "retension": ((30, 90, 200, 255), "Plus"),
    "strike": ((150, 0, 150, 255), "Asterisk"),
    "limit": ((0, 0, 0, 255), "Circle"),
}
"""Colour and marker shape of each event kind's points."""

TROLLEY_COLOR = (217, 140, 38, 255)
BOUNCE_COLOR = (230, 30, 30, 255)


def blueprint(extra_panels: tuple[str, ...] = ()) -> rrb.Blueprint:
    """3D view of the rig beside the time-series panels and the event log."""
    panels = [rrb.TimeSeriesView(origin=f"/channels/{p}", name=p) for p in (*SERIES, *extra_panels)]
    return rrb.Blueprint(
        rrb.Horizontal(
            rrb.Spatial3DView(origin="/rig", name="rig"),
            rrb.Vertical(*panels, rrb.TextLogView(origin="/events", name="events")),
            column_shares=[3, 2],
        ),
        collapse_panels=True,
    )


def _geom_shape(model: mujoco.MjModel, g: int) -> tuple[str, np.ndarray] | None:
    kind = model.geom_type[g]
    size = model.geom_size[g]
    if kind == mujoco.mjtGeom.mjGEOM_BOX:
        return "box", size.copy()
    if kind == mujoco.mjtGeom.mjGEOM_CYLINDER:
        return "cylinder", size[:2].copy()
    if kind == mujoco.mjtGeom.mjGEOM_SPHERE:
        return "sphere", size[:1].copy()
    return None


def _rgba(model: mujoco.MjModel, g: int) -> tuple[int, int, int, int]:
    return tuple(int(round(255 * c)) for c in geom_rgba(model, g))  # type: ignore[return-value]


def _log_shape(rec: rr.RecordingStream, path: str, shape: str, size: np.ndarray, color) -> None:
    if shape == "box":
        rec.log(path, rr.Boxes3D(half_sizes=[size], colors=[color], fill_mode="solid"), static=True)
    elif shape == "cylinder":
        rec.log(
            path,
            rr.Cylinders3D(lengths=[2 * size[1]], radii=[size[0]], colors=[color]),
            static=True,
        )
    else:
        rec.log(path, rr.Ellipsoids3D(half_sizes=[[size[0]] * 3], colors=[color]), static=True)


def _quat_xyzw(wxyz: np.ndarray) -> np.ndarray:
    return np.concatenate([wxyz[..., 1:], wxyz[..., :1]], axis=-1)


def scene_samples(time_s: np.ndarray, rate_hz: float = SCENE_RATE_HZ) -> np.ndarray:
    """Indices of the samples nearest each multiple of ``1 / rate_hz`` [s] from the first."""
    t = np.asarray(time_s, dtype=float)
    dt = float(t[1] - t[0]) if t.size > 1 else 1.0
    count = int(np.floor((t[-1] - t[0]) * rate_hz + 1e-9)) + 1
    index = np.rint(np.arange(count) / (rate_hz * dt)).astype(int)
    return np.unique(np.minimum(index, t.size - 1))


def log_scene(
    rec: rr.RecordingStream,
    rig: Rig,
    run: Run,
    frames: np.ndarray,
    base_offset_m: np.ndarray | None = None,
) -> None:
    """Log the 3D rig at the samples ``frames`` of ``run``, moving geoms as columns.

    The static geoms are logged once. ``base_offset_m`` (one row per sample
    of ``run``, x 3), if given, is the ground's displacement: the whole rig
    is drawn moving with it. The trolley is red in a frame if it is off the
    bridge at any sample from that frame to the next, so that no flight
    falls between frames.
    """
    model = rig.model
    scratch = mujoco.MjData(model)
    times = rr.TimeColumn("sim_time", duration=run.time[frames])
    n = frames.size
    xpos = np.empty((n, model.ngeom, 3))
    xmat = np.empty((n, model.ngeom, 9))
    site_top, site_bottom = model.site("cord_top_site").id, model.site("cord_bottom_site").id
    cord = np.empty((n, 2, 3))
    for i, sample in enumerate(frames):
        scratch.qpos[:] = run.qpos[sample]
        mujoco.mj_kinematics(model, scratch)
        xpos[i] = scratch.geom_xpos
        xmat[i] = scratch.geom_xmat
        cord[i, 0] = scratch.site_xpos[site_top]
        cord[i, 1] = scratch.site_xpos[site_bottom]
    if base_offset_m is not None:
        xpos += base_offset_m[frames, None, :]
        cord += base_offset_m[frames, None, :]
    off = np.maximum.reduceat(run.bounce > 0, np.concatenate([[0], frames[1:]]))
    rec.log("/rig", rr.ViewCoordinates.RIGHT_HAND_Z_UP, static=True)
    trolley_body = model.body("trolley").id
    for g in range(model.ngeom):
        shape = _geom_shape(model, g)
        if shape is None or model.geom_group[g] != VISUAL_GROUP:
            continue
        name = model.geom(g).name or f"geom_{g}"
        path = f"/rig/{model.body(model.geom_bodyid[g]).name}/{name}"
        color = _rgba(model, g)
        if model.geom_bodyid[g] == trolley_body and shape[0] == "box":
            colors = np.where(off[:, None], BOUNCE_COLOR, TROLLEY_COLOR)
            rec.log(path, rr.Boxes3D(half_sizes=[shape[1]], fill_mode="solid"), static=True)
            rec.send_columns(path, indexes=[times], columns=rr.Boxes3D.columns(colors=colors))
        else:
            _log_shape(rec, path, shape[0], shape[1], color)
        moving = model.body_weldid[model.geom_bodyid[g]] != 0
        quat = np.empty((n, 4))
        for i in range(n):
            mujoco.mju_mat2Quat(quat[i], xmat[i, g])
        if moving or base_offset_m is not None:
            rec.send_columns(
                path,
                indexes=[times],
                columns=rr.Transform3D.columns(translation=xpos[:, g], quaternion=_quat_xyzw(quat)),
            )
        else:
            rec.log(
                path,
                rr.Transform3D(translation=xpos[0, g], quaternion=_quat_xyzw(quat[0])),
                static=True,
            )
    rec.log("/rig/cord", rr.LineStrips3D.from_fields(colors=[(230, 230, 50, 255)], radii=[0.002]),
            static=True)
    rec.send_columns("/rig/cord", indexes=[times], columns=rr.LineStrips3D.columns(strips=cord))


def log_channels(
    rec: rr.RecordingStream,
    columns: dict[str, np.ndarray],
    times: rr.TimeColumn,
    panels: dict[str, tuple[str, ...]],
) -> None:
    """Each channel as a scalar column under ``/channels/<panel>/<name>``."""
    for panel, names in panels.items():
        for name in names:
            rec.send_columns(
                f"/channels/{panel}/{name}",
                indexes=[times],
                columns=rr.Scalars.columns(scalars=np.asarray(columns[name], dtype=float)),
            )


def log_events(
    rec: rr.RecordingStream,
    events: Sequence[Event],
    log_path: str,
    time_s: np.ndarray,
    marks: dict[str, tuple[str, np.ndarray]],
) -> None:
    """The events as text-log rows under ``log_path`` and as points on the panels.

    ``marks``: kind -> (entity, channel values at ``time_s``): the events of
    that kind are drawn at ``entity/<kind>`` as points on the channel, its
    value interpolated at each event's time (the channel at its own rate);
    DEBUG events (contact chatter) are in the log only.
    """
    if not events:
        return
    rec.send_columns(
        log_path,
        indexes=[rr.TimeColumn("sim_time", duration=[e.time_s for e in events])],
        columns=rr.TextLog.columns(text=[e.text for e in events],
                                   level=[e.level for e in events]),
    )
    for kind, (entity, values) in marks.items():
        at = np.array([e.time_s for e in events if e.kind == kind and e.level != "DEBUG"])
        if at.size == 0:
            continue
        color, shape = MARKER_STYLE[kind]
        path = f"{entity}/{kind}"
        rec.log(path, rr.SeriesPoints(colors=[color], markers=[shape], names=[kind],
                                      marker_sizes=[6.0]), static=True)
        rec.send_columns(path, indexes=[rr.TimeColumn("sim_time", duration=at)],
                         columns=rr.Scalars.columns(scalars=np.interp(at, time_s, values)))


def channel_every(period_s: float, rate_hz: float) -> int:
    """Samples of period ``period_s`` [s] between a recording's channel samples at ``rate_hz``.

    A CraneError naming ``--rrd-rate`` unless the rate divides ``1 / period_s``.
    """
    try:
        return stepping.steps_per_sample(period_s, rate_hz)
    except CraneError as exc:
        raise CraneError(f"--rrd-rate: {exc}") from None


def rerun_viewer() -> str:
    """Path of the rerun viewer's executable, once a window can open; a CraneError otherwise."""
    from crane_mj.common.viewer import require_display

    require_display("the rerun viewer (--spawn)")
    found = shutil.which("rerun") or shutil.which("rerun", path=str(Path(sys.executable).parent))
    if found is None:
        raise CraneError("--spawn: the rerun viewer's executable 'rerun' is not on PATH")
    return found


def open_recording(rrd_path: Path | None, bp: rrb.Blueprint, recording_id: str,
                   viewer: str | None = None) -> rr.RecordingStream:
    """A recording stream to ``rrd_path`` and/or a new viewer (``viewer``: its executable)."""
    rec = rr.RecordingStream("crane_mj", recording_id=recording_id)
    sinks: list[rr.FileSink | rr.GrpcSink] = []
    if viewer is not None:
        rr.spawn(connect=False, executable_path=viewer)
        sinks.append(rr.GrpcSink())
    try:
        if rrd_path is not None:
            sinks.append(rr.FileSink(rrd_path))
        rec.set_sinks(*sinks, default_blueprint=bp)
    except Exception as exc:  # rerun raises its own error types for I/O
        raise CraneError(f"{rrd_path}: cannot write recording: {exc}") from None
    return rec


def write_run(
    rig: Rig,
    run: Run,
    rrd_path: Path | None,
    viewer: str | None = None,
    extra: dict[str, dict[str, np.ndarray]] | None = None,
    base_offset_m: np.ndarray | None = None,
    events: Sequence[Event] = (),
    channel_rate_hz: float = CHANNEL_RATE_HZ,
    scene_rate_hz: float = SCENE_RATE_HZ,
) -> None:
    """Write ``run`` to the recording ``rrd_path`` and/or stream it to a new viewer.

    ``run`` at its full rate (every step): the channels are written at
    ``channel_rate_hz`` (a divisor of the run's rate), the scene at
    ``scene_rate_hz`` [Hz], the ``events`` at their own times. ``viewer``: the
    rerun executable to spawn (:func:`rerun_viewer`), None for none.
    ``extra`` adds panels: ``{panel: {channel: values at the run's samples}}``.
    ``base_offset_m``: the ground's displacement at the run's samples (n x 3)
    [m]. The caller stages the file (:class:`crane_mj.common.outputs.Outputs`).
    """
    extra = extra or {}
    k = channel_every(float(run.time[1] - run.time[0]), channel_rate_hz)
    rec = open_recording(rrd_path, blueprint(tuple(extra)), f"crane_mj-{run.variant}", viewer)
    columns = run.columns()
    panels = dict(SERIES)
    for panel, chans in extra.items():
        columns.update(chans)
        panels[panel] = tuple(chans)
    times = rr.TimeColumn("sim_time", duration=run.time[::k])
    log_channels(rec, {n: v[::k] for n, v in columns.items()}, times, panels)
    marks = {kind: (f"/channels/{panel}/events", columns[name])
             for kind, (panel, name) in MARKS.items()}
    log_events(rec, events, "/events", run.time, marks)
    log_scene(rec, rig, run, scene_samples(run.time, scene_rate_hz), base_offset_m)
    rec.flush()
    rec.disconnect()
