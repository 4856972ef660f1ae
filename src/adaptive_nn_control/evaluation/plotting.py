"""Figures of the paper's example. Each takes ``ax=None`` and returns the axes."""

import numpy as np

__all__ = ["plot_tracking", "plot_approximation", "save_figure"]


def save_figure(fig, out, filename, dpi=100, echo=print):
    """Lay out ``fig``, write it to ``out/filename`` (creating ``out``), close it.

    Returns the path; ``echo`` (default ``print``) reports it, None is silent.
    """
    import os

    import matplotlib.pyplot as plt
    os.makedirs(out, exist_ok=True)
    path = os.path.join(out, filename)
    fig.tight_layout()
    fig.savefig(path, dpi=dpi)
    plt.close(fig)
    if echo is not None:
        echo(f"wrote {path}")
    return path


def _axes(ax, nrows=1):
    if ax is not None:
        return ax
    import matplotlib.pyplot as plt
    _, ax = plt.subplots(nrows, 1, figsize=(7, 2.6 * nrows + 0.6), sharex=True,
                         squeeze=False)
    return ax[:, 0] if nrows > 1 else ax[0, 0]


def plot_tracking(time, states, refs, labels=("x", "z"), ax=None):
    """States against their references, like the paper's Figure 1.

    Parameters
    ----------
    time : ndarray, shape (T,)
    states, refs : ndarray, shape (n, T)
    labels : sequence of str
    ax : sequence of n Axes, optional

    Returns
    -------
    axes : ndarray of Axes
    """
    states, refs = np.atleast_2d(states), np.atleast_2d(refs)
    axes = np.atleast_1d(_axes(ax, nrows=states.shape[0]))
    for a, y, r, lab in zip(axes, states, refs, labels):
        a.plot(time, r, "-.", color="k", lw=1.2, label=f"${lab}_d$")
        a.plot(time, y, "-", color="C0", lw=1.4, label=f"${lab}$")
        a.set_ylabel(lab)
        a.grid(alpha=0.3)
        a.legend(loc="upper right", fontsize=8)
    axes[-1].set_xlabel("time (s)")
    axes[0].set_title("Tracking performance")
    return axes


def plot_approximation(z, truth, initial, final, name="w_3", var="x", ax=None):
    """Truth, initial and final approximation of one function, like Figure 2."""
    ax = _axes(ax)
    ax.plot(z, truth, "--", color="k", lw=1.4, label=f"truth ${name}({var})$")
    ax.plot(z, initial, "-", color="C1", lw=1.4, label="initial approximation")
    ax.plot(z, final, "-.", color="C0", lw=1.6, label="final approximation")
    ax.set_xlabel(var)
    ax.set_ylabel(f"${name}$")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    ax.set_title(f"Network approximation of ${name}({var})$")
    return ax
