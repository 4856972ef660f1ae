"""Safe output for the commands: checked arguments, whole files, a record of the run.

A command that writes files (``reproduce``, ``compare``) works in three steps:

1. it checks its arguments before any simulation: :func:`check_final_time`
   for ``T``, and :class:`RunOutput` for the output folder (a folder, not a
   file; created if missing; writable, by creating a file in it, which is
   the one test that holds for every user, root included, and for special
   file systems such as ``/proc``);
2. it stages its files: each is written under a temporary name in the
   output folder (``.<name>.<random>.part``), and nothing under a final name
   changes;
3. it commits: every staged file is moved to its final name with
   :func:`os.replace` (atomic on one file system), and ``summary.json`` last.
   The summary records the run (``run_id``, command, arguments, versions,
   engine, start and end time) and lists each of its files with size and
   SHA-256, so a file left from another run can be told apart.

An interrupted or failed run removes its staged files: the folder keeps the
files of the earlier run, whole. Problems with the arguments raise
:class:`UsageError` (a ``ValueError``), which the command line prints as one
line.
"""

import datetime
import hashlib
import json
import os
import platform
import secrets
import tempfile

import numpy as np

from .._checks import GRID_DT, MAX_FINAL_TIME, final_time
from .._version import __version__

__all__ = ["UsageError", "check_final_time", "check_output_file", "atomic_write_text",
           "RunOutput", "GRID_DT", "MAX_FINAL_TIME"]

#: The file that records a run; written last.
SUMMARY = "summary.json"


class UsageError(ValueError):
    """An argument a command cannot work with (the command line prints one line)."""


def check_final_time(T, argname="T", dt=GRID_DT, maximum=MAX_FINAL_TIME):
    """``T`` checked by :func:`adaptive_nn_control._checks.final_time`, the commands' way.

    The same rule and messages; a value out of range raises
    :class:`UsageError` (the command line prints it as one line, exit
    status 2), a value that is not a real number ``TypeError``.
    """
    return final_time(T, argname, dt, maximum, error=UsageError)


def _umask():
    mask = os.umask(0)
    os.umask(mask)
    return mask


def _staged(folder, name, write, binary):
    """Write a new file in ``folder`` under a temporary name; return that name.

    The file gets the mode of a file made by ``open`` (mkstemp's is 0600).
    """
    fd, tmp = tempfile.mkstemp(dir=folder, prefix=f".{name}.", suffix=".part")
    try:
        with os.fdopen(fd, "wb" if binary else "w",
                       **({} if binary else {"encoding": "utf-8", "newline": ""})) as fh:
            os.chmod(tmp, 0o666 & ~_umask())
            write(fh)
            fh.flush()
            os.fsync(fh.fileno())
    except BaseException:
        _remove(tmp)
        raise
    return tmp


def _remove(path):
    try:
        os.remove(path)
    except FileNotFoundError:
        pass


def atomic_write_text(path, text):
    """Write ``text`` to ``path`` whole or not at all (a temporary file, then os.replace).

    A reader sees the old file or the new one, never a part; an interrupted
    write leaves the old file and no temporary one.
    """
    folder, name = os.path.split(os.path.abspath(path))
    tmp = _staged(folder, name, lambda fh: fh.write(text), binary=False)
    try:
        os.replace(tmp, path)
    except BaseException:
        _remove(tmp)
        raise


def check_output_file(path, argname):
    """Check before a long run that ``path`` can be written; return it.

    The folder must exist and take a new file; ``path`` must not be a folder.
    """
    if not isinstance(path, (str, os.PathLike)):
        raise TypeError(f"{argname}: expected a file path; received {type(path).__name__}")
    path = os.fspath(path)
    folder = os.path.dirname(os.path.abspath(path))
    if os.path.isdir(path):
        raise UsageError(f"{argname}: expected a file path; received {path!r}, a folder")
    if not os.path.isdir(folder):
        raise UsageError(f"{argname}: expected a file in an existing folder; received "
                         f"{path!r} ({folder!r} is not a folder)")
    _check_writable(folder, argname, path)
    return path


def _check_writable(folder, argname, shown):
    """Create and remove a file in ``folder``: os.access alone is wrong for root and /proc."""
    reason = None if os.access(folder, os.W_OK | os.X_OK) else "permission denied"
    if reason is None:
        try:
            fd, probe = tempfile.mkstemp(dir=folder, prefix=".write-check.", suffix=".part")
            os.close(fd)
            os.remove(probe)
        except OSError as exc:
            reason = exc.strerror or type(exc).__name__
    if reason is not None:
        raise UsageError(f"{argname}: expected a folder this user can write to; received "
                         f"{shown!r} (cannot create a file in it: {reason.lower()})")


def _missing_folders(path):
    """The folders ``os.makedirs(path)`` would create, innermost first."""
    missing = []
    path = os.path.abspath(path)
    while not os.path.exists(path):
        missing.append(path)
        parent = os.path.dirname(path)
        if parent == path:
            break
        path = parent
    return tuple(missing)


def _versions():
    import control
    import numba
    import scipy

    return {"adaptive_nn_control": __version__, "python": platform.python_version(),
            "numpy": np.__version__, "scipy": scipy.__version__,
            "control": control.__version__, "numba": numba.__version__}


def _now():
    return datetime.datetime.now(datetime.timezone.utc)


def _sha256(path):
    h = hashlib.sha256()
    with open(path, "rb") as fh:
        for block in iter(lambda: fh.read(1 << 20), b""):
            h.update(block)
    return h.hexdigest()


