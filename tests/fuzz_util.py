"""Byte damage shared by the fuzz tests (hypothesis strategies): a file cut short, or with bytes changed."""

from __future__ import annotations

from hypothesis import strategies as st


def truncated(data: bytes):
    return st.integers(0, max(len(data) - 1, 0)).map(lambda k: data[:k])


def mutated(data: bytes):
    """``data`` with one to eight bytes replaced."""
    changes = st.lists(st.tuples(st.integers(0, len(data) - 1), st.integers(0, 255)), min_size=1, max_size=8)

    def apply(pairs):
        out = bytearray(data)
        for at, byte in pairs:
            out[at] = byte
        return bytes(out)

    return changes.map(apply)
