"""A controller specification compiled into the kernel's tables.

:class:`NeuralSMCLaw` takes what a user writes (networks on named states,
bounds on G, a pairing, defaults) and builds, once, the read-only records
of :mod:`~adaptive_nn_control.law.kernel`. Construction runs in four steps:

1. :func:`bounds_and_pairing` (below): the bounds on G, the pairing and the
   comparison matrix M (the stabilizability condition (46), generalized);
2. :func:`~adaptive_nn_control.law.layout.network_layout`: every network
   named, its inputs resolved, its place in theta, grouped by shared
   features, and the kernel's
   :class:`~adaptive_nn_control.law.kernel.FeatureMap`;
3. :func:`~adaptive_nn_control.law.layout.state_layout`: the controller
   state's slices and labels;
4. the defaults of the tunables, validated by :meth:`NeuralSMCLaw.parse_params`
   (:func:`~adaptive_nn_control.law.params.parse_params`) like any override.

Controller state ``xc = [eta (n), theta (all weights), psi (n (n+1))]``.

Why the bounds keep G_hat invertible is on the theory page of the
documentation (``docs/theory.md``, "Bounded estimates keep G_hat
invertible").
"""

import numbers

import numpy as np

from .._checks import checked_value, flag, shaped
from .._numba import as_struct
from ..plants._portable import Portable
from . import kernel
from .gains import check_bounds, find_pairing
from .layout import _floats, _ints, _projection_boxes, network_layout, state_layout
from .params import PARAM_NAMES, parse_params

__all__ = ["NeuralSMCLaw", "SLIDING_MODES", "MODIFICATIONS", "bounds_and_pairing",
           "check_order"]

SLIDING_MODES = ("exact", "smooth", "off")

#: Learning modifications: the leakage of (27)-(28) as the paper has it
#: ('sigma'), scaled by |s_j| ('e', Narendra and Annaswamy's
#: e-modification), or none (the pure gradient, which lets weights drift).
MODIFICATIONS = ("sigma", "e", "none")

#: Width of the smooth projection's boundary layer, as a fraction of the box.
#: The Lyapunov argument keeps holding when theta* lies in the inner box.
PROJECTION_LAYER = 0.1

_SLIDING = {"exact": kernel.EXACT, "smooth": kernel.SMOOTH, "off": kernel.OFF}
_MODIFICATION = {"sigma": kernel.SIGMA_MOD, "e": kernel.E_MOD, "none": kernel.NO_LEAKAGE}


def _check_callable_vec(fun, name, n, shape, x_probe):
    if fun is None:
        return None
    if not callable(fun):
        raise TypeError(f"{name}: expected a callable of x; received {type(fun).__name__}")
    checked_value(fun, (x_probe,), x_probe, shape, name, f" for n = {n}")
    return fun


# -- step 1: bounds and pairing -------------------------------------------------------

def bounds_and_pairing(G_lower, G_upper, n, pairing="auto"):
    """``(G_lower, G_upper, pairing, M, rho, Minv, diag_sign)`` for the sliding gains.

    M is the comparison matrix of the bounds under the pairing; the
    M-matrix condition (``rho < 1``) is checked here, so ``M^-1 >= 0``.
    """
    L, U = check_bounds(G_lower, G_upper, n)
    p, M, rho = find_pairing(L, U, pairing)
    p = np.asarray(p, dtype=np.int64)
    Minv = np.linalg.inv(M)
    Minv[np.abs(Minv) < 1e-15 * np.abs(Minv).max()] = 0.0
    if np.any(Minv < 0):
        raise ValueError("M-matrix check: M^-1 has negative entries (internal error)")
    diag_sign = np.sign(L[np.arange(n), p])
    return L, U, p, M, rho, Minv, diag_sign