class RunOutput:
    """The output folder of one command run: checked at once, written at the end.

    Parameters
    ----------
    out : str or os.PathLike
        Output folder. Created (with its parents) if missing; a file, a
        folder this user cannot write to, or one that cannot be created is
        refused with a :class:`UsageError` naming ``argname``.
    command : str
        The command (``"reproduce"``, ``"compare"``).
    arguments : dict
        The command's other arguments, recorded in ``summary.json`` with
        ``out`` (JSON values).
    names : sequence of str
        The files the run will write (besides ``summary.json``); refused if
        one of them is a folder.
    argname : str
        Name of the argument in messages (``--out`` on the command line).

    Notes
    -----
    Use as a context manager; leaving it without :meth:`commit` (an error,
    Ctrl-C) removes the staged files, and the folder if this run created it
    and left it empty. Files in the folder that this run does not write are
    left alone, and listed in the summary as ``not_of_this_run`` (the first 50,
    with their number in ``not_of_this_run_total``).
    """

    def __init__(self, out, command, arguments, names=(), argname="out"):
        if not isinstance(out, (str, os.PathLike)):
            raise TypeError(f"{argname}: expected a folder path; received "
                            f"{type(out).__name__}")
        self.path = os.fspath(out)
        self.command = command
        self.arguments = {argname: self.path, **arguments}
        self.names = tuple(names)
        self.argname = argname
        self.started = _now()
        self.run_id = f"{self.started:%Y%m%dT%H%M%SZ}-{secrets.token_hex(4)}"
        self._staged = {}
        self._created = ()                  # the folders this run made, innermost first
        self.committed = False
        self._prepare()

    def _prepare(self):
        path, arg = self.path, self.argname
        if os.path.exists(path) and not os.path.isdir(path):
            raise UsageError(f"{arg}: expected a folder; received {path!r}, which is a file")
        if not os.path.isdir(path):
            created = _missing_folders(path)
            try:
                os.makedirs(path)
            except OSError as exc:
                raise UsageError(f"{arg}: expected a folder that exists or can be created; "
                                 f"received {path!r} (cannot create it: "
                                 f"{(exc.strerror or type(exc).__name__).lower()})") from None
            self._created = created
        try:
            _check_writable(path, arg, path)
            for name in (*self.names, SUMMARY):
                if os.path.isdir(os.path.join(path, name)):
                    raise UsageError(f"{arg}: expected no folder named {name!r} in the output "
                                     f"folder (the run writes a file there); received {path!r}")
        except BaseException:
            self._discard()
            raise

    def __enter__(self):
        return self

    def __exit__(self, exc_type, exc, tb):
        if not self.committed:
            self._discard()
        return False

    def _discard(self):
        for tmp in self._staged.values():
            _remove(tmp)
        self._staged.clear()
        for folder in self._created:        # innermost first, each only if still empty
            try:
                os.rmdir(folder)
            except OSError:
                break
        self._created = ()

    def _stage(self, name, write, binary):
        if self.committed:
            raise RuntimeError(f"RunOutput: run {self.run_id} is committed; cannot add {name!r}")
        if name not in self.names:
            raise ValueError(f"name: expected one of the files announced {list(self.names)}; "
                             f"received {name!r}")
        old = self._staged.pop(name, None)
        if old is not None:
            _remove(old)
        self._staged[name] = _staged(self.path, name, write, binary)
        return os.path.join(self.path, name)

    def write_text(self, name, text):
        """Stage a text file ``name``; returns its final path."""
        return self._stage(name, lambda fh: fh.write(text), binary=False)

    def write_figure(self, fig, name, dpi=100):
        """Lay out ``fig``, stage it as the PNG ``name`` (its run id in the metadata), close it."""
        import matplotlib.pyplot as plt
        fig.tight_layout()
        meta = {"Software": f"adaptive_nn_control {self.command}", "run_id": self.run_id}
        try:
            return self._stage(name, lambda fh: fig.savefig(fh, format="png", dpi=dpi,
                                                           metadata=meta), binary=True)
        finally:
            plt.close(fig)

    def record(self, engine=None):
        """The ``run`` entry of ``summary.json`` (files as staged so far)."""
        files = [{"name": name, "bytes": os.path.getsize(tmp), "sha256": _sha256(tmp)}
                 for name, tmp in self._staged.items()]
        mine = set(self._staged) | {SUMMARY}
        others = sorted(e.name for e in os.scandir(self.path)
                        if e.name not in mine and not e.name.endswith(".part"))
        return {"run_id": self.run_id, "command": self.command, "arguments": self.arguments,
                "engine": engine, "versions": _versions(),
                "started": self.started.isoformat(timespec="seconds"),
                "finished": _now().isoformat(timespec="seconds"),
                "output_folder": os.path.abspath(self.path), "files": files,
                "not_of_this_run": others[:50], "not_of_this_run_total": len(others)}

    def commit(self, results, engine=None):
        """Move every staged file into place, then write ``summary.json`` last.

        ``summary.json`` holds ``results`` (a dict) and ``run``, the record of
        :meth:`record`. Returns the summary.
        """
        summary = {**results, "run": self.record(engine)}
        text = json.dumps(summary, indent=2, default=_json_default) + "\n"
        tmp = _staged(self.path, SUMMARY, lambda fh: fh.write(text), binary=False)
        self._staged[SUMMARY] = tmp
        for name, tmp in self._staged.items():          # summary.json is the last one
            os.replace(tmp, os.path.join(self.path, name))
        self._staged.clear()
        self.committed = True
        return summary


def _json_default(v):
    if isinstance(v, (np.floating, np.integer)):
        return v.item()
    if isinstance(v, np.ndarray):
        return v.tolist()
    raise TypeError(f"summary: cannot write {type(v).__name__} as JSON")
