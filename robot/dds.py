"""Cyclone DDS participant, topics, readers and writers, named the way ROS 2 names them.

A ROS 2 topic ``/iaso/posture`` is the DDS topic ``rt/iaso/posture``; QoS matches ROS 2's
defaults (reliable, volatile, keep last 10) and samples are plain XCDR1, the representation
rmw_cyclonedds uses. The network (interfaces, peers) is configured the Cyclone way, through
``CYCLONEDDS_URI``; the domain id defaults to ``ROS_DOMAIN_ID`` as in ROS 2.
"""

from __future__ import annotations

import os
import re
import threading
from typing import Any

from iaso.errors import UsageError

ROS_TOPIC_PREFIX = "rt"
DEFAULT_TOPIC_PREFIX = "/iaso"
_NAME = re.compile(r"^(/[A-Za-z][A-Za-z0-9_]*)+$")
MAX_DOMAIN_ID = 232  # the DDS port mapping allows 0..232


def check_topic_prefix(prefix: str) -> str:
    """``/iaso`` or ``/robot1/iaso``: ROS 2 name tokens after slashes, no trailing slash."""
    if not _NAME.match(prefix):
        raise UsageError(f"--topic-prefix must look like /iaso or /robot1/iaso (tokens of "
                         f"letters, digits and _ starting with a letter), got {prefix!r}")
    return prefix


def resolve_domain_id(domain_id: int | None) -> int:
    """``domain_id``, else ``ROS_DOMAIN_ID``, else 0; checked against the DDS range."""
    if domain_id is None:
        env = os.environ.get("ROS_DOMAIN_ID", "").strip()
        try:
            domain_id = int(env) if env else 0
        except ValueError as err:
            raise UsageError(f"ROS_DOMAIN_ID must be a whole number, got {env!r}") from err
    if not 0 <= domain_id <= MAX_DOMAIN_ID:
        raise UsageError(f"domain id must be between 0 and {MAX_DOMAIN_ID}, got {domain_id}")
    return domain_id


def dds_topic_name(prefix: str, name: str) -> str:
    """(``/iaso``, ``posture``) -> ``rt/iaso/posture``."""
    return f"{ROS_TOPIC_PREFIX}{check_topic_prefix(prefix)}/{name}"


def ros_qos(*, depth: int = 10, latched: bool = False):
    """ROS 2 default QoS (``latched``: transient local, for state a late joiner needs)."""
    from cyclonedds.qos import Policy, Qos

    durability = Policy.Durability.TransientLocal if latched else Policy.Durability.Volatile
    return Qos(Policy.Reliability.Reliable(max_blocking_time=0),
               Policy.History.KeepLast(depth), durability,
               Policy.DataRepresentation(use_cdrv0_representation=True))


#: Participants and topics are created one at a time in a process: two threads creating
#: the same topic in two participants at once (a fuser node and a peer in one process) failed
#: here now and then with Cyclone's DDS_RETCODE_ERROR "Non specific error".
_CREATING = threading.Lock()


class DdsLink:
    """One DDS participant with ROS 2-named writers and readers (a context manager)."""

    def __init__(self, *, domain_id: int | None = None,
                 topic_prefix: str = DEFAULT_TOPIC_PREFIX) -> None:
        self.domain_id = resolve_domain_id(domain_id)
        self.topic_prefix = check_topic_prefix(topic_prefix)
        self._participant: Any = None
        self._topics: dict[str, Any] = {}

    def __enter__(self) -> DdsLink:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    @property
    def participant(self):
        if self._participant is None:
            from cyclonedds.domain import DomainParticipant

            with _CREATING:
                self._participant = DomainParticipant(self.domain_id)
        return self._participant

    def ros_name(self, name: str) -> str:
        return f"{self.topic_prefix}/{name}"

    def _topic(self, name: str, idl_type: type):
        from cyclonedds.topic import Topic

        dds_name = dds_topic_name(self.topic_prefix, name)
        if dds_name not in self._topics:
            participant = self.participant
            with _CREATING:
                self._topics[dds_name] = Topic(participant, dds_name, idl_type)
        return self._topics[dds_name]

    def writer(self, name: str, idl_type: type, *, depth: int = 10, latched: bool = False):
        """A DataWriter for ROS 2 topic ``<prefix>/<name>``."""
        from cyclonedds.pub import DataWriter

        return DataWriter(self.participant, self._topic(name, idl_type),
                          qos=ros_qos(depth=depth, latched=latched))

    def reader(self, name: str, idl_type: type, *, depth: int = 10):
        from cyclonedds.sub import DataReader

        return DataReader(self.participant, self._topic(name, idl_type),
                          qos=ros_qos(depth=depth))

    def close(self) -> None:
        """Delete the participant and everything it owns (idempotent)."""
        self._topics.clear()
        if self._participant is not None:
            # dds_delete of a participant deletes its topics, readers and writers too;
            # cyclonedds exposes it only as the entity's finaliser
            participant, self._participant = self._participant, None
            participant.__del__()
