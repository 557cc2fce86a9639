"""Controller design: Eq. 29 loopshaping, compensation, discretization, margins, fidelity."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from vivrig.config import Rig
from vivrig.design.auto import MIN_GAIN_MARGIN_DB
from vivrig.design.build import build_controller
from vivrig.design.closed_loop import (
    Forcing,
    closed_loop_freq,
    closed_loop_poles,
    desired_freq,
    dominant_poles,
    loop_gain_freq,
    sampled_closed_loop,
)
from vivrig.design.controller import Compensation, Controller, ControllerOptions
from vivrig.design.fidelity import Prediction, omega_mod, predict, robustness
from vivrig.design.margins import Margins, loop_margins
from vivrig.design.structure import SimulatedStructure, from_mbk, from_nondimensional
from vivrig.errors import DesignError

# The MEI board integrates the velocity command and the controller has a zero at s = 0
# (z = 1): bracket position itself is a pure integrator that no force can observe. It is
# the one closed-loop eigenvalue allowed on the unit circle, and only at z = 1.
POSITION_MODE_TOL = 1e-6


@dataclass
class Design:
    """A checked controller design and what it will do: the rig, the controller, the loop's
    margins, the predicted fidelity (δζ over 2–8 rad/s), and the largest pole radii of the
    sampled closed loop and of the controller. Shows itself as a table in a notebook."""

    rig: Rig
    controller: Controller
    margins: Margins
    prediction: Prediction
    closed_loop_radius: float  # largest |z| of the sampled closed loop, position mode excluded
    controller_radius: float  # largest |z| of the discrete controller's poles

    @property
    def stable(self) -> bool:
        return self.closed_loop_radius < 1.0 and self.controller_radius <= 1.0 + MARGINAL_POLE

    def __repr__(self) -> str:
        st, c, dz = self.controller.structure, self.controller, self.prediction.delta_zeta
        return (
            f"Design({self.rig.name!r}, m*={st.m_star:.4g}, ζ_c={st.zeta_c:.4g}, ω_n={st.omega_n:.4g} rad/s, "
            f"compensation={c.compensation.value!r}, stable={self.stable}, "
            f"δζ over 2–8 rad/s {dz.min():+.2e} … {dz.max():+.2e})"
        )

    def _repr_html_(self) -> str:
        from vivrig.design.summary import design_rows, design_title
        from vivrig.reprs import html_table

        return html_table(design_title(self), design_rows(self))

    def to_json(self) -> dict:
        rig, c = self.rig, self.controller
        return {
            "structure": c.structure.as_dict(),
            "rig": {
                "name": rig.name,
                "filter_cutoff_hz": rig.load_cells.filter_cutoff_hz,
                "filter_model_cutoff_hz": c.filter_model_hz,
                "filter_order": rig.load_cells.filter_order,
                "inertia_mass_kg": c.inertia_mass,
                "delay_s": rig.loop.delay_s,
                "delay_samples": rig.loop.delay_samples,
                "control_rate_hz": rig.loop.control_rate_hz,
                "rolloff": [{"freq_hz": r.omega / (2 * math.pi), "zeta": r.zeta} for r in c.rolloffs],
                "lead_W_rad_s": c.lead_W,
            },
            "compensation": c.compensation.value,
            "controller": {
                "continuous": {
                    "zeros": _cplx(c.zeros),
                    "poles": _cplx(c.poles),
                    "gain": c.gain,
                },
                "discrete": {
                    "sample_rate_hz": c.sample_rate_hz,
                    "prewarp_rad_s": c.prewarp,
                    "sos": c.sos.tolist(),
                    "max_pole_radius": self.controller_radius,
                },
            },
            "margins": self.margins.as_dict(),
            "closed_loop_max_pole_radius": self.closed_loop_radius,
            "stable": self.stable,
            "prediction": _json_safe(self.prediction.as_dict()),
        }


def _cplx(a: np.ndarray) -> list[list[float]]:
    return [[float(np.real(x)), float(np.imag(x))] for x in a]


def _json_safe(obj):
    if isinstance(obj, dict):
        return {k: _json_safe(v) for k, v in obj.items()}
    if isinstance(obj, list):
        return [_json_safe(v) for v in obj]
    if isinstance(obj, float) and not math.isfinite(obj):
        return None
    return obj


def closed_loop_radius(rig: Rig, ctrl: Controller) -> float:
    """Largest |z| of the sampled closed loop's poles, the position mode at z = 1 (the drive
    integrates v_c and nothing observes the bracket's position) left out."""
    z = closed_loop_poles(rig, ctrl)
    z = z[np.abs(z - 1.0) > POSITION_MODE_TOL]
    return float(np.abs(z).max())


