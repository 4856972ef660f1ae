"""The compiled engine computes the same bits whatever CPU numba compiles it for.

Run by ``make test-cpu`` (marker ``cpu``, outside the default run: each CPU
kind compiles the kernel anew, in its own cache). Child processes run the
paper's example (the exact and the smooth sliding term, continuous and
sampled-data) compiled for the host CPU, for Haswell (AVX2, when the host
has it) and for a generic x86-64 CPU without vector extensions, and the
states and outputs must be bit-identical: no reassociated sum, no fused
multiply-add, nothing that depends on the vector width. (The C library's
exp and tanh are the same library in every child, so they cancel out here;
docs/performance.md says what they leave CPU-dependent.)
"""

import os
import platform
import subprocess
import sys
import textwrap

import numpy as np
import pytest

pytestmark = pytest.mark.cpu

CHILD = textwrap.dedent("""
    import sys
    import numpy as np
    import adaptive_nn_control as anc
    out = {}
    for key, kw in (("exact", {}), ("smooth", {"sliding": "smooth"}), ("sampled", {"Ts": 0.01})):
        ex = anc.paper_example(T=20.0, **kw)
        resp, info = anc.simulate(ex.clsys, ex.timepts, ex.inputs, ex.X0, engine="compiled",
                                  max_evaluations=100_000)
        out[key + "_states"], out[key + "_outputs"] = resp.states, resp.outputs
    np.savez(sys.argv[1], **out)
""")


def _cpu_kinds():
    kinds = [None, "generic"]                     # None: numba's choice, the host CPU
    flags = open("/proc/cpuinfo").read() if os.path.exists("/proc/cpuinfo") else ""
    if platform.machine() in ("x86_64", "AMD64") and " avx2" in flags and " fma" in flags:
        kinds.append("haswell")
    return kinds


@pytest.mark.timeout(900)
def test_the_compiled_engine_gives_the_same_bits_on_every_cpu_kind(tmp_path):
    if platform.machine() not in ("x86_64", "AMD64"):
        pytest.skip("the CPU kinds compared are x86-64 ones")
    script = tmp_path / "child.py"
    script.write_text(CHILD)
    procs = {}
    for kind in _cpu_kinds():
        env = {k: v for k, v in os.environ.items() if k != "NUMBA_CPU_NAME"}
        if kind is not None:
            env["NUMBA_CPU_NAME"] = kind
        env["NUMBA_CACHE_DIR"] = str(tmp_path / f"cache-{kind or 'host'}")
        procs[kind or "host"] = subprocess.Popen(
            [sys.executable, str(script), str(tmp_path / f"{kind or 'host'}.npz")], env=env,
            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    for kind, proc in procs.items():
        _, err = proc.communicate(timeout=800)
        assert proc.returncode == 0, f"{kind}: {err}"
    runs = {kind: np.load(tmp_path / f"{kind}.npz") for kind in procs}
    host = runs.pop("host")
    assert set(runs) >= {"generic"}
    for kind, run in runs.items():
        for key in host.files:
            assert np.array_equal(run[key], host[key]), (kind, key,
                                                         np.abs(run[key] - host[key]).max())
