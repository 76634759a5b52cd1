"""PX4 ULog export (issue 21): the file against the ULog specification (header, flag bits,
definitions, then the data section, byte for byte accounted for), read back by pyulog (the
reference reader of Flight Review and PlotJuggler) to the precision of each field's type,
its quaternions giving our Euler angles through pyulog's own conversion, and the CLI."""

from __future__ import annotations

import csv
import os
import struct
from pathlib import Path

import numpy as np
import pytest

import uamgpr
from uamgpr import ParameterError
from uamgpr.cli import main
from uamgpr.sim.ulog import MAGIC, TOPICS

pyulog = pytest.importorskip("pyulog")
from pyulog import ULog  # noqa: E402
from pyulog.px4 import PX4ULog  # noqa: E402

SIZES = {"uint64_t": 8, "uint16_t": 2, "float": 4}


@pytest.fixture(scope="module")
def flight() -> uamgpr.SimulationResult:
    sc = uamgpr.scenarios.get("turbulence").with_(duration=2.0, sensors=uamgpr.Sensors.adis16470(seed=3))
    return uamgpr.simulate(sc, uamgpr.Estimator.observer(sc.vehicle, [30.0, 30.0, 30.0]))


@pytest.fixture(scope="module")
def ulg(flight: uamgpr.SimulationResult, tmp_path_factory: pytest.TempPathFactory) -> Path:
    return flight.save_ulog(tmp_path_factory.mktemp("ulog") / "flight.ulg")


def test_the_layout_is_the_specifications(ulg: Path, flight: uamgpr.SimulationResult) -> None:
    data = ulg.read_bytes()
    assert data[:7] == MAGIC and data[7] == 1 and struct.unpack("<Q", data[8:16])[0] == 0
    pos, kinds, formats, added, counts = 16, [], {}, {}, {}
    while pos < len(data):
        size, kind = struct.unpack_from("<HB", data, pos)
        payload = data[pos + 3 : pos + 3 + size]
        assert len(payload) == size  # no message runs past the end
        kind = chr(kind)
        kinds.append(kind)
        if kind == "F":
            name, fields = payload.decode().split(":")
            formats[name] = [f.split(" ") for f in fields.rstrip(";").split(";")]
        elif kind == "A":
            multi, msg_id = struct.unpack_from("<BH", payload)
            assert multi == 0
            added[msg_id] = payload[3:].decode()
        elif kind == "D":
            (msg_id,) = struct.unpack_from("<H", payload)
            topic = added[msg_id]  # every data message follows its topic's subscription
            want = 2 + sum(SIZES[t.split("[")[0]] * (int(t.split("[")[1][:-1]) if "[" in t else 1)
                           for t, _ in formats[topic])  # fmt: skip
            assert size == want, topic
            counts[topic] = counts.get(topic, 0) + 1
        pos += 3 + size
    assert pos == len(data)  # every byte accounted for
    # Flag bits first (40 bytes: no flags, no appended data), then the definitions (info and
    # formats), then the data section.
    assert kinds[0] == "B" and data[16:19] == struct.pack("<HB", 40, ord("B")) and data[19:59] == bytes(40)
    first_a = kinds.index("A")
    assert set(kinds[1:first_a]) == {"I", "F"} and set(kinds[first_a:]) == {"A", "D"}
    assert set(formats) == set(TOPICS) == set(added.values())
    assert counts == dict.fromkeys(TOPICS, len(flight.t))
    assert [f[1] for f in formats["vehicle_attitude"]] == ["timestamp", "timestamp_sample", "q"]