def _closed_loop_instability(rig: Rig, ctrl: Controller, radius: float) -> str:
    st = ctrl.structure
    z = closed_loop_poles(rig, ctrl)
    z = z[np.abs(z - 1.0) > POSITION_MODE_TOL]
    worst = z[np.argmax(np.abs(z))]
    s = complex(np.log(complex(worst)) / ctrl.dt)
    head = (
        f"closed loop unstable for m* = {st.m_star:.3g}, ζ_c = {st.zeta_c:.3g}, "
        f"ω_n = {st.omega_n:.3g} rad/s, compensation '{ctrl.compensation.value}': pole at "
        f"|z| = {radius:.6f} (s = {s.real:.3g} {s.imag:+.3g}j rad/s). "
    )
    if abs(abs(s) - st.omega_n) < 0.5 * st.omega_n:
        return head + (
            "It is the simulated structure itself: the loop's phase error makes its net damping "
            "negative (δζ at ω_n exceeds −ζ_c). Raise zeta_c or change the compensation."
        )
    return head + (
        "It is a rig mode: the structural modes and the inertia loop limit how light the "
        f"simulated mass may be relative to M̂_c = {rig.inertia_mass} kg; raise m*."
    )


# A controller pole this close to the unit circle is the undamped structure itself (ζ_c = 0),
# on the circle by construction, where rounding alone puts it a hair inside or outside: one
# rule, not the last bit, decides. 1e-9 in |z| at 1 kHz is a growth rate below 1e-6 /s, an
# amplitude change under 0.4 % in an hour of running (docs/design.md, "Refusals").
MARGINAL_POLE = 1e-9


def checked_controller(
    rig: Rig,
    structure: SimulatedStructure,
    compensation: Compensation | str = Compensation.none,
    *,
    options: ControllerOptions | None = None,
    allow_unstable_controller: bool = False,
) -> tuple[Controller, float, float, Margins | None]:
    """Build the controller and refuse it as `design_controller` does, without the
    characterisation a run does not need: (controller, closed-loop radius, controller radius,
    margins where the refusal needed them)."""
    ctrl = build_controller(rig, structure, compensation, options=options)
    if len(ctrl.sos) == 0 or ctrl.law is None:
        raise DesignError(
            f"the controller is improper ({len(ctrl.zeros)} zeros, {len(ctrl.poles)} poles) and "
            "cannot be discretized; controller.rolloff needs more entries (two, as in the paper)"
        )
    c_rad = float(np.abs(ctrl.discrete_poles()).max())
    cl_rad = closed_loop_radius(rig, ctrl)
    st = structure
    if cl_rad >= 1.0:
        raise DesignError(_closed_loop_instability(rig, ctrl, cl_rad))
    if c_rad > 1.0 + MARGINAL_POLE and not allow_unstable_controller:
        s = np.log(ctrl.discrete_poles().astype(complex)) / ctrl.dt
        worst = s[np.argmax(s.real)]
        raise DesignError(
            f"discrete controller pole at |z| = {c_rad:.9f} (s = {worst.real:.3g} "
            f"{worst.imag:+.3g}j rad/s) is not strictly inside the unit circle. With "
            f"ζ_c = {st.zeta_c:.3g} the simulated structure is too lightly damped for the "
            "rolloff phase; the closed loop itself is stable "
            f"(|z| max {cl_rad:.6f}). Raise zeta_c, or pass --allow-unstable-controller to "
            "run it as the paper did."
        )
    margins = None
    if ctrl.compensation is Compensation.auto:
        margins = loop_margins(rig, ctrl)
        gm = margins.gain_margin_db
        if gm is not None and gm < MIN_GAIN_MARGIN_DB:
            raise DesignError(
                f"compensation 'auto' leaves a gain margin of {gm:.2f} dB at "
                f"{margins.gain_margin_at_rad_s:.4g} rad/s, below the stated minimum {MIN_GAIN_MARGIN_DB} dB"
            )
    return ctrl, cl_rad, c_rad, margins


def design_controller(
    rig: Rig,
    structure: SimulatedStructure,
    compensation: Compensation | str = Compensation.none,
    *,
    options: ControllerOptions | None = None,
    omega: np.ndarray | None = None,
    allow_unstable_controller: bool = False,
) -> Design:
    """Design, discretize, check and characterise the controller for `structure`.

    Raises DesignError when the sampled closed loop is unstable, or when the discrete
    controller has a pole on or outside the unit circle. The latter is inherent for
    ζ_c ≈ 0: Eq. 29's rolloff phase pushes the undamped simulated structure's poles just
    outside; the paper ran such cases, so `allow_unstable_controller` accepts them
    provided the closed loop is stable.
    """
    ctrl, cl_rad, c_rad, margins = checked_controller(
        rig, structure, compensation, options=options, allow_unstable_controller=allow_unstable_controller
    )
    return Design(
        rig=rig,
        controller=ctrl,
        margins=margins or loop_margins(rig, ctrl),
        prediction=predict(rig, ctrl, omega),
        closed_loop_radius=cl_rad,
        controller_radius=c_rad,
    )


__all__ = [
    "Compensation",
    "Controller",
    "ControllerOptions",
    "Design",
    "DesignError",
    "Forcing",
    "Margins",
    "Prediction",
    "SimulatedStructure",
    "build_controller",
    "checked_controller",
    "closed_loop_freq",
    "closed_loop_poles",
    "design_controller",
    "desired_freq",
    "dominant_poles",
    "from_mbk",
    "from_nondimensional",
    "loop_gain_freq",
    "loop_margins",
    "omega_mod",
    "predict",
    "robustness",
    "sampled_closed_loop",
]
