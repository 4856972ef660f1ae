"""The paper's simulation example (section 4), ready for ``ct.input_output_response``."""

import numbers
from dataclasses import dataclass, field

import control as ct
import numpy as np

from .._checks import real_array, sample_period
from ..bases import Basis, MultiResolutionRBF
from ..law.controller import NeuralSMCController
from ..law.loops import check_in_domain, closed_loop, closed_loop_initial_state
from ..law.networks import Network
from ..plants import paper_plant
from ..sim.budget import check_grid
from ..sim.sampled_plant import sampled_plant
from ..plants.margins import widen_bounds
from ..sim.simulate import DEFAULT_SOLVER, simulate

__all__ = ["PaperExample", "paper_bounds", "paper_controller", "paper_example",
           "paper_reference", "PAPER_DEFAULTS"]

#: Entries of G in (47), as (row, column, truth function name).
_G_ENTRIES = ((0, 0, "w2"), (0, 1, "w3"), (1, 0, "w5"), (1, 1, "w6"))

#: Design values the paper does not give, chosen here (see paper_controller).
PAPER_DEFAULTS = {
    "c": 1.0,
    "eps": 0.5,
    "sigma": 0.01,
    # psi for the f channel learns at 0.1; the multiplier channels see
    # s_j u_k with |u| in the tens, so their rate is 1e-5
    "gamma_psi": ((0.1, 1e-5, 1e-5), (0.1, 1e-5, 1e-5)),
    "psi0": 0.0,
    "rate_f": 5.0,
    "rate_g": 1e-4,
    "bound_margin": 0.2,
}


def _check_margin(margin, argname):
    """``(lower_margin, upper_margin)`` from a margin or a pair, each in [0, 1)."""
    what = "0 <= margin < 1 (or a (lower, upper) pair of them)"
    if isinstance(margin, (str, bytes, dict)):
        raise TypeError(f"{argname}: expected {what}; received {margin!r}")
    if np.ndim(margin) == 0:
        pair = (margin, margin)
    else:
        try:
            pair = tuple(margin)
        except TypeError:
            raise TypeError(f"{argname}: expected {what}; received {margin!r}") from None
        if len(pair) != 2:
            raise ValueError(f"{argname}: expected {what}; received {len(pair)} values "
                             f"{margin!r}")
    for m in pair:
        if isinstance(m, (bool, np.bool_)) or not isinstance(m, numbers.Real):
            raise TypeError(f"{argname}: expected {what}; received {margin!r}")
        if not (np.isfinite(m) and 0 <= m < 1):
            raise ValueError(f"{argname}: expected {what}; received {margin!r}")
    return float(pair[0]), float(pair[1])


def _check_domain(domain, argname="domain"):
    """``(lower, upper)`` of the scalar state x, finite with lower < upper."""
    try:
        lo, hi = domain
        lo, hi = float(lo), float(hi)
    except (TypeError, ValueError):
        raise TypeError(f"{argname}: expected a pair (lower, upper) of numbers; received "
                        f"{domain!r}") from None
    if not (np.isfinite(lo) and np.isfinite(hi) and lo < hi):
        raise ValueError(f"{argname}: expected finite lower < upper; received {domain!r}")
    return lo, hi


def _check_paper_plant(plant):
    """The paper's plant or one like it: 2 states and the truth functions of G (48)."""
    truth = getattr(plant, "truth", None)
    need = [nm for _, _, nm in _G_ENTRIES]
    if (not isinstance(plant, ct.NonlinearIOSystem) or plant.nstates != 2
            or not isinstance(truth, dict) or any(nm not in truth for nm in need)):
        got = (f"{type(plant).__name__} with {getattr(plant, 'nstates', '?')} states and "
               f"truth {sorted(truth) if isinstance(truth, dict) else None}")
        raise TypeError(f"plant: expected the paper's plant (2 states, truth functions "
                        f"{need}, e.g. paper_plant() or with_effectiveness_loss(paper_plant(), "
                        f"...)); received {got}")
    return plant


