"""The neural sliding-mode control law for an n x n plant, as pure functions.

:class:`NeuralSMCLaw` compiles a controller specification (networks, bounds,
pairing, defaults) into flat index arrays once, so that the right-hand side
does no Python loop over networks or basis functions: networks that share a
basis and inputs are evaluated together as one matrix-vector product.

Controller state ``xc`` = ``[eta (n), theta (all weights), psi (n*(n+1))]``.

Equation numbers refer to the paper; the general form is in
``shared/design/control-law.md``.
"""


from math import tanh

import numpy as np

from .._checks import checked_value
from .gains import check_bounds, find_pairing
from .networks import Network

__all__ = ["NeuralSMCLaw", "SLIDING_MODES", "PARAM_NAMES"]

SLIDING_MODES = ("exact", "smooth", "off")

#: Controller tunables held in ``params`` (each prefixed, e.g. ``nsmc_eps``),
#: plus one ``rate_<network>`` per network.
PARAM_NAMES = ("c", "k", "eps", "sigma", "gamma_psi", "psi0", "delta")

#: Largest ``(n + n^2) * n_weights`` for which network outputs are summed by
#: one dense matrix product (above it, a segment sum keeps the cost linear).
DENSE_ASSIGN_MAX = 20000

#: Largest number of weights for which features are evaluated directly in the
#: weights' layout (one exp per weight) rather than once per feature and gathered.
DIRECT_FEATURES_MAX = 2048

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
    checked_value(fun, (x_probe,), x_probe, shape, name, f" for n = {n}")
    return fun


