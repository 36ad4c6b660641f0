"""The generic embedded Runge–Kutta stepper and the Fehlberg 4(5) tableau."""

from __future__ import annotations

import math

import numba
import numpy as np
import pytest
from scipy.integrate import solve_ivp

from hipdyn.errors import IntegrationError
from hipdyn.integrate import RKF45, RKF45_CLASSIC, Tableau, solve

TABLEAUX = [RKF45, RKF45_CLASSIC]


@pytest.mark.parametrize("tab", TABLEAUX, ids=lambda t: t.name)
def test_tableau_identities(tab: Tableau):
    assert np.allclose(np.triu(tab.a), 0.0,
                       rtol=1e-5, atol=0), "explicit method: strictly lower triangular"
    assert np.allclose(tab.a.sum(axis=1), tab.c, atol=1e-15), "row sums of A equal c"
    assert math.isclose(tab.b.sum(), 1.0, abs_tol=1e-15)
    assert math.isclose(tab.b_hat.sum(), 1.0, abs_tol=1e-15)
    assert abs(tab.error_weights.sum()) < 1e-15


def _order_conditions(b, a, c):
    """Residuals of the Butcher order conditions up to order 5 (17 trees)."""
    ac = a @ c
    ac2 = a @ c**2
    aac = a @ ac
    res = {
        1: [b.sum() - 1],
        2: [b @ c - 1 / 2],
        3: [b @ c**2 - 1 / 3, b @ ac - 1 / 6],
        4: [b @ c**3 - 1 / 4, b @ (c * ac) - 1 / 8, b @ ac2 - 1 / 12, b @ aac - 1 / 24],
        5: [b @ c**4 - 1 / 5, b @ (c**2 * ac) - 1 / 10, b @ (c * ac2) - 1 / 15,
            b @ (c * aac) - 1 / 30, b @ ac**2 - 1 / 20, b @ (a @ c**3) - 1 / 20,
            b @ (a @ (c * ac)) - 1 / 40, b @ (a @ ac2) - 1 / 60, b @ (a @ aac) - 1 / 120],
    }
    return res


@pytest.mark.parametrize("tab", TABLEAUX, ids=lambda t: t.name)
def test_order_conditions(tab: Tableau):
    for weights, order in ((tab.b, tab.order), (tab.b_hat, tab.order_hat)):
        res = _order_conditions(weights, tab.a, tab.c)
        for p in range(1, order + 1):
            assert np.allclose(res[p], 0.0, atol=1e-14), f"order {p} conditions"
        if order < 5:
            assert not np.allclose(res[order + 1], 0.0, atol=1e-6), "not of higher order"


def _smooth_rhs(t, y, ctx, out):
    # y1' = y2, y2' = -y1 + sin(2t) * y1**2 / 4: smooth and nonlinear
    out[0] = y[1]
    out[1] = -y[0] + 0.25 * math.sin(2 * t) * y[0] ** 2


def _fixed_step(tab: Tableau, h: float, t_end: float = 2.0):
    """Integrate with a fixed step (huge tolerances: every step accepted)."""
    n = round(t_end / h)
    res = solve(_smooth_rhs, (0.0, t_end), [1.0, 0.0], t_out=h * np.arange(1, n + 1),
                tableau=tab, atol=1e6, rtol=0.0, h0=h, h_max=h)
    assert res["counters"]["steps_rejected"] == 0
    return res["y"]


@pytest.mark.parametrize("tab", TABLEAUX, ids=lambda t: t.name)
def test_observed_order(tab: Tableau):
    ref = solve_ivp(lambda t, y: [y[1], -y[0] + 0.25 * np.sin(2 * t) * y[0] ** 2], (0, 2),
                    [1.0, 0.0], method="DOP853", rtol=1e-13, atol=1e-14).y[:, -1]
    errs = [np.abs(_fixed_step(tab, h) - ref).max() for h in (0.1, 0.05, 0.025)]
    orders = np.log2(np.array(errs[:-1]) / np.array(errs[1:]))
    assert np.all(np.abs(orders - tab.order) < 0.3), orders