def paper_bounds(margin=PAPER_DEFAULTS["bound_margin"], domain=(-8.0, 8.0), plant=None):
    """Bounds on G for the paper's example, from (47) over the domain.

    Each entry's range over ``x in domain`` is widened outwards by a relative
    margin (:func:`~adaptive_nn_control.plants.margins.widen_bounds`):
    ``lower = min g - margin |min g|``, ``upper = max g + margin |max g|``; a
    pair ``(lower_margin, upper_margin)`` widens the two sides differently (a
    lower margin of 0.35 admits a 30% loss of control effectiveness). For
    the entries of (47), all positive, this is ``(1 - margin) min g`` and
    ``(1 + margin) max g``; for an entry of a perturbed plant that is
    negative (``paper_plant(G_scale=...)`` with a negative factor) the
    interval widens too, where the older form narrowed it. With
    ``margin = 0`` the constant entries w2, w6 get degenerate intervals
    (their estimates are pinned to the truth); the default 0.2 leaves every
    entry something to learn and keeps the M-matrix margin comfortable
    (Jacobi spectral radius 0.47 under the pairing (u2 -> x, u1 -> z)).

    Returns
    -------
    G_lower, G_upper : ndarray, shape (2, 2)
    """
    lo_m, hi_m = _check_margin(margin, "margin")
    lo, hi = _check_domain(domain)
    plant = paper_plant() if plant is None else _check_paper_plant(plant)
    xs = np.linspace(lo, hi, 1601)
    gmin, gmax = np.zeros((2, 2)), np.zeros((2, 2))
    for j, k, nm in _G_ENTRIES:
        v = plant.truth[nm](xs)
        gmin[j, k], gmax[j, k] = v.min(), v.max()
    return widen_bounds(gmin, gmax, (lo_m, hi_m))


def paper_reference(t):
    """The reference of the example and its exact derivative.

    ``x_d = 3 sin(0.5 t)``, ``z_d = 2 sin(0.3 t + 0.5)``.

    Returns
    -------
    xd, xd_dot : ndarray, shape (2,) or (2, len(t))
    """
    t = _real_times(t, "t")
    xd = np.array([3.0 * np.sin(0.5 * t), 2.0 * np.sin(0.3 * t + 0.5)])
    xd_dot = np.array([1.5 * np.cos(0.5 * t), 0.6 * np.cos(0.3 * t + 0.5)])
    return xd, xd_dot


def _real_times(t, argname):
    try:
        arr = np.asarray(t)
    except Exception:
        raise TypeError(f"{argname}: expected a time or a 1-D array of times; received "
                        f"{t!r}") from None
    if arr.dtype.kind not in "iuf":
        raise TypeError(f"{argname}: expected a time or a 1-D array of times; received {t!r}")
    arr = arr.astype(float)
    if arr.ndim > 1:
        raise ValueError(f"{argname}: expected a time or a 1-D array of times; received "
                         f"shape {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"{argname}: expected finite times")
    return arr


def _check_rate(value, argname):
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, numbers.Real):
        raise TypeError(f"{argname}: expected a finite number >= 0; received {value!r}")
    if not (np.isfinite(value) and value >= 0):
        raise ValueError(f"{argname}: expected a finite number >= 0; received {value!r}")
    return float(value)


def _paper_networks(G_lower, G_upper, rate_f, rate_g, basis):
    mid = 0.5 * (G_lower + G_upper)

    def net(name, inp, rate, theta0=None):
        return Network(basis, inputs=inp, theta0=theta0, rate=rate, name=name)

    # (48): w1 = w1x(x) + w1z(z), w4 = w4x(x) + w4z(z); multipliers on x.
    # Poor priors, as in the paper: f networks at zero, each g at the
    # midpoint of its bounds (a constant).
    f_nets = [[net("w1x", "x", rate_f), net("w1z", "z", rate_f)],
              [net("w4x", "x", rate_f), net("w4z", "z", rate_f)]]
    G_nets = [[net("w2", "x", rate_g, mid[0, 0]), net("w3", "x", rate_g, mid[0, 1])],
              [net("w5", "x", rate_g, mid[1, 0]), net("w6", "x", rate_g, mid[1, 1])]]
    return f_nets, G_nets


