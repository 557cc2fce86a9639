"""Controller design against time: the sampled closed loop's step response, simulated, against
the prediction."""

import control
import numpy as np

from vivrig.design import (
    build_controller,
    closed_loop_freq,
    from_nondimensional,
    sampled_closed_loop,
)


def test_sampled_closed_loop_time_response_matches_the_prediction(rig):
    """Simulate the discrete closed-loop state space with a software sinusoid and compare
    the steady state with the frequency-domain prediction the design reports."""
    st = from_nondimensional(rig, 4.0, 0.01, 5.0)
    ctrl = build_controller(rig, st)
    sysd = sampled_closed_loop(rig, ctrl)
    T = ctrl.dt
    w0 = 3.0
    n = round(200 * 2 * np.pi / w0 / T)
    t = np.arange(n) * T
    f = np.sin(w0 * t)
    res = control.forced_response(sysd, T=t, U=np.vstack([f, np.zeros_like(f)]))
    y = res.outputs[0]
    k = t > 0.6 * t[-1]
    basis = np.exp(1j * w0 * t[k])
    y_c = 2 * np.mean(y[k] * np.conj(basis))
    f_c = 2 * np.mean(f[k] * np.conj(basis))
    H_sim = y_c / f_c
    H_pred = closed_loop_freq(rig, ctrl, [w0])[0]
    assert abs(H_sim / H_pred - 1) < 2e-3
