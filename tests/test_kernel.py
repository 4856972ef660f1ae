"""The compiled kernel computes the law of the array form, for every basis and size.

``law/kernel.py`` evaluates the features of every shipped basis itself and
takes a user's basis as features computed in Python. These tests recompute
each quantity the plain way, network by network with numpy (the bases' own
Python evaluation, ``np.linalg.solve`` and ``gains.sliding_control``), and
compare.
"""

from typing import NamedTuple

import numpy as np
import pytest

import adaptive_nn_control as anc
from adaptive_nn_control.bases.base import kernel_factors
from adaptive_nn_control.bases import (FunctionBasis, GaussianRBF, HatBasis,
                                       MultiResolutionRBF, NormalizedGaussianRBF,
                                       TensorProductBasis)
from adaptive_nn_control.law.gains import sliding_control


def _plant(n):
    A = -np.eye(n) + 0.1 * np.ones((n, n))
    B = np.eye(n) + 0.05 * (np.ones((n, n)) - np.eye(n))
    return anc.control_affine_plant(lambda x: A @ x + 0.1 * np.sin(x), lambda x: B, n,
                                    name="p"), B


def _bounds(n, rng):
    L = np.where(np.eye(n) > 0, 0.5, -0.1 / n)
    U = np.where(np.eye(n) > 0, 1.6, 0.1 / n)
    sign = rng.choice([-1.0, 1.0], size=n)            # random signs of control authority
    L2, U2 = L.copy(), U.copy()
    for j in range(n):
        if sign[j] < 0:
            L2[j, j], U2[j, j] = -U[j, j], -L[j, j]
    return L2, U2


def _controller(n, kind, rng, sliding="exact"):
    plant, _ = _plant(n)
    L, U = _bounds(n, rng)
    if kind == "mra":
        bases = [MultiResolutionRBF(-4, 4, levels=3)]
    elif kind == "gauss":
        bases = [GaussianRBF.grid(-3, 3, 7), GaussianRBF.grid(-4, 4, 5)]
    elif kind == "mixed":
        bases = [HatBasis(-3, 3, 6), NormalizedGaussianRBF.grid(-3, 3, 5),
                 GaussianRBF.grid([-3, -3], [3, 3], [3, 4])]
    elif kind == "product":
        bases = [HatBasis(-3, 3, 5),
                 TensorProductBasis(HatBasis(-3, 3, 4), NormalizedGaussianRBF.grid(-3, 3, 3)),
                 TensorProductBasis(MultiResolutionRBF(-4, 4, levels=2), GaussianRBF.grid(-3, 3, 3))]
    elif kind == "python":          # features computed in Python and handed to the kernel
        bases = [FunctionBasis(lambda Z: np.hstack([Z ** 0, np.tanh(Z), Z ** 2 / 9]), -3.0, 3.0),
                 _SubclassedHat(-3, 3, 5), GaussianRBF.grid(-3, 3, 4)]
    else:
        raise AssertionError(kind)

    def net(j, m):
        b = bases[(j + m) % len(bases)]
        inputs = [j] if b.n_inputs == 1 else [j, (j + 1) % n][:b.n_inputs]
        if b.n_inputs == 2 and n == 1:
            b, inputs = bases[0], [0]
        theta0 = None
        if m > 0 and b.partition_of_unity:
            theta0 = np.full(b.n_features, 0.5 * (L[j, m - 1] + U[j, m - 1]))
        return anc.Network(b, inputs, theta0=theta0, rate=rng.uniform(0.1, 2.0))

    f_nets = [[net(j, 0), net(j, 1)] for j in range(n)]      # two networks summed
    G_nets = [[net(j, k + 1) for k in range(n)] for j in range(n)]
    ctrl = anc.NeuralSMCController(plant, f_nets, G_nets, L, U, eps=0.3, sigma=0.02,
                                   gamma_psi=0.5, psi0=0.05, sliding=sliding,
                                   pairing=list(range(n)) if n > 3 else "auto")
    return ctrl


class _SubclassedHat(HatBasis):
    """A user's subclass of a shipped basis, with features of its own."""

    partition_of_unity = False          # squared hats do not sum to one (checked at construction)

    def _evaluate(self, Z):
        return super()._evaluate(Z) ** 2

    def _evaluate_point(self, z):
        return super()._evaluate_point(z) ** 2


