r"""Reference signals for the neural controller: command filters and sampled references.

The controller block takes the desired trajectory ``xd[i]`` and its
derivative ``xd_dot[i]`` (i = 0..n-1) as inputs. Two ways to produce them:

- :func:`command_filter`: a python-control block of n decoupled
  second-order filters

  .. math::
      \ddot x_{d,i} = \omega_i^2 (r_i - x_{d,i}) - 2 \zeta_i \omega_i \dot x_{d,i}

  that turns arbitrary (e.g. step) commands ``r[i]`` into a smooth
  ``xd[i]`` and its exact derivative ``xd_dot[i]``. Wire it in front of the
  controller with :func:`control.interconnect`; the signal names match.
- :func:`sample_reference`: sample analytic references and their
  derivatives onto a time grid, stacked ``[xd; xd_dot]``, ready as the
  input array ``U`` of :func:`control.input_output_response` (which
  interpolates ``U`` linearly between time points). :func:`sinusoid`
  builds vector sinusoids with their exact derivatives.
"""

import numbers

import control as ct
import numpy as np

from .._checks import real_array

__all__ = [
    "NUMERIC_STEP",
    "command_filter",
    "command_filter_initial_state",
    "Sinusoid",
    "sample_reference",
    "sinusoid",
]


# -- validation helpers ------------------------------------------------------

def _check_n(n, argname="n"):
    if isinstance(n, (bool, np.bool_)) or not isinstance(n, (numbers.Integral, np.integer)):
        raise TypeError(f"{argname}: expected an integer >= 1; received {n!r} "
                        f"({type(n).__name__})")
    if n < 1:
        raise ValueError(f"{argname}: expected an integer >= 1; received {n!r}")
    return int(n)


def _check_label(value, argname):
    if not isinstance(value, str) or not value:
        raise TypeError(f"{argname}: expected a non-empty string; received {value!r}")
    return value


def _real_array(value, argname, what):
    """``value`` as a float array, or TypeError if it is not real numbers."""
    return real_array(value, argname, what)


def _positive_channels(value, n, argname):
    """Validate a positive scalar or (n,) array; return a float or an (n,) array."""
    what = f"a positive number or an array of {n} positive numbers"
    arr = _real_array(value, argname, what)
    if arr.ndim == 0:
        out = float(arr)
    elif arr.shape == (n,):
        out = arr.copy()
    else:
        raise ValueError(f"{argname}: expected {what} (shape () or ({n},)); "
                         f"received shape {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"{argname}: expected finite values; received {np.asarray(value).tolist()}")
    if not np.all(arr > 0):
        raise ValueError(f"{argname}: expected values > 0; received {np.asarray(value).tolist()}")
    return out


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
    name = _check_label(name, "name")
    ref = _check_label(ref, "ref")
    cmd = _check_label(cmd, "cmd")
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


# -- sampled references ----------------------------------------------------------

def _normalize_funcs(funcs, argname):
    """Return ('vector', f) for one callable or ('list', [f_i]) for a list of callables."""
    if callable(funcs):
        return "vector", funcs
    if isinstance(funcs, (list, tuple)):
        if len(funcs) == 0:
            raise ValueError(f"{argname}: expected a callable or a non-empty list of "
                             "callables; received an empty list")
        for i, f in enumerate(funcs):
            if not callable(f):
                raise TypeError(f"{argname}[{i}]: expected a callable r_i(t); "
                                f"received {type(f).__name__}")
        return "list", list(funcs)
    raise TypeError(f"{argname}: expected a callable r(t) or a list of callables; "
                    f"received {type(funcs).__name__}")


def _as_values(value, argname, t):
    try:
        arr = np.asarray(value, dtype=float)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"{argname}: expected real numbers at t = {t!r}; "
                         f"received {value!r}") from exc
    return arr


def _count_channels(kind, f, t0, argname):
    if kind == "list":
        return len(f)
    try:
        val = f(t0)
    except Exception as exc:
        raise ValueError(f"{argname}: failed when called at t = {t0!r}: {exc}") from exc
    val = _as_values(val, argname, t0)
    if val.ndim > 1:
        raise ValueError(f"{argname}: expected shape (n,) for a scalar t; "
                         f"received shape {val.shape}")
    return int(val.size)