def paper_controller(plant=None, *, name="nsmc", basis=None,
                     c=PAPER_DEFAULTS["c"], eps=PAPER_DEFAULTS["eps"],
                     sigma=PAPER_DEFAULTS["sigma"], gamma_psi=PAPER_DEFAULTS["gamma_psi"],
                     psi0=PAPER_DEFAULTS["psi0"], rate_f=PAPER_DEFAULTS["rate_f"],
                     rate_g=PAPER_DEFAULTS["rate_g"],
                     bound_margin=PAPER_DEFAULTS["bound_margin"], **kwargs):
    """The neural sliding-mode controller of the paper's example.

    Eight networks follow (48), each a :class:`MultiResolutionRBF` (32
    functions on [-8, 8]): w1x(x), w1z(z), w4x(x), w4z(z) for f, and w2, w3,
    w5, w6 of x for G. They start from poor approximations: the f networks
    at zero, each g network at the constant midpoint of its bounds (so
    ``max |w3_hat - w3|`` on [-3, 3] starts at about 0.046, twice the
    truth's own variation there).

    The paper gives no gains, rates, sigma or eps. The values chosen here:

    =================  ==========================  ===============================
    parameter          default                     params key (override per run)
    =================  ==========================  ===============================
    c                  1.0 (both rows)             ``nsmc_c``
    eps                0.5                         ``nsmc_eps``
    sigma              0.01                        ``nsmc_sigma``
    gamma_psi          0.1 (f), 1e-5 (g channels)  ``nsmc_gamma_psi``
    psi0               0                           ``nsmc_psi0``
    rate_f             5.0 (w1x, w1z, w4x, w4z)    ``nsmc_rate_w1x`` ...
    rate_g             1e-4 (w2, w3, w5, w6)       ``nsmc_rate_w3`` ...
    bound_margin       0.2 (see paper_bounds)      (construction only)
    =================  ==========================  ===============================

    The multiplier networks see ``xi s_j u_k`` with ``|u|`` in the tens, so
    their rate is 5e4 times smaller than the f networks'. eps = 0.5 keeps the
    tanh boundary layer in ``s_j u_k`` wide enough that the default solver
    (RK23 at rtol 1e-3) needs a few hundred evaluations per simulated second.

    Parameters
    ----------
    plant : NonlinearIOSystem, optional
        Default :func:`paper_plant`.
    name : str
        Controller name and params prefix.
    basis : Basis, optional
        Replace the MRA basis (shared by all eight networks).
    **kwargs
        Passed to :class:`NeuralSMCController` (e.g. ``sliding='smooth'``).
    """
    plant = paper_plant() if plant is None else _check_paper_plant(plant)
    _check_margin(bound_margin, "bound_margin")
    rate_f = _check_rate(rate_f, "rate_f")
    rate_g = _check_rate(rate_g, "rate_g")
    if basis is not None:
        if not isinstance(basis, Basis):
            raise TypeError(f"basis: expected an adaptive_nn_control.bases.Basis; received "
                            f"{type(basis).__name__}")
        if basis.n_inputs != 1:
            raise ValueError(f"basis: expected a basis of one input (every network of (48) "
                             f"reads one state); received one of {basis.n_inputs} inputs")
    G_lower, G_upper = paper_bounds(bound_margin, plant=plant)
    basis = MultiResolutionRBF(-8.0, 8.0) if basis is None else basis
    f_nets, G_nets = _paper_networks(G_lower, G_upper, rate_f, rate_g, basis)
    kw = dict(c=c, eps=eps, sigma=sigma, gamma_psi=gamma_psi, psi0=psi0, name=name)
    kw.update(kwargs)
    return NeuralSMCController(plant, f_nets, G_nets, G_lower, G_upper, **kw)


@dataclass
class PaperExample:
    """Everything ``ct.input_output_response`` needs for the paper's example.

    Attributes
    ----------
    plant, ctrl, clsys
        The truth plant (47), the controller and the closed loop.
    timepts : ndarray
        0 to 60 s, step 0.01 s.
    inputs : ndarray, shape (4, len(timepts)), or (5, len(timepts))
        ``xd[0], xd[1], xd_dot[0], xd_dot[1]`` sampled exactly; then, for a
        controller built with ``adapt_input=True``, ``adapt`` = 1 throughout
        (the paper's learning).
    X0 : ndarray
        x(0) = 0.5, z(0) = -0.5, then the controller's priors.
    truth : dict
        The truth functions w1x ... w6 of (48).
    solver : dict
        The solver settings used by :meth:`simulate` (method and tolerances).
    reference : callable
        :func:`paper_reference`.
    """

    plant: object
    ctrl: NeuralSMCController
    clsys: object
    timepts: np.ndarray
    inputs: np.ndarray
    X0: np.ndarray
    truth: dict
    solver: dict = field(default_factory=lambda: dict(DEFAULT_SOLVER))
    reference: object = paper_reference

    def simulate(self, params=None, solver=None):
        """Run the closed loop; returns ``(resp, info)`` as :func:`simulate`."""
        return simulate(self.clsys, self.timepts, self.inputs, self.X0, params=params,
                        solver=self.solver if solver is None else solver)

    @property
    def input_output_kwargs(self):
        """Keyword arguments for ``ct.input_output_response`` with the documented solver."""
        s = dict(self.solver)
        return {"solve_ivp_method": s.pop("method"), "solve_ivp_kwargs": s}


