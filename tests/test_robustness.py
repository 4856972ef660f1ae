"""Robustness of the neural sliding-mode controller (issue 4, points 3, 4, 6 and 7).

- Long runs stay bounded (3): 600 s of the paper's example with sigma-modification,
  and the drift that sigma = 0 allows under a persistent disturbance, the reason
  for the leakage in (27)-(28). A short scalar version runs by default.
- Faults and disturbances (4): a bounded additive disturbance plus seeded
  measurement noise, a loss of control effectiveness inside the declared bounds,
  and one that breaks the declared lower bound.
- Property-based robustness (6): random admissible plants, bounds, states and
  weights, n = 1..3, through the controller itself.
- Determinism (7): the same inputs give bit-identical outputs, in this process,
  from a fresh build, and in fresh interpreters with other hash seeds.

The long studies are marked ``slow`` and excluded from the default run. Run them
with ``make test-slow`` or ``pytest -m slow tests/test_robustness.py``. Add ``-s``
(or ``-rP``) to see the bounds that the 600 s test prints.

Integrator. Every simulation here uses the package's ``DEFAULT_SOLVER``, RK23
(Bogacki-Shampine) at rtol 1e-3. Equation (28) makes psi' >= 0 wherever
psi <= psi0, so psi >= 0 is an invariant, and with sigma = 0 psi can never
decrease. All of RK23's weights are nonnegative, so a step keeps both
properties. Dormand-Prince RK45 has a negative weight (b5 = -2187/6784). Near
s = 0 the paper-exact ``sgn(s)`` switching makes the stage derivatives jump,
and the scaled-RMS error norm over the roughly 270 states hides the error of
any one state: under RK45 at rtol 1e-3, psi[1,0] of the paper's example goes
negative after about 100 s (``test_default_solver_keeps_psi_nonnegative``
checks the default and shows RK45 failing the same check).
"""

import hashlib
import os
import subprocess
import sys
import textwrap

import control as ct
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import adaptive_nn_control as anc
from adaptive_nn_control.plants.variants import with_effectiveness_loss

from conftest import diagonally_dominant_bounds

#: The package's default, a positivity-preserving explicit integrator (see the
#: module docstring).
SOLVER = dict(anc.DEFAULT_SOLVER)
assert SOLVER["method"] == "RK23"


def solver_tol(y):
    """What the solver promises for y between its steps: the outputs come from its
    dense output (a cubic interpolant), exact to ``rtol |y| + atol``, while the
    invariants hold at the steps themselves."""
    return SOLVER["rtol"] * float(np.abs(y).max()) + SOLVER["atol"]

#: Seed of every random generator in this file.
SEED = 20261213

#: Disturbance of the paper's plant, ``a [sin 2.3t + 1/2, cos 1.7t - 0.3]`` (as in
#: ``examples/lab_sigma_modification.py``): persistent, with a nonzero mean, and
#: not a function of the state, so no network can learn it away.
DIST_AMPLITUDE = 0.5

#: Leakage that acts within a run. With the paper's psi rate on the f channels
#: (0.1), sigma = 0.25 gives those bounds a time constant 1 / (sigma gamma) =
#: 40 s. The paper's sigma = 0.01 gives 1000 s, longer than the run.
LEAKY_SIGMA = 0.25


# ---------------------------------------------------------------------------
# shared helpers
# ---------------------------------------------------------------------------
def paper_disturbance(a=DIST_AMPLITUDE):
    """``d(t)`` for the paper's two rows, and its bound ``sup_t |d_j(t)|``."""
    def d(t):
        return a * np.array([np.sin(2.3 * t) + 0.5, np.cos(1.7 * t) - 0.3])
    return d, a * np.array([1.5, 1.3])


def with_disturbance(plant, d):
    """The plant with a bounded additive disturbance: ``xdot = f(x) + d(t) + G(x) u``."""
    def f(t, x, params):
        return plant.f(t, x, params) + d(t)
    return anc.control_affine_plant(f, plant.G, plant.nstates, states=plant.state_labels,
                                    inputs=plant.input_labels, name=plant.name,
                                    params=dict(plant.params), truth=plant.truth)


class Run:
    """A simulated closed loop (plant states first), with its signals by name."""

    def __init__(self, loop, plant, ctrl, resp, info, params, reference):
        n = plant.nstates
        self.plant, self.ctrl, self.info, self.n = plant, ctrl, info, n
        self.params = {**ctrl.params, **(params or {})}
        self.t = np.asarray(resp.time)
        X = np.asarray(resp.states)
        self.x, self.xc = X[:n], X[n:n + ctrl.nstates]
        Y = np.asarray(resp.outputs).reshape(len(loop.output_labels), -1)
        self.y = {lab.split(".")[-1]: Y[i] for i, lab in enumerate(loop.output_labels)}
        self.xd = np.atleast_2d(reference(self.t)[0])
        self.e = self.x - self.xd                               # true tracking error

    def sig(self, name):
        """Vector signal ``name[0..n-1]`` as an (n, T) array."""
        return np.array([self.y[f"{name}[{j}]"] for j in range(self.n)])

    @property
    def psi(self):
        return self.ctrl.psi(self.xc)                           # (n, n+1, T)

    @property
    def theta(self):
        return self.xc[self.ctrl.law.sl_theta]

    def window(self, a, b):
        return (self.t >= a) & (self.t <= b)

    def rms(self, a, b):
        m = self.window(a, b)
        return float(np.sqrt(np.mean(np.sum(self.e[:, m] ** 2, axis=0))))

    def peak(self, a, b):
        return float(np.abs(self.e[:, self.window(a, b)]).max())


