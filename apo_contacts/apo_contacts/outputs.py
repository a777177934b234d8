"""Writing a command's outputs: every location checked before the work, all written or none.

``check_output(path)`` / ``check_output_dir(path)`` raise InputError (one line) when a
file or folder cannot be written there: a read-only folder, a path under a file, a folder
where a file should go. Call them for every output before the work starts.

``atomic_write`` writes one file through a temp file renamed over it. Inside
``with all_or_none():`` the renames wait until the block ends without an error, and
an error removes every temp file (and the folders the block created), so a command
leaves all of its outputs or none, and existing files byte for byte as they were.
"""

import contextlib
import os
import tempfile
import threading

from apo_contacts.errors import InputError

_STATE = threading.local()


def _missing_parents(folder):
    """The folders from ``folder`` up that do not exist yet (deepest first); InputError when a
    file stands where a folder must be."""
    missing = []
    while not os.path.exists(folder):
        missing.append(folder)
        parent = os.path.dirname(folder)
        if parent == folder:
            break
        folder = parent
    if not os.path.isdir(folder):
        raise InputError(folder, None, "is a file, so nothing can be written under it")
    if not os.access(folder, os.W_OK | os.X_OK):
        raise InputError(folder, None, "folder is not writable (permission denied)")
    try:  # the real test (read-only mounts, /proc, quotas): a temp file made and removed at once
        fd, probe = tempfile.mkstemp(prefix=".apo-probe-", dir=folder)
        os.close(fd)
        os.unlink(probe)
    except OSError as e:
        raise InputError(folder, None, f"folder is not writable ({e.strerror or type(e).__name__})") from None
    return missing


def check_output(path, what="output"):
    """Raise InputError unless a file can be written at ``path`` (checked before the work)."""
    if not isinstance(path, (str, os.PathLike)) or not str(path):
        raise InputError(repr(str(path)), None, f"{what} must be a file name")
    p = os.path.abspath(path)
    if os.path.isdir(p):
        raise InputError(path, None, f"{what} is a folder (give a file name)")
    if os.path.exists(p) and not os.access(p, os.W_OK) and not os.access(os.path.dirname(p), os.W_OK):
        raise InputError(path, None, f"{what} is not writable (permission denied)")
    try:
        _missing_parents(os.path.dirname(p))
    except InputError as e:
        raise InputError(path, None, f"cannot write {what}: {e.source} {e.problem}") from None


def check_output_dir(path, what="output folder"):
    """Raise InputError unless files can be written into folder ``path`` (created if missing)."""
    if not isinstance(path, (str, os.PathLike)) or not str(path):
        raise InputError(repr(str(path)), None, f"{what} must be a folder name")
    p = os.path.abspath(path)
    if os.path.exists(p) and not os.path.isdir(p):
        raise InputError(path, None, f"{what} is a file, not a folder")
    try:
        _missing_parents(p)
    except InputError as e:
        raise InputError(path, None, f"cannot write {what}: {e.source} {e.problem}") from None


class _Batch:
    """The temp files and new folders of one all_or_none block."""

    def __init__(self):
        self.pending = []  # (temp file, final path)
        self.made = []  # folders created, in creation order

    def commit(self):
        for tmp, path in self.pending:
            os.replace(tmp, path)
        self.pending = []

    def rollback(self):
        for tmp, _ in self.pending:
            with contextlib.suppress(OSError):
                os.unlink(tmp)
        for folder in reversed(self.made):
            with contextlib.suppress(OSError):
                os.rmdir(folder)  # only if still empty


@contextlib.contextmanager
def all_or_none():
    """Defer every atomic_write's rename to the end of the block; on error, write nothing."""
    outer = getattr(_STATE, "batch", None)
    if outer is not None:  # nested: the outer block decides
        yield outer
        return
    batch = _STATE.batch = _Batch()
    try:
        yield batch
        batch.commit()
    except BaseException:
        batch.rollback()
        raise
    finally:
        _STATE.batch = None


def make_dirs(folder):
    """os.makedirs that an all_or_none block undoes on error."""
    batch = getattr(_STATE, "batch", None)
    missing = _missing_parents(folder) if batch is not None else []
    os.makedirs(folder, exist_ok=True)
    if batch is not None:
        batch.made.extend(reversed(missing))


def atomic_write(path, writer, newline=None, binary=False):
    """Call writer(file) on a temp file next to path and rename it over path only on success
    (at the end of the enclosing all_or_none block, if any)."""
    folder = os.path.dirname(os.path.abspath(path))
    make_dirs(folder)
    fd, tmp = tempfile.mkstemp(prefix=".tmp-", suffix=os.path.basename(path), dir=folder)
    try:
        with (os.fdopen(fd, "wb") if binary else os.fdopen(fd, "w", encoding="utf-8", newline=newline)) as f:
            writer(f)
        batch = getattr(_STATE, "batch", None)
        if batch is None:
            os.replace(tmp, path)
        else:
            batch.pending.append((tmp, path))
    except BaseException:
        with contextlib.suppress(OSError):
            os.unlink(tmp)
        raise
