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

It is used only where it can help and cannot hurt: this process has
something to compile meanwhile, a second core is there (by the CPU
affinity and the cgroup's CPU quota), the process can start
``sys.executable``, the dispatcher caches on disk. The helper imports the
package from where this process did, never from the working directory (a
user's ``control.py`` there must not shadow python-control), and runs in a
session of its own, so that a terminal's Ctrl-C reaches this process only,
which then stops the helper. If the helper fails, is killed or takes longer
than :data:`TIMEOUT_S`, this process compiles the integrator itself, as it
would have without it; the results are the same either way (the same
compiled code). Set the environment variable ``ANC_PARALLEL_COMPILE=0`` to
turn it off.
"""

import importlib
import os
import pickle
import subprocess
import sys
import time
from contextlib import contextmanager

import numba
from numba import typeof

__all__ = ["beside", "ENV", "OFF", "TIMEOUT_S"]

#: ``ANC_PARALLEL_COMPILE=0`` (or false, no, off): compile everything in this process.
ENV = "ANC_PARALLEL_COMPILE"

#: How long to wait for the helper before compiling here instead (seconds).
TIMEOUT_S = 300.0

# the helper's first statement: the working directory off sys.path ("-c" puts it there),
# and the folder this process imported the package from (argv[1]) first, unless it is on
# the path already (site-packages must not come before the standard library)
_CHILD = ("import sys; sys.path[:] = [p for p in sys.path if p not in ('', '.')]; "
          "sys.argv[1] in sys.path or sys.path.insert(0, sys.argv[1]); "
          "from adaptive_nn_control.sim._parallel_compile import _child; _child()")

#: The values of :data:`ENV` that turn the helper off.
OFF = ("0", "false", "no", "off")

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


def _quota(root="/sys/fs/cgroup"):
    """The cgroup's CPU quota in cores (a container's ``--cpus``), or None if there is none."""
    def read(*parts):
        with open(os.path.join(root, *parts)) as fh:
            return fh.read().split()

    for parts in (("cpu.max",), ("cpu", "cpu.cfs_quota_us")):       # cgroup v2, v1
        try:
            words = read(*parts)
            quota, period = (words[:2] if len(parts) == 1
                             else (words[0], read("cpu", "cpu.cfs_period_us")[0]))
            if quota in ("max", "-1"):
                return None
            return int(quota) / int(period)
        except (OSError, ValueError, IndexError, ZeroDivisionError):
            continue
    return None


def _cores():
    """The cores this process may use: its CPU affinity, within the cgroup's quota."""
    try:
        cores = len(os.sched_getaffinity(0))
    except AttributeError:                          # not on Linux
        cores = os.cpu_count() or 1
    quota = _quota()
    return cores if quota is None else min(cores, int(quota))


def _start(dispatcher, sig):
    """The helper process compiling ``dispatcher`` for ``sig``, or None where it cannot help."""
    if (os.environ.get(ENV, "1").strip().lower() in OFF or _cores() < 2 or not sys.executable
            or getattr(sys, "frozen", False)        # an app's executable is not Python's
            or type(dispatcher._cache).__name__ == "NullCache"
            or _in_memory_or_cache(dispatcher, sig)):
        return None
    env = dict(os.environ, **{ENV: "0"})            # the helper compiles alone
    if numba.config.CACHE_DIR:                      # numba's settings as this process has them
        env["NUMBA_CACHE_DIR"] = numba.config.CACHE_DIR
    # the package from where this process imported it
    root = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
    try:
        payload = pickle.dumps((dispatcher.py_func.__module__,
                                dispatcher.py_func.__qualname__, sig))
        proc = subprocess.Popen([sys.executable, "-c", _CHILD, root], stdin=subprocess.PIPE,
                                stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                                env=env, start_new_session=True)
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


def _stop(proc):
    proc.kill()
    proc.wait()


@contextmanager
def beside(dispatcher, args, stopped=lambda: False):
    """Compile ``dispatcher`` for the types of ``args`` in a helper process (into numba's
    cache) while the ``with`` body compiles other functions here; at the end of the body,
    wait for the helper and load its result. Without a helper, nothing happens: the call
    of ``dispatcher`` compiles it, as usual. ``stopped()`` True while waiting (Ctrl-C
    noted by the run's watch) stops the helper and raises ``KeyboardInterrupt``."""
    sig = tuple(typeof(a) for a in args)
    proc = _start(dispatcher, sig)
    last.update(started=proc is not None, pid=getattr(proc, "pid", None), returncode=None,
                loaded=False)
    try:
        yield
    except BaseException:
        if proc is not None:
            _stop(proc)
        raise
    if proc is None:
        return
    deadline = time.monotonic() + TIMEOUT_S
    try:
        while proc.poll() is None:
            if stopped():
                raise KeyboardInterrupt("interrupted while the integrator was compiling")
            if time.monotonic() > deadline:         # compiled here instead
                _stop(proc)
                break
            try:
                proc.wait(0.05)
            except subprocess.TimeoutExpired:
                pass
    except BaseException:                           # Ctrl-C
        _stop(proc)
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