def simulate_loop(loop, plant, ctrl, T, *, params=None, x0=(0.5, -0.5),
                  reference=anc.paper_reference, extra_inputs=None, dt_out=0.05,
                  solver=SOLVER):
    """Simulate ``loop`` from x0 and the controller's priors; returns a :class:`Run`.

    ``reference(t) -> (xd, xd_dot)``; the loop's inputs are ``[xd; xd_dot]``, then
    ``extra_inputs(t)`` (e.g. noise) if given. Inputs are sampled every 0.01 s,
    outputs every ``dt_out``.
    """
    t = np.linspace(0.0, T, round(T / 0.01) + 1)
    xd, xd_dot = reference(t)
    U = np.vstack([np.atleast_2d(xd), np.atleast_2d(xd_dot)])
    if extra_inputs is not None:
        U = np.vstack([U, extra_inputs(t)])
    X0 = np.concatenate([np.atleast_1d(np.asarray(x0, float)), ctrl.initial_state(params)])
    t_eval = np.linspace(0.0, T, round(T / dt_out) + 1)
    resp, info = anc.simulate(loop, t, U, X0, params=params, solver=solver, t_eval=t_eval)
    return Run(loop, plant, ctrl, resp, info, params, reference)


def flipped_sliding_loop(plant, ctrl):
    """A *broken* closed loop: the controller's sliding term enters with the wrong sign.

    Built from the block's own callbacks (its adaptation is untouched), with
    ``u* = u_ce - u_s`` from its diagnostic outputs. Used only to show that the
    bounded-error criterion can fail.
    """
    n = plant.nstates
    lab = list(ctrl.output_labels)
    i_ce = [lab.index(f"u_ce[{k}]") for k in range(n)]
    i_s = [lab.index(f"u_s[{k}]") for k in range(n)]
    pupd, cupd, cout = plant.updfcn, ctrl.updfcn, ctrl.outfcn

    def upd(t, X, U, params):
        xp, xc = X[:n], X[n:]
        uc = np.concatenate([xp, U])
        y = cout(t, xc, uc, params)
        return np.concatenate([pupd(t, xp, y[i_ce] - y[i_s], params),
                               cupd(t, xc, uc, params)])

    def out(t, X, U, params):
        xp, xc = X[:n], X[n:]
        y = np.array(cout(t, xc, np.concatenate([xp, U]), params), dtype=float)
        y[:n] = y[i_ce] - y[i_s]
        return np.concatenate([xp, y])

    return ct.nlsys(upd, out, inputs=ctrl.ref_labels + ctrl.ref_dot_labels,
                    outputs=list(plant.output_labels) + lab,
                    states=plant.nstates + ctrl.nstates,
                    params={**plant.params, **ctrl.params}, name="flipped", dt=0)


def noisy_loop(plant, ctrl):
    """Plant, sensor and controller wired with ``ct.interconnect``: the controller
    measures ``x + v``, where ``v[i]`` is an external input (the noise samples)."""
    n = plant.nstates
    sensor = ct.summing_junction(inputs=["y", "v"], output="ym", dimension=n, name="sensor")
    refs = ctrl.ref_labels + ctrl.ref_dot_labels
    pname, cname = plant.name, ctrl.name
    conns = []
    for i, lab in enumerate(plant.output_labels):
        conns += [[f"sensor.y[{i}]", f"{pname}.{lab}"], [f"{cname}.{lab}", f"sensor.ym[{i}]"]]
    conns += [[f"{pname}.{u}", f"{cname}.{u}"] for u in plant.input_labels]
    outs = list(plant.output_labels) + list(ctrl.output_labels)
    return ct.interconnect(
        [plant, sensor, ctrl], connections=conns,
        inplist=[f"{cname}.{r}" for r in refs] + [f"sensor.v[{i}]" for i in range(n)],
        inputs=refs + [f"v[{i}]" for i in range(n)],
        outlist=[f"{pname}.{y}" for y in plant.output_labels]
        + [f"{cname}.{y}" for y in ctrl.output_labels],
        outputs=outs, name="noisy_loop")


def inequality_23_excess(run, G_true, u_s=None):
    """Row-wise excess of (23) along a trajectory, relative to the terms' size.

    (23), per row j (its sum over j is the paper's form), for the true G at the
    true state:

        s_j (G u_s)_j  <=  - sum_m psi_jm s_j q_m tanh(s_j q_m / eps),   q = (1, u).

    ``G_true(t, x) -> (n, n)``; ``u_s`` (n, T): the sliding part actually applied
    (default: the controller's ``u_s`` output). Returns an (n, T) array: > 0 where
    the inequality fails by more than round-off.
    """
    n = run.n
    s, u = run.sig("s"), run.sig("u_ce")
    us = run.sig("u_s") if u_s is None else u_s
    psi = np.maximum(run.psi, 0.0)       # the law guards round-off below 0 the same way
    eps = float(run.params[run.ctrl.param("eps")])
    out = np.empty((n, run.t.size))
    for i, ti in enumerate(run.t):
        G = G_true(ti, run.x[:, i])
        q = np.concatenate([[1.0], u[:, i]])
        sq = np.outer(s[:, i], q)
        lhs = s[:, i] * (G @ us[:, i])
        rhs = -np.sum(psi[:, :, i] * sq * np.tanh(sq / eps), axis=1)
        scale = (np.abs(s[:, i]) * (np.abs(G) @ np.abs(us[:, i]))
                 + np.sum(psi[:, :, i] * np.abs(sq), axis=1))
        out[:, i] = lhs - rhs - (1e-9 * scale + 1e-300)
    return out


def true_G(plant):
    return lambda t, x: np.asarray(plant.G(t, x, plant.params), dtype=float)