def test_pyulog_reads_the_values_to_their_precision(ulg: Path, flight: uamgpr.SimulationResult) -> None:
    log = ULog(str(ulg))
    assert log.msg_info_dict["sys_name"] == "uamgpr" and log.msg_info_dict["uamgpr_estimator"] == "observer"
    assert {d.name for d in log.data_list} == set(TOPICS)
    us = np.round(flight.t * 1e6).astype(np.uint64)

    def topic(name: str) -> dict[str, np.ndarray]:
        d = log.get_dataset(name).data
        np.testing.assert_array_equal(d["timestamp"], us)
        return d

    f32 = lambda a: np.asarray(a, dtype=np.float32)  # noqa: E731 - the field type's rounding
    rates = topic("vehicle_angular_velocity")
    for i in range(3):
        np.testing.assert_array_equal(rates[f"xyz[{i}]"], f32(flight.measured_rates[:, i]))
    sp = topic("vehicle_rates_setpoint")
    for i, axis in enumerate(("roll", "pitch", "yaw")):
        np.testing.assert_array_equal(sp[axis], f32(flight.rate_command[:, i]))
    motors = topic("actuator_motors")
    for i in range(8):
        np.testing.assert_array_equal(motors[f"control[{i}]"], f32(flight.throttle[:, i]))
    assert all(np.isnan(motors[f"control[{i}]"]).all() for i in range(8, 12))
    est = topic("uamgpr_disturbance_estimate")
    for i in range(3):
        np.testing.assert_array_equal(est[f"estimate[{i}]"], f32(flight.estimate[:, i]))
        np.testing.assert_array_equal(topic("uamgpr_disturbance")[f"lumped[{i}]"], f32(flight.disturbance[:, i]))
        np.testing.assert_array_equal(topic("uamgpr_wind")[f"velocity[{i}]"], f32(flight.wind[:, i]))
    # The NED velocity: the body velocity rotated by the logged attitude quaternion,
    # q v q*, computed here by quaternion products (not the writer's rotation matrix).
    pos = topic("vehicle_local_position")
    q = np.stack([topic("vehicle_attitude_groundtruth")[f"q[{i}]"] for i in range(4)], axis=1).astype(float)
    w, x, y, z = q.T
    v = flight.velocity
    t = 2 * np.cross(q[:, 1:], v)
    ned = v + w[:, None] * t + np.cross(q[:, 1:], t)
    for i, k in enumerate(("vx", "vy", "vz")):
        np.testing.assert_allclose(pos[k], ned[:, i], atol=1e-5 * (1 + np.abs(v).max()))
    np.testing.assert_array_equal(pos["z"], f32(flight.position[:, 2]))


def test_pyulogs_euler_angles_are_ours(ulg: Path, flight: uamgpr.SimulationResult) -> None:
    log = ULog(str(ulg))
    PX4ULog(log).add_roll_pitch_yaw()
    for name, euler in (("vehicle_attitude_groundtruth", flight.euler), ("vehicle_attitude", flight.measured_euler)):
        d = log.get_dataset(name).data
        wrap = lambda a: np.angle(np.exp(1j * a))  # noqa: E731
        for axis, i in (("roll", 0), ("pitch", 1), ("yaw", 2)):
            assert np.abs(wrap(d[axis] - euler[:, i])).max() < 1e-6, (name, axis)


def test_ulog2csv_gives_the_values(ulg: Path, flight: uamgpr.SimulationResult, tmp_path: Path) -> None:
    from pyulog.ulog2csv import convert_ulog2csv  # what the ulog2csv command runs

    convert_ulog2csv(str(ulg), None, str(tmp_path), ",", None, None)
    path = next(tmp_path.glob("*_vehicle_rates_setpoint_0.csv"))
    with path.open() as f:
        rows = list(csv.DictReader(f))
    assert len(rows) == len(flight.t)
    got = np.array([[float(r[k]) for k in ("roll", "pitch", "yaw")] for r in rows])
    np.testing.assert_allclose(got, flight.rate_command, rtol=2**-23, atol=1e-30)


def test_bad_targets_and_empty_flights(flight: uamgpr.SimulationResult, tmp_path: Path,
                                       capsys: pytest.CaptureFixture[str]) -> None:  # fmt: skip
    empty = uamgpr.SimulationResult(scenario=flight.scenario, **{k: v[:0] for k, v in flight.arrays().items()})
    with pytest.raises(ParameterError) as info:
        empty.save_ulog(tmp_path / "e.ulg")
    assert info.value.field == "result" and "no samples" in str(info.value)
    fifo = tmp_path / "fifo.ulg"
    os.mkfifo(fifo)
    with pytest.raises(ParameterError, match="is a FIFO"):
        flight.save_ulog(fifo)
    assert main(["simulate", "case1", "--duration", "0.5", "--out", str(tmp_path / "a.npz"), "--ulog",
                 str(tmp_path / "a.csv")]) == 2  # fmt: skip
    assert "--ulog" in capsys.readouterr().err
    assert main(["simulate", "case1", "--duration", "0.5", "--out", str(tmp_path / "a.npz"), "--ulog",
                 str(tmp_path / "a.ulg")]) == 0  # fmt: skip
    assert ULog(str(tmp_path / "a.ulg")).get_dataset("vehicle_attitude").data["timestamp"].size == 500
