"""Freed memory kept for the next map: the C heap's policy for a process that makes many maps.

A 100 x 100 SCARA map allocates about 3.6 MB of result and scratch arrays and frees them at its
end.  glibc hands freed memory at the top of its heap back to the kernel once more of it is free
than its trim threshold, which it sets itself to twice the largest block it has freed (here
under 1 MB).  The next map then touches fresh pages: 640 minor page faults a map, 0.7-1.2 ms of a
17 ms map on one thread on a KVM guest, about the same on two threads, where it is time outside
the parallel kernels (2026-12-17, docs/model-notes.md, "Freed memory kept").

:func:`keep_freed` fixes both thresholds instead: freed memory up to :data:`KEEP_BYTES` stays in
the process for the next allocation, and blocks below :data:`HEAP_BLOCK_BYTES` come from the heap
rather than from mmap (whose pages are new on every allocation).  The cost is memory: the
process keeps up to :data:`KEEP_BYTES` it no longer uses.  The command line and the study's
workers call it; a library user making many maps in one process may.  Elsewhere than glibc
(macOS, musl) it does nothing.
"""

from __future__ import annotations

import ctypes
import platform

#: Free memory [bytes] the heap keeps instead of giving it back (glibc's M_TRIM_THRESHOLD).
KEEP_BYTES = 64 * 2**20
#: Blocks [bytes] below this come from the heap, not from mmap (glibc's M_MMAP_THRESHOLD; its
#: largest allowed value on 64-bit Linux, 32 MiB).
HEAP_BLOCK_BYTES = 32 * 2**20

_M_TRIM_THRESHOLD, _M_MMAP_THRESHOLD = -1, -3  # glibc's malloc.h
_state = {"kept": False}


def keep_freed() -> bool:
    """Keep freed memory for the next allocation (see the module's text); True where it took
    effect (glibc), False elsewhere.  Calling it again changes nothing."""
    if _state["kept"]:
        return True
    if platform.libc_ver()[0] != "glibc":
        return False
    mallopt = ctypes.CDLL(None).mallopt
    _state["kept"] = bool(mallopt(_M_TRIM_THRESHOLD, KEEP_BYTES)) and bool(mallopt(_M_MMAP_THRESHOLD, HEAP_BLOCK_BYTES))
    return _state["kept"]


def is_kept() -> bool:
    """Whether :func:`keep_freed` has taken effect in this process."""
    return _state["kept"]
