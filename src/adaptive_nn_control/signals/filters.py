r"""Command filters: python-control blocks that smooth commands into a reference.

:func:`command_filter` is a block of n decoupled second-order filters

.. math::
    \ddot x_{d,i} = \omega_i^2 (r_i - x_{d,i}) - 2 \zeta_i \omega_i \dot x_{d,i}

that turns arbitrary (e.g. step) commands ``r[i]`` into a smooth ``xd[i]``
and its exact derivative ``xd_dot[i]`` (with ``order=3`` also the second
derivative). Wire it in front of the controller with
:func:`control.interconnect`; the signal names match.
:func:`command_filter_initial_state` gives its initial state.
"""

import control as ct
import numpy as np

from .._checks import name_string

from ._args import _check_n, _positive_channels, _real_array

__all__ = [
    "command_filter",
    "command_filter_initial_state",
]


def _channel_values(value, n, argname):
    """A scalar or (n,) real array broadcast to shape (n,)."""
    arr = _real_array(value, argname, f"a number or an array of {n} numbers")
    if arr.ndim == 0:
        arr = np.full(n, float(arr))
    elif arr.shape != (n,):
        raise ValueError(f"{argname}: expected a number or shape ({n},); "
                         f"received shape {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"{argname}: expected finite values; received {arr.tolist()}")
    return arr


def _run_param(params, key, n):
    """Read a per-channel parameter at run time (override-friendly, no mutation).

    Returns a float or an (n,) array; both broadcast over the channels.
    """
    try:
        value = params[key]
    except KeyError:
        raise KeyError(f"params: missing {key!r}") from None
    if isinstance(value, float):              # fast path (the stored default)
        return value
    try:
        arr = np.asarray(value, dtype=float)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"params[{key!r}]: expected a number or shape ({n},); "
                         f"received {value!r}") from exc
    if arr.shape not in ((), (n,)):
        raise ValueError(f"params[{key!r}]: expected a number or shape ({n},); "
                         f"received shape {arr.shape}")
    return arr


# -- command filter ------------------------------------------------------------

