"""uav.dynamics: derivative and step agree with each other and with the models' physics."""

from __future__ import annotations

import numpy as np
import pytest

import uav
from uav import dynamics


def rk4(f, x, dt):
    k1 = f(x)
    k2 = f(x + 0.5 * dt * k1)
    k3 = f(x + 0.5 * dt * k2)
    k4 = f(x + dt * k3)
    return x + dt / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4)


def test_quadrotor_hovers_and_steps_by_rk4_of_its_derivative():
    q = dynamics.Quadrotor()
    x0 = q.state
    assert x0.shape == (16,) and x0.dtype == np.float64
    hover = np.full(4, q.hover_rotor_speed)
    np.testing.assert_allclose(q.derivative(x0, hover), 0.0, atol=1e-9)
    # A climbing, rolling command: one step equals one RK4 step of derivative().
    u = hover * np.array([1.02, 1.0, 1.02, 1.0])
    x = q.state
    dt = dynamics.Quadrotor().default_dt
    want = rk4(lambda s: q.derivative(s, u), x, dt)
    got = q.step(u, dt)
    np.testing.assert_allclose(got, want, rtol=0, atol=1e-9)
    np.testing.assert_array_equal(q.state, got)
    for _ in range(240):
        q.step(u, dt)
    assert q.state[2] < -0.01  # NED: it climbed


def test_quadrotor_state_setter_and_ground():
    q = dynamics.Quadrotor(ground=True)
    x = q.state
    x[2] = -1.0  # one metre up
    q.state = x
    assert q.state[2] == -1.0
    for _ in range(2400):  # ten seconds with the rotors off
        q.step(np.zeros(4), dynamics.Quadrotor().default_dt)
    assert q.state[2] == pytest.approx(0.0, abs=1e-9)  # resting on the ground, not below it


@pytest.mark.parametrize("make,n,m", [(dynamics.FixedWingLateral, 4, 2), (dynamics.FixedWingLon, 5, 2), (dynamics.FixedWingLat, 5, 2)])
def test_linear_models_step_exactly(make, n, m):
    model = make()
    a, b = model.a, model.b
    assert a.shape == (n, n) and b.shape == (n, m)
    assert len(model.state_names) == n and len(model.input_names) == m
    rng = np.random.default_rng(n)
    x = rng.normal(size=n) * 0.01
    u = rng.normal(size=m) * 0.01
    np.testing.assert_allclose(model.derivative(x, u), a @ x + b @ u, rtol=1e-14, atol=1e-15)
    model.state = x
    got = model.step(u, 0.1)
    # The exact zero-order hold against a fine RK4 integration of the same ODE.
    want = x.copy()
    for _ in range(1000):
        want = rk4(lambda s: a @ s + b @ u, want, 1e-4)
    np.testing.assert_allclose(got, want, rtol=1e-9, atol=1e-12)


def test_follower_steps_by_rk4_of_its_derivative():
    f = dynamics.Follower()
    x = f.state
    np.testing.assert_array_equal(x, [0, 0, 0, 2.0, 0, 0])
    x[3] = 20.0
    f.state = x
    u = np.array([1.0, 2.0, -0.5])
    want = rk4(lambda s: f.derivative(s, u), x, 0.05)
    np.testing.assert_allclose(f.step(u, 0.05), want, rtol=1e-12, atol=1e-12)
    with pytest.raises(uav.ConfigError, match="dt"):
        f.step(u, 0.0)