def ideal_loop_bound(d_sup, c, noise=0.0, noise_slope=0.0, lipschitz_f=0.0):
    """Ultimate bound on |e_j| of a perfectly informed certainty-equivalent loop.

    With f and G known exactly and no sliding term, the law gives
    ``s' = -s + d + v' + (f(x) - f(x + v))`` on the measured sliding variable
    (measurement noise v). Then ``|s_j| <= D_j + V'_j + L_j |v|`` ultimately, and
    ``e' = -c e + s`` gives ``|e_j| <= sup|s_j| / c_j``, plus ``|v|`` for the true
    error. The adaptive controller must do at least this well once it has learned.
    """
    s_sup = np.asarray(d_sup) + noise_slope + np.asarray(lipschitz_f) * noise
    return s_sup / np.asarray(c) + noise


def ultimately_bounded(run, bound, t_settle, T):
    """Finite-horizon form of ultimate boundedness of the true tracking error.

    The run reached T; after ``t_settle`` every |e_j| stays below ``bound[j]``;
    and the error does not grow: its RMS over the second half of
    ``[t_settle, T]`` is at most 1.25 times the RMS over the first half (RMS, not
    peaks: single chattering bursts move the peaks). Returns ``(ok, why)``.
    """
    if run.t[-1] < T - 1e-9:
        return False, f"the run stopped at t = {run.t[-1]:.4g} s (error escaped)"
    peak = np.abs(run.e[:, run.window(t_settle, T)]).max(axis=1)
    if not np.all(peak <= bound):
        return False, f"peak |e| after {t_settle:g} s: {peak} > bound {bound}"
    mid = t_settle + 0.5 * (T - t_settle)
    first, second = run.rms(t_settle, mid), run.rms(mid, T)
    if second > 1.25 * first:
        return False, f"the error grows: RMS {first:.4g} then {second:.4g}"
    return True, ""


def assert_ultimately_bounded(run, bound, t_settle, T=None):
    ok, why = ultimately_bounded(run, bound, t_settle, run.t[-1] if T is None else T)
    assert ok, why


# ---------------------------------------------------------------------------
# 6. property-based robustness, through the controller itself
# ---------------------------------------------------------------------------
def random_bounds(n, rng):
    """Bounds on G that pass the M-matrix condition: random pairing and signs.

    Paired entries lie in an interval away from 0 with a random sign. Off-pairing
    intervals (which may contain 0) are small enough that every row of M is
    strictly diagonally dominant. Random positive row and column scalings (D1 M D2
    is still an M-matrix) spread the magnitudes the way the paper's example does
    (0.002 next to 0.13).
    """
    L, U, _ = diagonally_dominant_bounds(n, rng)
    r = 10.0 ** rng.uniform(-2.5, 1.0, size=n)
    c = 10.0 ** rng.uniform(-1.0, 1.0, size=n)
    return r[:, None] * L * c[None, :], r[:, None] * U * c[None, :]


def random_plant(n, L, U, rng):
    """An admissible plant: smooth f, and G(x) inside [L, U] at every x."""
    A = rng.normal(size=(n, n))
    B = rng.normal(size=(n, n))
    W = rng.normal(size=(n, n, n))
    phase = rng.uniform(0.0, 2 * np.pi, size=(n, n))

    def f(x):
        return A @ x + np.sin(B @ x)

    def G(x):
        return L + (U - L) * (0.5 + 0.5 * np.sin(W @ x + phase))

    return anc.control_affine_plant(f, G, n, name="plant"), G


BASIS_KINDS = ("mra", "gauss", "ngauss", "hat", "tensor")


def make_basis(kind, D, rng):
    if kind == "mra":
        return anc.MultiResolutionRBF(-D, D, levels=int(rng.integers(2, 6)))
    if kind == "gauss":
        return anc.GaussianRBF.grid(-D, D, int(rng.integers(3, 12)))
    if kind == "ngauss":
        return anc.NormalizedGaussianRBF.grid(-D, D, int(rng.integers(3, 12)))
    return anc.HatBasis(-D, D, int(rng.integers(2, 12)))


def random_networks(n, L, U, kind, D, rng):
    """f_j: a sum of networks, one per state (or one tensor-product network on two
    states); g_jk: one network on a random state, starting at the middle of its
    bounds."""
    one_d = make_basis("hat" if kind == "tensor" else kind, D, rng)
    f_nets, G_nets = [], []
    for j in range(n):
        if kind == "tensor" and n >= 2:
            i, k = rng.choice(n, size=2, replace=False)
            tb = anc.TensorProductBasis(anc.HatBasis(-D, D, 4), anc.HatBasis(-D, D, 3))
            f_nets.append([anc.Network(tb, (int(i), int(k)), rate=float(rng.uniform(0, 5)))])
        else:
            f_nets.append([anc.Network(one_d, i, rate=float(rng.uniform(0, 5))) for i in range(n)])
        G_nets.append([anc.Network(one_d, int(rng.integers(n)), theta0=0.5 * (L[j, k] + U[j, k]),
                                   rate=float(10.0 ** rng.uniform(-5, -1)))
                       for k in range(n)])
    return f_nets, G_nets


@settings(max_examples=150, deadline=None, derandomize=True)
@given(n=st.integers(1, 3), seed=st.integers(0, 2 ** 32 - 1),
       kind=st.sampled_from(BASIS_KINDS), sliding=st.sampled_from(["exact", "smooth"]),
       wscale=st.sampled_from([0.0, 1e-2, 1.0, 1e3]))
