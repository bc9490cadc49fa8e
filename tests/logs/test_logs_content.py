"""What an MCAP log of a run holds, and that it reads back as what was flown.

References: docs/logs.md (one MCAP per run with configuration and
versions as metadata, the vehicle model as an attachment, named topics,
foxglove.FrameTransforms each frame and one frame-locked foxglove.SceneUpdate,
protobuf encoding, MuJoCo (w, x, y, z) against Foxglove (x, y, z, w),
each message's timestamp equal to its log time, numbers at ~500 Hz and 3D at
~60 Hz) and the logging brief of (topic names, rates, CSV/npz export,
determinism, re-posing the logged model). Expected values come from the
in-memory results of the same run, from MuJoCo itself or from the spec,
never from the logger's own output.
"""
from __future__ import annotations

import csv
import datetime as dt
import importlib.metadata
import json
import re
import subprocess
import sys
from pathlib import Path

import mujoco
import numpy as np
import pytest
from foxglove_schemas_protobuf.FrameTransforms_pb2 import FrameTransforms
from foxglove_schemas_protobuf.SceneUpdate_pb2 import SceneUpdate
from mcap.reader import make_reader

import fwuav_mj
from fwuav_mj.logs import load, transforms
from fwuav_mj.logs.replay import model_from_run, repose
from fwuav_mj.logs.schema import MESSAGES, message_class
from fwuav_mj.logs.writer import FlightLogger
from fwuav_mj.sim.config import FlightConfig
from fwuav_mj.sim.simulation import Simulation

OWN_TOPICS = {"/state": "State", "/wings": "Wings", "/wings/strips": "WingStrips", "/tail": "Tail", "/wind": "Wind"}
ALL_TOPICS = {"/state", "/wings", "/wings/strips", "/tail", "/wind", "/tf", "/scene"}
CHILDREN = ("wing_left", "wing_right", "tail")
DT = 1e-3


@pytest.fixture(autouse=True)
def _no_callback_left_behind():
    """Hygiene only: a failing test must not leave the passive callback installed."""
    yield
    if mujoco.get_mjcb_passive() is not None:
        mujoco.set_mjcb_passive(None)


def _fly_in_memory(vehicle, path, background):
    sim = Simulation(vehicle, FlightConfig.from_case(vehicle, "trim-3hz", duration_s=2.0))
    lg = FlightLogger(sim, path, background=background)
    res = sim.run(progress=False, observer=lg)
    lg.finish(res)
    return sim, res


@pytest.fixture(scope="module")
def flown(vehicle, tmp_path_factory):
    """One 2 s trim-3hz run logged with the default (background) writer."""
    path = tmp_path_factory.mktemp("logs") / "trim.mcap"
    sim, res = _fly_in_memory(vehicle, path, background=True)
    return dict(path=path, sim=sim, res=res, summary=res.summary.to_dict(), run=load(path))


def _raw_messages(path):
    """{topic: [(log_time, publish_time, bytes)]} read with the seeking reader."""
    out = {}
    with open(path, "rb") as fh:
        for _schema, channel, msg in make_reader(fh).iter_messages(log_time_order=False):
            out.setdefault(channel.topic, []).append((msg.log_time, msg.publish_time, msg.data))
    return out


def _close(actual, expected, rel=1e-12):
    """Equal to `rel` relative to the size of the expected series."""
    expected = np.asarray(expected, float)
    scale = max(float(np.max(np.abs(expected))), 1e-300)
    np.testing.assert_allclose(actual, expected, rtol=rel, atol=rel * scale)


# ------------------------------------------------------------ 1. round trip

