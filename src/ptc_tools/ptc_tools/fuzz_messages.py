"""Mutated copies of valid serialized messages, for the fuzz campaign and the property tests.

A mutation takes a message's CDR bytes and changes them the way a broken or hostile sender
would: cut them short, flip a byte, set a length or count field (any aligned uint32) to an
extreme, write an extreme float, append bytes, or repeat a tail.  Each is deterministic
given its parameters (``kind``, ``position``, ``value``), so a property test can draw them
and shrink them, and the campaign can draw them from a seeded generator.
"""

from __future__ import annotations

import math
import random
import struct

#: The mutations, by name.
KINDS = ("truncate", "flip", "count", "extreme_float", "append", "repeat_tail")
#: Values a length or count field is set to (every uint32 boundary a parser may trip on).
EXTREME_COUNTS = (0, 1, 2, 3, 7, 17, 255, 65535, 2**31 - 1, 2**32 - 1, 100_000, 10_000_000)
#: Floats written over a field (extremes and specials).
EXTREME_FLOATS = (math.nan, math.inf, -math.inf, 1e308, -1e308, 5e-324, 0.0, -0.0, 2.0**63,
                  3600.0 * 24 * 365)
_UINT32 = struct.Struct("<I")
_FLOAT64 = struct.Struct("<d")
CDR_HEADER = 4


def mutate(data: bytes, kind: str, position: int, value: int) -> bytes:
    """``data`` mutated by ``kind`` at ``position`` (taken modulo the length) with ``value``.

    ``value`` indexes the extreme tables (``count``, ``extreme_float``), is the byte XORed
    (``flip``) or the number of bytes added (``append``, ``repeat_tail``).
    """
    size = len(data)
    if size == 0:
        return bytes([value & 0xFF])
    if kind == "truncate":
        return data[:position % size]
    if kind == "flip":
        index = position % size
        return data[:index] + bytes([data[index] ^ ((value % 255) + 1)]) + data[index + 1:]
    if kind == "count":
        count = EXTREME_COUNTS[value % len(EXTREME_COUNTS)]
        return _overwrite(data, position, _UINT32.pack(count))
    if kind == "extreme_float":
        number = EXTREME_FLOATS[value % len(EXTREME_FLOATS)]
        return _overwrite(data, position, _FLOAT64.pack(number))
    if kind == "append":
        return data + bytes((position + i) & 0xFF for i in range(value % 4096 + 1))
    if kind == "repeat_tail":
        tail = data[position % size:]
        return data + tail * (value % 64 + 1)
    raise ValueError(f"unknown mutation {kind!r} (one of {', '.join(KINDS)})")


def _overwrite(data: bytes, position: int, field: bytes) -> bytes:
    """``field`` written over the aligned slot ``position`` picks (appended where none fits)."""
    width = len(field)
    offset = CDR_HEADER + width * (position % max(1, (len(data) - CDR_HEADER) // width))
    if offset + width > len(data):
        return data + field
    return data[:offset] + field + data[offset + width:]


def random_mutation(rng: random.Random, data: bytes) -> tuple[str, bytes]:
    """One mutation drawn from ``rng``: (its kind, the mutated bytes)."""
    kind = rng.choice(KINDS)
    return kind, mutate(data, kind, rng.randrange(1 << 20), rng.randrange(1 << 16))
