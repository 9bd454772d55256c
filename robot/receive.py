"""Taking samples off a DDS reader one by one, so one undecodable sample costs only itself.

`cyclonedds.sub.DataReader.take` decodes a whole batch and raises on the first bad sample,
losing the good ones with it; here each sample is decoded on its own and a peer that sends
bytes our type cannot decode is logged once and its samples are counted and dropped.
"""

from __future__ import annotations

import logging
import struct

log = logging.getLogger(__name__)
_DECODE_ERRORS = (ValueError, IndexError, TypeError, OverflowError, UnicodeDecodeError,
                  struct.error)


class RawReader:
    """Wraps a `cyclonedds.sub.DataReader` of ``idl_type``."""

    def __init__(self, reader, idl_type: type, batch: int = 64):
        self.reader = reader
        self.idl_type = idl_type
        self.batch = batch
        self.undecodable = 0

    def take(self) -> list:
        """Every sample waiting now (non-blocking), decoded; bad ones dropped."""
        from cyclonedds._clayer import ddspy_take
        from cyclonedds.core import InstanceState, SampleState, ViewState

        mask = SampleState.Any | ViewState.Any | InstanceState.Any
        out = []
        ret = ddspy_take(self.reader._ref, mask, self.batch)
        if isinstance(ret, int):  # a DDS return code: nothing to take
            return out
        for data, info in ret:
            if not info.valid_data:
                continue
            try:
                out.append(self.idl_type.deserialize(data))
            except _DECODE_ERRORS as err:
                self.undecodable += 1
                if self.undecodable == 1:
                    log.warning("%s: a sample could not be decoded (%s: %s); such samples "
                                "are dropped and counted", self.reader.topic.name,
                                type(err).__name__, err)
        return out
