"""Ctrl-C and signal handlers stop a long compiled run within a second, its finished part kept.

The compiled integrator hands control to Python at every progress report
(every :data:`~adaptive_nn_control.sim.rk.REPORT_EVERY` accepted steps, or
as many sample periods), bar or no bar, budget or no budget; pending
signal handlers run there. A child process runs a compiled simulation that
would take many minutes, the test interrupts it, and the child must end
within 2 s with the exception and the partial response attached.
"""

import os
import signal
import subprocess
import sys
import textwrap
import time

import pytest

CHILD = textwrap.dedent("""
    import signal, sys
    import numpy as np
    import adaptive_nn_control as anc

    mode = sys.argv[1]
    if mode == "alarm":                      # a user's handler that raises
        def on_alarm(signum, frame):
            raise TimeoutError("alarm")
        signal.signal(signal.SIGALRM, on_alarm)
    ex = anc.paper_example(T=1.0)
    anc.simulate(ex.clsys, ex.timepts, ex.inputs, ex.X0, engine="compiled")   # compiled now
    T = np.array([0.0, 5e5, 1e6])            # about fifteen minutes of compiled run
    U = np.repeat(ex.inputs[:, :1], 3, axis=1)
    t_eval = np.linspace(0.0, 1e6, 100001)   # an output every 10 s
    if mode == "alarm":
        signal.setitimer(signal.ITIMER_REAL, 3.0)
    print("running", flush=True)
    try:
        anc.simulate(ex.clsys, T, U, ex.X0, engine="compiled", t_eval=t_eval,
                     domain="ignore")
    except (KeyboardInterrupt, TimeoutError) as exc:
        r = getattr(exc, "response", None)
        if r is None:                        # raised before the compiled run began
            print("early", type(exc).__name__, flush=True)
            sys.exit(4)
        print("interrupted", type(exc).__name__, r.time.size, r.time[-1], r.states.shape[1],
              r.success, flush=True)
        sys.exit(3)
    print("finished", flush=True)
""")


@pytest.mark.timeout(300)
@pytest.mark.parametrize("mode", ["sigint", "alarm"])
def test_a_signal_stops_a_long_compiled_run_within_two_seconds(mode, tmp_path):
    script = tmp_path / "child.py"
    script.write_text(CHILD)
    # SIGINT as a terminal's Python has it (pytest-xdist's workers ignore it, and a child
    # inherits that)
    child = subprocess.Popen([sys.executable, str(script), mode], stdout=subprocess.PIPE,
                             stderr=subprocess.PIPE, text=True,
                             env={**os.environ, "MPLBACKEND": "Agg"},
                             preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))
    try:
        assert child.stdout.readline().strip() == "running"
        time.sleep(3.0)                        # well into the long run
        if mode == "sigint":
            child.send_signal(signal.SIGINT)   # what Ctrl-C sends
        t0 = time.perf_counter()               # (the alarm fires 3 s after 'running')
        out, err = child.communicate(timeout=2.0 if mode == "sigint" else 3.0)
        waited = time.perf_counter() - t0
    finally:
        if child.poll() is None:
            child.kill()
            child.communicate()
    assert child.returncode == 3, err
    word, kind, size, last, columns, success = out.split()
    assert word == "interrupted"
    assert kind == ("KeyboardInterrupt" if mode == "sigint" else "TimeoutError")
    # the finished part: several output times, short of the end, states for each
    assert int(size) >= 2 and int(columns) == int(size)
    assert 0.0 < float(last) < 1e6 and success == "False"
    assert waited < (2.0 if mode == "sigint" else 3.0)


LATE = textwrap.dedent("""
    import os, signal, sys
    import adaptive_nn_control as anc
    from adaptive_nn_control.sim import _runs

    ex = anc.paper_example(T=0.5)
    make = _runs.response                   # where a compiled run makes its response

    def late(*args, **kwargs):              # Ctrl-C after the integrator's last report
        os.kill(os.getpid(), signal.SIGINT)
        return make(*args, **kwargs)

    _runs.response = late
    try:
        anc.simulate(ex.clsys, ex.timepts, ex.inputs, ex.X0, engine="compiled")
    except KeyboardInterrupt as exc:
        print("interrupted", exc.response.time.size == ex.timepts.size, flush=True)
        sys.exit(3)
    print("finished", flush=True)
""")


@pytest.mark.timeout(300)
def test_ctrl_c_after_the_last_report_is_not_lost(tmp_path):
    """A Ctrl-C that arrives once the integrator has made its last report still raises."""
    script = tmp_path / "late.py"
    script.write_text(LATE)
    r = subprocess.run([sys.executable, str(script)], capture_output=True, text=True,
                       timeout=240, preexec_fn=lambda: signal.signal(signal.SIGINT,
                                                                    signal.SIG_DFL))
    assert r.returncode == 3, r.stdout + r.stderr
    assert r.stdout.split() == ["interrupted", "True"]      # with the whole response