def _evaluate_one(f, t, shape_vec, shape_pt, argname, vectorized):
    """Evaluate f on the grid t; shape_vec for the whole grid, shape_pt per point."""
    T = t.size
    if vectorized is not False:
        try:
            out = np.asarray(f(t), dtype=float)
        except Exception as exc:
            if vectorized:
                raise ValueError(f"{argname}: failed when called with the time vector: "
                                 f"{exc}") from exc
            out = None
        if out is not None:
            if out.shape == shape_vec:
                return out
            if shape_vec == (1, T) and out.shape == (T,):      # one channel
                return out.reshape(shape_vec)
            if vectorized:
                raise ValueError(f"{argname}: expected shape {shape_vec} for a time vector "
                                 f"of length {T}; received shape {out.shape}")
    cols = []
    for tk in t:
        tk = float(tk)
        try:
            val = f(tk)
        except Exception as exc:
            raise ValueError(f"{argname}: failed when called at t = {tk!r}: {exc}") from exc
        val = _as_values(val, argname, tk)
        if val.size != int(np.prod(shape_pt)) or val.ndim > 1:
            raise ValueError(f"{argname}: expected shape {shape_pt} at t = {tk!r}; "
                             f"received shape {val.shape}")
        cols.append(val.reshape(shape_pt))
    return np.stack(cols, axis=-1).reshape(shape_vec)


def _evaluate(kind, f, t, n, argname, vectorized):
    """Values of the references on the grid, shape (n, T)."""
    T = t.size
    if kind == "vector":
        out = _evaluate_one(f, t, (n, T), (n,), argname, vectorized)
    else:
        out = np.vstack([_evaluate_one(fi, t, (1, T), (), f"{argname}[{i}]", vectorized)
                         for i, fi in enumerate(f)])
    bad = ~np.isfinite(out)
    if bad.any():
        i, k = np.argwhere(bad)[0]
        raise ValueError(f"{argname}: returned a non-finite value in channel {i} "
                         f"at t = {float(t[k])!r}")
    return out


#: Default step of the numerical derivative: eps**(1/5) ~ 7.4e-4, which balances
#: truncation and round-off of the fourth-order centred difference for
#: references varying on a time scale of about 1 (error ~ eps**(4/5) ~ 3e-13).
NUMERIC_STEP = float(np.finfo(float).eps ** 0.2)