@pytest.mark.parametrize("background", [True, False], ids=["writer-process", "in-process"])
def test_logged_state_equals_in_memory_results(vehicle, tmp_path, background):
    """docs/logs.md: a 2 s run loaded back equals the
    in-memory FlightResult to float precision at the logged times (500 Hz with
    dt = 1 ms: every 2nd step): airspeed, AoA, pitch, CG position, body rates
    on /state, flap angles on /wings, the tail angle on /tail; and the run_end
    summary equals res.summary.to_dict().
    Holds for the writer process and for the in-process writer alike."""
    path = tmp_path / "run.mcap"
    _sim, res = _fly_in_memory(vehicle, path, background)
    run = load(path)
    assert run.complete and run.status == "ok"
    st = run["/state"]
    sel = np.arange(0, res.t_s.size, 2)
    assert len(st) == sel.size == 1001
    # log time is in integer ns: equal to the step time to the ns rounding
    np.testing.assert_allclose(st.t_s, res.t_s[sel], rtol=0, atol=1e-9)
    _close(st["airspeed_mps"], res.airspeed_mps[sel])
    _close(st["aoa_deg"], np.degrees(res.aoa_rad[sel]))
    _close(st["euler_deg"][:, 1], np.degrees(res.pitch_rad[sel]))
    _close(st["position_w_m"], res.com_w_m[sel])
    _close(st["altitude_m"], res.com_w_m[sel, 2])
    _close(st["omega_b_radps"], res.omega_b_radps[sel])
    wings, tail = run["/wings"], run["/tail"]
    np.testing.assert_array_equal(wings.t_s, st.t_s)
    _close(wings["flap_angle_rad"], res.flap_angle_rad[sel])
    _close(tail["angle_deg"], np.degrees(res.tail_angle_rad[sel]))
    assert run.summary == res.summary.to_dict()


# ------------------------------------------------------- 2. topics, schemas

def test_topics_schemas_and_encodings(flown):
    """docs/logs.md: topics exactly /state, /wings,
    /wings/strips, /tail, /wind, /tf, /scene; protobuf everywhere; /tf is
    foxglove.FrameTransforms, /scene foxglove.SceneUpdate, the own topics
    fwuav.State, fwuav.Wings, fwuav.WingStrips, fwuav.Tail, fwuav.Wind; the file is
    indexed (seeking reader's summary) and /scene has exactly one message."""
    with open(flown["path"], "rb") as fh:
        summary = make_reader(fh).get_summary()
    assert summary is not None
    channels = {c.topic: c for c in summary.channels.values()}
    assert set(channels) == ALL_TOPICS
    schema_of = {t: summary.schemas[c.schema_id] for t, c in channels.items()}
    for topic, c in channels.items():
        assert c.message_encoding == "protobuf", topic
        assert schema_of[topic].encoding == "protobuf", topic
    assert schema_of["/tf"].name == "foxglove.FrameTransforms"
    assert schema_of["/scene"].name == "foxglove.SceneUpdate"
    for topic, msg in OWN_TOPICS.items():
        assert schema_of[topic].name == f"fwuav.{msg}"
    counts = summary.statistics.channel_message_counts
    assert counts[channels["/scene"].id] == 1
    assert all(counts[channels[t].id] > 0 for t in ALL_TOPICS)