def _reference(law, xc, x, xd, xd_dot, P):
    """The law, network by network, with numpy only."""
    n = law.n
    theta = xc[law.sl_theta]
    f_hat, G_hat = np.zeros(n), np.zeros((n, n))
    xis = []
    for d in law.networks:
        xi = d["network"].basis(x[list(d["inputs"])])
        xis.append(xi)
        out = theta[d["theta"]] @ xi
        if d["channel"] == 0:
            f_hat[d["row"]] += out
        else:
            G_hat[d["row"], d["channel"] - 1] += out
    G_clip = np.clip(G_hat, law.G_lower, law.G_upper)
    e = x - xd
    s = e + P["c"] * xc[law.sl_eta]
    u = np.linalg.solve(G_clip, xd_dot - f_hat - P["c"] * e - P["k"] * s)
    q = np.concatenate([[1.0], u])
    psi = xc[law.sl_psi].reshape(n, n + 1)
    if law.sliding == "off":
        u_s = np.zeros(n)
    else:
        u_s = sliding_control(s, q, psi, P["eps"], law.Minv, law.pairing, law.diag_sign,
                              None if law.sliding == "exact" else P["delta"])
    t = np.tanh(np.outer(s, q) / P["eps"])
    dtheta = np.concatenate([
        d["rate"] * (xi * s[d["row"]] * q[d["channel"]]
                     - P["sigma"] * (theta[d["theta"]] - law.theta0[d["theta"]]))
        for d, xi in zip(law.networks, xis)])
    dpsi = P["gamma_psi"] * (np.outer(s, q) * t - P["sigma"] * (psi - P["psi0"]))
    return dict(f_hat=f_hat, G_raw=G_hat, G_hat=G_clip, s=s, u=u, u_s=u_s, e=e,
                deriv=np.concatenate([e, dtheta, dpsi.ravel()]))


@pytest.mark.parametrize("sliding", ["exact", "smooth", "off"])
@pytest.mark.parametrize("kind", ["mra", "gauss", "mixed", "product", "python"])
@pytest.mark.parametrize("n", [1, 2, 3, 4])
def test_kernel_equals_the_array_form(n, kind, sliding, rng):
    ctrl = _controller(n, kind, rng, sliding)
    law = ctrl.law
    P = law.parse_params(ctrl.params)
    for _ in range(5):
        x = rng.uniform(-3, 3, n)
        xd, xd_dot = rng.uniform(-2, 2, n), rng.uniform(-2, 2, n)
        xc = ctrl.initial_state().copy()
        xc[law.sl_eta] = rng.uniform(-1, 1, n)
        xc[law.sl_theta] += rng.normal(0, 0.05, law.n_theta)
        if law.proj_lo is not None:          # keep projected weights inside their box
            xc[law.sl_theta] = np.clip(xc[law.sl_theta], law.proj_lo, law.proj_hi)
        xc[law.sl_psi] = rng.uniform(0, 0.3, law.n_psi)
        ev = law.evaluate(xc, x, xd, xd_dot, P)
        ref = _reference(law, xc, x, xd, xd_dot, P)
        for key in ("f_hat", "G_raw", "G_hat", "s", "u", "u_s", "e"):
            np.testing.assert_allclose(ev[key], ref[key], rtol=1e-10, atol=1e-12,
                                       err_msg=key)
        np.testing.assert_allclose(ev["ustar"], ref["u"] + ref["u_s"], rtol=1e-10,
                                   atol=1e-12)
        deriv = law.derivatives(ev, P)
        if law.proj_lo is None:
            np.testing.assert_allclose(deriv, ref["deriv"], rtol=1e-10, atol=1e-12)
        else:                                 # the projection only removes outward parts
            free = np.ones(law.nstates, bool)
            free[law.sl_theta.start + np.flatnonzero(np.isfinite(law.proj_hi))] = False
            np.testing.assert_allclose(deriv[free], ref["deriv"][free], rtol=1e-10,
                                       atol=1e-12)
        # the block's callbacks are the same kernel
        uin = np.concatenate([x, xd, xd_dot])
        np.testing.assert_array_equal(ctrl.dynamics(0.0, xc, uin), deriv)
        np.testing.assert_array_equal(ctrl.output(0.0, xc, uin)[:n], ev["u_out"])