def paper_example(T=60.0, dt=0.01, x0=(0.5, -0.5), Ts=None, **controller_kwargs):
    """The paper's simulation example: plant (47), controller, reference, X0.

    Parameters
    ----------
    T : float
        Final time (60 s in the paper).
    dt : float
        Spacing of ``timepts`` (the reference is interpolated linearly
        between them by python-control).
    x0 : (float, float)
        Initial plant state (x, z).
    Ts : float, optional
        A sample period: the sampled-data example, with the plant sampled
        by :func:`~adaptive_nn_control.sampled_plant` and the controller
        built with ``dt=Ts``; ``timepts`` are then the samples (``dt`` is
        unused) and ``T`` must be a whole number of periods. None
        (default): the continuous loop of the paper.
    **controller_kwargs
        Passed to :func:`paper_controller`.

    Returns
    -------
    PaperExample

    Examples
    --------
    >>> import control as ct
    >>> ex = paper_example(T=1.0)
    >>> resp = ct.input_output_response(ex.clsys, ex.timepts, ex.inputs, ex.X0,
    ...                                 **ex.input_output_kwargs)
    >>> bool(resp.success)
    True
    """
    for val, nm in ((T, "T"), (dt, "dt")):
        if isinstance(val, (bool, np.bool_)) or not isinstance(val, numbers.Real):
            raise TypeError(f"{nm}: expected a finite number > 0; received {val!r}")
    if not (np.isfinite(T) and T > 0):
        raise ValueError(f"T: expected a final time > 0; received {T!r}")
    if not (np.isfinite(dt) and 0 < dt <= T):
        raise ValueError(f"dt: expected 0 < dt <= T; received {dt!r}")
    x0_arr = real_array(x0, "x0", "the initial plant state (x, z), two numbers")
    if x0_arr.shape != (2,):
        raise ValueError(f"x0: expected the initial plant state (x, z), shape (2,); "
                         f"received shape {x0_arr.shape}")
    if not np.all(np.isfinite(x0_arr)):
        raise ValueError(f"x0: expected finite values; received {x0_arr.tolist()}")
    plant = paper_plant()
    name = controller_kwargs.pop("name", "nsmc")
    if Ts is None:
        check_grid(T, dt, "dt")
    else:
        Ts = sample_period(Ts, "Ts", continuous=False)
        check_grid(T, Ts, "Ts")
        periods = int(round(T / Ts))
        if periods < 1 or not np.isclose(periods * Ts, T, rtol=1e-9, atol=0.0):
            raise ValueError(f"Ts: expected a period that divides T = {T!r} into whole "
                             f"samples; received {Ts!r} ({T / Ts:.6g} periods)")
        plant = sampled_plant(plant, Ts)
        controller_kwargs["dt"] = Ts
        dt = Ts
    ctrl = paper_controller(plant, name=name, **controller_kwargs)
    clsys = closed_loop(plant, ctrl, name="paper_loop")
    timepts = np.linspace(0.0, T, int(round(T / dt)) + 1)
    xd, xd_dot = paper_reference(timepts)
    switch = [np.ones_like(timepts)] * len(ctrl.adapt_labels)    # adapt = 1: the paper's
    inputs = np.vstack([xd, xd_dot] + switch)
    check_in_domain(ctrl, x0, "x0")
    X0 = closed_loop_initial_state(clsys, x0)
    return PaperExample(plant=plant, ctrl=ctrl, clsys=clsys, timepts=timepts,
                        inputs=inputs, X0=X0, truth=dict(plant.truth))