def test_own_messages_decode_with_the_schema_fields(flown):
    """docs/logs.md: the project's protobuf messages hold the numbers as
    double / repeated double fields (MESSAGES in log_schema), with array
    lengths fixed by the run (qpos: nq, strips: strips per wing); each
    message's own time field equals its log time (to the ns of the log time)."""
    sim = flown["sim"]
    raw = _raw_messages(flown["path"])
    lengths = dict(nq=sim.model.nq, strips=sim.wing.n_stations)
    for topic, name in OWN_TOPICS.items():
        cls = message_class(name)
        fields = dict(MESSAGES[name])
        for log_t, pub_t, data in raw[topic][:: max(1, len(raw[topic]) // 50)]:
            m = cls.FromString(data)
            assert abs(m.t_s * 1e9 - log_t) <= 0.5 + 1e-6, topic
            assert pub_t == log_t, topic
            for f, n in fields.items():
                if n is None:
                    continue
                n = lengths.get(n, n)
                assert len(getattr(m, f)) == n, (topic, f)


def test_tf_timestamps_frames_and_quaternion_order(flown):
    """docs/logs.md: /tf transforms carry the log time
    as their timestamp; the tree is world -> fuselage -> wing_left,
    wing_right, tail -> rudder (the fin on its hinge); the world -> fuselage rotation is MuJoCo's (w, x, y, z)
    written as Foxglove's (x, y, z, w): at the times /state is also logged,
    rotation (x, y, z, w) = quat_wxyz[[1, 2, 3, 0]] and translation =
    fuselage_position_w_m."""
    raw = _raw_messages(flown["path"])
    st = flown["run"]["/state"]
    st_ns = np.round(st.t_s * 1e9).astype(np.int64)
    by_ns = {int(t): i for i, t in enumerate(st_ns)}
    matched = 0
    for log_t, pub_t, data in raw["/tf"]:
        msg = FrameTransforms.FromString(data)
        edges = {(tr.parent_frame_id, tr.child_frame_id) for tr in msg.transforms}
        assert edges == {("world", "fuselage"), ("fuselage", "wing_left"), ("fuselage", "wing_right"),
                         ("fuselage", "tail"), ("tail", "rudder")}
        for tr in msg.transforms:
            assert tr.timestamp.seconds * 1_000_000_000 + tr.timestamp.nanos == log_t
        assert pub_t == log_t
        i = by_ns.get(log_t)
        if i is None:
            continue
        fus = next(tr for tr in msg.transforms if tr.child_frame_id == "fuselage")
        q = st["quat_wxyz"][i]
        assert (fus.rotation.x, fus.rotation.y, fus.rotation.z, fus.rotation.w) == (q[1], q[2], q[3], q[0])
        p = st["fuselage_position_w_m"][i]
        assert (fus.translation.x, fus.translation.y, fus.translation.z) == tuple(p)
        matched += 1
    # /tf every 17 steps, /state every 2: they meet every 34 ms over 2 s
    assert matched >= 50


def test_scene_is_one_frame_locked_update_drawing_each_body(flown):
    """docs/logs.md: one frame-locked foxglove.SceneUpdate with the
    vehicle geometry drawn as primitives (the 3D panel does not read MJCF),
    each entity attached to a frame that /tf publishes."""
    raw = _raw_messages(flown["path"])
    assert len(raw["/scene"]) == 1
    scene = SceneUpdate.FromString(raw["/scene"][0][2])
    assert len(scene.entities) >= 1
    frames = {"world", "fuselage", *CHILDREN, "rudder"}
    for ent in scene.entities:
        assert ent.frame_locked, ent.id
        assert ent.frame_id in frames, ent.frame_id
        n_prims = (len(ent.triangles) + len(ent.cubes) + len(ent.spheres) + len(ent.cylinders)
                   + len(ent.lines) + len(ent.models) + len(ent.arrows))
        assert n_prims > 0, ent.id
        for tri in ent.triangles:   # indexed: three indices a triangle, each to a point
            assert len(tri.indices) % 3 == 0 and len(tri.indices) > 0
            assert max(tri.indices) < len(tri.points)
    assert {"fuselage", "wing_left", "wing_right"} <= {e.frame_id for e in scene.entities}


# ------------------------------------------------------------- 3. metadata

def test_run_start_metadata(flown):
    """docs/logs.md: run_start holds the full
    configuration, the vehicle parameters, the versions of fwuav-mj, mujoco,
    numpy and mcap, a git commit key, the start time, the integrator and the
    timestep."""
    run, sim = flown["run"], flown["sim"]
    start = run.start
    assert run.config == json.loads(json.dumps(sim.config.to_dict()))
    params = json.loads(start["vehicle_parameters"])
    assert set(params) == set(sim.vehicle.params)
    for k, p in sim.vehicle.params.items():
        assert params[k]["value"] == json.loads(json.dumps(p.value)), k
        assert params[k]["unit"] == p.unit, k
    assert start["version_fwuav-mj"] == importlib.metadata.version("fwuav-mj")
    assert start["version_mujoco"] == mujoco.__version__
    assert start["version_numpy"] == np.__version__
    assert start["version_mcap"] == importlib.metadata.version("mcap")
    assert "git_commit" in start
    assert re.fullmatch(r"[0-9a-f]{40}(-dirty)?|None", start["git_commit"]), start["git_commit"]
    t0 = dt.datetime.fromisoformat(start["start_time_utc"])
    assert t0.tzinfo is not None
    assert abs((dt.datetime.now(dt.UTC) - t0).total_seconds()) < 3600
    assert "IMPLICITFAST" in start["integrator"].upper()
    assert float(start["timestep_s"]) == DT
    assert start["case"] == "trim-3hz"


def test_run_end_metadata(flown):
    """docs/logs.md ("a readable file that says how it ended"): run_end
    holds the status and the summary."""
    run = flown["run"]
    assert run.end["status"] == "ok"
    assert json.loads(run.end["summary"]) == flown["summary"]


def test_attachments_compiled_mjcf_and_vehicle_file(flown, vehicle_path):
    """docs/logs.md ("the vehicle model as an attachment")
    item 3: the compiled MJCF loads with MjModel.from_xml_string and is the
    flown model (same bodies, joints, actuators, timestep, integrator); the
    vehicle TOML attachment is byte-equal to the vehicle file."""
    run, sim = flown["run"], flown["sim"]
    assert "cleo11_compiled.xml" in run.attachments
    m = mujoco.MjModel.from_xml_string(run.attachments["cleo11_compiled.xml"].decode())
    ref = sim.model
    assert (m.nq, m.nv, m.nbody, m.njnt, m.nu) == (ref.nq, ref.nv, ref.nbody, ref.njnt, ref.nu)
    assert [m.body(i).name for i in range(m.nbody)] == [ref.body(i).name for i in range(ref.nbody)]
    assert m.opt.timestep == ref.opt.timestep and m.opt.integrator == ref.opt.integrator
    np.testing.assert_allclose(m.body_mass, ref.body_mass, rtol=1e-6)
    assert run.attachments[Path(vehicle_path).name] == Path(vehicle_path).read_bytes()


# ----------------------------------------------------------------- 4. rates

def _spacing(t):
    d = np.diff(t)
    return float(d.min()), float(d.max())


def test_default_rates(flown):
    """docs/logs.md (≈ 500 Hz numbers, ≈ 60 Hz 3D) and the fly
    defaults (500, 100, 60 Hz): /state, /wings, /tail every 2 ms, the strips
    every 10 ms, /tf within 5 % of 60 Hz; all start at t = 0 and share the
    numbers' times."""
    run = flown["run"]
    for topic in ("/state", "/wings", "/tail"):
        lo, hi = _spacing(run[topic].t_s)
        assert abs(lo - 0.002) < 1e-9 and abs(hi - 0.002) < 1e-9, topic
        np.testing.assert_array_equal(run[topic].t_s, run["/state"].t_s)
    lo, hi = _spacing(run["/wings/strips"].t_s)
    assert abs(lo - 0.01) < 1e-9 and abs(hi - 0.01) < 1e-9
    lo, hi = _spacing(run["/tf"].t_s)
    assert lo == pytest.approx(hi, abs=1e-9)
    assert 1.0 / lo == pytest.approx(60.0, rel=0.05)
    for topic in ("/state", "/wings/strips", "/tf"):
        assert run[topic].t_s[0] == 0.0


def test_log_rate_options(tmp_path):
    """LogOptions rates (fly --log-rate, --strip-rate, --tf-rate): rate_hz 100
    gives /state, /wings, /tail every 0.01 s, strip_rate_hz 50 the strips every
    0.02 s, tf_rate_hz 20 /tf every 0.05 s, over a 1 s run (t = 0 ... 1 s);
    run_start records the rates."""
    log = tmp_path / "rates.mcap"
    res = fwuav_mj.fly(case="trim-3hz", duration_s=1.0,
                       log=fwuav_mj.LogOptions(path=log, rate_hz=100.0, strip_rate_hz=50.0, tf_rate_hz=20.0))
    assert res.summary.status == "ok", res.summary.message
    assert res.log_error is None, res.log_error
    run = load(log)
    for topic in ("/state", "/wings", "/tail"):
        t = run[topic].t_s
        assert t.size == 101, topic
        np.testing.assert_allclose(np.diff(t), 0.01, rtol=0, atol=1e-9)
    np.testing.assert_allclose(np.diff(run["/wings/strips"].t_s), 0.02, rtol=0, atol=1e-9)
    t_tf = run["/tf"].t_s
    np.testing.assert_allclose(np.diff(t_tf), 0.05, rtol=0, atol=1e-9)
    assert t_tf.size == 21
    rates = json.loads(run.start["log_rates_hz"])
    assert rates == pytest.approx(dict(numbers=100.0, strips=50.0, tf=20.0), rel=1e-9)


# ----------------------------------------------------------- 7. determinism

def test_identical_runs_give_identical_payloads(tmp_path):
    """Two identical 1 s runs, one in this process and one in a fresh
    process, give byte-identical message payloads and log times on /state,
    /wings, /wings/strips, /tail and /tf (only the metadata's wall-clock
    times may differ): results do not depend on the process."""
    logs = [tmp_path / "a.mcap", tmp_path / "b.mcap"]
    res = fwuav_mj.fly(case="trim-3hz", duration_s=1.0, log=logs[0])
    assert res.summary.status == "ok" and res.log_error is None, res.summary.message
    code = (f"import fwuav_mj; r = fwuav_mj.fly(case='trim-3hz', duration_s=1.0, log={str(logs[1])!r}); "
            "assert r.summary.status == 'ok' and r.log_error is None")
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=180)
    assert r.returncode == 0, r.stderr
    a, b = (_raw_messages(p) for p in logs)
    for topic in ("/state", "/wings", "/wings/strips", "/tail", "/tf"):
        assert len(a[topic]) == len(b[topic]) > 0, topic
        assert [m[0] for m in a[topic]] == [m[0] for m in b[topic]], topic
        assert [m[2] for m in a[topic]] == [m[2] for m in b[topic]], topic


# --------------------------------------------------------------- 9. re-pose

def _common_samples(run):
    """Indices into /state and /tf (fuselage) at equal log times."""
    t_tf, _, _ = transforms(run, "fuselage")
    s_ns = np.round(run["/state"].t_s * 1e9).astype(np.int64)
    t_ns = np.round(t_tf * 1e9).astype(np.int64)
    _, i_s, i_t = np.intersect1d(s_ns, t_ns, return_indices=True)
    assert i_s.size >= 10
    pick = np.linspace(0, i_s.size - 1, 8).astype(int)
    return i_s[pick], i_t[pick]


def _quat_close(a, b, tol):
    a, b = np.asarray(a), np.asarray(b)
    return min(np.max(np.abs(a - b)), np.max(np.abs(a + b))) <= tol


def test_reposed_fuselage_matches_tf(flown):
    """(docs/logs.md: the model attachment and /tf show
    the same vehicle): the compiled MJCF from the log re-posed at logged
    /state qpos puts the fuselage body where /tf's world -> fuselage
    transform says, to 1e-9 (quaternion up to sign)."""
    run = flown["run"]
    model = model_from_run(run)
    data = mujoco.MjData(model)
    _, pos, quat = transforms(run, "fuselage")
    b = model.body("fuselage").id
    for i, k in zip(*_common_samples(run)):
        repose(model, data, run["/state"]["qpos"][i])
        np.testing.assert_allclose(data.xpos[b], pos[k], rtol=0, atol=1e-9)
        assert _quat_close(data.xquat[b], quat[k], 1e-9), (data.xquat[b], quat[k])


@pytest.mark.parametrize("child", CHILDREN)
def test_reposed_child_bodies_match_composed_tf(flown, child):
    """with the compiled MJCF from the log re-posed at logged
    /state qpos, each wing's and the tail's world pose equals the composition
    of /tf's world -> fuselage and fuselage -> child transforms at the same
    time, to 1e-9 (position in m; quaternion up to sign). The composition is
    done here with MuJoCo's own mju_mulQuat and mju_rotVecQuat."""
    run = flown["run"]
    model = model_from_run(run)
    data = mujoco.MjData(model)
    _, fpos, fquat = transforms(run, "fuselage")
    t_c, cpos, cquat = transforms(run, child)
    assert t_c.size == fpos.shape[0]
    b = model.body(child).id
    for i, k in zip(*_common_samples(run)):
        repose(model, data, run["/state"]["qpos"][i])
        p = np.zeros(3)
        mujoco.mju_rotVecQuat(p, cpos[k], fquat[k])
        p += fpos[k]
        q = np.zeros(4)
        mujoco.mju_mulQuat(q, fquat[k], cquat[k])
        err = np.max(np.abs(data.xpos[b] - p))
        assert err <= 1e-9, f"{child} position differs by {err:.3g} m at t = {run['/state'].t_s[i]:.3f} s"
        assert _quat_close(data.xquat[b], q, 1e-9), (data.xquat[b], q)


def test_reposed_rudder_matches_tf_through_the_tail(flown):
    """The rudder (the fin on its hinge) is a child of the tail in /tf: its
    world pose is world -> fuselage -> tail -> rudder composed, to 1e-9."""
    run = flown["run"]
    model = model_from_run(run)
    data = mujoco.MjData(model)
    chain = [transforms(run, name) for name in ("fuselage", "tail", "rudder")]
    b = model.body("rudder").id
    for i, k in zip(*_common_samples(run)):
        repose(model, data, run["/state"]["qpos"][i])
        p, q = np.zeros(3), np.array([1.0, 0.0, 0.0, 0.0])
        for _, pos, quat in chain:
            step = np.zeros(3)
            mujoco.mju_rotVecQuat(step, pos[k], q)
            p = p + step
            q_next = np.zeros(4)
            mujoco.mju_mulQuat(q_next, q, quat[k])
            q = q_next
        assert np.max(np.abs(data.xpos[b] - p)) <= 1e-9
        assert _quat_close(data.xquat[b], q, 1e-9), (data.xquat[b], q)


# ----------------------------------------------------------- 10. CSV / npz

def test_csv_round_trips_the_arrays(flown, tmp_path):
    """run.to_csv writes state.csv, wings.csv, tail.csv and
    wings_strips.csv whose columns (t_s, then field or field[i]) give back
    the loaded arrays to 1e-15 relative (%.17g)."""
    run = flown["run"]
    paths = run.to_csv(tmp_path / "csv")
    names = {p.name for p in paths}
    assert {"state.csv", "wings.csv", "tail.csv", "wings_strips.csv"} <= names
    for topic in OWN_TOPICS:
        p = tmp_path / "csv" / (topic.strip("/").replace("/", "_") + ".csv")
        with p.open() as fh:
            rows = list(csv.reader(fh))
        header, table = rows[0], np.array(rows[1:], dtype=float)
        assert table.shape[0] == len(run[topic])
        col = {h: j for j, h in enumerate(header)}
        np.testing.assert_allclose(table[:, col["t_s"]], run[topic].t_s, rtol=1e-15, atol=0)
        for f, a in run[topic].fields.items():
            if a.ndim == 1:
                np.testing.assert_allclose(table[:, col[f]], a, rtol=1e-15, atol=0, err_msg=f)
            else:
                for j in range(a.shape[1]):
                    np.testing.assert_allclose(table[:, col[f"{f}[{j}]"]], a[:, j], rtol=1e-15, atol=0,
                                               err_msg=f"{topic} {f}[{j}]")


def test_npz_round_trips_exactly(flown, tmp_path):
    """run.to_npz writes one .npz (keys '<topic>/<field>' and
    '<topic>/t_s') that np.load reads back (without pickles) equal to the
    loaded arrays, bit for bit."""
    run = flown["run"]
    path = run.to_npz(tmp_path / "run.npz")
    with np.load(path) as npz:
        for topic in OWN_TOPICS:
            key = topic.strip("/")
            np.testing.assert_array_equal(npz[f"{key}/t_s"], run[topic].t_s)
            for f, a in run[topic].fields.items():
                got = npz[f"{key}/{f}"]
                assert got.dtype == a.dtype and got.shape == a.shape, (topic, f)
                np.testing.assert_array_equal(got, a)