def test_controller_rhs_finite_G_hat_nonsingular_and_23_holds(n, seed, kind, sliding, wscale):
    rng = np.random.default_rng(seed)
    L, U = random_bounds(n, rng)
    plant, G = random_plant(n, L, U, rng)
    D = float(rng.uniform(1.0, 8.0))
    f_nets, G_nets = random_networks(n, L, U, kind, D, rng)
    ctrl = anc.NeuralSMCController(
        plant, f_nets, G_nets, L, U, c=float(rng.uniform(0.2, 5.0)),
        k=float(rng.uniform(0.2, 5.0)), eps=float(10.0 ** rng.uniform(-2, 0.5)),
        sigma=float(rng.uniform(0.0, 0.2)), gamma_psi=float(rng.uniform(0.0, 2.0)),
        psi0=float(rng.uniform(0.0, 0.5)), sliding=sliding,
        delta=float(10.0 ** rng.uniform(-3, 0)))
    law = ctrl.law
    P = law.parse_params(ctrl.params)
    loop = anc.fused_closed_loop(plant, ctrl)
    p = list(ctrl.pairing)
    Minv = np.linalg.inv(ctrl.M)
    B = np.maximum(np.abs(L), np.abs(U))
    cond_bound = np.abs(B).sum(axis=1).max() * Minv.sum(axis=1).max()   # ||B||_inf ||M^-1||_inf
    labels = list(ctrl.output_labels)
    psi0 = P["psi0"]
    for _ in range(4):
        xc = ctrl.initial_state()
        xc[law.sl_eta] = rng.normal(size=n) * rng.choice([0.01, 1.0, 10.0])
        xc[law.sl_theta] = law.theta0 + wscale * rng.normal(size=law.n_theta)
        psi = rng.uniform(0.0, 2.0, size=(n, n + 1)) * 10.0 ** rng.uniform(-3, 1)
        # some bounds below their leakage target, where (28) must push them up
        below = rng.random(size=(n, n + 1)) < 0.3
        psi[below] = psi0[below] * rng.uniform(0.0, 1.0, size=below.sum())
        xc[law.sl_psi] = psi.ravel()
        x = rng.uniform(-2 * D, 2 * D, size=n)            # inside and outside the domain
        xd = rng.normal(size=n) * 2.0
        xd_dot = rng.normal(size=n) * 2.0
        uin = np.concatenate([x, xd, xd_dot])

        # the block's right-hand side and outputs, and the fused loop's, are finite
        dxc = ctrl.dynamics(0.0, xc, uin)
        y = ctrl.output(0.0, xc, uin)
        assert np.all(np.isfinite(dxc)) and np.all(np.isfinite(y))
        X = np.concatenate([x, xc])
        assert np.all(np.isfinite(loop.dynamics(0.0, X, np.concatenate([xd, xd_dot]))))
        assert np.all(np.isfinite(loop.output(0.0, X, np.concatenate([xd, xd_dot]))))
        # (28): psi' >= 0 wherever psi <= psi0 (so psi >= 0 is invariant)
        dpsi = dxc[law.sl_psi].reshape(n, n + 1)
        assert np.all(dpsi[psi <= psi0] >= -1e-12 * (1 + np.abs(dpsi).max()))

        ev = law.evaluate(xc, x, xd, xd_dot, P)
        G_hat = np.asarray(ev["G_hat"], dtype=float).reshape(n, n)
        s, u, u_s = (np.asarray(ev[k], dtype=float) for k in ("s", "u", "u_s"))
        np.testing.assert_array_equal(y[:n], u + u_s)                      # u* = u + u_s

        # G_hat (the clipped estimate) lies in the bounds, hence is an H-matrix:
        # nonsingular, |A^-1| <= M^-1 for A = G_hat[:, p], cond bounded by the bounds
        assert np.all((G_hat >= L) & (G_hat <= U))
        assert np.linalg.det(G_hat) != 0.0
        Ainv = np.linalg.inv(G_hat[:, p])
        assert np.all(np.abs(Ainv) <= Minv * (1 + 1e-9) + 1e-12 * Minv.max())
        assert np.linalg.cond(G_hat, np.inf) <= cond_bound * (1 + 1e-9)

        # the diagnostics say what the state is: raw entries clipped, domain excess
        _, G_raw = ctrl.estimates(x, xc, clip=False)
        if "G_clipped" in labels:
            assert y[labels.index("G_clipped")] == np.count_nonzero((G_raw < L) | (G_raw > U))
        if "domain_excess" in labels:
            excess = y[labels.index("domain_excess")]
            assert excess >= 0.0
            used = sorted({i for nets in f_nets + [g for row in G_nets for g in row]
                           for net in (nets if isinstance(nets, list) else [nets])
                           for i in net.inputs})
            assert (excess > 0.0) == bool(np.any(np.abs(x[used]) > D))

        # (23), row by row, for the true G at x and for the worst G in the bounds
        q = np.concatenate([[1.0], u])
        sq = np.outer(s, q)
        t = np.tanh(sq / P["eps"])
        rhs = -np.sum(psi * sq * t, axis=1)
        worst = np.where(s[:, None] * u_s[None, :] > 0, U, L)   # maximizes s_j (G u_s)_j
        for Gx in (G(x), worst):
            lhs = s * (Gx @ u_s)
            tol = 1e-9 * (np.abs(s) * (np.abs(Gx) @ np.abs(u_s)) + np.sum(psi * np.abs(sq), axis=1))
            if sliding == "smooth":
                # documented residual kappa delta |g_{j,p(j)}| sum_m a_jm |q_m|
                a = Minv @ (psi * np.abs(t))
                tol = tol + anc.KAPPA * P["delta"] * np.abs(Gx[np.arange(n), p]) * (a @ np.abs(q))
            assert np.all(lhs <= rhs + tol + 1e-300), (lhs, rhs)


# ---------------------------------------------------------------------------
# 7. determinism
# ---------------------------------------------------------------------------
_DIGEST_SCRIPT = textwrap.dedent("""
    import hashlib, numpy as np, adaptive_nn_control as anc
    ex = anc.paper_example(T=2.0)
    resp, _ = ex.simulate()
    h = hashlib.sha256()
    for a in (resp.time, resp.states, resp.outputs):
        h.update(np.ascontiguousarray(np.asarray(a, dtype=np.float64)).tobytes())
    print(h.hexdigest())
""")


