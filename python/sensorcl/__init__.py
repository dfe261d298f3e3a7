"""SensorCL for Python: ray-traced camera, lidar, radar and depth camera, and GPS,
IMU and magnetometer, on any OpenCL device.

Two ways in:

* Scenario files, as ``sensorcl run`` runs them::

      sim = sensorcl.load_scenario("scenarios/quickstart.json")
      for frame in sim.run(seconds=2, out="out", seed=7):
          if "points" in frame:
              xyz = frame["points"][["x", "y", "z"]]

* The C++ API mirrored: a Scene, a World (or an ExternalWorld fed from your
  own physics), sensors built with keyword arguments (the keys of a rig
  file's sensor entry, presets included), a SensorManager stepped with the
  world, and frames from each sensor's access point (``pop()`` or
  ``on_frame(callback)``). python/examples/follow_wall.py is a closed loop.

Frames hand out their channels as read-only NumPy arrays over the frame's
own memory (no copy; ``.copy()`` makes a writable one); an array keeps its
frame alive, so it stays valid after the manager is gone. Errors are
``sensorcl.Error`` with the C++ message, ``.reason`` and ``.where``.
"""
from __future__ import annotations

import json as _json
import os as _os
import pathlib as _pathlib
from typing import Any, Iterator, Optional

import numpy as _np

from ._sensorcl import (  # noqa: F401  (the public API)
    AccessPoint,
    Asset,
    BodyState,
    DeviceSet,
    Error,
    ExternalWorld,
    Frame,
    Material,
    Mesh,
    Pose,
    ReferenceSceneInfo,
    Scene,
    Sensor,
    SensorManager,
    World,
    WorldView,
    enumerate_devices,
    import_asset,
    load_mesh,
    make_box,
    make_cone,
    make_cylinder,
    make_plane,
    make_uv_sphere,
    preset_json,
    preset_names,
    version,
)
from . import _sensorcl

_BIN = _pathlib.Path(__file__).resolve().parent / "bin"
# The model importer (a child process, scene/asset.hpp) ships beside the
# command line in the package; the C++ code looks beside itself otherwise.
if (_BIN / "sensorcl-import").is_file():
    _os.environ.setdefault("SENSORCL_IMPORTER", str(_BIN / "sensorcl-import"))


def _plain(value: Any) -> Any:
    """JSON for NumPy values; anything else json rejects with TypeError."""
    if isinstance(value, _np.ndarray):
        return value.tolist()
    if isinstance(value, _np.generic):
        return value.item()
    if isinstance(value, Pose):
        raise TypeError("a Pose goes in pose=, not in a sensor's parameters")
    raise TypeError(f"{type(value).__name__} is not a sensor parameter value")


