"""The neural sliding-mode control law for an n x n plant, as pure functions.

:class:`NeuralSMCLaw` compiles a controller specification (networks, bounds,
pairing, defaults) into flat index arrays once, so that the right-hand side
does no Python loop over networks or basis functions: networks that share a
basis and inputs are evaluated together as one matrix-vector product.

Controller state ``xc`` = ``[eta (n), theta (all weights), psi (n*(n+1))]``.

Equation numbers refer to the paper; the general form is in
``shared/design/control-law.md``.
"""


import numpy as np

from .gains import _sliding, check_bounds, find_pairing
from .networks import Network

__all__ = ["NeuralSMCLaw", "SLIDING_MODES", "PARAM_NAMES"]

SLIDING_MODES = ("exact", "smooth", "off")

#: Controller tunables held in ``params`` (each prefixed, e.g. ``nsmc_eps``),
#: plus one ``rate_<network>`` per network.
PARAM_NAMES = ("c", "k", "eps", "sigma", "gamma_psi", "psi0", "delta")

#: Width of the smooth projection's boundary layer, as a fraction of the box.
#: The Lyapunov argument keeps holding when theta* lies in the inner box.
PROJECTION_LAYER = 0.1


def _as_list(item):
    if item is None:
        return []
    if isinstance(item, Network):
        return [item]
    if isinstance(item, (list, tuple)):
        for net in item:
            if not isinstance(net, Network):
                raise TypeError(
                    f"expected Network instances; received {type(net).__name__}")
        return list(item)
    raise TypeError(f"expected None, a Network or a list of Networks; received "
                    f"{type(item).__name__}")


def _check_callable_vec(fun, name, n, shape, x_probe):
    if fun is None:
        return None
    if not callable(fun):
        raise TypeError(f"{name}: expected a callable of x; received {type(fun).__name__}")
    try:
        val = np.asarray(fun(x_probe), dtype=float)
    except Exception as exc:
        raise ValueError(f"{name}: failed when called at x = {x_probe.tolist()}: {exc}") from exc
    if val.shape != shape:
        raise ValueError(f"{name}: expected a value of shape {shape} for n = {n}; "
                         f"received shape {val.shape}")
    if not np.all(np.isfinite(val)):
        raise ValueError(f"{name}: returned non-finite values at x = {x_probe.tolist()}")
    return fun


