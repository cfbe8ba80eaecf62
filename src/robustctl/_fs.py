"""File-system checks shared by `run`, `reproduce`, `sweep` and `codegen`: output folders, locks, leftovers.

* :func:`check_out` refuses an output path that is a file or lies in a folder this process cannot
  write, before anything runs or is created.
* :class:`Lock` keeps two writers out of one folder: a lock file created exclusively, holding the
  owner's pid and host. A lock left by a process that no longer exists (killed) is taken over,
  with a note on stderr.
* :func:`clean_leftovers` removes the hidden temporary folders and files of writers that died
  (their names carry the writer's pid) and reports each one.
"""
from __future__ import annotations

import errno
import json
import os
import re
import shutil
import socket
import sys
import time
from pathlib import Path

from .errors import ParameterError, RobustCtlError


def note(msg: str) -> None:
    """One line on stderr (what was found and done: a stale lock taken over, a leftover removed)."""
    print(f"robustctl: note: {msg}", file=sys.stderr, flush=True)


def check_out(path, flag: str = "--out") -> Path:
    """``path`` can be (or become) a folder this process writes into; nothing is created."""
    path = Path(path)
    if path.exists() and not path.is_dir():
        raise ParameterError(f"`{flag}` = {str(path)!r}: is an existing file, not a folder. "
                             "Fix: give a folder path (new or existing)")
    probe = path
    while not probe.exists():
        if probe.parent == probe:
            break
        probe = probe.parent
    if probe.exists() and not probe.is_dir():
        raise ParameterError(f"`{flag}` = {str(path)!r}: {str(probe)!r} is a file, so no folder can be made "
                             "under it. Fix: give a path whose parents are folders")
    if probe.exists() and not os.access(probe, os.W_OK | os.X_OK):
        raise ParameterError(f"`{flag}` = {str(path)!r}: {str(probe)!r} is not writable by this user. "
                             "Fix: give a folder you can write to")
    return path


def pid_alive(pid: int) -> bool:
    if pid <= 0:
        return False
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:                  # exists, owned by someone else
        return True
    return True


def _owner_dead(info: dict) -> bool:
    """The lock's owner ran on this host and no longer exists (a lock of another host is kept)."""
    if info.get("host") not in (None, socket.gethostname()):
        return False
    return not pid_alive(int(info.get("pid", -1)))


class Lock:
    """``with Lock(folder / ".lock", "--out 'x'"):`` one writer at a time; a dead owner's lock is taken over."""

    def __init__(self, path, what: str):
        self.path, self.what, self.held = Path(path), what, False

    def acquire(self) -> "Lock":
        info = {"pid": os.getpid(), "host": socket.gethostname(), "started": time.time(), "argv": sys.argv[:4]}
        for _ in range(3):
            try:
                fd = os.open(self.path, os.O_CREAT | os.O_EXCL | os.O_WRONLY, 0o644)
            except FileExistsError:
                try:
                    other = json.loads(self.path.read_text() or "{}")
                except (OSError, ValueError):
                    other = {}                # written half by a writer that died: stale
                if other and not _owner_dead(other):
                    since = time.strftime("%H:%M:%S", time.localtime(other.get("started", 0)))
                    raise ParameterError(
                        f"{self.what}: in use by process {other.get('pid')} on {other.get('host')} (since {since}); "
                        "two writers would mix their files. Fix: wait for it to finish, or give another --out "
                        f"(if that process is gone, delete {str(self.path)!r})") from None
                note(f"{self.what}: took over the lock of process {other.get('pid', '?')}, which no longer runs")
                self.path.unlink(missing_ok=True)
                continue
            try:
                with os.fdopen(fd, "w") as f:
                    f.write(json.dumps(info))
            except BaseException:                 # a full disk: no half-written lock stays behind
                self.path.unlink(missing_ok=True)
                raise
            self.held = True
            return self
        raise RobustCtlError(f"{self.what}: could not take the lock {str(self.path)!r}. Fix: retry")

    def release(self) -> None:
        if self.held:
            self.path.unlink(missing_ok=True)
            self.held = False

    def __enter__(self):
        return self.acquire()

    def __exit__(self, *exc):
        self.release()


def tmp_prefix(name: str) -> str:
    """Prefix of this process's hidden temporary entries for ``name`` (the pid says who made them)."""
    return f".{name}.tmp-{os.getpid()}-"


def clean_leftovers(folder, name: str, what: str) -> list[Path]:
    """Remove ``folder``'s hidden temporaries of ``name`` (``"*"``: of any name) left by writers
    that no longer run; a note on stderr says what was removed."""
    folder = Path(folder)
    removed = []
    if not folder.is_dir():
        return removed
    for p in folder.glob(f".{name}.tmp-*"):
        m = re.search(r"\.tmp-(\d+)-", p.name)
        if m is None:
            continue
        pid = int(m.group(1))
        if pid == os.getpid() or pid_alive(pid):
            continue
        if p.is_dir():
            shutil.rmtree(p, ignore_errors=True)
        else:
            p.unlink(missing_ok=True)
        removed.append(p)
    if removed:
        note(f"{what}: removed {len(removed)} leftover temporary "
             f"{'entry' if len(removed) == 1 else 'entries'} of an interrupted run ({removed[0].name}"
             + (", ..." if len(removed) > 1 else "") + ")")
    return removed


FIXES = {errno.ENOSPC: "free some disk space, or give an --out on another disk",
         errno.EDQUOT: "free some of your disk quota, or give an --out on another disk",
         errno.EROFS: "give a folder on a writable file system",
         errno.EACCES: "give a folder you can write to",
         errno.EPERM: "give a folder you can write to",
         errno.EEXIST: "give a path that is not an existing file",
         errno.ENOTDIR: "give a path whose parents are folders, not files",
         errno.EISDIR: "give a file path, not a folder",
         errno.ENAMETOOLONG: "give a shorter path",
         errno.ENOMEM: "close other programs or use fewer samples"}


def describe_os_error(e: OSError) -> str:
    """One line: what failed, on which path, and the fix."""
    where = f" ({e.filename!r})" if e.filename else ""
    fix = FIXES.get(e.errno, "check the path and the disk, then rerun")
    return f"{e.strerror or type(e).__name__}{where}. Fix: {fix}"
