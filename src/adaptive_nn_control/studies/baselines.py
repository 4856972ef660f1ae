"""Baseline controllers to put next to the neural controller.

Every baseline here is a :class:`control.NonlinearIOSystem` with the same
signals as :class:`~adaptive_nn_control.NeuralSMCController`: inputs are the
plant's outputs, then ``xd[i]`` and ``xd_dot[i]``; outputs are the plant's
input labels. So one closed-loop builder and one reference array serve them
all, and a user swaps controllers in the same script.

The LQR baselines are designed with python-control's own tools
(``ct.linearize``, ``ct.lqr`` with ``integral_action``) on a *designer's
model* passed in by the user: the baselines need a model, the neural
controller only bounds on G. Each is one block, with the law that
python-control's construction (``ct.create_statefbk_iosystem`` and
:func:`model_feedforward`, joined by ``ct.interconnect``) gives, at a
fraction of its cost per evaluation: sweeps run them thousands of times.
"""

import control as ct
import numpy as np

from .._checks import real_array, real_vector

from ..law.controller import NeuralSMCController
from ._lqr_law import Feedforward, FixedGain, IntegralLQR, ScheduledGain, TrackingError

__all__ = [
    "model_feedforward",
    "lqr_baseline",
    "gainsched_lqr_baseline",
    "fixed_smc_baseline",
    "neural_no_sliding_baseline",
    "equilibrium_input",
]


def _check_model(model, name="model"):
    if not (hasattr(model, "f") and hasattr(model, "G")
            and isinstance(model, ct.NonlinearIOSystem)):
        raise TypeError(f"{name}: expected a ControlAffinePlant (from control_affine_plant "
                        f"or paper_plant); received {type(model).__name__}")
    return model.nstates


def _first_order(model):
    if getattr(model, "order", 1) != 1:
        raise ValueError(f"model: expected a first-order model xdot = f(x) + G(x) u; received "
                         f"the mechanical model {model.name!r} (lqr_baseline and "
                         f"computed_torque_baseline take mechanical models)")


def _check_name(name, argname="name"):
    if not isinstance(name, str) or not name:
        raise TypeError(f"{argname}: expected a non-empty string; received {name!r}")
    return name


def _state_vector(x, n, argname):
    """``x`` as a finite float array of shape (n,), or a clear error naming ``argname``."""
    return real_vector(x, n, argname, "a state of the model", "a state of the model")


def equilibrium_input(model, x, params=None, *, argname="x"):
    """The input that holds ``x`` at rest in the model: ``u = -G(x)^-1 f(x)``."""
    n = _check_model(model)
    x = _state_vector(x, n, argname)
    if params is not None and not isinstance(params, dict):
        raise TypeError(f"params: expected a dict; received {type(params).__name__}")
    p = dict(model.params, **(params or {}))
    Gx = np.asarray(model.G(0.0, x, p), dtype=float)
    sv = np.linalg.svd(Gx, compute_uv=False) if np.all(np.isfinite(Gx)) else np.zeros(1)
    if not sv[-1] > sv[0] * n * np.finfo(float).eps:
        raise ValueError(f"{argname}: the model's G(x) is singular at x = {x.tolist()}, so "
                         "no input holds the state at rest")
    return -np.linalg.solve(Gx, model.f(0.0, x, p))


