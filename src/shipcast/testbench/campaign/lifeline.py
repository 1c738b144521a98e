"""No process outlives the sweep that started it, even when that process is killed (SIGKILL).

Two mechanisms, each enough on its own where it applies:

* :func:`die_with_parent`: on Linux, ``prctl(PR_SET_PDEATHSIG, SIGKILL)`` asks the kernel to kill this
  process when its parent ends.  The ``forkserver`` of a pool (a child of the sweep's process) gets it by
  importing :mod:`shipcast.testbench.campaign.lifeline_preload`, which the pool names as the fork server's preload;
  its workers are children of the fork server and call it in their initializer.
* :func:`watch`: a daemon thread that checks every :data:`POLL_S` seconds whether the sweep's process
  (by pid) still runs, and ends this one (``os._exit``) when it does not: for a worker whose parent is not
  the sweep's process, and where ``prctl`` does not exist.

A process that has exited but is not yet reaped (a zombie) counts as ended.
"""

from __future__ import annotations

import ctypes
import ctypes.util
import os
import signal
import sys
import threading
import time

__all__ = ["die_with_parent", "watch", "die_with", "alive", "POLL_S", "PRELOAD"]

#: seconds between two checks of the watched process
POLL_S = 0.5
#: the module a pool's fork server preloads (it calls :func:`die_with_parent` on import)
PRELOAD = __name__ + "_preload"
_PR_SET_PDEATHSIG = 1


def die_with_parent() -> bool:
    """Have the kernel SIGKILL this process when its parent ends (Linux); False where not available.
    If the parent already ended (this process was re-parented), end now."""
    if not sys.platform.startswith("linux"):
        return False
    parent = os.getppid()
    try:
        libc = ctypes.CDLL(ctypes.util.find_library("c") or "libc.so.6", use_errno=True)
        if libc.prctl(_PR_SET_PDEATHSIG, int(signal.SIGKILL), 0, 0, 0) != 0:
            return False
    except (OSError, AttributeError):
        return False
    if os.getppid() != parent or parent == 1:  # the parent ended before the request took effect
        os._exit(1)
    return True


def alive(pid: int) -> bool:
    """Whether process ``pid`` runs (False for a zombie, which has ended but is not reaped)."""
    try:
        with open(f"/proc/{pid}/stat", "rb") as fh:
            stat = fh.read()
    except FileNotFoundError:
        return False
    except OSError:  # no /proc: ask the kernel
        try:
            os.kill(pid, 0)
        except ProcessLookupError:
            return False
        except PermissionError:
            return True
        return True
    state = stat[stat.rfind(b")") + 2: stat.rfind(b")") + 3]
    return state not in (b"Z", b"X")


def watch(pid: int, *, poll_s: float = POLL_S) -> threading.Thread:
    """Start a daemon thread that ends this process (exit status 1) once ``pid`` no longer runs."""
    def run() -> None:
        while alive(pid):
            time.sleep(poll_s)
        os._exit(1)

    t = threading.Thread(target=run, name=f"shipcast-lifeline-{pid}", daemon=True)
    t.start()
    return t


def die_with(pid: int) -> None:
    """Both mechanisms for a worker: the kernel's parent-death signal, and a watch on the sweep's ``pid``."""
    die_with_parent()
    watch(pid)
