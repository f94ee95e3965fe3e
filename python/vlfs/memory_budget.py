"""Whether an allocation fits in this machine's memory, checked before it is made,
so a run too large fails at once with a message saying what to do instead."""

from __future__ import annotations

import os
from pathlib import Path

from .errors import InputError


def available_memory() -> int | None:
    """Bytes of memory available to a new allocation (Linux: ``MemAvailable``;
    elsewhere the physical memory), or ``None`` where it cannot be told."""
    try:
        for line in Path("/proc/meminfo").read_text().splitlines():
            if line.startswith("MemAvailable:"):
                return int(line.split()[1]) * 1024
    except (OSError, ValueError, IndexError):
        pass
    try:
        return os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES")
    except (AttributeError, ValueError, OSError):
        return None


def require_memory(needed: float, what: str, instead: str) -> None:
    """Refuses ``what`` when its ``needed`` bytes exceed the available memory.

    Raises
    ------
    InputError
        Saying how much ``what`` needs, how much there is, and ``instead``.
    """
    available = available_memory()
    if available is not None and needed > available:
        raise InputError(
            f"{what} needs about {needed / 2**30:.1f} GiB, more than the "
            f"{available / 2**30:.1f} GiB available; {instead}"
        )