def sample_reference(funcs, timepts, derivs=None, *, n=None, numeric=False, step=None,
                     vectorized=None):
    r"""Sample references xd(t) and their derivatives onto a grid, stacked as ``U``.

    Parameters
    ----------
    funcs : callable or list of callables
        Either one callable ``r(t)`` returning shape (n,) for a scalar t (and,
        if vectorized, shape (n, T) for a time vector of length T), or a list
        of n scalar callables ``r_i(t)``.
    timepts : array_like, shape (T,)
        Strictly increasing, finite time points (the ``T`` of
        :func:`control.input_output_response`).
    derivs : callable or list of callables, optional
        The derivatives, in the same form as ``funcs``. Required unless
        ``numeric=True``.
    n : int, optional
        Expected number of channels (e.g. the controller's n); checked
        against ``funcs`` and ``derivs``. Default: inferred from ``funcs``.
    numeric : bool
        If True and ``derivs`` is None, differentiate ``funcs`` numerically
        with the fourth-order centred difference

        .. math::
            \dot r(t) \approx \frac{-r(t+2h) + 8 r(t+h) - 8 r(t-h) + r(t-2h)}{12 h},

        with ``h = step``. For a reference of amplitude A varying at up to
        omega rad/s the error is about ``A omega (h omega)^4 / 30``
        (truncation) plus about ``eps (A + |t| A omega) / h`` (round-off):
        below 1e-10 A for ``omega <= 1`` rad/s and ``|t| <= 100`` with the
        default step; for faster references take ``step ~ NUMERIC_STEP / omega``.
        ``funcs`` must be smooth and defined on ``[t0 - 2h, tf + 2h]``; for
        references with kinks (steps, ramps) give ``derivs`` or use
        :func:`command_filter`.
    step : float, optional
        Step h of the numerical derivative, in the units of t (> 0; default
        :data:`NUMERIC_STEP` = ``eps**(1/5)`` ~ 7.4e-4).
    vectorized : bool, optional
        None (default): call each callable once with the whole time vector
        and, if that fails or the result does not have the expected shape,
        call it point by point. True: require vectorized callables. False:
        always call point by point.

    Returns
    -------
    ndarray, shape (2n, T)
        ``[xd[0..n-1]; xd_dot[0..n-1]]``, rows in the order of the
        controller's (or closed loop's) inputs ``xd[i]``, ``xd_dot[i]``.

    Raises
    ------
    TypeError, ValueError
        On non-callables, mismatched channel counts, wrong shapes,
        non-finite values, a bad time grid, or ``derivs=None`` without
        ``numeric=True``.

    Examples
    --------
    >>> import numpy as np
    >>> t = np.linspace(0.0, 1.0, 3)
    >>> U = sample_reference([np.sin, np.cos], t, derivs=[np.cos, lambda s: -np.sin(s)])
    >>> U.shape
    (4, 3)
    >>> bool(np.allclose(U[2], np.cos(t)))
    True

    Numerical derivatives are opt-in:

    >>> U = sample_reference(lambda s: np.array([s**3]), t, numeric=True)
    >>> bool(np.allclose(U[1], 3 * t**2, atol=1e-9))
    True
    """
    t = _real_array(timepts, "timepts", "a 1-D array of time points")
    if t.ndim != 1 or t.size == 0:
        raise ValueError(f"timepts: expected a non-empty 1-D array; received shape {t.shape}")
    if not np.all(np.isfinite(t)):
        raise ValueError("timepts: expected finite time points; received non-finite values")
    if t.size > 1 and not np.all(np.diff(t) > 0):
        raise ValueError("timepts: expected strictly increasing time points")
    if vectorized not in (None, True, False):
        raise TypeError(f"vectorized: expected None, True or False; received {vectorized!r}")

    kind, f = _normalize_funcs(funcs, "funcs")
    nf = _count_channels(kind, f, float(t[0]), "funcs")
    if n is None:
        n = nf
    else:
        n = _check_n(n, "n")
        if nf != n:
            raise ValueError(f"funcs: expected {n} reference channels; received {nf}")
    xd = _evaluate(kind, f, t, n, "funcs", vectorized)

    if derivs is not None:
        if numeric:
            raise ValueError("numeric: expected False when derivs is given; received True")
        dkind, df = _normalize_funcs(derivs, "derivs")
        nd = _count_channels(dkind, df, float(t[0]), "derivs")
        if nd != n:
            raise ValueError(f"derivs: expected {n} reference channels; received {nd}")
        xd_dot = _evaluate(dkind, df, t, n, "derivs", vectorized)
    elif numeric:
        if step is None:
            step = NUMERIC_STEP
        step = _positive_channels(step, 1, "step")
        if np.ndim(step):
            step = float(step[0])
        h = float(step)
        vals = [_evaluate(kind, f, t + k * h, n, "funcs", vectorized) for k in (-2, -1, 1, 2)]
        xd_dot = (vals[0] - 8.0 * vals[1] + 8.0 * vals[2] - vals[3]) / (12.0 * h)
    else:
        raise ValueError("derivs: expected the derivatives of funcs (or numeric=True for "
                         "numerical differentiation); received None")
    return np.vstack([xd, xd_dot])


