"""The neural sliding-mode controller as a python-control block.

The law it runs is stated on the theory page of the documentation
(``docs/theory.md``), and how to choose its bounds and gains in the tuning
guide (``docs/tuning.md``). The block's checks of its arguments and
signals are in :mod:`~adaptive_nn_control.law.block_checks`, the reading
of its state in :mod:`~adaptive_nn_control.law.block_state`, and the
builders of its closed loops in :mod:`~adaptive_nn_control.law.loops`.
"""

import control as ct

from .._checks import flag, real_vector
from . import block_state, weights_io
from .block_checks import check_block_arguments, check_signal_clashes
from .build import MODIFICATIONS, NeuralSMCLaw

__all__ = [
    "NeuralSMCController",
    "ANTI_WINDUP_RULES",
    "ANTI_WINDUP_LAYER",
    "ADAPT_LABEL",
    "MODIFICATIONS",
]

#: The label of the adaptation switch input (``adapt_input=True``).
ADAPT_LABEL = "adapt"


#: Rules for the adaptation while an actuator saturates (``anti_windup``).
ANTI_WINDUP_RULES = ("freeze", "none")

#: Width of the anti-windup fade, as a fraction of ``u_max`` beyond the limit.
ANTI_WINDUP_LAYER = 0.05


def _resolved_pairing(law):
    """The pairing a law resolved (a tuple), so that a rebuilt controller keeps it."""
    return tuple(int(i) for i in law.pairing)