def command_filter(n=1, omega=1.0, zeta=1.0, name="cmdfilt", ref=None, cmd="r", order=2):
    r"""Command filters: commands ``r[i]`` -> smooth ``xd[i]``, ``xd_dot[i]`` (and ``_ddot``).

    n decoupled filters

    .. math::
        \dot x_{d,i} = v_i, \qquad
        \dot v_i = \omega_i^2 (r_i - x_{d,i}) - 2 \zeta_i \omega_i v_i ,

    i.e. ``Xd(s) / R(s) = omega^2 / (s^2 + 2 zeta omega s + omega^2)`` per
    channel: unit DC gain, no overshoot to a step for ``zeta >= 1``, and
    ``xd_dot`` is exactly the derivative of ``xd`` (it is the second state).

    With ``order=3`` (for a mechanical plant, which needs the reference's
    acceleration) each channel is ``(s + omega) (s^2 + 2 zeta omega s +
    omega^2)``, with states and outputs ``qd``, ``qd_dot``, ``qd_ddot``,
    each exactly the derivative of the one before:

    .. math::
        \dddot q_{d,i} = \omega_i^3 (r_i - q_{d,i})
            - (2 \zeta_i + 1) \omega_i^2 \dot q_{d,i}
            - (2 \zeta_i + 1) \omega_i \ddot q_{d,i} .

    Parameters
    ----------
    n : int
        Number of channels (>= 1).
    omega : float or array_like, shape (n,)
        Natural frequencies in rad/s (> 0, finite).
    zeta : float or array_like, shape (n,)
        Damping ratios (> 0, finite); 1 gives the fastest step response
        without overshoot.
    name : str
        System name. The parameters are stored as ``params[name + '_omega']``
        and ``params[name + '_zeta']``, so they do not collide with other
        blocks' parameters when :func:`control.interconnect` merges them.
    ref : str, optional
        Base name of the outputs: ``ref[i]`` and ``ref_dot[i]`` (and
        ``ref_ddot[i]`` for order 3). Default ``xd`` (order 2) or ``qd``
        (order 3), the neural controller's reference inputs.
    cmd : str
        Base name of the inputs ``cmd[i]`` (default ``r[i]``).
    order : {2, 3}
        2 (default): outputs the reference and its derivative; 3: also its
        second derivative, for :func:`~adaptive_nn_control.mechanical_plant`.

    Returns
    -------
    control.NonlinearIOSystem
        Continuous time (``dt=0``). Inputs ``r[0..n-1]``; outputs
        ``xd[0..n-1]`` then ``xd_dot[0..n-1]``; states ``xd_f[0..n-1]`` then
        ``xd_dot_f[0..n-1]`` (outputs equal states). The parameters may be
        overridden per run, e.g.
        ``ct.input_output_response(sys, T, U, X0, params={'cmdfilt_omega': 4.0})``
        (a scalar or an array of shape (n,)).

    Raises
    ------
    TypeError, ValueError
        On a non-integer or non-positive ``n``, non-numeric, non-positive,
        non-finite or wrongly shaped ``omega`` or ``zeta``, or bad labels.

    See Also
    --------
    command_filter_initial_state : state vector starting at a given xd, xd_dot.

    Examples
    --------
    >>> import numpy as np, control as ct
    >>> filt = command_filter(2, omega=[2.0, 5.0])
    >>> filt.input_labels, filt.output_labels
    (['r[0]', 'r[1]'], ['xd[0]', 'xd[1]', 'xd_dot[0]', 'xd_dot[1]'])
    >>> sorted(filt.params)
    ['cmdfilt_omega', 'cmdfilt_zeta']

    A unit step on ``r[0]`` settles to 1 without overshoot (zeta = 1):

    >>> T = np.linspace(0, 10, 201)
    >>> resp = ct.input_output_response(filt, T, [np.ones_like(T), np.zeros_like(T)])
    >>> bool(abs(resp.outputs[0, -1] - 1) < 1e-3), bool(resp.outputs[0].max() <= 1 + 1e-6)
    (True, True)

    Poles of channel 0 are the roots of s^2 + 2 zeta omega s + omega^2:

    >>> lin = ct.linearize(filt, np.zeros(4), np.zeros(2))
    >>> np.sort_complex(lin.poles()).real.round(6).tolist()
    [-5.0, -5.0, -2.0, -2.0]
    """
    n = _check_n(n, "n")
    if isinstance(order, bool) or order not in (2, 3):
        raise ValueError(f"order: expected 2 (xd, xd_dot) or 3 (qd, qd_dot, qd_ddot); received "
                         f"{order!r}")
    ref = ("xd" if order == 2 else "qd") if ref is None else ref
    omega = _positive_channels(omega, n, "omega")
    zeta = _positive_channels(zeta, n, "zeta")
    name = name_string(name, "name")
    ref = name_string(ref, "ref")
    cmd = name_string(cmd, "cmd")
    if ref == cmd:
        raise ValueError(f"ref, cmd: expected different base names; received {ref!r} for both")

    key_omega, key_zeta = f"{name}_omega", f"{name}_zeta"

    def updfcn(t, x, u, params):
        w = _run_param(params, key_omega, n)
        z = _run_param(params, key_zeta, n)
        x = np.asarray(x, dtype=float)
        u = np.asarray(u, dtype=float)
        xd, v = x[:n], x[n:2 * n]
        if order == 2:
            return np.concatenate([v, w * w * (u - xd) - 2.0 * z * w * v])
        a, k = x[2 * n:], 2.0 * z + 1.0          # (s + w)(s^2 + 2 z w s + w^2)
        return np.concatenate([v, a, w ** 3 * (u - xd) - k * w * w * v - k * w * a])

    def outfcn(t, x, u, params):
        return np.array(x, dtype=float)          # [xd; xd_dot(; xd_ddot)] = the states (a copy)

    stems = [ref, f"{ref}_dot"] + ([f"{ref}_ddot"] if order == 3 else [])
    return ct.nlsys(
        updfcn, outfcn,
        inputs=[f"{cmd}[{i}]" for i in range(n)],
        outputs=[f"{stem}[{i}]" for stem in stems for i in range(n)],
        states=[f"{stem}_f[{i}]" for stem in stems for i in range(n)],
        params={key_omega: omega, key_zeta: zeta},
        name=name, dt=0)


def command_filter_initial_state(n, xd0=0.0, xd_dot0=0.0):
    """Initial state ``[xd0; xd_dot0]`` (shape (2n,)) of a :func:`command_filter`.

    Starting the filter at the initial command (``xd0 = r(0)``,
    ``xd_dot0 = 0``) avoids a start-up transient.

    Parameters
    ----------
    n : int
        Number of channels.
    xd0, xd_dot0 : float or array_like, shape (n,)
        Initial filtered reference and its derivative.

    Returns
    -------
    ndarray, shape (2n,)

    Examples
    --------
    >>> command_filter_initial_state(2, xd0=[1.0, -1.0]).tolist()
    [1.0, -1.0, 0.0, 0.0]
    """
    n = _check_n(n, "n")
    return np.concatenate([_channel_values(xd0, n, "xd0"),
                           _channel_values(xd_dot0, n, "xd_dot0")])