def sinusoid(amplitude, omega, phase=0.0, offset=0.0):
    r"""Vector sinusoid ``offset + amplitude sin(omega t + phase)`` and its derivative.

    Parameters
    ----------
    amplitude, omega, phase, offset : float or array_like, shape (n,)
        Broadcast together to n channels; omega in rad/s.

    Returns
    -------
    func, deriv : callable
        Vectorized: shape (n,) for a scalar t, (n, T) for a time vector;
        ``deriv(t) = amplitude omega cos(omega t + phase)``. Pass them to
        :func:`sample_reference`.

    Examples
    --------
    The paper's reference ``xd = (3 sin 0.5t, 2 sin(0.3t + 0.5))``:

    >>> import numpy as np
    >>> r, dr = sinusoid([3.0, 2.0], [0.5, 0.3], phase=[0.0, 0.5])
    >>> t = np.linspace(0, 60, 601)
    >>> U = sample_reference(r, t, dr)
    >>> U.shape
    (4, 601)
    >>> bool(np.allclose(U[3], 0.6 * np.cos(0.3 * t + 0.5)))
    True
    >>> r(0.0).shape, r(t).shape
    ((2,), (2, 601))
    """
    args = {}
    for nm, val in (("amplitude", amplitude), ("omega", omega), ("phase", phase),
                    ("offset", offset)):
        arr = _real_array(val, nm, "a number or a 1-D array of numbers")
        if arr.ndim > 1:
            raise ValueError(f"{nm}: expected a number or a 1-D array; received shape {arr.shape}")
        if not np.all(np.isfinite(arr)):
            raise ValueError(f"{nm}: expected finite values; received {arr.tolist()}")
        args[nm] = np.atleast_1d(arr)
    try:
        A, w, p, c = np.broadcast_arrays(*args.values())
    except ValueError:
        shapes = ", ".join(f"{k} {v.shape}" for k, v in args.items())
        raise ValueError(f"amplitude, omega, phase, offset: expected shapes that broadcast "
                         f"to (n,); received {shapes}") from None
    ref = Sinusoid.__new__(Sinusoid)
    ref.amplitude, ref.omega, ref.phase, ref.offset = (np.array(a, dtype=float)
                                                       for a in (A, w, p, c))
    return ref.value, ref.derivative


class Sinusoid:
    """A vector sinusoid reference, ``reference(t) -> (xd, xd_dot)`` (it pickles).

    ``Sinusoid(amplitude, omega, phase=0.0, offset=0.0)`` takes the
    arguments of :func:`sinusoid` (checked there); ``value(t)`` and
    ``derivative(t)`` are the two functions :func:`sinusoid` returns, and
    calling it gives both, the form a
    :class:`~adaptive_nn_control.studies.effort.Study` takes.

    >>> ref = Sinusoid([3.0, 2.0], [0.5, 0.3], phase=[0.0, 0.5])
    >>> xd, xd_dot = ref(np.linspace(0.0, 1.0, 3))
    >>> xd.shape, xd_dot.shape
    ((2, 3), (2, 3))
    """

    def __init__(self, amplitude, omega, phase=0.0, offset=0.0):
        checked = sinusoid(amplitude, omega, phase, offset)[0].__self__
        self.__dict__.update(checked.__dict__)

    def _arg(self, t):
        t = real_array(t, "t", "a time or a 1-D array of times (finite numbers)", finite=True)
        if t.ndim > 1:
            raise ValueError(f"t: expected a scalar or a 1-D array; received shape {t.shape}")
        if t.ndim == 1:
            return self.omega[:, None] * t[None, :] + self.phase[:, None]
        return self.omega * t + self.phase

    @staticmethod
    def _col(v, t):
        return v[:, None] if np.ndim(t) == 1 else v

    def value(self, t):
        """``offset + amplitude sin(omega t + phase)``."""
        return self._col(self.offset, t) + self._col(self.amplitude, t) * np.sin(self._arg(t))

    def derivative(self, t):
        """``amplitude omega cos(omega t + phase)``."""
        return self._col(self.amplitude * self.omega, t) * np.cos(self._arg(t))

    def second_derivative(self, t):
        """``-amplitude omega^2 sin(omega t + phase)``."""
        return -self._col(self.amplitude * self.omega ** 2, t) * np.sin(self._arg(t))

    def __call__(self, t):
        return self.value(t), self.derivative(t)

    def mechanical(self, t):
        """``(qd, qd_dot, qd_ddot)``: the reference of a mechanical plant, exact derivatives."""
        return self.value(t), self.derivative(t), self.second_derivative(t)
