"""The build cache: content-addressed folders with an O_EXCL lock and ready/failed markers.

Layout: ``${XDG_CACHE_HOME:-~/.cache}/hlc/build/<key[:2]>/<key>/``.  The key is a sha256 over
everything that determines the artifacts (compiler_style.md §5.8: generated C, runtime sources
and headers, compiler identity, flags, SUNDIALS record, target, hlc version), so a hit never
needs checking.  Protocol for one entry:

* ``.ready`` exists -> hit (it holds the build log);
* else take ``.lock`` with ``O_CREAT | O_EXCL`` (it records pid and host), build into the
  entry, write ``.ready`` atomically, release the lock;
* on failure write ``.failed`` (with the log) and release: the next run retries instead of
  waiting for a build that will never finish;
* a lock whose owner is dead (same host) is broken; a live owner is waited for until `timeout`,
  then the error says which folder to delete.
"""

from __future__ import annotations

import hashlib
import os
import socket
import time
from contextlib import contextmanager
from pathlib import Path
from typing import Iterable, Iterator

from hlc.diagnostics import error


def cache_root() -> Path:
    """``${XDG_CACHE_HOME:-~/.cache}/hlc/build``."""
    base = os.environ.get("XDG_CACHE_HOME") or str(Path.home() / ".cache")
    return Path(base) / "hlc" / "build"


def digest(parts: Iterable[bytes | str]) -> str:
    """sha256 over length-prefixed parts (so no two part lists collide)."""
    h = hashlib.sha256()
    for part in parts:
        data = part.encode() if isinstance(part, str) else part
        h.update(len(data).to_bytes(8, "little"))
        h.update(data)
    return h.hexdigest()


def entry_dir(key: str, root: Path | None = None) -> Path:
    """The entry's folder, always absolute: the compilers run inside it (cwd)."""
    return Path(root or cache_root()).absolute() / key[:2] / key


def _owner_alive(lock: Path) -> bool:
    try:
        pid_text, host = lock.read_text().split(None, 1)
        pid = int(pid_text)
    except (OSError, ValueError):
        # being written right now, or garbage: treat as alive unless it is old
        try:
            return time.time() - lock.stat().st_mtime < 60
        except OSError:
            return False
    if host.strip() != socket.gethostname():
        return True  # cannot check another machine's processes
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True


class Entry:
    """One cache folder while its lock is held (or after a hit)."""

    def __init__(self, path: Path, hit: bool):
        self.path = path
        self.hit = hit

    @property
    def ready(self) -> Path:
        return self.path / ".ready"

    @property
    def failed(self) -> Path:
        return self.path / ".failed"

    def mark_ready(self, log: str) -> None:
        tmp = self.path / f".ready.{os.getpid()}"
        tmp.write_text(log)
        os.replace(tmp, self.ready)
        self.failed.unlink(missing_ok=True)

    def mark_failed(self, log: str) -> None:
        self.failed.write_text(log)


@contextmanager
def locked_entry(key: str, *, root: Path | None = None, timeout: float = 900.0,
                 poll: float = 0.2) -> Iterator[Entry]:
    """Yield the entry of `key`: `hit` when it is ready, else locked for building by us."""
    path = entry_dir(key, root)
    path.mkdir(parents=True, exist_ok=True)
    ready, lock = path / ".ready", path / ".lock"
    deadline = time.monotonic() + timeout
    while True:
        if ready.exists():
            yield Entry(path, True)
            return
        try:
            fd = os.open(lock, os.O_CREAT | os.O_EXCL | os.O_WRONLY, 0o644)
        except FileExistsError:
            if not _owner_alive(lock):
                lock.unlink(missing_ok=True)  # its builder died: take over
                continue
            if time.monotonic() > deadline:
                raise error("E605", f"the build cache entry {path} has been locked for more "
                            f"than {timeout:.0f} s by another hlc process", None,
                            help=f"if no other hlc is running, delete {path} and retry")
            time.sleep(poll)
            continue
        try:
            os.write(fd, f"{os.getpid()} {socket.gethostname()}\n".encode())
        finally:
            os.close(fd)
        try:
            if ready.exists():  # finished by someone else between our check and the lock
                yield Entry(path, True)
            else:
                yield Entry(path, False)
        finally:
            lock.unlink(missing_ok=True)
        return