def sensor(type: Optional[str] = None, name: Optional[str] = None, body: int = 0, *,
           preset: Optional[str] = None, pose: Optional[Pose] = None,
           xyz_m=None, rpy_deg=None, quaternion_wxyz=None,
           rate_hz: Optional[float] = None, lag_s: Optional[float] = None,
           window_s: Optional[float] = None, offset_s: Optional[float] = None,
           noise: Optional[dict] = None, filters: Optional[list] = None,
           frame_id: Optional[str] = None, files: Optional[bool] = None, mcap: Optional[bool] = None,
           **params: Any) -> Sensor:
    """A sensor, from the keys of a rig file's sensor entry
    (schema/sensorcl-1.schema.json, $defs/sensor; README "Scenario files").

    type      "lidar", "camera", "depth_camera", "gps", "imu", "magnetometer"
              (or left out with a preset that gives it)
    preset    a preset's name (sensorcl.preset_names()); its keys come first,
              the arguments given here win key by key
    body      the body id it is mounted on; pose (a Pose, sensor-to-body) or
              xyz_m with rpy_deg (degrees, R = Rz(yaw) Ry(pitch) Rx(roll)) or
              quaternion_wxyz
    rate_hz, lag_s, window_s, offset_s   its timing
    noise     the entry's "noise" object; filters its "filters" list
    **params  the entry's "params": columns=900, hfov_deg=360, lens={...} ...

    Every key is checked as in a file: an unknown key, a wrong type or a value
    out of range raises sensorcl.Error naming it.
    """
    entry: dict[str, Any] = {}
    if type is not None:
        entry["type"] = type
    if preset is not None:
        entry["preset"] = preset
    entry["name"] = name
    mount: dict[str, Any] = {"body": "body"}
    if pose is not None:
        if xyz_m is not None or rpy_deg is not None or quaternion_wxyz is not None:
            raise TypeError("give pose= or xyz_m / rpy_deg / quaternion_wxyz, not both")
        pose = Pose(pose) if not isinstance(pose, Pose) else pose
        xyz_m, quaternion_wxyz = pose.position, pose.quaternion_wxyz
    for key, value in (("xyz_m", xyz_m), ("rpy_deg", rpy_deg), ("quaternion_wxyz", quaternion_wxyz)):
        if value is not None:
            mount[key] = value
    entry["mount"] = mount
    timing = {k: v for k, v in (("rate_hz", rate_hz), ("lag_s", lag_s), ("window_s", window_s),
                                ("offset_s", offset_s)) if v is not None}
    if timing:
        entry["timing"] = timing
    if params:
        entry["params"] = params
    if noise is not None:
        entry["noise"] = noise
    if filters is not None:
        entry["filters"] = filters
    if frame_id is not None:
        entry["frame_id"] = frame_id
    outputs = {k: v for k, v in (("files", files), ("mcap", mcap)) if v is not None}
    if outputs:
        entry["outputs"] = outputs
    if not isinstance(body, (int, _np.integer)) or isinstance(body, bool):
        raise TypeError(f"body must be a body id (int), not {body.__class__.__name__}")
    where = f"sensorcl.sensor({name!r})"
    return _sensorcl._sensor_from_json(_json.dumps(entry, default=_plain), int(body), where)


def _typed(sensor_type: str):
    def make(name: str, body: int = 0, **kwargs: Any) -> Sensor:
        return sensor(sensor_type, name, body, **kwargs)
    make.__name__ = sensor_type
    make.__qualname__ = sensor_type
    make.__doc__ = (f"A {sensor_type.replace('_', ' ')}: sensorcl.sensor({sensor_type!r}, name, body, **kwargs). "
                    f"Its parameters are the \"{sensor_type}_params\" keys of the schema, as keyword arguments.")
    return make


lidar = _typed("lidar")
camera = _typed("camera")
depth_camera = _typed("depth_camera")
gps = _typed("gps")
imu = _typed("imu")
magnetometer = _typed("magnetometer")
radar = _typed("radar")


def add_filter(target: Sensor, filter_type: str, **keys: Any) -> Sensor:
    """Appends a filter ($defs/filter: "pixel_noise", "srgb", "to_rgba8", ...)
    to a sensor's chain; returns the sensor."""
    target._add_filter_json(_json.dumps({"type": filter_type, **keys}, default=_plain))
    return target


_POINT_FIELDS = [("x", "<f4"), ("y", "<f4"), ("z", "<f4"), ("intensity", "<f4"), ("ring", "<u4"),
                 ("time", "<f4"), ("return", "<u4"), ("instance", "<u4"), ("class", "<u4")]


def lidar_points(frame: Frame) -> _np.ndarray:
    """The valid returns of a lidar frame as one structured array (a copy):
    x, y, z (sensor frame at the point's time), intensity, ring, time,
    return, and the instance and class ids of the surface hit."""
    points = frame["points"]
    valid = points["valid"] > 0
    out = _np.empty(int(valid.sum()), dtype=_POINT_FIELDS)
    for field in ("x", "y", "z", "intensity", "ring", "time", "return"):
        out[field] = points[field][valid]
    out["instance"] = frame["instance"].reshape(-1)[valid]
    out["class"] = frame["class"].reshape(-1)[valid]
    return out


# In the order of the "detections" floats (SCL_RADAR_DET_* in kernels/radar_types.h); "valid" follows.
_DETECTION_FIELDS = ["x", "y", "z", "range", "azimuth", "elevation", "radial_velocity", "rcs_dbsm", "snr_db"]
_DETECTION_VALID = len(_DETECTION_FIELDS)