class _Evaluation(dict):
    """What :meth:`NeuralSMCLaw.evaluate` returns: ndarrays built on first access.

    The n-sized quantities are computed as Python lists (see ``evaluate``);
    ``ev[key]`` gives the ndarray (``sq``, ``t``, ``psi`` and ``G_hat`` with
    their 2-D shapes), ``ev.raw(key)`` the list. ``f_hat`` and ``G_raw`` are
    views of the networks' summed outputs, made when asked for. So the
    right-hand side pays for no array it does not use.
    """

    _SHAPES = {"sq": 1, "t": 1, "psi": 1, "G_hat": 0}

    def raw(self, key):
        """The value as computed (a list for the n-sized quantities)."""
        val = dict.__getitem__(self, key)
        if val.__class__ is np.ndarray:
            return self.__dict__.get("_lists", {}).get(key, val)
        return val

    def __getitem__(self, key):
        try:
            val = dict.__getitem__(self, key)
        except KeyError:
            if key not in ("f_hat", "G_raw"):
                raise
            n = dict.__getitem__(self, "_n")
            acc = dict.__getitem__(self, "_acc")
            val = acc[:n] if key == "f_hat" else acc[n:].reshape(n, n)
            dict.__setitem__(self, key, val)
            return val
        if val.__class__ is list:
            n = dict.__getitem__(self, "_n")
            arr = np.array(val, dtype=float)
            if key in self._SHAPES:
                arr = arr.reshape(n, n + self._SHAPES[key])
            if "_lists" not in self.__dict__:
                self._lists = {}
            self._lists[key] = val
            dict.__setitem__(self, key, arr)
            return arr
        return val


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
        self._compile_hot_path()
        self._Minv_list = self.Minv.tolist()
        self._G_lower_list = self.G_lower.ravel().tolist()
        self._G_upper_list = self.G_upper.ravel().tolist()
        self._diag_sign_list = self.diag_sign.tolist()
        self._pairing_list = [int(i) for i in self.pairing]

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
        # state-independent products, computed once per simulation
        out["inv_eps"] = 1.0 / out["eps"]
        out["rate_sigma"] = out["rate_theta"] * out["sigma"]
        out["rate_sigma_theta0"] = out["rate_sigma"] * self.theta0
        out["gamma_sigma"] = out["gamma_psi"] * out["sigma"]
        out["gamma_sigma_psi0"] = out["gamma_sigma"] * out["psi0"]
        out["c_list"] = out["c"].tolist()
        out["k_list"] = out["k"].tolist()
        out["gamma_list"] = out["gamma_psi"].ravel().tolist()
        out["gamma_sigma_list"] = out["gamma_sigma"].ravel().tolist()
        out["gamma_sigma_psi0_list"] = out["gamma_sigma_psi0"].ravel().tolist()
        self._cache = (params, out)
        return out

    # ------------------------------------------------------------------
    # the law
    # ------------------------------------------------------------------
    def _compile_hot_path(self):
        """Flat index arrays so the right-hand side loops over neither networks nor features.

        All features of all groups live in one vector ``xi`` (group after
        group). Plain Gaussian groups (``GaussianRBF``, ``MultiResolutionRBF``)
        are evaluated together by one ``exp``; other bases by their own
        ``_evaluate_point``, once per group. ``xi[widx]`` lines the features
        up with the weights, so every network's output is one segment sum and
        every weight's update one product.
        """
        from ..bases.gaussian import GaussianRBF
        from ..bases.mra import MultiResolutionRBF
        n = self.n
        koff = 0
        xi0, g_state, g_centre, g_scale, g_pos, g_nfeat, other = [], [], [], [], [], [], []
        widx = []
        for g in self.groups:
            basis, inputs, k = g["basis"], g["inputs"], g["k"]
            g["xi"] = slice(koff, koff + k)
            block = np.zeros(k)
            if type(basis) in (GaussianRBF, MultiResolutionRBF):
                C, W = basis.centres, basis.widths
                m = C.shape[0]
                for i in range(m):
                    g_pos.append(koff + i)
                    g_nfeat.append(C.shape[1])
                    for d in range(C.shape[1]):
                        g_state.append(inputs[d])
                        g_centre.append(C[i, d])
                        g_scale.append(0.5 / W[i, d] ** 2)
                block[m:] = 1.0                      # the MRA's bias
            else:
                other.append((basis, inputs, g["xi"]))
            xi0.append(block)
            for _ in range(g["count"]):
                widx.append(koff + np.arange(k))
            koff += k
        self.n_features_total = koff
        self._xi0 = np.concatenate(xi0) if xi0 else np.zeros(0)
        self._g_state = np.asarray(g_state, dtype=int)
        self._g_centre = np.asarray(g_centre, dtype=float)
        self._g_scale = np.asarray(g_scale, dtype=float)
        self._g_pos = np.asarray(g_pos, dtype=int)
        nfeat = np.asarray(g_nfeat, dtype=int)
        # multi-input Gaussians sum their per-input exponents; 1-D ones need no sum
        self._g_starts = (None if np.all(nfeat == 1)
                          else np.concatenate([[0], np.cumsum(nfeat)[:-1]]))
        self._other = other
        self._widx = np.concatenate(widx) if widx else np.zeros(0, dtype=int)
        self._wnet = np.repeat(np.arange(self.n_networks),
                               [d["theta"].stop - d["theta"].start for d in self.networks])
        self._net_start = np.array([d["theta"].start for d in self.networks], dtype=int)
        # where each network's output goes in [f_hat, vec(G_hat)]
        self._dest = np.array([d["row"] if d["channel"] == 0
                               else n + d["row"] * n + d["channel"] - 1
                               for d in self.networks], dtype=int)
        # all-Gaussian 1-D groups (the paper's case): evaluate the features directly
        # in the weights' layout, exp(-a (x_i - c)^2) per weight, a bias being
        # a = 0; that skips building xi and gathering it
        # (only while the controller is small: the direct layout evaluates one
        # exp per weight, not per feature, and pays when numpy's per-call cost
        # dominates; a large controller evaluates each feature once and gathers)
        self._direct = (not other and self._g_starts is None
                        and 0 < self.n_theta <= DIRECT_FEATURES_MAX)
        if self._direct:
            pos_state = np.zeros(koff, dtype=int)
            pos_centre = np.zeros(koff)
            pos_nscale = np.zeros(koff)
            pos_state[self._g_pos] = self._g_state
            pos_centre[self._g_pos] = self._g_centre
            pos_nscale[self._g_pos] = -self._g_scale
            self._w_state = pos_state[self._widx]
            self._w_centre = pos_centre[self._widx]
            self._w_nscale = pos_nscale[self._widx]
        # theta^T xi summed into [f_hat, vec(G_hat)]: one dense product while
        # that matrix is small, else a segment sum and a scatter (linear cost)
        self._H = None
        if self.n_theta and (n + n * n) * self.n_theta <= DENSE_ASSIGN_MAX:
            self._H = np.zeros((n + n * n, self.n_theta))
            self._H[self._dest[self._wnet], np.arange(self.n_theta)] = 1.0
        # s_j q_m of each weight's network, as an index into s q^T (row-major)
        self._w_sq = (self.row_idx * (n + 1) + self.q_idx)[self._wnet]
        # the domain every state must stay in for its networks (diagnostics)
        lo, hi = np.full(n, -np.inf), np.full(n, np.inf)
        for g in self.groups:
            b = g["basis"]
            for d, i in enumerate(g["inputs"]):
                lo[i] = max(lo[i], b.lower[d])
                hi[i] = min(hi[i], b.upper[d])
        self.domain_lower, self.domain_upper = lo, hi

    def features_per_weight(self, x):
        """``xi[widx]``: the feature each weight multiplies, at plant state ``x``."""
        if self._direct:
            d = x[self._w_state] - self._w_centre
            return np.exp(d * d * self._w_nscale)
        return self.features(x)[self._widx]

    def features(self, x):
        """All feature values ``xi`` at plant state ``x``, group after group."""
        xi = self._xi0.copy()
        if self._g_pos.size:
            d = x[self._g_state] - self._g_centre
            a = d * d * self._g_scale
            if self._g_starts is not None:
                a = np.add.reduceat(a, self._g_starts)
            xi[self._g_pos] = np.exp(-a)
        for basis, inputs, sl in self._other:
            xi[sl] = basis._evaluate_point(x[inputs])
        return xi

    def network_outputs(self, theta, xi_w):
        """theta^T xi for every network, in state order (7); ``xi_w = xi[widx]``."""
        if self.n_networks == 0:
            return np.zeros(0)
        return np.add.reduceat(theta * xi_w, self._net_start)

    def _estimates_flat(self, x, theta, xi_w):
        """``[f_hat, vec(G_hat_raw)]`` in one vector (row-major G)."""
        n = self.n
        if self._H is not None:
            acc = np.dot(self._H, theta * xi_w)
        elif self.n_networks == 0:              # a nominal model alone (no learning)
            acc = np.zeros(n + n * n)
        else:
            acc = np.bincount(self._dest, weights=self.network_outputs(theta, xi_w),
                              minlength=n + n * n)
        if self.f0 is not None:
            acc[:n] += self.f0(x)
        if self.G0 is not None:
            acc[n:] += np.ravel(self.G0(x))
        return acc

    def estimates(self, x, theta, xi_w=None):
        """``(f_hat, G_hat_raw)``: nominal model plus networks, before clipping."""
        n = self.n
        if xi_w is None:
            xi_w = self.features_per_weight(x)
        acc = self._estimates_flat(x, theta, xi_w)
        return acc[:n], acc[n:].reshape(n, n)

    def clip_G(self, G_hat):
        """Bounded estimate: clip every g_hat_jk into its known interval."""
        return np.minimum(np.maximum(G_hat, self.G_lower), self.G_upper)

    @staticmethod
    def _solve(G, r):
        """``G^-1 r`` as a list; closed forms for n = 1 and 2 (G is an H-matrix).

        ``G`` is a row-major list of n*n floats, ``r`` a list.
        """
        n = len(r)
        if n == 1:
            return [r[0] / G[0]]
        if n == 2:
            a, b, c, d = G
            r0, r1 = r
            det = a * d - b * c
            return [(d * r0 - b * r1) / det, (a * r1 - c * r0) / det]
        return np.linalg.solve(np.array(G).reshape(n, n), np.array(r)).tolist()

    def evaluate(self, xc, x, xd, xd_dot, P):
        """Everything the output and the update need, at one instant.

        Returns a dict of ndarrays: e, s, u (certainty-equivalent), u_s,
        ustar = u + u_s, q = (1, u), sq = s q^T and t = tanh(sq / eps)
        (both (n, n+1)), psi (n, n+1), G_hat (clipped), G_raw (before
        clipping), f_hat, theta, and xi_w (the feature of every weight).

        The weights and features are whole-array operations. The rest is a
        few dozen numbers (n(n+1) of them), where one numpy call costs more
        than the arithmetic, so it is done on Python floats; a test checks
        it against the array form (:func:`gains.sliding_control`).
        """
        n = self.n
        n1 = n + 1
        theta = xc[self.sl_theta]
        xi_w = self.features_per_weight(x)
        acc = self._estimates_flat(x, theta, xi_w)
        accl = acc.tolist()
        fl, graw = accl[:n], accl[n:]
        # the bounded estimate: clip every g_hat_jk into its known interval
        gl = [lo if v < lo else (hi if v > hi else v)
              for v, lo, hi in zip(graw, self._G_lower_list, self._G_upper_list)]
        c, k = P["c_list"], P["k_list"]
        eta = xc[:n].tolist()
        xl, xdl, vl = x.tolist(), xd.tolist(), xd_dot.tolist()
        e, s, r = [], [], []
        for j in range(n):
            ej = xl[j] - xdl[j]                                          # (13)-(14)
            sj = ej + c[j] * eta[j]                                      # (15)
            e.append(ej)
            s.append(sj)
            r.append(vl[j] - fl[j] - c[j] * ej - k[j] * sj)
        u = self._solve(gl, r)                                           # (19)-(20)
        q = [1.0] + u
        aq = [abs(v) for v in q]
        inv_eps = P["inv_eps"]
        psi = xc[self.sl_psi].tolist()
        g, gs, gs0 = P["gamma_list"], P["gamma_sigma_list"], P["gamma_sigma_psi0_list"]
        # one pass over the n(n+1) pairs (j, m): s_j q_m, its tanh, psi's update
        # (28), and w_j = sum_m psi_jm |t_jm| |q_m| for the sliding term (psi >= 0
        # in exact arithmetic; the guard drops solver round-off below 0)
        sq, t, dpsi, w = [], [], [], []
        i = 0
        for j in range(n):
            sj = s[j]
            wj = 0.0
            for m in range(n1):
                v = sj * q[m]
                tv = tanh(v * inv_eps)
                pv = psi[i]
                sq.append(v)
                t.append(tv)
                dpsi.append(g[i] * v * tv - gs[i] * pv + gs0[i])
                if pv > 0.0:
                    wj += pv * abs(tv) * aq[m]
                i += 1
            w.append(wj)
        if self.sliding == "off":
            u_s = [0.0] * n
        else:
            # (33)-(34), general n: u_s[p(k)] = -sw_k sgn(g_k,p(k)) (M^-1 w)_k
            if self.sliding == "exact":
                sw = [(v > 0.0) - (v < 0.0) for v in s]
            else:
                idelta = 1.0 / P["delta"]
                sw = [tanh(v * idelta) for v in s]
            u_s = [0.0] * n
            Minv, ds, p = self._Minv_list, self._diag_sign_list, self._pairing_list
            for kk in range(n):
                row = Minv[kk]
                b = 0.0
                for j in range(n):
                    b += row[j] * w[j]
                u_s[p[kk]] = -sw[kk] * ds[kk] * b
        return _Evaluation(e=e, s=s, u=u, u_s=u_s,
                           ustar=np.array([a + b for a, b in zip(u, u_s)]),
                           q=q, sq=sq, t=t, psi=psi, G_hat=gl, _G_raw=graw, theta=theta,
                           xi_w=xi_w,
                           _dpsi=dpsi, _acc=acc, _n=n)

    def derivatives(self, ev, P, hold=None, out=None):
        """d/dt of the controller state: eta, theta (27) and psi (28).

        ``hold`` in [0, 1] (anti-windup) scales the whole update: 1 adapts
        and integrates as the paper does, 0 freezes eta, theta and psi.
        ``out``: an array of length ``nstates`` to fill (default: a new one).
        """
        if out is None:
            out = np.empty(self.nstates)
        sq = ev.raw("sq")
        # Gamma xi s_j q_m, per weight, minus the leakage (27), written in place
        dtheta = out[self.sl_theta]
        np.multiply(np.array(sq)[self._w_sq], dict.__getitem__(ev, "xi_w"), out=dtheta)
        dtheta *= P["rate_theta"]
        if P["sigma"]:
            dtheta -= P["rate_sigma"] * dict.__getitem__(ev, "theta")
            dtheta += P["rate_sigma_theta0"]
        if self.proj_lo is not None:
            # smooth box projection (Lavretsky-Wise, per coordinate): the outward
            # part of the update fades from 1 to 0 across a boundary layer inside
            # the box, so the field stays Lipschitz and the solver cannot step out
            i = self._proj_idx
            th, d = ev["theta"][i], dtheta[i]
            fade = np.where(d > 0, self._proj_hi_i - th, th - self._proj_lo_i)
            dtheta[i] = d * np.clip(fade * self._proj_inv_layer, 0.0, 1.0)
        out[self.sl_eta] = ev.raw("e")                                   # eta' = e
        out[self.sl_psi] = ev.raw("_dpsi")                               # (28), from evaluate
        if hold is not None and hold != 1.0:
            out *= hold
        return out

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
