"""The cold start on two cores: the integrator compiled in a helper process beside the law.

numba compiles in one thread and holds Python's global lock while it does,
so a first run in a process with an empty cache keeps one core busy and
the other idle. Its two halves do not need each other's machine code: the
integrator receives the law and the loop's right-hand side as pointers
(:func:`~adaptive_nn_control.sim.loop.pointers`), and needs only their
types to compile. So when the integrator is neither compiled in this
process nor in numba's cache on disk, :func:`beside` starts a helper
process that compiles it into the cache, this process compiles the law and
the right-hand side meanwhile, and then loads the helper's result from the
cache. The first compiled run takes the longer of the two instead of their
sum.

It is used only where it can help and cannot hurt: a second core is there,
the process can start ``sys.executable``, the dispatcher caches on disk.
If the helper fails, is killed or takes longer than :data:`TIMEOUT_S`, this
process compiles the integrator itself, as it would have without it; the
results are the same either way (the same compiled code). Set the
environment variable ``ANC_PARALLEL_COMPILE=0`` to turn it off.
"""

import importlib
import os
import pickle
import subprocess
import sys
from contextlib import contextmanager

import numba
from numba import typeof

__all__ = ["beside", "ENV", "TIMEOUT_S"]

#: ``ANC_PARALLEL_COMPILE=0``: compile everything in this process.
ENV = "ANC_PARALLEL_COMPILE"

#: How long to wait for the helper before compiling here instead (seconds).
TIMEOUT_S = 300.0

_CHILD = "from adaptive_nn_control.sim._parallel_compile import _child; _child()"

#: What the last :func:`beside` did (for tests and the bench): whether it started a
#: helper, the helper's exit code, and whether its compile was loaded from the cache.
last = {"started": False, "pid": None, "returncode": None, "loaded": False}


def _in_memory_or_cache(dispatcher, sig):
    """Whether ``dispatcher`` has ``sig`` compiled: in this process, or now loaded from disk."""
    if sig in dispatcher.overloads:
        return True
    cres = dispatcher._cache.load_overload(sig, dispatcher.targetctx)
    if cres is None:
        return False
    # what Dispatcher.compile does with a compile result found in the cache
    dispatcher.targetctx.insert_user_function(cres.entry_point, cres.fndesc, [cres.library])
    dispatcher.add_overload(cres)
    return True


def _cores():
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:                          # not on Linux
        return os.cpu_count() or 1


def _start(dispatcher, sig):
    """The helper process compiling ``dispatcher`` for ``sig``, or None where it cannot help."""
    if (os.environ.get(ENV, "1").strip() == "0" or _cores() < 2 or not sys.executable
            or type(dispatcher._cache).__name__ == "NullCache"
            or _in_memory_or_cache(dispatcher, sig)):
        return None
    env = dict(os.environ, **{ENV: "0"})            # the helper compiles alone
    if numba.config.CACHE_DIR:                      # numba's settings as this process has them
        env["NUMBA_CACHE_DIR"] = numba.config.CACHE_DIR
    try:
        payload = pickle.dumps((dispatcher.py_func.__module__,
                                dispatcher.py_func.__qualname__, sig))
        proc = subprocess.Popen([sys.executable, "-c", _CHILD], stdin=subprocess.PIPE,
                                stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                                env=env)
    except Exception:                               # no process, or a type that won't pickle
        return None
    try:
        proc.stdin.write(payload)
        proc.stdin.close()
    except OSError:                                 # it died at once
        proc.kill()
        proc.wait()
        return None
    return proc


@contextmanager
def beside(dispatcher, args):
    """Compile ``dispatcher`` for the types of ``args`` in a helper process (into numba's
    cache) while the ``with`` body compiles other functions here; at the end of the body,
    wait for the helper and load its result. Without a helper, nothing happens: the call
    of ``dispatcher`` compiles it, as usual."""
    sig = tuple(typeof(a) for a in args)
    proc = _start(dispatcher, sig)
    last.update(started=proc is not None, pid=getattr(proc, "pid", None), returncode=None,
                loaded=False)
    try:
        yield
    except BaseException:
        if proc is not None:
            proc.kill()
            proc.wait()
        raise
    if proc is None:
        return
    try:
        proc.wait(TIMEOUT_S)
    except subprocess.TimeoutExpired:               # compiled here instead
        proc.kill()
        proc.wait()
    except BaseException:                           # Ctrl-C
        proc.kill()
        proc.wait()
        raise
    last["returncode"] = proc.returncode
    if proc.returncode == 0:
        last["loaded"] = _in_memory_or_cache(dispatcher, sig)   # else the call compiles it


def _child():
    """The helper process: compile one dispatcher for one signature, into numba's cache."""
    module, qualname, sig = pickle.load(sys.stdin.buffer)
    target = importlib.import_module(module)
    for part in qualname.split("."):
        target = getattr(target, part)
    target.compile(sig)