class NeuralSMCLaw:
    """Compiled neural sliding-mode control law (pure; holds no run state).

    See :class:`adaptive_nn_control.NeuralSMCController` for the parameters;
    this class does the mathematics and knows nothing of python-control.
    """

    def __init__(self, n, state_labels, f_nets, G_nets, G_lower, G_upper, *,
                 c=1.0, k=1.0, eps=0.1, sigma=0.01, gamma_psi=1.0, psi0=0.0, delta=0.05,
                 pairing="auto", sliding="exact", f0=None, G0=None,
                 projection=True, prefix="nsmc_", x_probe=None):
        # the tunables, captured before any loop variable can shadow them
        tunables = dict(c=c, k=k, eps=eps, sigma=sigma, gamma_psi=gamma_psi, psi0=psi0,
                        delta=delta)
        self.n = n = int(n)
        self.prefix = prefix
        self.state_labels = list(state_labels)
        if sliding not in SLIDING_MODES:
            raise ValueError(f"sliding: expected one of {SLIDING_MODES}; received {sliding!r}")
        self.sliding = sliding

        # -- bounds, pairing and comparison matrix (stabilizability, (46)) --
        self.G_lower, self.G_upper = check_bounds(G_lower, G_upper, n)
        self.pairing, self.M, self.rho = find_pairing(self.G_lower, self.G_upper, pairing)
        self.pairing = np.asarray(self.pairing, dtype=int)
        self.Minv = np.linalg.inv(self.M)
        self.Minv[np.abs(self.Minv) < 1e-15 * np.abs(self.Minv).max()] = 0.0
        if np.any(self.Minv < 0):
            raise ValueError("M-matrix check: M^-1 has negative entries (internal error)")
        p = self.pairing
        self.diag_sign = np.sign(self.G_lower[np.arange(n), p])
        x_probe = np.zeros(n) if x_probe is None else np.asarray(x_probe, float)

        # -- nominal model (a priori knowledge the networks correct) --
        self.f0 = _check_callable_vec(f0, "f0", n, (n,), x_probe)
        self.G0 = _check_callable_vec(G0, "G0", n, (n, n), x_probe)

        # -- networks: flatten, name, resolve inputs, group by shared features --
        if f_nets is None:
            f_nets = [None] * n
        if G_nets is None:
            G_nets = [[None] * n for _ in range(n)]
        if not isinstance(f_nets, (list, tuple)) or len(f_nets) != n:
            raise ValueError(f"f_nets: expected a list of {n} entries (one per row of f); "
                             f"received {type(f_nets).__name__} of length "
                             f"{len(f_nets) if hasattr(f_nets, '__len__') else '?'}")
        if (not isinstance(G_nets, (list, tuple)) or len(G_nets) != n
                or any(not isinstance(r, (list, tuple)) or len(r) != n for r in G_nets)):
            raise ValueError(f"G_nets: expected a nested list of shape ({n}, {n}) "
                             "(entry [j][k] for g_jk)")
        entries = []       # (network, row j, channel m, function label)
        for j in range(n):
            try:
                for net in _as_list(f_nets[j]):
                    entries.append((net, j, 0, f"f{j}"))
            except TypeError as exc:
                raise TypeError(f"f_nets[{j}]: {exc}") from None
            for k in range(n):
                try:
                    for net in _as_list(G_nets[j][k]):
                        entries.append((net, j, k + 1, f"g{j}{k}"))
                except TypeError as exc:
                    raise TypeError(f"G_nets[{j}][{k}]: {exc}") from None
        # names: the user's, else the function label (suffixed when several)
        counts = {}
        for net, _, _, lab in entries:
            counts[lab] = counts.get(lab, 0) + 1
        seen = {}
        named = []
        for net, j, m, lab in entries:
            if net.name is not None:
                name = net.name
            else:
                seen[lab] = seen.get(lab, 0) + 1
                name = lab if counts[lab] == 1 else f"{lab}_{seen[lab] - 1}"
            named.append((net, j, m, lab, name))
        names = [e[4] for e in named]
        dup = sorted({nm for nm in names if names.count(nm) > 1})
        if dup:
            raise ValueError(f"networks: names must be unique; repeated: {dup}")
        label_index = {lab: i for i, lab in enumerate(self.state_labels)}

        def resolve(net, name):
            idx = []
            for i in net.inputs:
                if isinstance(i, str):
                    if i not in label_index:
                        raise ValueError(
                            f"network {name!r}: input {i!r} is not a plant state; "
                            f"states are {self.state_labels}")
                    idx.append(label_index[i])
                else:
                    if not 0 <= i < n:
                        raise ValueError(
                            f"network {name!r}: input index {i} out of range 0..{n - 1}")
                    idx.append(int(i))
            return tuple(idx)

        groups = {}        # (id(basis), inputs) -> list of entries
        for net, j, m, lab, name in named:
            key = (id(net.basis), resolve(net, name))
            groups.setdefault(key, []).append((net, j, m, lab, name))

        # -- flat layout, ordered by group so each group's weights are one block --
        self.networks = []          # in state order: dicts with metadata
        self.groups = []            # (basis, inputs array, theta slice, net slice, k, count)
        theta0, proj_lo, proj_hi = [], [], []
        n_entries_per_fn = {}
        for net, j, m, lab, name in named:
            n_entries_per_fn[(j, m)] = n_entries_per_fn.get((j, m), 0) + 1
        toff, noff = 0, 0
        any_proj = False
        for (bid, inputs), members in groups.items():
            basis = members[0][0].basis
            k = basis.n_features
            for net, j, m, lab, name in members:
                self.networks.append(dict(
                    name=name, network=net, row=j, channel=m, function=lab,
                    inputs=inputs, theta=slice(toff, toff + k), rate=net.rate))
                theta0.append(net.theta0)
                lo = np.full(k, -np.inf)
                hi = np.full(k, np.inf)
                # box projection keeps g_hat_jk in its bounds (partition of unity only)
                if (projection and m > 0 and basis.partition_of_unity and self.G0 is None):
                    r = n_entries_per_fn[(j, m)]
                    lo[:] = self.G_lower[j, m - 1] / r
                    hi[:] = self.G_upper[j, m - 1] / r
                    any_proj = True
                proj_lo.append(lo)
                proj_hi.append(hi)
                toff += k
            self.groups.append(dict(
                basis=basis, inputs=np.asarray(inputs, dtype=int), k=k,
                theta=slice(toff - k * len(members), toff),
                nets=slice(noff, noff + len(members)), count=len(members)))
            noff += len(members)
        self.n_networks = noff
        self.n_theta = toff
        self.theta0 = np.concatenate(theta0) if theta0 else np.zeros(0)
        self.theta0.setflags(write=False)
        if any_proj:
            self.proj_lo = np.concatenate(proj_lo)
            self.proj_hi = np.concatenate(proj_hi)
            # projected weights only; boundary layer PROJECTION_LAYER of the box
            # width (a degenerate box, lower == upper, freezes its weights)
            self._proj_idx = np.flatnonzero(np.isfinite(self.proj_hi))
            self._proj_lo_i = self.proj_lo[self._proj_idx]
            self._proj_hi_i = self.proj_hi[self._proj_idx]
            width = self._proj_hi_i - self._proj_lo_i
            self._proj_inv_layer = 1.0 / (PROJECTION_LAYER * np.maximum(width, 1e-300))
            if np.any(self.theta0 < self.proj_lo - 1e-12) or np.any(self.theta0 > self.proj_hi + 1e-12):
                bad = [d["name"] for d in self.networks
                       if np.any(self.theta0[d["theta"]] < self.proj_lo[d["theta"]] - 1e-12)
                       or np.any(self.theta0[d["theta"]] > self.proj_hi[d["theta"]] + 1e-12)]
                raise ValueError(
                    f"theta0: the prior weights of {bad} lie outside the projection box "
                    "given by the bounds on G (a partition-of-unity network's weights "
                    "must lie in [lower, upper] of its entry)")
        else:
            self.proj_lo = self.proj_hi = None
        self.row_idx = np.array([d["row"] for d in self.networks], dtype=int)
        self.q_idx = np.array([d["channel"] for d in self.networks], dtype=int)
        # assignment matrices: f_hat = Sf @ outs, vec(G_hat) = Sg @ outs
        self.Sf = np.zeros((n, self.n_networks))
        self.Sg = np.zeros((n * n, self.n_networks))
        for i, d in enumerate(self.networks):
            if d["channel"] == 0:
                self.Sf[d["row"], i] = 1.0
            else:
                self.Sg[d["row"] * n + d["channel"] - 1, i] = 1.0
        self.network_index = {d["name"]: i for i, d in enumerate(self.networks)}

        # -- state layout and labels --
        self.n_psi = n * (n + 1)
        self.nstates = n + self.n_theta + self.n_psi
        self.sl_eta = slice(0, n)
        self.sl_theta = slice(n, n + self.n_theta)
        self.sl_psi = slice(n + self.n_theta, self.nstates)
        labels = [f"eta[{j}]" for j in range(n)]
        for d in self.networks:
            labels += [f"theta_{d['name']}[{i}]" for i in range(d["theta"].stop - d["theta"].start)]
        labels += [f"psi[{j},{m}]" for j in range(n) for m in range(n + 1)]
        self.controller_state_labels = labels

        # -- default tunables (validated through the same parser as overrides) --
        self.defaults = {prefix + key: tunables[key] for key in PARAM_NAMES}
        for d in self.networks:
            self.defaults[prefix + "rate_" + d["name"]] = d["rate"]
        self._keys = set(self.defaults)
        self._cache = (None, None)
        parsed = self.parse_params(self.defaults)
        # store defaults as read-only arrays/floats (params are shallow-copied)
        self.defaults = {}
        for key in PARAM_NAMES:
            val = parsed[key]
            if isinstance(val, np.ndarray):
                val = val.copy()
                val.setflags(write=False)
            self.defaults[prefix + key] = val
        for d, r in zip(self.networks, parsed["rates"]):
            self.defaults[prefix + "rate_" + d["name"]] = float(r)
        self._cache = (None, None)

    # ------------------------------------------------------------------
    # parameters
    # ------------------------------------------------------------------
    def parse_params(self, params):
        """Validate and convert the controller's entries of ``params``.

        The result is cached per params dict (python-control passes the same
        dict for every call of one simulation), so the hot path pays only a
        dict identity check.
        """
        if params is self._cache[0]:
            return self._cache[1]
        n, pre = self.n, self.prefix
        unknown = [k for k in params if isinstance(k, str) and k.startswith(pre)
                   and k not in self._keys]
        if unknown:
            raise ValueError(
                f"params: unknown controller parameter(s) {sorted(unknown)}; "
                f"known: {sorted(self._keys)}")

        def get(key):
            return params[pre + key] if (pre + key) in params else self.defaults[pre + key]

        def arr(key, shape, lo, strict=False):
            raw = get(key)
            try:
                val = np.array(raw, dtype=float)
            except (TypeError, ValueError):
                raise TypeError(f"params[{pre + key!r}]: expected a number or array; "
                                f"received {type(raw).__name__}") from None
            try:
                val = np.broadcast_to(val, shape).copy()
            except ValueError:
                raise ValueError(f"params[{pre + key!r}]: expected a scalar or shape "
                                 f"{shape}; received shape {val.shape}") from None
            if not np.all(np.isfinite(val)):
                raise ValueError(f"params[{pre + key!r}]: expected finite values; "
                                 f"received {raw!r}")
            if (np.any(val <= lo) if strict else np.any(val < lo)):
                raise ValueError(f"params[{pre + key!r}]: expected values "
                                 f"{'>' if strict else '>='} {lo}; received {raw!r}")
            return val

        out = {
            "c": arr("c", (n,), 0.0, strict=True),
            "k": arr("k", (n,), 0.0, strict=True),
            "eps": float(arr("eps", (), 0.0, strict=True)),
            "sigma": float(arr("sigma", (), 0.0)),
            "gamma_psi": arr("gamma_psi", (n, n + 1), 0.0),
            "psi0": arr("psi0", (n, n + 1), 0.0),
            "delta": float(arr("delta", (), 0.0, strict=True)),
        }
        rates = np.empty(self.n_networks)
        for i, d in enumerate(self.networks):
            rates[i] = float(arr("rate_" + d["name"], (), 0.0))
        out["rates"] = rates
        # per-weight rates (and prior) laid out like theta, for the update
        out["rate_theta"] = np.repeat(rates, [d["theta"].stop - d["theta"].start
                                              for d in self.networks])
        self._cache = (params, out)
        return out

    # ------------------------------------------------------------------
    # the law
    # ------------------------------------------------------------------
    def features(self, x):
        """Feature vectors xi of every group at plant state ``x``."""
        return [g["basis"]._evaluate_point(x[g["inputs"]]) for g in self.groups]

    def network_outputs(self, theta, xis):
        """theta^T xi for every network, in state order (7)."""
        outs = np.empty(self.n_networks)
        for g, xi in zip(self.groups, xis):
            outs[g["nets"]] = theta[g["theta"]].reshape(g["count"], g["k"]) @ xi
        return outs

    def estimates(self, x, theta, xis=None):
        """``(f_hat, G_hat_raw)``: nominal model plus networks, before clipping."""
        n = self.n
        if xis is None:
            xis = self.features(x)
        outs = self.network_outputs(theta, xis)
        f_hat = self.Sf @ outs
        G_hat = (self.Sg @ outs).reshape(n, n)
        if self.f0 is not None:
            f_hat = f_hat + self.f0(x)
        if self.G0 is not None:
            G_hat = G_hat + self.G0(x)
        return f_hat, G_hat

    def clip_G(self, G_hat):
        """Bounded estimate: clip every g_hat_jk into its known interval."""
        return np.minimum(np.maximum(G_hat, self.G_lower), self.G_upper)

    @staticmethod
    def _solve(G, r):
        n = r.shape[0]
        if n == 1:
            return r / G[0, 0]
        if n == 2:
            det = G[0, 0] * G[1, 1] - G[0, 1] * G[1, 0]
            return np.array([G[1, 1] * r[0] - G[0, 1] * r[1],
                             G[0, 0] * r[1] - G[1, 0] * r[0]]) / det
        return np.linalg.solve(G, r)

    def sliding_term(self, s, q, t, psi, P):
        """u_s from s, channels q, t = tanh(s q^T / eps) and psi (33)-(34), general n."""
        if self.sliding == "off":
            return np.zeros(self.n)
        sw = np.sign(s) if self.sliding == "exact" else np.tanh(s / P["delta"])
        return _sliding(q, t, psi, self.Minv, self.pairing, self.diag_sign, sw)

    def evaluate(self, xc, x, xd, xd_dot, P):
        """Everything the output and the update need, at one instant.

        Returns a dict with e, s, xis, theta, psi, u (certainty-equivalent),
        q, t, u_s and G_hat (clipped).
        """
        theta = xc[self.sl_theta]
        psi = xc[self.sl_psi].reshape(self.n, self.n + 1)
        e = x - xd                                         # (13)-(14)
        c = P["c"]
        s = e + c * xc[self.sl_eta]                        # (15)
        xis = self.features(x)
        f_hat, G_hat = self.estimates(x, theta, xis)
        G_hat = self.clip_G(G_hat)
        u = self._solve(G_hat, -P["k"] * s - f_hat + xd_dot - c * e)  # (19)-(20), k = 1 in the paper
        q = np.empty(self.n + 1)
        q[0] = 1.0
        q[1:] = u
        sq = np.outer(s, q)
        t = np.tanh(sq / P["eps"])
        u_s = self.sliding_term(s, q, t, psi, P)
        return dict(e=e, s=s, xis=xis, theta=theta, psi=psi, u=u, q=q, sq=sq,
                    t=t, u_s=u_s, G_hat=G_hat, f_hat=f_hat)

    def derivatives(self, ev, P):
        """d/dt of the controller state: eta, theta (27) and psi (28)."""
        out = np.empty(self.nstates)
        out[self.sl_eta] = ev["e"]                          # eta' = e
        sigma = P["sigma"]
        reg = ev["s"][self.row_idx] * ev["q"][self.q_idx]   # s_j q_m per network
        theta = ev["theta"]
        dtheta = out[self.sl_theta]
        for g, xi in zip(self.groups, ev["xis"]):
            sl = g["theta"]
            dtheta[sl] = (reg[g["nets"], None] * xi[None, :]).ravel()   # xi s_j q_m
        dtheta -= sigma * (theta - self.theta0)                          # leakage (27)
        dtheta *= P["rate_theta"]                                        # Gamma
        if self.proj_lo is not None:
            # smooth box projection (Lavretsky-Wise, per coordinate): the outward
            # part of the update fades from 1 to 0 across a boundary layer inside
            # the box, so the field stays Lipschitz and the solver cannot step out
            i = self._proj_idx
            th, d = theta[i], dtheta[i]
            fade = np.where(d > 0, self._proj_hi_i - th, th - self._proj_lo_i)
            dtheta[i] = d * np.clip(fade * self._proj_inv_layer, 0.0, 1.0)
        psi = ev["psi"]
        out[self.sl_psi] = (P["gamma_psi"] * (ev["sq"] * ev["t"] - sigma * (psi - P["psi0"]))).ravel()  # (28)
        return out

    # ------------------------------------------------------------------
    # helpers
    # ------------------------------------------------------------------
    def initial_state(self, params=None):
        """Controller initial state: eta = 0, theta = theta_0, psi = psi_0."""
        P = self.parse_params(params if params is not None else self.defaults)
        return np.concatenate([np.zeros(self.n), self.theta0, P["psi0"].ravel()])