class NeuralSMCController(ct.NonlinearIOSystem):
    r"""Stable local neural sliding-mode controller for ``xdot = f(x) + G(x) u*``.

    The law of "Stable Local Neural Control of Uncertain Systems", in the
    general n x n form (the gains and the M-matrix condition are derived in
    :mod:`adaptive_nn_control.law.gains`):

    - integral sliding surface ``s = e + C eta``, ``eta' = e``, ``e = x - x_d`` (15);
    - certainty-equivalent control: solve
      ``G_hat(x) u = -s - f_hat(x) + xdot_d - C e`` (19)-(20), where every
      unknown function is a sum of linear-in-the-parameters networks (7),
      plus an optional nominal model ``f0``, ``G0``;
    - tanh-smoothed sliding term ``u_s`` with M-matrix gains and an
      input-output pairing (33)-(45), generalized; ``u* = u + u_s`` (5)-(6);
    - adaptive laws with sigma-modification toward the priors (27), and
      adaptive bounds psi on the reconstruction error (28);
    - bounded estimates: ``G_hat`` is clipped into its known bounds where it
      is used, and the weights of partition-of-unity networks on G are
      box-projected, so ``G_hat`` is nonsingular (an H-matrix) everywhere.

    A mechanical plant ``qddot = f(q, qdot) + G(q) u`` (order 2, e.g. from
    :func:`mechanical_plant`) is controlled through the filtered tracking
    error ``r = edot + Lambda e``, ``e = q - q_d``: then ``rdot = f + G u -
    (qddot_d - Lambda edot)``, the paper's form in r, and the law above runs
    with r in place of e (*not in the paper*). r bounded bounds e, since
    ``edot = -Lambda e + r`` is a stable filter.

    Parameters
    ----------
    plant : NonlinearIOSystem
        Full-state plant with n states, n inputs and outputs equal to its
        states (e.g. from :func:`control_affine_plant`), or a mechanical
        plant with 2 n states ``(q, qdot)`` and n inputs (from
        :func:`mechanical_plant`). Only its signal labels and sizes are
        used; the law never calls its dynamics.
    f_nets : list of length n
        ``f_nets[j]``: None, a :class:`Network`, or a list of them, summed,
        approximating f_j.
    G_nets : nested list, shape (n, n)
        ``G_nets[j][k]`` likewise for g_jk.
    G_lower, G_upper : array_like, shape (n, n)
        Known elementwise bounds on G over the domain. Paired (diagonal)
        intervals must exclude 0; off-diagonal intervals may contain 0.
    c : float or array_like (n,)
        Integral gains C = diag(c) > 0 of the sliding surface (15).
    k : float or array_like (n,)
        Gain K = diag(k) > 0 on s in the certainty-equivalent control,
        ``G_hat u = -K s - f_hat + xdot_d - C e``. The paper uses K = I
        (the default), which fixes the ideal error dynamics at ``s' = -s``;
        a larger k speeds them up (*not in the paper*; the Lyapunov argument
        carries over with ``-s^T K s`` and ``c = min(2 min k, sigma gamma)``).
    eps : float
        Boundary layer of the tanh smoothing (> 0).
    sigma : float
        Sigma-modification leakage (>= 0), in (27) and (28).
    gamma_psi : float or array_like (n, n+1)
        Adaptation rates of the bounds psi (>= 0).
    psi0 : float or array_like (n, n+1)
        Initial values and leakage targets of psi (>= 0).
    pairing : 'auto' or sequence of int
        Input that drives each row; 'auto' searches all pairings for the one
        with the best M-matrix margin. Checked at construction.
    sliding : {'exact', 'smooth', 'off'}
        'exact' (default) is the paper's law, with ``sgn(s_k)`` in the
        cross-coupling part: nearly discontinuous at s = 0. 'smooth' is *not
        in the paper*: ``sgn(s_k)`` becomes ``tanh(s_k / delta)``; inequality
        (23) then holds only up to a residual ``kappa * delta * sum_j
        |g_{j,p(j)}| sum_m a_jm |q_m|`` (bounded with the *upper* bound of
        the paired entry), which enters lambda in (30): the ultimate bound
        stays uniform but widens with delta, on compact sets. 'off' drops the sliding term (an
        ablation; no guarantee).
    delta : float
        Width of the smooth variant (> 0); unused for 'exact'.
    f0, G0 : callable, optional
        Nominal model ``f0(x) -> (n,)``, ``G0(x) -> (n, n)`` that the networks
        correct (the paper's a priori information). None: zero.
    projection : bool
        Box-project the weights of partition-of-unity networks on G (only
        when G0 is None). Default True.
    u_max : float or array_like (n,), optional
        Actuator limits: the block outputs ``u*`` clipped to
        ``[-u_max, u_max]`` (*not in the paper*). None (default): no limit.
    anti_windup : {'freeze', 'none'}
        What the adaptation does while an actuator saturates (only with
        ``u_max``). 'freeze' (default): conditional integration and
        adaptation. While the command ``|u*_k|`` exceeds ``u_max_k`` the
        updates of eta, theta and psi are held, because the error then
        reflects the limit, not the model, and integrating it winds eta up
        and drags theta and psi away from anything the networks can learn.
        The hold fades in over the first 5% beyond the limit
        (:data:`ANTI_WINDUP_LAYER`), so the vector field stays Lipschitz.
        'none': the paper's updates run on regardless (windup).
    diagnostics : bool
        Add outputs ``s[j]``, ``u_ce[k]`` (certainty-equivalent part),
        ``u_s[k]`` (sliding part), ``domain_excess`` (how far the plant state
        lies outside the networks' domains, where they have learned nothing;
        0 inside), ``G_clipped`` (how many entries of the raw estimate of G
        lie outside their declared bounds and are clipped; an estimate held
        at its bound is common, e.g. 2 of 4 in the paper's example, so read
        it against a run whose bounds are known to hold: more clipping, with
        growing psi and ``|u_s|``, points to bounds that are wrong) and, with ``u_max``,
        ``aw_hold`` (0 adapting, 1 frozen by the anti-windup). Default True.
    modification : {'sigma', 'e', 'none'}
        The learning modification of (27)-(28). 'sigma' (default, the
        paper's): the leakage ``-sigma (theta - theta0)``. 'e'
        (e-modification, *not in the paper*): the leakage scaled by the
        row's ``|s_j|``, so it fades as the error does and the weights are
        not pulled from their ideal values at rest. 'none': the pure
        gradient; with the tanh smoothing's residual and any disturbance
        the weights and psi can drift without bound (no ultimate bound).
    adapt_input : bool
        Add an input ``adapt`` (after the references; *not in the paper*):
        the updates of theta and psi are scaled by it, clipped into [0, 1]
        (1 adapts as the paper does, 0 freezes the learning; eta keeps
        integrating). Off by default, since python-control feeds 0 to an
        unconnected input, which would freeze the learning silently.
    dt : float
        0 (default): a continuous-time block, as in the paper. A sample
        period ``Ts > 0``: a discrete-time block (*not in the paper*) that
        at each sample reads the plant's outputs and the reference,
        outputs u* (held for the period by the sampled plant, see
        :func:`~adaptive_nn_control.sampled_plant`), and updates eta, theta
        and psi by forward Euler over the period, then projects the box
        weights into their box and psi onto psi >= 0
        (:func:`~adaptive_nn_control.law.kernel.sampled_update`). The plant
        must be sampled at the same period.
    order : {None, 1, 2}
        1: ``xdot = f(x) + G(x) u``; 2: a mechanical plant, its first n
        states the positions q, the next n the velocities qdot. None
        (default): the plant's own ``order`` attribute (2 for
        :func:`mechanical_plant`), else 1.
    Lambda : float or array_like (n,), optional
        Mechanical plants only: Lambda = diag(Lambda) > 0 of the filtered
        error ``r = edot + Lambda e`` (default 1; a param,
        ``{name}_Lambda``). The position error follows r through the
        filter ``edot = -Lambda e + r``, so ``|e_j| <= sup |r_j| / Lambda_j``
        once the initial error has decayed at the rate Lambda_j.
    ref : str, optional
        Prefix of the reference inputs: ``{ref}[i]`` and ``{ref}_dot[i]``
        (default ``xd``); for a mechanical plant ``{ref}[i]``,
        ``{ref}_dot[i]`` and ``{ref}_ddot[i]``, the positions' reference and
        its two derivatives (default ``qd``).
    name : str
        System name; also the prefix of the params, ``{name}_eps`` etc.

    Notes
    -----
    Inputs: the plant's output labels, then ``xd[i]``, then ``xd_dot[i]``
    (for a mechanical plant ``qd[i]``, ``qd_dot[i]``, ``qd_ddot[i]``), then
    ``adapt`` with ``adapt_input=True``.
    Outputs: the plant's input labels (so ``ct.interconnect`` wires them by
    name), then the diagnostics. States: ``eta[j]``, ``theta_<net>[i]``,
    ``psi[j,m]``. Tunables in ``params`` (sweepable in
    ``ct.input_output_response(..., params=...)``): ``{name}_c``,
    ``{name}_k``, ``{name}_eps``, ``{name}_sigma``, ``{name}_gamma_psi``, ``{name}_psi0``,
    ``{name}_delta`` (``{name}_Lambda`` for a mechanical plant), one ``{name}_rate_<net>`` and one
    ``{name}_sigma_<net>`` per network (None: the network leaks with
    ``{name}_sigma``).

    The callbacks are pure: weights and bounds are states, and nothing is
    mutated during a simulation.

    See Also
    --------
    create_neural_smc_iosystem : build the controller and the closed loop.
    """

    def __init__(self, plant, f_nets=None, G_nets=None, G_lower=None, G_upper=None, *,
                 c=1.0, k=1.0, eps=0.1, sigma=0.01, gamma_psi=1.0, psi0=0.0, delta=0.05,
                 pairing="auto", sliding="exact", f0=None, G0=None, projection=True,
                 u_max=None, anti_windup="freeze", diagnostics=True, ref=None,
                 name="nsmc", modification="sigma", adapt_input=False, dt=0, order=None,
                 Lambda=None):
        order, n, ref, prefix, dt, u_max = check_block_arguments(
            plant, G_lower, G_upper, name, ref, dt, u_max, order, Lambda)
        projection, diagnostics = flag(projection, "projection"), flag(diagnostics, "diagnostics")
        adapt_input = flag(adapt_input, "adapt_input")
        if anti_windup not in ANTI_WINDUP_RULES:
            raise ValueError(f"anti_windup: expected one of {ANTI_WINDUP_RULES}; "
                             f"received {anti_windup!r}")
        law = NeuralSMCLaw(
            n, plant.state_labels, f_nets, G_nets, G_lower, G_upper,
            c=c, k=k, eps=eps, sigma=sigma, gamma_psi=gamma_psi, psi0=psi0, delta=delta,
            pairing=pairing, sliding=sliding, f0=f0, G0=G0, projection=projection,
            prefix=prefix, u_max=u_max, freeze=anti_windup == "freeze",
            aw_layer=ANTI_WINDUP_LAYER, diagnostics=bool(diagnostics),
            modification=modification, adapt_input=adapt_input, order=order, Lambda=Lambda)
        clash = sorted(set(law.defaults) & set(plant.params))
        if clash:
            raise ValueError(f"name: controller params {clash} collide with the plant's "
                             f"params; choose another controller name than {name!r}")
        self.law = law
        # what the constructor was given besides the tunables (in params) and the
        # networks (in law), so that a controller like this one can be built again:
        # the checked copies, never the caller's arrays (which the caller may change)
        self._construction = dict(G_lower=law.G_lower.copy(), G_upper=law.G_upper.copy(),
                                  pairing=_resolved_pairing(law), sliding=sliding, f0=f0,
                                  G0=G0, projection=projection, u_max=u_max,
                                  anti_windup=anti_windup, diagnostics=bool(diagnostics),
                                  ref=ref, modification=modification,
                                  adapt_input=law.adapt_input, dt=dt, order=order)
        self.plant = plant          # for its signal labels only; the law never calls it
        self.plant_outputs = list(plant.output_labels)
        self.ref_labels = [f"{ref}[{i}]" for i in range(n)]
        self.ref_dot_labels = [f"{ref}_dot[{i}]" for i in range(n)]
        if order == 2:                               # qddot_d after qdot_d
            self.ref_dot_labels += [f"{ref}_ddot[{i}]" for i in range(n)]
        self.order = order
        self.control_labels = list(plant.input_labels)
        self.adapt_labels = [ADAPT_LABEL] if law.adapt_input else []
        self.u_max = u_max
        self.anti_windup = anti_windup
        self.diagnostics = bool(diagnostics)
        outputs = list(self.control_labels)
        if self.diagnostics:
            outputs += ([f"s[{j}]" for j in range(n)] + [f"u_ce[{k}]" for k in range(n)]
                        + [f"u_s[{k}]" for k in range(n)] + ["domain_excess", "G_clipped"])
            if self.u_max is not None:
                outputs.append("aw_hold")
        inputs = (self.plant_outputs + self.ref_labels + self.ref_dot_labels
                  + self.adapt_labels)
        check_signal_clashes(plant, name, outputs, self.ref_labels + self.ref_dot_labels
                             + self.adapt_labels)
        self._n = n
        self._nx = order * n
        super().__init__(self._updfcn, self._outfcn, inputs=inputs, outputs=outputs,
                         states=law.controller_state_labels, params=dict(law.defaults),
                         name=name, dt=dt)

    @property
    def external_labels(self):
        """The inputs a closed loop takes from outside: the references, then ``adapt``."""
        return self.ref_labels + self.ref_dot_labels + self.adapt_labels

    # -- callbacks (pure) ------------------------------------------------
    # Both evaluate the law once, in the compiled kernel (law/kernel.py); each
    # keeps what python-control asked for. Nothing is cached or mutated.
    # Sampled (dt > 0), the update is the state at the next sample.
    def _updfcn(self, t, xc, u, params):
        nx = self._nx                                # the plant's states, then the references
        if self.dt:
            return self.law.sampled_step(xc, u[:nx], u[nx:], params, self.dt)[0]
        return self.law.step(xc, u[:nx], u[nx:], params)[0]

    def _outfcn(self, t, xc, u, params):
        nx = self._nx
        return self.law.step(xc, u[:nx], u[nx:], params)[1]

    # -- conveniences ------------------------------------------------------
    @property
    def pairing(self):
        """Input that drives each row (tuple)."""
        return tuple(int(i) for i in self.law.pairing)

    @property
    def M(self):
        """Comparison matrix of the bounds under the pairing."""
        return self.law.M.copy()

    @property
    def network_names(self):
        """Names of the networks, in state order."""
        return [d["name"] for d in self.law.networks]

    def network(self, name):
        """The :class:`Network` called ``name``."""
        return self.law.networks[self._net_index(name)]["network"]

    def _net_index(self, name):
        try:
            return self.law.network_index[name]
        except KeyError:
            raise KeyError(f"no network {name!r}; networks: {self.network_names}") from None

    def initial_state(self, params=None):
        """Controller initial state: eta = 0, theta = theta_0, psi = psi_0."""
        return self.law.initial_state(None if params is None else {**self.params, **params})

    def controller_state(self, X, sys=None):
        """This controller's state, cut out of a closed loop's state or a response.

        ``controller_state(resp)``: from a :class:`control.TimeResponseData`
        of a loop holding this controller (its states, by label), shape
        ``(nstates, T)``. ``controller_state(X, sys)``: from a state ``X`` of
        the system ``sys`` (``(sys.nstates,)`` or ``(sys.nstates, T)``). The
        states are found by their labels (``<name>_eta[0]``, ...), so any
        loop python-control or :func:`fused_closed_loop` made works.
        """
        return block_state.controller_state(self, X, sys)

    def _own_state(self, xc, argname="xc"):
        """``xc`` checked as this controller's state (nstates,) or (nstates, T), or a response."""
        return block_state.own_state(self, xc, argname)

    def weights(self, name, xc):
        """Weights of network ``name`` in controller state(s) ``xc``.

        ``xc``: the controller's state (nstates,), a trajectory of it
        (nstates, T), or a response of a loop holding this controller; the
        result is (k,) or (k, T). For a closed loop's state use
        :meth:`controller_state`.
        """
        sl = self.law.networks[self._net_index(name)]["theta"]
        return self._own_state(xc)[self.law.sl_theta][sl]

    def export_weights(self, xc, path=None):
        """What this controller has learned: each network's weights and psi, by name.

        ``xc``: one controller state, or a response of a loop holding this
        controller (its last state). Returns ``{network name: weights (k,),
        ..., 'psi': (n, n+1)}``; with ``path``, also saves it there as an
        ``.npz`` file (numpy's format; ``np.load`` reads it back). See
        :func:`~adaptive_nn_control.law.weights_io.export_weights`.
        """
        return weights_io.export_weights(self, xc, path)

    def with_weights(self, weights, name=None):
        """A controller like this one that starts from saved weights and psi.

        ``weights``: the dict of :meth:`export_weights`, or the path of its
        ``.npz`` file, checked against this controller's network names and
        shapes. The saved weights and psi become the new controller's priors
        (theta0, psi0), which are also the targets of the sigma-leakage.
        See :func:`~adaptive_nn_control.law.weights_io.with_weights`.
        """
        return weights_io.with_weights(self, weights, name)

    def networks_with_weights(self, xc):
        """``(f_nets, G_nets)`` like this controller's, with the weights of ``xc`` as priors.

        Use it to warm-start a new controller from what this one learned (its
        memory), or to build a controller from offline-fitted weights.
        ``xc`` may also be a weight vector alone (length ``law.n_theta``).
        """
        return block_state.networks_with_weights(self, xc)

    def network_output(self, name, z, xc=None):
        """Output of network ``name`` at its input point(s) z, with weights from xc.

        ``xc`` None means the prior weights theta_0.
        """
        net = self.network(name)
        theta = net.theta0 if xc is None else self.weights(name, xc)
        return net.basis(z) @ theta

    def estimates(self, x, xc=None, clip=True):
        """``(f_hat, G_hat)`` at plant state x, from controller state xc (default: priors)."""
        clip = flag(clip, "clip")
        xc = self.initial_state() if xc is None else self._own_state(xc)
        if xc.ndim != 1:
            raise ValueError(f"xc: expected one state ({self.nstates},); received shape "
                             f"{xc.shape}")
        x = real_vector(x, self._nx, "x", "a plant state", "one value per plant state")
        f_hat, G_hat = self.law.estimates(x, xc[self.law.sl_theta])
        return f_hat, (self.law.clip_G(G_hat) if clip else G_hat)

    def psi(self, xc):
        """The bounds psi, shape (n, n+1) (or (n, n+1, T) for a trajectory or a response)."""
        v = self._own_state(xc)[self.law.sl_psi]
        return v.reshape((self._n, self._n + 1) + v.shape[1:])

    def param(self, key):
        """The full params key of tunable ``key`` ('eps' -> 'nsmc_eps')."""
        full = self.law.prefix + key
        if full not in self.params:
            raise KeyError(f"no controller parameter {key!r}; known: "
                           f"{sorted(k[len(self.law.prefix):] for k in self.params)}")
        return full