def model_feedforward(model, name="ffwd", ref="xd"):
    """The model-inverting feedforward ``u_d = G_m(x_d)^-1 (xdot_d - f_m(x_d))``, as a block.

    A static :class:`control.NonlinearIOSystem` on the designer's model
    ``(f_m, G_m)``: inputs ``{ref}[i]``, ``{ref}_dot[i]``; outputs ``ud[i]``,
    the desired input of ``ct.create_statefbk_iosystem``'s trajectory
    pattern. With the true model and a feasible reference it makes the
    reference an exact trajectory of the plant.

    The LQR baselines compute the same ``u_d`` (the same function) inside
    their single block. This block, joined by ``ct.interconnect`` with the
    controller of ``ct.create_statefbk_iosystem``, is python-control's own
    construction of :func:`lqr_baseline` and :func:`gainsched_lqr_baseline`;
    ``tests/test_baselines_fast.py`` checks that both constructions give the
    same closed-loop response.

    Parameters
    ----------
    model : ControlAffinePlant
        The designer's model.
    name : str
        Name of the block.
    ref : str
        Stem of the input labels (``{ref}[i]``, ``{ref}_dot[i]``).

    Returns
    -------
    ffwd : control.NonlinearIOSystem
        No states; a singular ``G_m(x_d)`` during a run raises a
        ``ValueError`` naming the time, the model and ``x_d``.
    """
    n = _check_model(model)
    _first_order(model)
    _check_name(name)
    _check_name(ref, "ref")
    refs = [f"{ref}[{i}]" for i in range(n)]
    refs_dot = [f"{ref}_dot[{i}]" for i in range(n)]
    return ct.nlsys(None, Feedforward(model, n), inputs=refs + refs_dot,
                    outputs=[f"ud[{i}]" for i in range(n)], name=name, dt=None,
                    params=dict(model.params))


def _weight(W, n, nm):
    """A weight matrix from None (identity), n diagonal weights or an (n, n) array."""
    if W is None:
        return np.eye(n)
    what = f"{n} diagonal weights or a finite ({n}, {n}) matrix"
    raw = W
    try:
        W = np.asarray(W)
    except Exception:
        W = np.asarray(None)
    if W.dtype.kind not in "iuf":
        raise TypeError(f"{nm}: expected {what}; received {raw!r}")
    W = W.astype(float)
    if W.ndim <= 1 and W.size in (1, n):
        W = np.diag(np.broadcast_to(W.ravel(), (n,)))
    if W.shape != (n, n):
        raise ValueError(f"{nm}: expected {what}; received shape {W.shape}")
    if not np.all(np.isfinite(W)):
        raise ValueError(f"{nm}: expected {what}; received non-finite entries")
    if not np.allclose(W, W.T, rtol=1e-10, atol=0.0):
        raise ValueError(f"{nm}: expected a symmetric matrix; received {W.tolist()}")
    lam = np.linalg.eigvalsh(0.5 * (W + W.T))
    definite = nm == "R"
    if (lam.min() <= 0) if definite else (lam.min() < -1e-12 * max(1.0, abs(lam).max())):
        kind = "positive definite" if definite else "positive semidefinite"
        raise ValueError(f"{nm}: expected a {kind} weight; received eigenvalues "
                         f"{lam.tolist()}")
    return W


def _lqr_weights(n, Q, R, Qi, m=None):
    """``blkdiag(Q, Qi)`` and R: n states, m integrators and inputs (m = n but mechanical)."""
    m = n if m is None else m
    Qa = np.zeros((n + m, n + m))
    Qa[:n, :n] = _weight(Q, n, "Q")
    Qa[n:, n:] = _weight(Qi, m, "Qi")
    return Qa, _weight(R, m, "R")


def _lqr_gain(model, x_op, Qa, R, argname):
    """``[K_p, K_i]``: ``ct.lqr`` with integral action on the model linearized at rest at x_op.

    The integrators act on the states, or on the positions of a mechanical model.
    """
    n, m = model.nstates, model.ninputs
    lin = ct.linearize(model, x_op, equilibrium_input(model, x_op, argname=argname))
    K, _, _ = ct.lqr(lin, Qa, R, integral_action=np.eye(m, n))
    return K


def _integral_lqr_block(model, gain, name, states):
    """The one block of an LQR baseline: ``eta' = x - x_d``, ``u = u_d - gain(x) [x - x_d; eta]``.

    Inputs: the model's outputs, ``xd[i]``, ``xd_dot[i]`` (a mechanical model:
    ``qd[i]``, ``qd_dot[i]``, ``qd_ddot[i]``, and ``eta' = q - q_d``); outputs
    the model's input labels; states ``eta`` labelled ``states`` (start at zero).
    """
    n, m = model.nstates, model.ninputs
    if getattr(model, "order", 1) == 2:
        ins = (list(model.output_labels) + [f"qd[{i}]" for i in range(m)]
               + [f"qd_dot[{i}]" for i in range(m)] + [f"qd_ddot[{i}]" for i in range(m)])
        ffwd = Feedforward(model, m, order=2)
    else:
        ins = (list(model.output_labels) + [f"xd[{i}]" for i in range(n)]
               + [f"xd_dot[{i}]" for i in range(n)])
        ffwd = Feedforward(model, n)
    return ct.nlsys(TrackingError(m, n), IntegralLQR(ffwd, gain, n),
                    inputs=ins, outputs=list(model.input_labels), states=states, name=name,
                    dt=0, params=dict(model.params))


