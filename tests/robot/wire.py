"""Test helpers: loopback-only Cyclone DDS, raw wire bytes, IDL -> rosbags messages."""

from __future__ import annotations

import dataclasses
import os
import time
from pathlib import Path

import numpy as np

LOOPBACK_XML = (
    "<CycloneDDS><Domain><General><Interfaces><NetworkInterface name=\"lo\"/></Interfaces>"
    "</General></Domain></CycloneDDS>"
)


def loopback_env(tmp: Path) -> dict[str, str]:
    """Environment for child processes: Cyclone restricted to the loopback interface."""
    cfg = tmp / "cyclonedds-lo.xml"
    cfg.write_text(LOOPBACK_XML)
    env = dict(os.environ)
    env["CYCLONEDDS_URI"] = cfg.as_uri()
    env["GLOG_minloglevel"] = "2"
    return env


def ros_type_of(idl_obj) -> str:
    """``std_msgs::msg::dds_::String_`` -> ``std_msgs/msg/String``."""
    pkg, kind, _dds, name = idl_obj.__idl_typename__.split("::")
    return f"{pkg}/{kind}/{name[:-1]}"


def to_rosbags(typestore, idl_obj):
    """The same message as a rosbags object, built field by field from ``idl_obj``."""
    cls = typestore.types[ros_type_of(idl_obj)]
    values = {}
    for f in dataclasses.fields(idl_obj):
        v = getattr(idl_obj, f.name)
        if hasattr(v, "__idl_typename__"):
            v = to_rosbags(typestore, v)
        elif isinstance(v, list) and v and hasattr(v[0], "__idl_typename__"):
            v = [to_rosbags(typestore, x) for x in v]
        elif isinstance(v, list):
            v = np.array(v, dtype=np.float64)
        values[f.name] = v
    return cls(**values)


def take_raw(reader, expected: int, timeout_s: float = 10.0) -> list[bytes]:
    """Serialized samples exactly as they arrived at ``reader`` (encapsulation header on)."""
    from cyclonedds._clayer import ddspy_take
    from cyclonedds.core import InstanceState, SampleState, ViewState

    mask = SampleState.Any | ViewState.Any | InstanceState.Any
    out: list[bytes] = []
    t_end = time.monotonic() + timeout_s
    while len(out) < expected and time.monotonic() < t_end:
        for data, info in ddspy_take(reader._ref, mask, 64):
            if info.valid_data:
                out.append(bytes(data))
        time.sleep(0.02)
    return out


def wait_matched(writer, timeout_s: float = 10.0) -> None:
    t_end = time.monotonic() + timeout_s
    while not writer.get_matched_subscriptions():
        if time.monotonic() > t_end:
            raise TimeoutError("no reader matched the writer")
        time.sleep(0.02)
