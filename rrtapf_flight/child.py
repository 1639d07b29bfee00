"""Child processes of the flight process: a fresh interpreter and a socket pair to talk over.

``python -m MODULE FD [ARG ...]``, where FD is the child's end of a socket pair wrapped in a
:class:`multiprocessing.connection.Connection` (pickles both ways). A fresh interpreter rather
than a :mod:`multiprocessing` spawn, so a user's script needs no ``if __name__ == "__main__"``
guard (a spawn re-imports the parent's main module). The simulator's process and the link
workers both start this way; each child stops when told to, or when its parent goes away (the
connection closes).
"""

from __future__ import annotations

import socket
import subprocess
import sys
from collections.abc import Sequence
from multiprocessing.connection import Connection


def start_child(
    module: str,
    args: Sequence[str] = (),
    *,
    pass_fds: Sequence[int] = (),
    new_session: bool = False,
) -> tuple[subprocess.Popen, Connection]:
    """Start ``python -m module FD *args``; returns the process and this end's connection.

    ``pass_fds``: more descriptors the child inherits. ``new_session``: the child leaves the
    terminal's process group, so a Ctrl-C or a closed terminal reaches only the parent."""
    parent, child = socket.socketpair()
    try:
        process = subprocess.Popen(
            [sys.executable, "-m", module, str(child.fileno()), *args],
            pass_fds=(child.fileno(), *pass_fds),
            stdin=subprocess.DEVNULL,
            start_new_session=new_session,
        )
    except BaseException:
        parent.close()
        raise
    finally:
        child.close()
    return process, Connection(parent.detach())