def test_error_estimate_bounds_true_error():
    """One step from the exact solution: |estimate| >= |true error| of the propagated value."""
    tab = RKF45
    for h in (0.2, 0.1, 0.05, 0.025):
        y0 = np.array([1.0, 0.0])
        k = np.zeros((6, 2))
        for i in range(6):
            _smooth_rhs(tab.c[i] * h, y0 + h * (tab.a[i] @ k), (), k[i])
        y_new = y0 + h * (tab.b @ k)
        estimate = np.abs(h * (tab.error_weights @ k))
        exact = solve_ivp(lambda t, y: [y[1], -y[0] + 0.25 * np.sin(2 * t) * y[0] ** 2],
                          (0, h), y0, method="DOP853", rtol=1e-13, atol=1e-16).y[:, -1]
        true = np.abs(y_new - exact)
        assert np.all(estimate >= true), (h, estimate, true)
        # and it is a sharp estimate of the embedded fourth-order solution's error
        y_low = y0 + h * (tab.b_hat @ k)
        ratio = np.linalg.norm(estimate) / np.linalg.norm(y_low - exact)
        assert 0.8 < ratio < 1.25, (h, ratio)


def _lotka(t, y, ctx, out):
    out[0] = 1.5 * y[0] - y[0] * y[1]
    out[1] = -3.0 * y[1] + y[0] * y[1]


def test_agrees_with_solve_ivp():
    t_out = np.linspace(0.5, 10, 20)
    ours = []
    y = np.array([10.0, 5.0])
    t0 = 0.0
    for t in t_out:
        res = solve(_lotka, (t0, t), y, atol=1e-10, rtol=1e-10)
        y, t0 = res["y"], t
        ours.append(y)
    ref = solve_ivp(lambda t, y: [1.5 * y[0] - y[0] * y[1], -3 * y[1] + y[0] * y[1]], (0, 10),
                    [10.0, 5.0], t_eval=t_out, method="DOP853", rtol=1e-12, atol=1e-12)
    assert np.allclose(np.array(ours), ref.y.T, rtol=1e-7, atol=1e-7)


def test_counters_and_per_component_atol():
    res = solve(_lotka, (0, 5), [10.0, 5.0], atol=[1e-9, 1e-3], rtol=1e-12)
    c = res["counters"]
    # 1 initial evaluation, s-1 per attempt, one fresh k1 after each accepted step
    assert c["rhs_evaluations"] == 1 + 5 * (c["steps_accepted"] + c["steps_rejected"]) \
        + c["steps_accepted"]
    tight = solve(_lotka, (0, 5), [10.0, 5.0], atol=[1e-9, 1e-9], rtol=1e-12)["counters"]
    assert tight["steps_accepted"] > c["steps_accepted"], "atol is honoured per component"


def _blow_up(t, y, ctx, out):
    out[0] = y[0] * y[0]


@pytest.mark.filterwarnings("ignore:overflow encountered:RuntimeWarning")  # deliberate
def test_underflow_raises_integration_error_with_context():
    with pytest.raises(IntegrationError) as err:
        solve(_blow_up, (0.0, 2.0), [1.0], atol=1e-8, rtol=1e-8)
    msg = str(err.value)
    assert "t = 0.99" in msg or "t = 1.00" in msg
    assert "state" in msg
    assert err.value.t < 1.0 + 1e-6


@pytest.mark.slow
def test_compiled_equals_python():
    rhs = numba.njit(_lotka)
    a = solve(rhs, (0, 3), [10.0, 5.0], atol=1e-9, rtol=1e-9, compiled=True)
    b = solve(_lotka, (0, 3), [10.0, 5.0], atol=1e-9, rtol=1e-9)
    assert np.array_equal(a["y"], b["y"])
    assert a["counters"] == b["counters"]