def radar_detections(frame: Frame) -> _np.ndarray:
    """The valid detections of a radar frame as one structured array (a
    copy): x, y, z (sensor frame), range, azimuth, elevation, radial_velocity
    (negative approaching), rcs_dbsm, snr_db, and the instance and class ids
    of the strongest contributor (sensors/radar.hpp)."""
    d = frame["detections"]
    valid = d[:, _DETECTION_VALID] > 0
    out = _np.empty(int(valid.sum()), dtype=[(f, "<f4") for f in _DETECTION_FIELDS] +
                    [("instance", "<u4"), ("class", "<u4")])
    for i, field in enumerate(_DETECTION_FIELDS):
        out[field] = d[valid, i]
    out["instance"] = frame["instance"].reshape(-1)[valid]
    out["class"] = frame["class"].reshape(-1)[valid]
    return out


# In the order of the "objects" floats (RadarObjectField in sensors/radar_clusters.hpp); "members" and
# "valid" follow.
_OBJECT_FIELDS = ["x", "y", "z", "range", "azimuth", "radial_velocity", "rcs_dbsm", "extent"]
_OBJECT_MEMBERS, _OBJECT_VALID = len(_OBJECT_FIELDS), len(_OBJECT_FIELDS) + 1


def radar_objects(frame: Frame) -> _np.ndarray:
    """The objects a "radar_clusters" filter found in a radar frame, as one
    structured array (a copy): x, y, z (members' mean, sensor frame), range,
    azimuth, mean radial_velocity, rcs_dbsm (summed), extent, members, and
    the instance most members came from (sensors/radar_clusters.hpp)."""
    o = frame["objects"]
    valid = o[:, _OBJECT_VALID] > 0
    out = _np.empty(int(valid.sum()), dtype=[(f, "<f4") for f in _OBJECT_FIELDS] +
                    [("members", "<u4"), ("instance", "<u4")])
    for i, field in enumerate(_OBJECT_FIELDS):
        out[field] = o[valid, i]
    out["members"] = o[valid, _OBJECT_MEMBERS].astype("<u4")
    out["instance"] = frame["object_instance"].reshape(-1)[valid]
    return out


class Simulation:
    """A scenario file, loaded as ``sensorcl run`` loads it (load_scenario)."""

    def __init__(self, scenario: "_sensorcl._Scenario"):
        self._scenario = scenario
        #: After a run: seed, simulated and wall seconds, frames per sensor,
        #: the device plan, and the summary text ``sensorcl run`` prints;
        #: ``stopped`` is True when the loop ended before ``duration_s``.
        self.summary: Optional[dict] = None

    @property
    def file(self) -> _pathlib.Path:
        return _pathlib.Path(self._scenario.file)

    @property
    def sensors(self) -> list[Sensor]:
        return self._scenario.sensors

    @property
    def bodies(self) -> list[str]:
        return self._scenario.bodies

    def body_state(self, body: str) -> BodyState:
        return self._scenario.body_state(body)

    def run(self, seconds: Optional[float] = None, *, seed: Optional[int] = None,
            devices: Optional[int] = None, out=None, files: Optional[bool] = None,
            mcap: Optional[bool] = None) -> Iterator[Frame]:
        """Runs the scenario once (the file's "run" settings unless given) and
        yields every frame as it becomes available, in delivery order: the
        frames ``sensorcl run`` records, with the same bytes. Outputs go under
        ``out`` as with the command line (files=False, mcap=False: none but
        plan.txt). The devices open and the outputs are created at this call;
        stopping early (break) closes the outputs with the frames so far."""
        run = self._scenario._start(seconds, seed, devices, None if out is None else _os.fspath(out), files, mcap)
        return self._frames(run)

    def _frames(self, run) -> Iterator[Frame]:
        try:
            yield from run.take()  # the update at t = 0
            while not run.done:
                run.step()
                yield from run.take()
        except GeneratorExit:
            # Stopped early (a break): the frames so far are recorded, the outputs closed.
            self.summary = run.finish()
            raise
        except BaseException:
            # An error (a device, a disk, a callback): as the command line does, the
            # outputs are closed with what was written, and the error comes out.
            run.close()
            raise
        self.summary = run.finish()
        yield from run.take()  # due at the last step, finished by the flush


def load_scenario(path, rig=None) -> Simulation:
    """Reads a scenario file (and a rig file replacing its "rig", if given);
    sensorcl.Error names the file and the JSON pointer of what is wrong."""
    return Simulation(_sensorcl._load_scenario(_os.fspath(path), "" if rig is None else _os.fspath(rig)))


__version__ = version()
