import matplotlib
import numpy as np
import pytest

matplotlib.use("Agg")

import adaptive_nn_control as anc  # noqa: E402


def three_state_plant():
    """A 3 x 3 test plant: f and G nonlinear, G diagonally dominant."""
    def f(x):
        return -x + 0.5 * np.sin(np.roll(x, -1))

    def G(x):
        g = 0.1 * np.sin(x)[None, :] * np.ones((3, 1))
        np.fill_diagonal(g, 1.0 + 0.2 * np.cos(x))
        return g

    return anc.control_affine_plant(f, G, 3, name="plant3"), f, G


def one_state_plant():
    def f(x):
        return np.array([-x[0] + 0.5 * np.sin(2 * x[0])])

    def G(x):
        return np.array([[1.0 + 0.3 * np.cos(x[0])]])

    return anc.control_affine_plant(f, G, 1, name="plant1"), f, G


@pytest.fixture
def rng():
    return np.random.default_rng(20261213)