def check_order(order, Lambda):
    """The plant's order, 1 (``xdot = f + G u``) or 2 (mechanical: ``qddot = f + G u``)."""
    if (isinstance(order, (bool, np.bool_)) or not isinstance(order, numbers.Integral)
            or order not in (1, 2)):
        raise ValueError(f"order: expected 1 (xdot = f(x) + G(x) u) or 2 (a mechanical "
                         f"plant, qddot = f(q, qdot) + G(q) u); received {order!r}")
    if order == 1 and Lambda is not None:
        raise ValueError(f"Lambda: the gain of the filtered error r = edot + Lambda e is for "
                         f"mechanical (second-order) plants; received Lambda={Lambda!r} for "
                         f"a first-order plant")
    return int(order)


class NeuralSMCLaw(Portable):
    """Compiled neural sliding-mode control law (pure; holds no run state).

    See :class:`adaptive_nn_control.NeuralSMCController` for the parameters;
    this class does the mathematics and knows nothing of python-control.
    The law itself is :func:`adaptive_nn_control.law.kernel.law`; this class
    builds its tables and calls it.
    """

    # pickles and deep copies leave out the cache of the last params parsed
    _transient = {"_cache": (None, None), "_structs": None}

    def _pickle_name(self):
        return f"controller {self.prefix[:-1]!r}"

    def __init__(self, n, state_labels, f_nets, G_nets, G_lower, G_upper, *,
                 c=1.0, k=1.0, eps=0.1, sigma=0.01, gamma_psi=1.0, psi0=0.0, delta=0.05,
                 pairing="auto", sliding="exact", f0=None, G0=None,
                 projection=True, prefix="nsmc_", x_probe=None, u_max=None,
                 freeze=True, aw_layer=0.05, diagnostics=True, modification="sigma",
                 adapt_input=False, order=1, Lambda=None):
        # the tunables, captured before any loop variable can shadow them
        tunables = dict(c=c, k=k, eps=eps, sigma=sigma, gamma_psi=gamma_psi, psi0=psi0,
                        delta=delta)
        self.n = n = int(n)
        self.prefix = prefix
        self.state_labels = list(state_labels)
        # order 2: a mechanical plant, states (q, qdot), tracked through r = edot + Lambda e
        self.order = order = check_order(order, Lambda)
        self.nx = nx = order * n
        if len(self.state_labels) != nx:
            raise ValueError(f"state_labels: expected {nx} plant states ({order} per input); "
                             f"received {len(self.state_labels)}")
        if order == 2:
            tunables["Lambda"] = 1.0 if Lambda is None else Lambda
        if sliding not in SLIDING_MODES:
            raise ValueError(f"sliding: expected one of {SLIDING_MODES}; received {sliding!r}")
        self.sliding = sliding
        if not isinstance(modification, str) or modification not in MODIFICATIONS:
            raise ValueError(f"modification: expected one of {MODIFICATIONS}; received "
                             f"{modification!r}")
        self.modification = modification
        self.adapt_input = flag(adapt_input, "adapt_input")
        projection, freeze = flag(projection, "projection"), flag(freeze, "freeze")
        diagnostics = flag(diagnostics, "diagnostics")

        # 1. bounds, pairing and comparison matrix (stabilizability, (46))
        (self.G_lower, self.G_upper, self.pairing, self.M, self.rho, self.Minv,
         self.diag_sign) = bounds_and_pairing(G_lower, G_upper, n, pairing)
        x_probe = np.zeros(nx) if x_probe is None else np.asarray(x_probe, float)
        # nominal model (a priori knowledge the networks correct)
        self.f0 = _check_callable_vec(f0, "f0", n, (n,), x_probe)
        self.G0 = _check_callable_vec(G0, "G0", n, (n, n), x_probe)

        # 2. networks, their groups and the feature map
        self.networks, self.groups, self.feature_map, self.external = network_layout(
            n, self.state_labels, f_nets, G_nets)
        self.network_index = {d["name"]: i for i, d in enumerate(self.networks)}
        self.n_networks = len(self.networks)
        self.theta0 = (np.concatenate([d["network"].theta0 for d in self.networks])
                       if self.networks else np.zeros(0))
        self.n_theta = self.theta0.size
        self.theta0.setflags(write=False)
        boxes = _projection_boxes(self.networks, self.groups, self.G_lower, self.G_upper,
                                  projection and self.G0 is None)
        self.proj_lo, self.proj_hi = boxes if boxes is not None else (None, None)
        if boxes is not None:
            self._check_priors_in_boxes()
        self.domain_lower, self.domain_upper = self._domain()

        # 3. the controller state
        self.sl_eta, self.sl_theta, self.sl_psi, self.controller_state_labels = state_layout(
            n, self.networks)
        self.n_psi = n * (n + 1)
        self.nstates = self.sl_psi.stop

        # the kernel's record of all of it
        lo = self.proj_lo if boxes is not None else np.full(self.n_theta, -np.inf)
        hi = self.proj_hi if boxes is not None else np.full(self.n_theta, np.inf)
        width = hi - lo
        inv_layer = np.where(np.isfinite(width),
                             1.0 / (PROJECTION_LAYER * np.maximum(width, 1e-300)), 0.0)
        self.u_max = None if u_max is None else _floats(u_max)
        self.spec = kernel.LawSpec(
            n=n, net_row=_ints([d["row"] for d in self.networks]),
            net_channel=_ints([d["channel"] for d in self.networks]),
            net_weights=_ints([d["theta"].start for d in self.networks]),
            net_size=_ints([d["theta"].stop - d["theta"].start for d in self.networks]),
            net_features=_ints([self.groups[d["group"]]["xi"].start for d in self.networks]),
            theta0=_floats(self.theta0), G_lower=self.G_lower.copy(), G_upper=self.G_upper.copy(),
            proj_lower=_floats(lo), proj_upper=_floats(hi), proj_inv_layer=_floats(inv_layer),
            projected=_ints(np.flatnonzero(inv_layer > 0)),
            Minv=np.ascontiguousarray(self.Minv), pairing=self.pairing.copy(),
            diag_sign=_floats(self.diag_sign), sliding=_SLIDING[sliding],
            u_max=_floats([] if u_max is None else u_max), freeze=bool(freeze),
            aw_layer=float(aw_layer), diagnostics=bool(diagnostics),
            domain_lower=_floats(self.domain_lower), domain_upper=_floats(self.domain_upper),
            modification=_MODIFICATION[modification], adapt_input=self.adapt_input,
            order=order)
        self._structs = None                                      # see structs
        self.n_outputs = kernel.n_outputs(n, diagnostics, u_max is not None)
        self._zeros_f = np.zeros(n)
        self._zeros_G = np.zeros((n, n))
        # what python_parts gives when the kernel computes everything itself
        self._no_python_parts = ((self._zeros_f, self._zeros_G, self._zeros_f[:0])
                                 if self.f0 is None and self.G0 is None and not self.external
                                 else None)

        # 4. default tunables, validated through the same parser as overrides
        self.param_names = PARAM_NAMES + (("Lambda",) if order == 2 else ())
        self.defaults = {prefix + key: tunables[key] for key in self.param_names}
        for d in self.networks:
            self.defaults[prefix + "rate_" + d["name"]] = d["rate"]
            self.defaults[prefix + "sigma_" + d["name"]] = d["network"].sigma
        self._keys = set(self.defaults)
        self._cache = (None, None)
        parsed = self.parse_params(self.defaults)
        # store defaults as read-only arrays/floats (params are shallow-copied)
        self.defaults = {}
        for key in self.param_names:
            val = parsed[key]
            if isinstance(val, np.ndarray):
                val = val.copy()
                val.setflags(write=False)
            self.defaults[prefix + key] = val
        for d, r in zip(self.networks, parsed["rates"]):
            self.defaults[prefix + "rate_" + d["name"]] = float(r)
            own = d["network"].sigma
            self.defaults[prefix + "sigma_" + d["name"]] = None if own is None else float(own)
        self._cache = (None, None)

    def _check_priors_in_boxes(self):
        out = (self.theta0 < self.proj_lo - 1e-12) | (self.theta0 > self.proj_hi + 1e-12)
        if np.any(out):
            bad = [d["name"] for d in self.networks if np.any(out[d["theta"]])]
            raise ValueError(
                f"theta0: the prior weights of {bad} lie outside the projection box "
                "given by the bounds on G (a partition-of-unity network's weights "
                "must lie in [lower, upper] of its entry)")

    def _domain(self):
        """The box every state must stay in for its networks (the diagnostics' domain)."""
        lo, hi = np.full(self.nx, -np.inf), np.full(self.nx, np.inf)
        for g in self.groups:
            b = g["basis"]
            for d, i in enumerate(g["inputs"]):
                lo[i] = max(lo[i], b.lower[d])
                hi[i] = min(hi[i], b.upper[d])
        return lo, hi

    # ------------------------------------------------------------------
    # parameters: validated and converted by law/params.py (the method is that function)
    # ------------------------------------------------------------------
    parse_params = parse_params

    # ------------------------------------------------------------------
    # the law
    # ------------------------------------------------------------------
    def python_parts(self, x):
        """``(f0(x), G0(x), xi_external)``: what the kernel cannot compute itself.

        The nominal model's values (zeros without one) and the features of
        the groups whose basis is not one the kernel knows (a
        :class:`~adaptive_nn_control.bases.FunctionBasis` or a user's own
        :class:`~adaptive_nn_control.bases.Basis`), evaluated here in Python.
        Their shapes are checked at every call (a
        :class:`~adaptive_nn_control._checks.ShapeError`: the compiled law
        would read part of a longer vector, or past a shorter one).
        """
        n = self.n
        f0x = self._zeros_f if self.f0 is None else np.asarray(
            shaped(self.f0(x), (n,), "f0", context=f" for n = {n}"), dtype=float)
        G0x = self._zeros_G if self.G0 is None else np.asarray(
            shaped(self.G0(x), (n, n), "G0", context=f" for n = {n}"), dtype=float)
        if self.external:
            xi_ext = np.concatenate([np.asarray(shaped(
                b._evaluate_point(x[inputs]), (b.n_features,),
                f"basis {type(b).__name__}"), dtype=float) for b, inputs in self.external])
        else:
            xi_ext = self._zeros_f[:0]
        return f0x, G0x, xi_ext

    @property
    def structs(self):
        """``(feature_map, spec)`` as structs for compiled code (made on first use)."""
        if self._structs is None:
            self._structs = (as_struct(self.feature_map), as_struct(self.spec))
        return self._structs

    def step(self, xc, x, r, params):
        """``(dxc, y)``: the controller state's derivative and the block's outputs.

        ``x``: the plant state; ``r``: ``(x_d, xdot_d)``, or ``(q_d, qdot_d,
        qddot_d)`` for a mechanical plant (order 2). One call of the
        compiled law (:func:`adaptive_nn_control.law.kernel.step`).
        """
        P = self.parse_params(params)["struct"]
        parts = self._no_python_parts or self.python_parts(x)
        return kernel.step(*self.structs, P, xc, x, r, *parts, self.n_outputs)

    def sampled_step(self, xc, x, r, params, Ts):
        """``(xc(k+1), y(k))``: one sample period of the sampled-data law (forward Euler).

        :meth:`step`, then the Euler update over ``Ts`` and the projections
        (:func:`adaptive_nn_control.law.kernel.sampled_update`), in one
        compiled call.
        """
        P = self.parse_params(params)["struct"]
        parts = self._no_python_parts or self.python_parts(x)
        return kernel.sampled_step(*self.structs, P, xc, x, r, *parts, self.n_outputs, Ts)

    def evaluate(self, xc, x, xd, xd_dot, P, adapt=1.0):
        """Everything the law computes at one instant, as a dict of arrays (for tests).

        ``xd``, ``xd_dot``: the desired plant state and its derivative (for a
        mechanical plant ``(q_d, qdot_d)`` and ``(qdot_d, qddot_d)``).
        ``e`` (the filtered error r for a mechanical plant), ``s``, ``u`` (certainty-equivalent), ``u_s``, ``ustar`` (u +
        u_s, before any limit), ``u_out`` (after it), ``f_hat``, ``G_raw``
        (before clipping), ``G_hat`` (clipped), ``dxc`` (the state's
        derivative) and ``y`` (the block's outputs). ``P`` is a parsed params
        dict (:meth:`parse_params`) or a params dict.
        """
        if "kernel" not in P:
            P = self.parse_params(P)
        n = self.n
        spec = self.spec._replace(diagnostics=True)     # s, u, u_s wanted here
        f0x, G0x, xi_ext = self.python_parts(np.asarray(x, float))
        dxc = np.empty(self.nstates)
        y = np.empty(kernel.n_outputs(n, True, self.u_max is not None))
        trace = np.empty(2 * n * (n + 1))
        args = [np.ascontiguousarray(a, dtype=float) for a in (xc, x, xd, xd_dot)]
        kernel.law_fresh(self.structs[0], as_struct(spec), P["struct"], *args, float(adapt), f0x,
                         G0x, xi_ext, dxc, y, trace)
        u, u_s = y[2 * n:3 * n], y[3 * n:4 * n]
        return {"e": trace[n + 2 * n * n:], "s": y[n:2 * n], "u": u, "u_s": u_s,
                "ustar": u + u_s, "u_out": y[:n], "f_hat": trace[:n],
                "G_raw": trace[n:n + n * n].reshape(n, n),
                "G_hat": trace[n + n * n:n + 2 * n * n].reshape(n, n),
                "dxc": dxc, "y": y[:self.n_outputs] if self.spec.diagnostics else y[:n]}

    def derivatives(self, ev, P=None):
        """d/dt of the controller state, eta, theta (27) and psi (28), from :meth:`evaluate`."""
        return ev["dxc"]

    def features(self, x):
        """All feature values ``xi`` at plant state ``x``, group after group."""
        x = np.ascontiguousarray(x, dtype=float)
        return kernel.features(self.structs[0], x, self.python_parts(x)[2])

    def estimates(self, x, theta):
        """``(f_hat, G_hat_raw)``: nominal model plus networks, before clipping (7)."""
        n = self.n
        xi = self.features(x)
        f_hat, G_hat = self.python_parts(np.asarray(x, float))[:2]
        f_hat, G_hat = np.array(f_hat, dtype=float), np.array(G_hat, dtype=float)
        for d in self.networks:
            out = float(np.dot(theta[d["theta"]], xi[self.groups[d["group"]]["xi"]]))
            if d["channel"] == 0:
                f_hat[d["row"]] += out
            else:
                G_hat[d["row"], d["channel"] - 1] += out
        return f_hat, G_hat.reshape(n, n)

    def clip_G(self, G_hat):
        """Bounded estimate: clip every g_hat_jk into its known interval."""
        return np.minimum(np.maximum(G_hat, self.G_lower), self.G_upper)

    def domain_excess(self, x):
        """How far ``x`` lies outside the networks' domains (0 inside)."""
        return float(max(0.0, np.max(self.domain_lower - x), np.max(x - self.domain_upper)))

    # ------------------------------------------------------------------
    # helpers
    # ------------------------------------------------------------------
    def initial_state(self, params=None):
        """Controller initial state: eta = 0, theta = theta_0, psi = psi_0."""
        P = self.parse_params(params if params is not None else self.defaults)
        return np.concatenate([np.zeros(self.n), self.theta0, P["psi0"].ravel()])