def test_the_kernel_evaluates_the_shipped_bases_and_python_the_others():
    shipped = [MultiResolutionRBF(), GaussianRBF.grid([-1, -1], [1, 1], 3), HatBasis(0, 1, 3),
               NormalizedGaussianRBF.grid(-1, 1, 4),
               TensorProductBasis(HatBasis(0, 1, 3), MultiResolutionRBF(levels=2))]
    assert all(kernel_factors(b) is not None for b in shipped)
    others = [FunctionBasis(lambda Z: np.hstack([Z ** 0, Z]), -1.0, 1.0),
              _SubclassedHat(0, 1, 3), TensorProductBasis(HatBasis(0, 1, 3), _SubclassedHat(0, 1, 3))]
    assert all(kernel_factors(b) is None for b in others)


def test_the_callbacks_are_pure(rng):
    """Same arguments, same result; the arguments are never written to."""
    ctrl = _controller(3, "python", rng)
    xc = ctrl.initial_state() + rng.normal(0, 0.01, ctrl.nstates)
    uin = rng.uniform(-1, 1, 9)
    keep_xc, keep_u = xc.copy(), uin.copy()
    a = [ctrl.dynamics(0.5, xc, uin), ctrl.output(0.5, xc, uin)]
    b = [ctrl.dynamics(0.5, xc, uin), ctrl.output(0.5, xc, uin)]
    for p, q in zip(a, b):
        np.testing.assert_array_equal(p, q)
    a[0][:] = 99.0                                   # a careless caller
    np.testing.assert_array_equal(ctrl.dynamics(0.5, xc, uin), b[0])
    np.testing.assert_array_equal(xc, keep_xc)
    np.testing.assert_array_equal(uin, keep_u)


def test_nominal_model_without_networks(rng):
    """No networks at all (a fixed controller on f0, G0): still the array form."""
    plant, B = _plant(2)
    L = np.where(np.eye(2) > 0, 0.5, -0.1)
    U = np.where(np.eye(2) > 0, 1.6, 0.1)
    ctrl = anc.NeuralSMCController(plant, None, None, L, U, f0=lambda x: -x,
                                   G0=lambda x: B)
    law = ctrl.law
    P = law.parse_params(ctrl.params)
    x = np.array([0.4, -0.3])
    ev = law.evaluate(ctrl.initial_state(), x, np.zeros(2), np.zeros(2), P)
    assert law.n_theta == 0
    np.testing.assert_allclose(ev["f_hat"], -x)
    np.testing.assert_allclose(ev["G_raw"], B)
    assert law.derivatives(ev, P).shape == (law.nstates,)


def _reader(fields):
    """A compiled function returning every field of a struct, in the NamedTuple's order."""
    from numba import njit
    src = f"def read(st):\n    return ({', '.join('st.' + f for f in fields)},)\n"
    scope = {}
    exec(src, scope)
    return njit(scope["read"])


def test_structs_written_from_python_are_the_structs_compiled_code_makes(rng):
    """_numba.as_structs writes a struct from Python as numba's data model lays it out; the
    compiled constructor (_make_structs) is the reference: the same type, every field alike,
    nested records and every record kind of an engine run included."""
    from adaptive_nn_control._numba import as_structs
    from adaptive_nn_control._numba.structs import _fixed, _make_structs
    from adaptive_nn_control._numba.written import built as _built
    from adaptive_nn_control.sim import engine, loop, rk

    ex = anc.paper_example(T=1.0)
    p = engine.plan(ex.clsys)
    law = ex.ctrl.law
    L = engine.make_loop(p, ex.timepts, ex.inputs)
    records = [L, law.feature_map, law.spec, law.parse_params(ex.ctrl.params)["kernel"],
               loop.loop_work(L, law.feature_map, law.spec), rk.work(rk.RK45, 7)]
    for kind in ("mixed", "product"):
        other = _controller(3, kind, rng).law
        records += [other.feature_map, other.spec]
    # numbers of every kind a record holds, and arrays of other shapes and types
    Odd = NamedTuple("Odd", [("i", int), ("x", float), ("b", bool), ("u8", np.ndarray),
                             ("cube", np.ndarray), ("empty", np.ndarray), ("ints", np.ndarray)])
    records.append(Odd(-3, 2.5, True, np.arange(4, dtype=np.uint8),
                       rng.normal(size=(2, 3, 4)), np.zeros((0, 3)), np.arange(5)))
    for record in records:
        written = as_structs(record)[0]
        fixed = _fixed(record)             # read-only arrays copied, as as_structs does;
        compiled = _make_structs((fixed,))[0]          # kept alive: the struct borrows them
        assert _built(record) is not None, type(record).__name__     # no fallback taken
        assert written._type == compiled._type
        read = _reader(record._fields)
        for name, a, b, c in zip(record._fields, record, read(written), read(compiled)):
            if isinstance(a, tuple):                                  # a nested record
                inner = _reader(a._fields)
                for sub, x, y, z in zip(a._fields, a, inner(b), inner(c)):
                    np.testing.assert_array_equal(y, x, err_msg=f"{name}.{sub}")
                    np.testing.assert_array_equal(y, z, err_msg=f"{name}.{sub}")
                continue
            assert np.shape(b) == np.shape(a) == np.shape(c), name
            np.testing.assert_array_equal(b, a, err_msg=name)
            np.testing.assert_array_equal(b, c, err_msg=name)