def lqr_baseline(model, Q=None, R=None, Qi=None, x_op=None, name="lqr"):
    """LQR with integral action and model-based feedforward, at one operating point.

    Design: ``ct.linearize(model, x_op, u_op)`` (u_op holds x_op at rest),
    then ``K = [K_p, K_i] = ct.lqr(lin, Qa, R, integral_action=I)`` with
    ``Qa = blkdiag(Q, Qi)``. Law: ``u = u_d - K_p (x - x_d) - K_i eta``,
    ``eta' = x - x_d``, with ``u_d`` of :func:`model_feedforward`: the law of
    ``ct.create_statefbk_iosystem(model, K, integral_action=I)`` joined with
    the feedforward, in one block (``tests/test_baselines_fast.py`` checks
    that the two give the same closed-loop response).

    Parameters
    ----------
    model : ControlAffinePlant or MechanicalPlant
        The designer's model (may differ from the truth). Its signal labels
        must match the plant's. For a mechanical model (2 n states) the
        integrators act on the positions' errors, ``eta' = q - q_d``, the
        reference is ``qd[i]``, ``qd_dot[i]``, ``qd_ddot[i]`` and ``u_d =
        G(x_d)^-1 (qddot_d - f(x_d))``.
    Q, R, Qi : array_like, optional
        State, input and integral weights (default identity; Qi and R have
        one entry per input).
    x_op : array_like, optional
        Operating point (default zeros).
    name : str

    Returns
    -------
    ctrl : control.NonlinearIOSystem
        Inputs: plant outputs, ``xd[i]``, ``xd_dot[i]``; outputs the plant's
        input labels. Its states are the integrators ``{name}_fb_x[i]``
        (start at zero), named as in python-control's construction. The
        gain is in ``ctrl.K``.
    """
    n = _check_model(model)
    m = model.ninputs                              # n, or the positions of a mechanical model
    _check_name(name)
    x_op = np.zeros(n) if x_op is None else _state_vector(x_op, n, "x_op")
    Qa, R = _lqr_weights(n, Q, R, Qi, m)
    K = _lqr_gain(model, x_op, Qa, R, "x_op")
    ctrl = _integral_lqr_block(model, FixedGain(K), name,
                               [f"{name}_fb_x[{i}]" for i in range(m)])
    ctrl.K = K
    return ctrl


def _sched_indices(sched_states, labels):
    """The scheduled states as distinct indices into ``labels``, from indices or labels."""
    n = len(labels)
    if isinstance(sched_states, (str, int, np.integer)):
        sched_states = (sched_states,)
    try:
        sched_states = list(sched_states)
    except TypeError:
        raise TypeError(f"sched_states: expected a sequence of state indices or labels; "
                        f"received {sched_states!r}") from None
    if not sched_states:
        raise ValueError("sched_states: expected at least one scheduled state; received none")
    idx = []
    for k in sched_states:
        if isinstance(k, str):
            if k not in labels:
                raise ValueError(f"sched_states: {k!r} is not a state of the model; states "
                                 f"are {labels}")
            idx.append(labels.index(k))
        elif isinstance(k, (int, np.integer)) and not isinstance(k, (bool, np.bool_)):
            if not 0 <= k < n:
                raise ValueError(f"sched_states: state index {k} out of range 0..{n - 1}")
            idx.append(int(k))
        else:
            raise TypeError(f"sched_states: expected state indices or labels; received {k!r}")
    if len(set(idx)) != len(idx):
        raise ValueError(f"sched_states: expected distinct states; received {sched_states!r}")
    return idx