def _digest(resp):
    h = hashlib.sha256()
    for a in (resp.time, resp.states, resp.outputs):
        h.update(np.ascontiguousarray(np.asarray(a, dtype=np.float64)).tobytes())
    return h.hexdigest()


@pytest.mark.slow
def test_same_inputs_give_bit_identical_outputs():
    ex = anc.paper_example(T=2.0)
    a, _ = ex.simulate()
    b, _ = ex.simulate()                                  # the same objects, again
    c, _ = anc.paper_example(T=2.0).simulate()            # a fresh build
    for other in (b, c):
        assert np.array_equal(a.states, other.states)
        assert np.array_equal(a.outputs, other.outputs)
        assert np.array_equal(a.time, other.time)
    # fresh interpreters, with different hash seeds (set and dict order, ids)
    env = {**os.environ, "MPLBACKEND": "Agg"}
    for hashseed in ("0", "4242"):
        r = subprocess.run([sys.executable, "-c", _DIGEST_SCRIPT], check=False, capture_output=True,
                           text=True, timeout=300, env={**env, "PYTHONHASHSEED": hashseed},
                           cwd=os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
        assert r.returncode == 0, r.stderr
        assert r.stdout.strip() == _digest(a)


def test_seeded_noise_run_is_bit_identical_and_seed_matters():
    plant = with_disturbance(anc.paper_plant(), paper_disturbance()[0])

    def run(seed):
        ctrl = anc.paper_controller(plant)
        loop = noisy_loop(plant, ctrl)

        def noise(t):
            rng = np.random.default_rng(seed)
            tn = np.arange(0.0, t[-1] + 0.05, 0.05)
            vn = 0.01 * rng.uniform(-1.0, 1.0, size=(2, tn.size))
            return np.array([np.interp(t, tn, v) for v in vn])

        return simulate_loop(loop, plant, ctrl, 2.0, extra_inputs=noise)

    a, b, c = run(SEED), run(SEED), run(SEED + 1)
    assert np.array_equal(a.x, b.x) and np.array_equal(a.xc, b.xc)
    assert all(np.array_equal(a.y[k], b.y[k]) for k in a.y)
    assert not np.array_equal(a.x, c.x)                   # and the noise does enter


# ---------------------------------------------------------------------------
# 4a. bounded disturbance, and measurement noise: ultimately bounded error
# ---------------------------------------------------------------------------
C_PAPER = anc.PAPER_DEFAULTS["c"]


@pytest.fixture(scope="module")
def disturbed_run():
    d, _ = paper_disturbance()
    plant = with_disturbance(anc.paper_plant(), d)
    ctrl = anc.paper_controller(plant)
    return simulate_loop(anc.fused_closed_loop(plant, ctrl), plant, ctrl, 45.0)


def test_bounded_disturbance_error_is_ultimately_bounded(disturbed_run):
    run = disturbed_run
    _, d_sup = paper_disturbance()
    bound = ideal_loop_bound(d_sup, C_PAPER)
    print(f"\ndisturbance: peak |e| after 15 s {np.abs(run.e[:, run.t >= 15]).max(axis=1)}, "
          f"bound {bound}; RMS 15-30 s {run.rms(15, 30):.4g}, 30-45 s {run.rms(30, 45):.4g}")
    assert_ultimately_bounded(run, bound, t_settle=15.0)
    # (23) holds at every sample: the disturbance does not touch the bounds on G
    assert np.all(inequality_23_excess(run, true_G(run.plant)) <= 0)
    # the disturbance is felt: the error ends above the undisturbed loop's
    # (checked against the same reference phase, the last 15 s)
    clean_plant = anc.paper_plant()
    ctrl = anc.paper_controller(clean_plant)
    clean = simulate_loop(anc.fused_closed_loop(clean_plant, ctrl), clean_plant, ctrl, 45.0)
    assert run.rms(30, 45) > clean.rms(30, 45)


def test_bounded_error_criterion_rejects_a_wrong_sign_sliding_term():
    """Sanity: the criterion above can fail. Same scenario, sliding term sign flipped."""
    d, d_sup = paper_disturbance()
    plant = with_disturbance(anc.paper_plant(), d)
    ctrl = anc.paper_controller(plant)
    bound = ideal_loop_bound(d_sup, C_PAPER)

    def escape(t, X):                       # stop once the error is far outside the bound
        return 5 * bound.max() - np.max(np.abs(X[:2] - anc.paper_reference(t)[0]))
    escape.terminal = True
    run = simulate_loop(flipped_sliding_loop(plant, ctrl), plant, ctrl, 45.0,
                        solver={**SOLVER, "events": escape})
    applied = run.sig("u") - run.sig("u_ce")                 # = -u_s
    np.testing.assert_allclose(applied, -run.sig("u_s"), atol=1e-9 * np.abs(run.sig("u")).max())
    # the applied sliding term violates (23) wherever it is active ...
    active = np.any(np.abs(run.sig("u_s")) > 1e-6, axis=0)
    viol = np.any(inequality_23_excess(run, true_G(plant), u_s=applied) > 0, axis=0)
    assert viol[active].mean() > 0.9
    # ... and the bounded-error criterion rejects the loop
    ok, why = ultimately_bounded(run, bound, t_settle=15.0, T=45.0)
    print(f"\nwrong-sign sliding term: {why}; (23) violated at {viol[active].mean():.0%} "
          "of the samples where u_s is active")
    assert not ok, "a wrong-sign sliding term passed the bounded-error criterion"


def test_disturbance_and_measurement_noise_error_is_ultimately_bounded():
    d, d_sup = paper_disturbance()
    plant = with_disturbance(anc.paper_plant(), d)
    ctrl = anc.paper_controller(plant)
    a, dt_noise = 0.01, 0.05                 # |v| <= a, redrawn every dt_noise (seeded)
    rng = np.random.default_rng(SEED)
    T = 30.0
    tn = np.arange(0.0, T + dt_noise, dt_noise)
    vn = a * rng.uniform(-1.0, 1.0, size=(2, tn.size))

    def noise(t):
        return np.array([np.interp(t, tn, v) for v in vn])

    run = simulate_loop(noisy_loop(plant, ctrl), plant, ctrl, T, extra_inputs=noise)
    # the controller saw x + v: its own s is not the s of the true error
    s_true = run.e + C_PAPER * run.xc[ctrl.law.sl_eta]
    assert np.abs(run.sig("s") - s_true).max() > 0
    # python-control interpolates the samples linearly: |v'| <= 2a / dt_noise
    lipschitz = np.abs(anc.plants.PAPER_A).sum(axis=1)
    bound = ideal_loop_bound(d_sup, C_PAPER, noise=a, noise_slope=2 * a / dt_noise,
                             lipschitz_f=lipschitz)
    print(f"\ndisturbance + noise: peak |e| after 10 s "
          f"{np.abs(run.e[:, run.t >= 10]).max(axis=1)}, "
          f"bound {bound}; RMS 10-20 s {run.rms(10, 20):.4g}, 20-30 s {run.rms(20, 30):.4g}")
    assert_ultimately_bounded(run, bound, t_settle=10.0)
    assert np.all(inequality_23_excess(run, true_G(plant)) <= 0)


# ---------------------------------------------------------------------------
# 4b, 4c. loss of control effectiveness: within the bounds, and below them
# ---------------------------------------------------------------------------
T_LOSS, T_FAULT_RUN = 20.0, 60.0
#: Bounds widened to admit a 30% loss (lower margin 0.35, as in the comparison).
LOSS_MARGIN = (0.35, 0.2)


@pytest.fixture(scope="module")
def loss_runs():
    """The same controller (bounds admit a 30% loss) on three plants: no loss,
    a 30% loss at T_LOSS (inside the bounds), and a 70% loss (below them)."""
    runs = {}
    for factor in (1.0, 0.7, 0.3):
        plant = with_effectiveness_loss(anc.paper_plant(), T_LOSS, factor)
        ctrl = anc.paper_controller(plant, bound_margin=LOSS_MARGIN)
        runs[factor] = simulate_loop(anc.fused_closed_loop(plant, ctrl), plant, ctrl,
                                     T_FAULT_RUN)
    return runs


def _G_inside(run):
    law = run.ctrl.law
    G = np.array([true_G(run.plant)(t, x) for t, x in zip(run.t, run.x.T)])
    return np.all((G >= law.G_lower - 1e-15) & (G <= law.G_upper + 1e-15), axis=(1, 2))


@pytest.mark.slow
def test_effectiveness_loss_within_bounds_recovers(loss_runs):
    nominal, lossy = loss_runs[1.0], loss_runs[0.7]
    assert np.all(_G_inside(lossy))                      # the scenario respects the bounds
    # the guarantee survives the loss: (23) holds at every sample with the reduced G
    assert np.all(inequality_23_excess(lossy, true_G(lossy.plant)) <= 0)
    # the loss is felt ...
    just_after = lossy.rms(T_LOSS, T_LOSS + 5)
    assert just_after > lossy.rms(T_LOSS - 10, T_LOSS)
    assert just_after > nominal.rms(T_LOSS, T_LOSS + 5)
    # ... and the loop recovers: the error comes back down and stays near the
    # nominal loop's over the same stretch of reference
    late = (2 * T_FAULT_RUN / 3, T_FAULT_RUN)
    print(f"\n30% loss at {T_LOSS:g} s: RMS before {lossy.rms(T_LOSS - 10, T_LOSS):.4g}, "
          f"first 5 s after {just_after:.4g} (no loss: {nominal.rms(T_LOSS, T_LOSS + 5):.4g}), "
          f"last 20 s {lossy.rms(*late):.4g} (no loss: {nominal.rms(*late):.4g})")
    assert lossy.rms(*late) < just_after
    assert lossy.rms(*late) <= 2.0 * nominal.rms(*late)
    assert lossy.peak(*late) <= lossy.peak(0, 1)         # never back near the initial error
    if "domain_excess" in lossy.y:
        assert np.all(lossy.y["domain_excess"] == 0)      # the state stayed in the domain


def test_effectiveness_below_the_declared_bound_is_diagnosed_not_a_crash(loss_runs):
    """Documented behaviour when G leaves its declared bounds (70% loss, bounds admit 35%).

    The simulation finishes (a LinAlgError would fail this test: G_hat stays in
    the bounds, so it stays nonsingular), and the diagnostics show that the bounds
    are wrong: after the loss, (23) no longer holds with the true G, the tracking
    error is larger than with a loss inside the bounds, psi grows, |u_s| grows,
    and more raw entries of G_hat are clipped (``G_clipped``).
    """
    ok, bad = loss_runs[0.7], loss_runs[0.3]
    after = bad.t >= T_LOSS
    assert not np.any(_G_inside(bad)[after])              # the bound really is violated
    assert np.all(np.isfinite(bad.x)) and np.all(np.isfinite(bad.xc))
    # (23) holds before the loss, and fails at many samples after it
    exc = np.any(inequality_23_excess(bad, true_G(bad.plant)) > 0, axis=0)
    gc = {k: (r.y["G_clipped"][r.window(2 * T_FAULT_RUN / 3, T_FAULT_RUN)].mean()
              if "G_clipped" in r.y else np.nan) for k, r in (("ok", ok), ("bad", bad))}
    print(f"\n70% loss (below the bounds): RMS after the loss {bad.rms(T_LOSS, T_FAULT_RUN):.4g} "
          f"(30% loss: {ok.rms(T_LOSS, T_FAULT_RUN):.4g}); psi_f at the end "
          f"{bad.psi[:, 0, -1].round(4)} ({ok.psi[:, 0, -1].round(4)}); max |u_s| after "
          f"{np.abs(bad.sig('u_s')[:, after]).max():.4g} "
          f"({np.abs(ok.sig('u_s')[:, after]).max():.4g}); "
          f"(23) fails at {exc[after].mean():.0%} of the samples after the loss; mean G_clipped "
          f"over the last 20 s {gc['bad']:.3g} ({gc['ok']:.3g})")
    assert not exc[~after].any()
    assert exc[after].mean() > 0.2
    # the tracking error grows beyond the in-bounds run
    assert bad.rms(T_LOSS, T_FAULT_RUN) > 1.5 * ok.rms(T_LOSS, T_FAULT_RUN)
    # psi grows: the f-channel bounds end higher than in the in-bounds run
    assert np.all(bad.psi[:, 0, -1] > ok.psi[:, 0, -1])
    # the sliding term grows
    us_bad, us_ok = np.abs(bad.sig("u_s"))[:, after], np.abs(ok.sig("u_s"))[:, after]
    assert us_bad.max() > 2 * us_ok.max()
    # the raw estimate is pushed out of its bounds: G_clipped is nonzero for long
    # stretches, and above the in-bounds run's level
    if "G_clipped" in bad.y:
        last = bad.window(2 * T_FAULT_RUN / 3, T_FAULT_RUN)
        assert np.mean(bad.y["G_clipped"][after] > 0) > 0.9
        assert bad.y["G_clipped"][last].mean() > ok.y["G_clipped"][last].mean()


# ---------------------------------------------------------------------------
# 3 (fast). drift without leakage, on a scalar plant
# ---------------------------------------------------------------------------
def scalar_run(sigma, T=150.0):
    """x' = -x + sin(2x)/2 + d(t) + (1 + 0.3 cos x) u, hat-function networks."""
    def f(t, x, params):
        return np.array([-x[0] + 0.5 * np.sin(2 * x[0]) + 0.5 * (np.sin(2.3 * t) + 0.5)])

    def G(x):
        return np.array([[1.0 + 0.3 * np.cos(x[0])]])

    plant = anc.control_affine_plant(f, G, 1, name="plant1")
    basis = anc.HatBasis(-4.0, 4.0, 9)
    ctrl = anc.NeuralSMCController(
        plant, [anc.Network(basis, 0, rate=2.0)],
        [[anc.Network(basis, 0, theta0=1.0, rate=0.05)]], [[0.5]], [[1.5]],
        eps=0.1, sigma=sigma, gamma_psi=0.5, psi0=0.0)

    def reference(t):
        return np.sin(0.4 * t)[None], 0.4 * np.cos(0.4 * t)[None]

    return simulate_loop(anc.fused_closed_loop(plant, ctrl), plant, ctrl, T, x0=[0.5],
                         reference=reference)


def late_growth(y, t):
    """Growth of y's running level over the last third, relative to its peak:
    (max over the last third - max over the middle third) / max overall."""
    T = t[-1]
    mid, last = (t >= T / 3) & (t < 2 * T / 3), t >= 2 * T / 3
    return (y[last].max() - y[mid].max()) / np.abs(y).max()


def test_scalar_sigma_zero_drifts_sigma_positive_settles():
    """psi' = gamma s q tanh(s q / eps) >= 0 without leakage: under a persistent
    disturbance the bounds only grow. With leakage (time constant 1/(sigma gamma)
    = 10 s here, 5 of them per window) they settle."""
    free, leaky = scalar_run(0.0), scalar_run(0.2)
    psi_free, psi_leaky = free.psi[0], leaky.psi[0]          # (2, T): channels 1 and u
    print(f"\nscalar, late growth of psi: sigma = 0 "
          f"{[round(late_growth(p, free.t), 3) for p in psi_free]}, sigma = 0.2 "
          f"{[round(late_growth(p, leaky.t), 3) for p in psi_leaky]}")
    # sigma = 0: psi never decreases (exact for (28), kept by RK23's steps; the
    # samples between steps are interpolated) and keeps growing
    assert np.all(np.diff(psi_free, axis=1) >= -solver_tol(psi_free))
    for m in range(2):
        assert late_growth(psi_free[m], free.t) > 0.05, m
        assert late_growth(psi_leaky[m], leaky.t) <= 0.02, m
    # both loops still track: the drift is in the adaptive bounds, not (yet) in e
    for run in (free, leaky):
        assert run.peak(100, 150) < run.peak(0, 1)


# ---------------------------------------------------------------------------
# 3 (slow). 600 s of the paper's example
# ---------------------------------------------------------------------------
T_LONG = 600.0


def paper_long_run(disturbance=False, **params):
    plant = anc.paper_plant()
    if disturbance:
        plant = with_disturbance(plant, paper_disturbance()[0])
    ctrl = anc.paper_controller(plant)
    pr = {ctrl.param(k): v for k, v in params.items()}
    return simulate_loop(anc.fused_closed_loop(plant, ctrl), plant, ctrl, T_LONG,
                         params=pr, dt_out=0.1)


@pytest.fixture(scope="module")
def long_runs():
    return {
        "paper": paper_long_run(),                               # the paper's defaults
        "drift": paper_long_run(True, sigma=0.0),
        "leaky": paper_long_run(True, sigma=LEAKY_SIGMA),
    }


def _thirds(t):
    T = t[-1]
    return [(t >= a) & (t <= b) for a, b in ((0, T / 3), (T / 3, 2 * T / 3), (2 * T / 3, T))]


def _theta_dev(run, name):
    law = run.ctrl.law
    sl = law.networks[law.network_index[name]]["theta"]
    return np.linalg.norm(run.theta[sl] - law.theta0[sl, None], axis=0)


@pytest.mark.slow
def test_600s_with_sigma_modification_stays_bounded(long_runs):
    run = long_runs["paper"]
    law = run.ctrl.law
    sigma = float(run.params[run.ctrl.param("sigma")])
    s, psi, theta = run.sig("s"), run.psi, run.theta
    w = _thirds(run.t)
    print(f"\n600 s, paper's example, sigma = {sigma:g} ({run.info['rhs_evaluations']} rhs "
          f"evaluations, {SOLVER['method']} rtol {SOLVER['rtol']:g}):")
    print(f"  max |s|     = {np.abs(s).max():.4g} (initial error), "
          f"{np.abs(s[:, run.t >= 200]).max():.4g} after 200 s")
    print(f"  max |theta| = {np.abs(theta).max():.4g}")
    print(f"  max |psi|   = {np.abs(psi).max():.4g}")
    us_max = [round(float(np.abs(run.sig("u_s")[:, m]).max()), 1) for m in w]
    print(f"  max |u_s| per 200 s: {us_max}")
    for d in law.networks:
        dev = _theta_dev(run, d["name"])
        print(f"  |theta - theta0| of {d['name']:>4s} per 200 s: "
              f"{[round(float(dev[m].max()), 4) for m in w]}")
    print(f"  psi per 200 s: {[psi[:, :, m].max(axis=2).round(4).tolist() for m in w]}")
    # psi >= 0 at all times (invariant of (28) with psi0 = 0)
    assert psi.min() >= -solver_tol(psi)
    # the leakage bound of (27)-(28), per weight: |theta_i - theta0_i| and psi_jm
    # never exceed sup |xi_i s_j q_m| / sigma (xi <= 1 for the MRA basis)
    q = np.vstack([np.ones_like(run.t), run.sig("u_ce")])
    sq_sup = np.abs(s[:, None, :] * q[None, :, :]).max(axis=2)            # (n, n+1)
    for d in law.networks:
        dev = np.abs(theta[d["theta"]] - law.theta0[d["theta"], None]).max()
        assert dev <= 1.05 * sq_sup[d["row"], d["channel"]] / sigma
    assert np.all(psi.max(axis=2) <= 1.05 * sq_sup / sigma)
    # the tracking error is ultimately bounded, and does not grow
    assert np.abs(s[:, w[2]]).max() <= 1.25 * np.abs(s[:, w[1]]).max()
    assert np.abs(s[:, w[1]]).max() < np.abs(s[:, w[0]]).max()
    # no drift where the leakage acts within the run: the f networks (time constant
    # 1/(sigma rate) = 20 s) have settled, their excursion from the prior no longer
    # grows
    for d in law.networks:
        if d["channel"] == 0:
            dev = _theta_dev(run, d["name"])
            assert dev[w[2]].max() <= 1.1 * dev[w[1]].max(), d["name"]


@pytest.mark.slow
def test_600s_sigma_zero_with_persistent_disturbance_drifts(long_runs):
    """The counter-example to leakage: sigma = 0 and a disturbance no network can learn.

    Without leakage (28) is psi' = gamma s q tanh(s q / eps) >= 0, so the bounds can
    only grow, and the persistent disturbance keeps s from settling. The same run
    with sigma = 0.25 (f-channel psi time constant 40 s) settles: the criterion
    separates them. The criterion is on the f channels, where d enters.
    """
    drift, leaky = long_runs["drift"], long_runs["leaky"]
    print("\n600 s, paper's example with a persistent disturbance:")
    for name, run in (("sigma = 0", drift), (f"sigma = {LEAKY_SIGMA:g}", leaky)):
        w = _thirds(run.t)
        psi_f = [run.psi[:, 0, m].max(axis=1).round(4).tolist() for m in w]
        us_max = [round(float(np.abs(run.sig("u_s")[:, m]).max()), 1) for m in w]
        print(f"  {name}: psi_f per 200 s {psi_f}, max |u_s| per 200 s {us_max}"
              f", max |theta| {np.abs(run.theta).max():.4g}, max |s| after 200 s "
              f"{np.abs(run.sig('s')[:, run.t >= 200]).max():.4g}, late growth of sum psi_f "
              f"{late_growth(run.psi[:, 0].sum(axis=0), run.t):.3g}")
    # sigma = 0: every bound is nondecreasing, and the f-channel bounds keep growing
    assert np.all(np.diff(drift.psi, axis=2) >= -solver_tol(drift.psi))
    assert late_growth(drift.psi[:, 0].sum(axis=0), drift.t) > 0.05
    # sigma > 0, same disturbance: they have settled
    assert late_growth(leaky.psi[:, 0].sum(axis=0), leaky.t) <= 0.02
    for j in range(2):
        assert late_growth(leaky.psi[j, 0], leaky.t) <= 0.02, j
    # both still track: the drift is in the adaptive bounds (and the sliding gains)
    bound = ideal_loop_bound(paper_disturbance()[1], C_PAPER)
    assert_ultimately_bounded(drift, bound, t_settle=200.0)
    assert_ultimately_bounded(leaky, bound, t_settle=200.0)


@pytest.mark.slow
def test_default_solver_keeps_psi_nonnegative():
    """psi >= 0 is an invariant of (28); the default solver keeps it over 150 s.

    RK45 at the same tolerance does not (psi[1,0] drops below 0 near 100 s),
    which is why the default is RK23: the check can fail, and does for RK45.
    """
    plant = anc.paper_plant()
    ctrl = anc.paper_controller(plant)
    loop = anc.fused_closed_loop(plant, ctrl)
    run = simulate_loop(loop, plant, ctrl, 150.0, solver=anc.DEFAULT_SOLVER)
    assert run.psi.min() >= -solver_tol(run.psi)
    rk45 = simulate_loop(loop, plant, ctrl, 150.0,
                         solver={"method": "RK45", "rtol": 1e-3, "atol": 1e-6})
    assert rk45.psi.min() < -solver_tol(rk45.psi)
