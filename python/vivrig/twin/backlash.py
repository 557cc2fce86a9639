"""The drive's backlash as two linear modes of the twin's plant.

The encoder counts the motor; the slide follows it across a gap of width b (`drive.backlash`).
δ = y_motor − y is the lost motion, |δ| ≤ b/2, and it is a state of its own:

- **engaged**: the motor bears on one flank (δ = ±b/2) and δ̇ = 0; the plant is the rigid
  one with the encoder reading δ ahead of the slide;
- **open**: the gap is crossed, and the drive train's damping across it (`drive.
  backlash_damping`, c_g: the ball nut's preload and its lubricant) passes the motor's force
  to the slide, F_m = c_g δ̇, so δ̇ = F_m / c_g.

The paper found its 1 mm of backlash had no significant effect and put that down to "the high
damping in the slide": with c_g large the gap is crossed slowly, the slide is never thrown
across it, and the lost motion's fundamental is in phase with position (a compliance), not
with velocity (a damping). c_g → 0 is the force-switched play that reverses δ at once.

Both modes share the state (x, δ), each is discretized exactly for held inputs, and the core
switches between them at internal-step boundaries (`crates/vivrig-core/src/twin.rs`): engaged
to open when F_m turns to pull the motor off its flank, open to engaged when δ reaches a flank.
The encoder error input becomes the quantization error alone; δ is added inside the plant.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from vivrig.model.lti import zoh
from vivrig.twin.assembly import E_ENC, TwinPlant, static_state


@dataclass(frozen=True)
class BacklashPlant:
    """The twin's plant with the lost motion δ as its last state: the engaged and the open
    modes over the same state (x, δ) and inputs (v, q, F_a, F_b), q the quantization error."""

    engaged_A: np.ndarray
    open_A: np.ndarray
    B_engaged: np.ndarray
    B_open: np.ndarray
    C: np.ndarray
    D: np.ndarray
    rate_x: np.ndarray  # δ̇ of the open mode = rate_x · (x, δ) + rate_u · u: F_m / c_g
    rate_u: np.ndarray
    half_gap: float

    @property
    def n(self) -> int:
        return self.engaged_A.shape[0]

    def discretize(self, h: float) -> tuple[tuple[np.ndarray, np.ndarray], tuple[np.ndarray, np.ndarray]]:
        """Exact ZOH discretizations of the engaged and the open mode over the internal step h."""
        return zoh(self.engaged_A, self.B_engaged, h), zoh(self.open_A, self.B_open, h)


def with_backlash(plant: TwinPlant, gap: float, damping: float) -> BacklashPlant:
    """The two modes of `plant` with a backlash of width `gap` [m] and the damping `damping`
    [N s/m] across it."""
    if gap <= 0.0 or damping <= 0.0:
        raise ValueError(f"a backlash needs a gap and a damping above 0, got {gap} m and {damping} N s/m")
    n = plant.n
    b_e = plant.B[:, E_ENC]
    engaged_A = np.zeros((n + 1, n + 1))
    engaged_A[:n, :n] = plant.A
    engaged_A[:n, n] = b_e  # the encoder leads the slide by δ
    rate_x = np.append(plant.C_m, plant.D_m[E_ENC]) / damping
    open_A = engaged_A.copy()
    open_A[n] = rate_x
    B = np.vstack([plant.B, np.zeros((1, plant.B.shape[1]))])
    rate_u = plant.D_m / damping
    B_open = B.copy()
    B_open[n] = rate_u
    C = np.hstack([plant.C, np.zeros((plant.C.shape[0], 1))])
    return BacklashPlant(engaged_A=engaged_A, open_A=open_A, B_engaged=B, B_open=B_open, C=C, D=plant.D,
                         rate_x=rate_x, rate_u=rate_u, half_gap=0.5 * gap)  # fmt: skip


def backlash_rest_state(plant: TwinPlant, bp: BacklashPlant, y_d: float) -> np.ndarray:
    """The engaged rest state with the board's integrated command at y_d (a pluck's hold): the
    motor bears on the flank its holding force pushes toward, and the slide rests b/2 behind
    the encoder."""
    state = np.append(static_state(plant, y_d, e_enc=bp.half_gap), bp.half_gap)
    if bp.rate_x @ state < 0.0:  # the hold pulls the motor the other way
        state = np.append(static_state(plant, y_d, e_enc=-bp.half_gap), -bp.half_gap)
    return state