def _sched_points(points, idx, labels):
    """The scheduling points as a finite (N >= 2, len(idx)) array of distinct rows."""
    points = real_array(points, "points", "an array of scheduling points (numbers)")
    if points.ndim == 1:
        points = points[:, None]
    if points.ndim != 2 or points.shape[1] != len(idx) or points.shape[0] < 2:
        raise ValueError(f"points: expected shape (N >= 2, {len(idx)}) for the scheduled "
                         f"states {[labels[i] for i in idx]}; received shape {points.shape}")
    if not np.all(np.isfinite(points)):
        raise ValueError("points: expected finite scheduling points")
    if np.unique(points, axis=0).shape[0] != points.shape[0]:
        raise ValueError(f"points: expected distinct scheduling points; received "
                         f"{points.tolist()}")
    k = len(idx)
    if k > 1 and np.linalg.matrix_rank(points[1:] - points[0]) < k:
        raise ValueError(f"points: expected points that span the {k} scheduled states (at "
                         f"least {k + 1}, not all on one hyperplane) to interpolate between; "
                         f"received {points.tolist()}")
    return points


def gainsched_lqr_baseline(model, points, sched_states=(0,), Q=None, R=None, Qi=None,
                           other_states=None, name="gainsched_lqr"):
    """Gain-scheduled LQR with integral action and model feedforward.

    At each scheduling point the model is linearized about the equilibrium
    there (the scheduled states at the point, the others at
    ``other_states``, default 0, with the input that holds it at rest) and
    ``ct.lqr(lin, Qa, R, integral_action=I)`` gives ``K_j = [K_p, K_i]``, as
    in :func:`lqr_baseline`. The law is :func:`lqr_baseline`'s,
    ``u = u_d - K_p (x - x_d) - K_i eta``, ``eta' = x - x_d``, with
    ``[K_p, K_i]`` interpolated at the measured scheduled states (see Notes).

    Parameters
    ----------
    model : ControlAffinePlant
        The designer's model.
    points : array_like, shape (N,) or (N, len(sched_states))
        Scheduling points.
    sched_states : sequence of int or str
        The scheduled states (for the paper's plant, ``('x',)``: B depends on x).
    Q, R, Qi, other_states, name
        As for :func:`lqr_baseline`.

    Returns
    -------
    ctrl : control.NonlinearIOSystem
        The signals of :func:`lqr_baseline`; its states, the integrators,
        are ``{name}_int_{name}_eta[i]`` (start at zero), named as in
        python-control's construction. The gains and the points, in the
        order given, are in ``ctrl.gains`` and ``ctrl.points``.

    Notes
    -----
    The gains are interpolated linearly between the points, with the
    nearest point's gain where that is undefined, as
    ``ct.create_statefbk_iosystem((gains, points), gainsched_indices=...)``
    does: on one scheduled state, ``interp1d``'s linear formula between the
    points and the end point's gain outside them (python-control's
    ``interp1d`` raises there instead); on several, ``LinearNDInterpolator``
    and ``NearestNDInterpolator`` outside the convex hull.

    python-control 0.10.2 cannot combine a gain schedule with its own
    ``integral_action`` (the interpolated gain comes back with an extra
    leading axis and the integral term fails with a shape error), and its
    block is built of closures, which do not pickle. Its construction is
    therefore a gain-scheduled state feedback on the stacked ``[x; eta]``
    against ``[x_d; 0]``, with the integrators ``eta' = x - x_d`` in a block
    of their own and :func:`model_feedforward`; ``tests/test_baselines_fast.py``
    checks that this block gives the same closed-loop response.
    """
    n = _check_model(model)
    _first_order(model)
    _check_name(name)
    labels = list(model.state_labels)
    idx = _sched_indices(sched_states, labels)
    points = _sched_points(points, idx, labels)
    base = np.zeros(n) if other_states is None else _state_vector(other_states, n,
                                                                   "other_states")
    Qa, R = _lqr_weights(n, Q, R, Qi)
    gains = []
    for mu in points:
        xe = base.copy()
        xe[idx] = mu
        gains.append(_lqr_gain(model, xe, Qa, R, "points"))
    ctrl = _integral_lqr_block(model, ScheduledGain(points, gains, idx), name,
                               [f"{name}_int_{name}_eta[{i}]" for i in range(n)])
    ctrl.gains, ctrl.points = gains, points
    return ctrl


