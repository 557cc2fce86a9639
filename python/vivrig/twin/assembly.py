"""Assemble the twin's continuous plant from a rig and discretize it exactly.

States: MEI integrator ŷ_d (1), servo/motor lag (1), three-mass structure (6), and one
analog Butterworth amplifier per load cell (2 × order). Inputs (held over each internal
step, order fixed by crates/vivrig-core/src/twin.rs):

  v      velocity command reaching the motion board [m/s]
  e_enc  encoder error y_enc − y (quantization and backlash) seen by the PD servo [m]
  F_a    fluid lift on cylinder end a [N]
  F_b    fluid lift on cylinder end b [N]

Outputs: y (bracket), y_c (cylinder midspan), and the filtered load-cell forces
F_k,a = F_a + F_i/2 and F_k,b = F_b + F_i/2 (F_i of Eq. 18; each end carries half).
The fluid force acts on the cylinder as `model.blocks.loaded_structure` distributes it.
"""

from __future__ import annotations

from dataclasses import dataclass

import control
import numpy as np

from vivrig.config import Rig
from vivrig.model import blocks
from vivrig.model.lti import zoh

# the order crates/vivrig-core/src/twin.rs takes them in
TWIN_INPUTS = ("v", "e_enc", "F_a", "F_b")
TWIN_OUTPUTS = ("y", "y_c", "F_f_a", "F_f_b")
E_ENC = TWIN_INPUTS.index("e_enc")


@dataclass(frozen=True)
class TwinPlant:
    """The twin's continuous plant: its state-space matrices with the inputs (command, encoder
    error, the two cells' fluid forces) and outputs (position, cylinder position, cells' forces)."""

    A: np.ndarray
    B: np.ndarray
    C: np.ndarray  # rows: y, y_c, F_k,a, F_k,b
    D: np.ndarray
    integrator_index: int
    # the motor's force F_m = C_m x + D_m u on the slide (Eq. 8): what the drive passes
    # across its backlash (vivrig.twin.backlash)
    C_m: np.ndarray
    D_m: np.ndarray

    @property
    def n(self) -> int:
        return self.A.shape[0]

    def discretize(self, h: float) -> tuple[np.ndarray, np.ndarray]:
        """Exact ZOH discretization over the internal step h."""
        return zoh(self.A, self.B, h)


def with_added_mass(rig: Rig, m_a: float) -> Rig:
    """The rig as it moves in water: the potential-flow added mass m_a = C_A ρ π D² L / 4
    rides with the cylinder, distributed as the cylinder's own mass is (half in the bending
    mode's modal mass, a quarter at each beam end), so the load cells see −m_a ÿ exactly and
    without a one-step-late algebraic loop."""
    if m_a == 0.0:
        return rig
    s, c = rig.structure, rig.cylinder
    r = m_a / c.M_c
    share_mode = s.Mc1 / c.M_c
    structure = s.model_copy(
        update={
            "Mc1": s.Mc1 + share_mode * m_a,
            "Mb1": s.Mb1 + 0.5 * (1.0 - share_mode) * m_a,
            "Mc1_prime": s.Mc1_prime * (1.0 + r),
        }
    )
    cylinder = c.model_copy(update={"M_c": c.M_c + m_a})
    return rig.model_copy(update={"structure": structure, "cylinder": cylinder})


def build_twin_plant(rig: Rig) -> TwinPlant:
    """The twin's plant, composed from the model's blocks by their signal names."""
    named = {
        "board": (blocks.integrator(), ["v"], ["y_hat"]),
        "servo": (blocks.servo(rig), ["e_s"], ["F_m"]),
        "amp_a": (blocks.force_filter(rig), ["F_k_a"], ["F_f_a"]),
        "amp_b": (blocks.force_filter(rig), ["F_k_b"], ["F_f_b"]),
    }
    systems = [control.ss(s, inputs=i, outputs=o, name=n) for n, (s, i, o) in named.items()]
    systems += [
        blocks.loaded_structure(rig),
        # the servo sees the board's integrated command less the encoder's reading of y
        control.summing_junction(["y_hat", "-y", "-e_enc"], "e_s"),
        control.summing_junction(["F_a", "F_b"], "F_w"),
        # each load cell carries its end's fluid force and half the inertial force
        control.ss([], [], [], [[1.0, 0.5]], inputs=["F_a", "F_i"], outputs=["F_k_a"], name="cell_a"),
        control.ss([], [], [], [[1.0, 0.5]], inputs=["F_b", "F_i"], outputs=["F_k_b"], name="cell_b"),
    ]
    outputs = [*TWIN_OUTPUTS, "F_m"]
    sys = control.interconnect(
        systems, inplist=list(TWIN_INPUTS), outlist=outputs, inputs=list(TWIN_INPUTS),
        outputs=outputs, ignore_outputs=["y_b"],
    )  # fmt: skip
    A, B, C, D = (np.asarray(m, dtype=float) for m in (sys.A, sys.B, sys.C, sys.D))
    k = len(TWIN_OUTPUTS)
    return TwinPlant(A=A, B=B, C=C[:k], D=D[:k], integrator_index=sys.state_labels.index("board_x[0]"),
                     C_m=C[k], D_m=D[k])  # fmt: skip


def static_state(plant: TwinPlant, y_d: float, e_enc: float = 0.0) -> np.ndarray:
    """The rest state with the board's integrated command at y_d (for a pluck's hold), the
    encoder reading e_enc ahead of the slide."""
    A = plant.A
    i = plant.integrator_index
    rest = [k for k in range(plant.n) if k != i]
    x = np.zeros(plant.n)
    x[i] = y_d
    x[rest] = np.linalg.solve(A[np.ix_(rest, rest)], -A[rest, i] * y_d - plant.B[rest, E_ENC] * e_enc)
    return x