def test_a_struct_outlives_the_names_of_its_record(rng):
    """The struct keeps its record (and a nested record's struct) alive: nothing dangles."""
    import gc
    from adaptive_nn_control._numba import as_struct
    from adaptive_nn_control.sim import engine, loop

    ex = anc.paper_example(T=1.0)
    F, S = ex.ctrl.law.feature_map, ex.ctrl.law.spec
    L = engine.make_loop(engine.plan(ex.clsys), ex.timepts, ex.inputs)
    st = as_struct(loop.loop_work(L, F, S))
    expected = np.arange(st._record.law.xi.size, dtype=float)
    st._record.law.xi[:] = expected
    del F, S, L
    gc.collect()
    got = _reader(["law"])(st)[0]
    np.testing.assert_array_equal(_reader(["xi"])(got)[0], expected)


def test_compiled_code_that_assigns_a_field_of_a_struct_written_from_python_is_safe():
    """A struct written from Python owns what its fields hold as the compiled constructor's
    does: assigning a nested struct or an array field in compiled code releases the old
    value and keeps the new one alive as long as the struct (and no longer)."""
    import gc
    from numba import njit
    from adaptive_nn_control._numba import as_struct

    Inner = NamedTuple("Inner", [("z", np.ndarray), ("k", int)])
    Outer = NamedTuple("Outer", [("inner", Inner), ("x", np.ndarray)])

    @njit
    def put(st, inner, x):
        st.inner = inner
        st.x = x

    @njit
    def read(st):
        return st.inner.k, st.inner.z.sum(), st.x.sum()

    @njit
    def inner_of(st):
        return st.inner

    st = as_struct(Outer(Inner(np.arange(3.0), 1), np.zeros(2)))
    old = inner_of(st)                       # a handle on the nested struct being replaced
    before = old._meminfo.refcount
    new = inner_of(as_struct(Outer(Inner(np.arange(4.0), 2), np.zeros(1))))
    put(st, new, np.ones(5))                 # an owned array into a borrowed field
    assert old._meminfo.refcount == before - 1          # the struct let go of the old one
    del new, old
    gc.collect()
    _ = [np.full(64, 7.0) for _ in range(200)]          # reuse freed memory, if any was
    assert read(st) == (2, 6.0, 5.0)
    held = inner_of(st)
    count = held._meminfo.refcount
    del st
    gc.collect()
    assert held._meminfo.refcount == count - 1          # the struct's own reference, released


def test_a_field_of_another_kind_takes_the_compiled_constructor():
    """A field that is neither a number, an array nor a record (a tuple) is not written from
    Python: the compiled constructor makes that struct, with the same fields."""
    from adaptive_nn_control._numba import as_struct
    from adaptive_nn_control._numba.written import built as _built

    Pair = NamedTuple("Pair", [("t", tuple), ("x", np.ndarray)])
    record = Pair((1.0, 2.0), np.arange(3.0))
    assert _built(record) is None
    t, x = _reader(record._fields)(as_struct(record))
    assert t == (1.0, 2.0)
    np.testing.assert_array_equal(x, record.x)


def test_structs_hold_every_field_of_their_records(rng):
    """_numba.as_struct: compiled code reads each field of the struct as the record has it."""
    from adaptive_nn_control._numba import as_struct

    for kind in ("mixed", "product"):
        ctrl = _controller(3, kind, rng)
        law = ctrl.law
        P = law.parse_params(ctrl.params)
        for record in (law.feature_map, law.spec, P["kernel"]):
            st = as_struct(record)          # kept alive: what it returns are views of it
            got = _reader(record._fields)(st)
            assert len(got) == len(record._fields)
            for name, a, b in zip(record._fields, record, got):
                assert np.shape(a) == np.shape(b), name
                np.testing.assert_array_equal(np.asarray(a), np.asarray(b), err_msg=name)