def fixed_smc_baseline(neural, psi, name="fixed_smc", sliding=None):
    """Ablation: the neural controller's law with no learning and fixed bounds.

    The certainty-equivalent model is frozen at the networks' priors (they
    become the nominal model ``f0``, ``G0``, with no weight states), and psi
    is held at the given fixed bounds (``gamma_psi = 0``, ``psi0 = psi``):
    a sliding-mode controller with fixed gains on a fixed model. Same law,
    same bounds and pairing, no adaptation; only the eta and psi states.

    Parameters
    ----------
    neural : NeuralSMCController
        The controller to ablate.
    psi : float or array_like (n, n+1)
        Fixed reconstruction-error bounds (they should cover the error of the
        frozen model for the sliding term to dominate it).
    """
    if not isinstance(neural, NeuralSMCController):
        raise TypeError(f"neural: expected a NeuralSMCController; received "
                        f"{type(neural).__name__}")
    n = neural.law.n
    psi_arr = real_array(psi, "psi", f"a number or an ({n}, {n + 1}) array of bounds")
    try:
        np.broadcast_to(psi_arr, (n, n + 1))
    except ValueError:
        raise ValueError(f"psi: expected a number or shape ({n}, {n + 1}) (row j, channel "
                         f"m); received shape {psi_arr.shape}") from None
    if not np.all(np.isfinite(psi_arr)):
        raise ValueError("psi: expected finite bounds")
    if np.any(psi_arr < 0):
        raise ValueError(f"psi: expected bounds >= 0; received min {psi_arr.min():g}")
    prior = neural.initial_state()
    f0, G0 = _PriorEstimate(neural, prior, 0), _PriorEstimate(neural, prior, 1)
    law = neural.law
    pre = law.prefix
    return NeuralSMCController(
        neural.plant, None, None, law.G_lower, law.G_upper, c=neural.params[pre + "c"],
        k=neural.params[pre + "k"],
        eps=neural.params[pre + "eps"], sigma=neural.params[pre + "sigma"], gamma_psi=0.0,
        psi0=psi, delta=neural.params[pre + "delta"], pairing=neural.pairing,
        sliding=law.sliding if sliding is None else sliding, f0=f0, G0=G0,
        diagnostics=neural.diagnostics, name=name)


class _PriorEstimate:
    """``f_hat(x)`` (``which = 0``) or ``G_hat(x)`` (1) of a controller at its prior weights."""

    def __init__(self, neural, prior, which):
        self.neural, self.prior, self.which = neural, prior, which

    def __call__(self, x):
        return self.neural.estimates(x, self.prior, clip=False)[self.which]


def neural_no_sliding_baseline(neural, name="neural_no_sliding"):
    """Ablation: the neural certainty-equivalent control without its sliding term."""
    return _rebuild(neural, name, sliding="off")


def _rebuild(neural, name, **changes):
    if not isinstance(neural, NeuralSMCController):
        raise TypeError(f"neural: expected a NeuralSMCController; received "
                        f"{type(neural).__name__}")
    law = neural.law
    f_nets, G_nets = neural.networks_with_weights(law.theta0)
    pre = law.prefix
    kw = dict(c=neural.params[pre + "c"], k=neural.params[pre + "k"], eps=neural.params[pre + "eps"],
              sigma=neural.params[pre + "sigma"], gamma_psi=neural.params[pre + "gamma_psi"],
              psi0=neural.params[pre + "psi0"], delta=neural.params[pre + "delta"],
              pairing=neural.pairing, sliding=law.sliding, f0=law.f0, G0=law.G0,
              projection=law.proj_lo is not None, diagnostics=neural.diagnostics)
    kw.update(changes)
    return NeuralSMCController(neural.plant, f_nets, G_nets, law.G_lower, law.G_upper,
                               name=name, **kw)
