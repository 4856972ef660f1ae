import itertools
import os
import traceback

import matplotlib
import numpy as np
import pytest

matplotlib.use("Agg")

import adaptive_nn_control as anc  # noqa: E402


def pytest_configure(config):
    """With xdist (make test: -n auto), compile the package's code once, here in the
    controlling process before the workers start, instead of once in every worker."""
    if getattr(config.option, "numprocesses", None) and not hasattr(config, "workerinput"):
        from adaptive_nn_control.commands.warmup import warmup
        warmup(echo=lambda line: None)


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


def diagonally_dominant_bounds(n, rng):
    """Bounds on G that pass the M-matrix condition under a random pairing ``p``.

    Paired entries lie in an interval away from 0 with a random sign; the
    others (which may contain 0) are small enough that every row of M is
    strictly diagonally dominant. Returns ``(L, U, p)``.
    """
    p = rng.permutation(n)
    sign = rng.choice([-1.0, 1.0], size=n)
    dmin = rng.uniform(0.5, 2.0, size=n)
    L, U = np.empty((n, n)), np.empty((n, n))
    for j in range(n):
        for k in range(n):
            if k == p[j]:
                lo, hi = dmin[j], dmin[j] * rng.uniform(1.0, 3.0)
                L[j, k], U[j, k] = (lo, hi) if sign[j] > 0 else (-hi, -lo)
            else:
                m = rng.uniform(0.0, 0.9 * dmin[j] / max(n - 1, 1))
                L[j, k], U[j, k] = np.sort(rng.uniform(-m, m, size=2))
    return L, U, p


def rigid_body_controller(plant, G_lower, G_upper, **kwargs):
    """A neural controller for the rigid body: f a quadratic form, G constant."""
    n = 3
    hat = anc.HatBasis(-1.0, 1.0, 5)
    pair = anc.TensorProductBasis(hat, hat)          # f is a quadratic form in omega
    const = anc.HatBasis(-1.0, 1.0, 2)
    f_nets = [[anc.Network(pair, (a, b), rate=2.0) for a, b in itertools.combinations(range(3), 2)]
              for _ in range(n)]
    mid = 0.5 * (G_lower + G_upper)
    G_nets = [[anc.Network(const, k, theta0=mid[j, k] * (1.2 if j == k else 0.75), rate=1e-6)
               for k in range(n)] for j in range(n)]
    return anc.create_neural_smc_iosystem(
        plant, f_nets, G_nets, G_lower, G_upper, eps=5.0, sigma=0.05,
        gamma_psi=[[0.5] + [1e-7] * 3] * 3, psi0=1e-3, **kwargs)


def short_period_networks(G_lower, G_upper):
    """Hat-function networks for the short-period plant: ``(f_nets, G_nets)``."""
    basis = anc.HatBasis(-0.3, 0.5, 17)
    mid = 0.5 * (G_lower + G_upper)
    f_nets = [[anc.Network(basis, "alpha", rate=50.0), anc.Network(basis, "q", rate=50.0)]
              for _ in range(2)]
    G_nets = [[anc.Network(basis, "alpha", theta0=mid[j, k], rate=1e-2) for k in range(2)]
              for j in range(2)]
    return f_nets, G_nets


@pytest.fixture
def rng():
    return np.random.default_rng(20261213)


# -- the tables of bad inputs (test_validation.py, test_reliability*.py) ------------------

PKG_DIR = os.path.dirname(os.path.abspath(anc.__file__))

#: Fragments of numpy's, scipy's and Python's own messages that must not reach a user.
FOREIGN = ("could not convert string to float", "ufunc", "object is not iterable",
           "has no attribute", "operands could not be broadcast", "setting an array")


def raised(make, *args):
    """The exception ``make(*args)`` raises (numpy's warnings silenced); fails if none."""
    with np.errstate(all="ignore"):
        try:
            make(*args)
        except Exception as err:        # noqa: BLE001 - the caller inspects whatever comes out
            return err
    pytest.fail("no exception raised")


def check_specific_message(make, exc, regex, arg, *args):
    """``make(*args)`` raises ``exc`` with a message matching ``regex`` that names ``arg``."""
    with np.errstate(all="ignore"), pytest.raises(exc, match=regex) as info:
        make(*args)
    assert arg in str(info.value), f"the message does not name {arg!r}: {info.value}"


def check_raised_by_the_package(make, arg, test_file, *args, kinds=(ValueError, TypeError),
                                foreign=FOREIGN):
    """``make(*args)`` raises one of ``kinds`` from the package's own code (or the test's),
    naming ``arg``, with no message from deep inside numpy or scipy."""
    caught = raised(make, *args)
    where = os.path.abspath(traceback.extract_tb(caught.__traceback__)[-1].filename)
    assert isinstance(caught, kinds), \
        f"{type(caught).__module__}.{type(caught).__name__} from {where}: {caught}"
    assert where.startswith(PKG_DIR + os.sep) or where == os.path.abspath(test_file), \
        f"raised from {where}, not from adaptive_nn_control: {caught}"
    assert arg in str(caught), f"the message does not name {arg!r}: {caught}"
    for text in foreign:
        assert text not in str(caught), f"a message from deep inside leaked through: {caught}"
    return caught


# -- tables of bad inputs ---------------------------------------------------------------

def case(id, fn, exc, regex, arg):
    """One row of a table of bad inputs: ``fn()`` must raise ``exc`` matching ``regex``,
    naming ``arg``."""
    return pytest.param(fn, exc, regex, arg, id=id)


def bad_input_tests(cases, test_file):
    """The two tests every table of bad inputs gets, for its module to take as its own::

        test_bad_input_gets_a_specific_message, \\
            test_bad_input_never_escapes_from_numpy_or_scipy = bad_input_tests(CASES, __file__)
    """
    @pytest.mark.parametrize("make, exc, regex, arg", cases)
    def test_bad_input_gets_a_specific_message(make, exc, regex, arg):
        check_specific_message(make, exc, regex, arg)

    @pytest.mark.parametrize("make, exc, regex, arg", cases)
    def test_bad_input_never_escapes_from_numpy_or_scipy(make, exc, regex, arg):
        """A plain ValueError/TypeError raised by the package's own code, naming the
        argument, with no message from deep inside numpy or scipy."""
        check_raised_by_the_package(make, arg, test_file)

    return test_bad_input_gets_a_specific_message, \
        test_bad_input_never_escapes_from_numpy_or_scipy
