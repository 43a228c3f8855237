"""Variable-length messages packed end to end (the payloads of many MCAP messages written at once)."""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

__all__ = ["PackedMessages"]


class PackedMessages(NamedTuple):
    """Variable-length messages packed end to end: ``data`` (uint8, 1-D) and each message's length."""

    data: np.ndarray
    lengths: np.ndarray

    @classmethod
    def of(cls, messages: list[bytes]) -> PackedMessages:
        """Pack a list of bytes."""
        return cls(np.frombuffer(b"".join(messages), np.uint8), np.fromiter(map(len, messages), np.int64, len(messages)))

    @property
    def starts(self) -> np.ndarray:
        """Offset of each message in ``data``."""
        s = np.zeros(len(self.lengths), np.int64)
        np.cumsum(self.lengths[:-1], out=s[1:])
        return s

    def __len__(self) -> int:  # type: ignore[override]
        return len(self.lengths)
