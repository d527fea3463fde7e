"""Floating-point operations of one IMEX step of one instance, counted from the kernels.

Counted by hand from the Taichi kernels (``engines/taichi_kernels``), statement by
statement. An add, a multiply, a ``max`` and each half of a multiply-add count one flop; a
division, square root, sine or cosine count one too (they cost more cycles: this is a count
of operations, not of time). n = beam dofs (2 per node), K = contacts, n_p = pantograph
coordinates. Per stage (two per step):

| piece | flops |
|---|---|
| contact, per contact: position (4), element and local ξ (4), Hermite shapes (13), wire height N·q_e (7), roughness and μ interpolation (2 × 11), gap and penalty law (5), wire and friction (3) | 60 |
| pantograph accelerations, ``Pantograph.acc_flops`` (counted in each pantograph's module): multibody (``model/multibody_pantograph.py``: spring boxes, joints, reduced multiplier system, Cholesky) | 1460 |
| lumped (``model/lumped.py``: 3 springs, 3 masses) | 25 |

Per step: the beam stage — w = c v + h (q − q0) (4 n), (1 − α h/2) M v − K w with two
band-3 matvecs (28 n), the banded solve of S (14 n), q, v update (3 n) —, the velocity
correction — banded solve of M (14 n), final update (2 n) —: 65 n; the load scatters
(3 × 12 per contact): 36 K; the Heun updates of the pantograph (10 per coordinate): 10 n_p.

Total per instance-step: 2 (60 K + A_p) + 65 n + 36 K + 10 n_p, A_p the accelerations' count
— 11 822 flops for the benchmark model (multibody, K = 2, n = 130, n_p = 14). ``bench``
multiplies it by the measured instance-steps per second and compares the sustained rate
with the machine's measured f64 peak (``bench.peak``).
"""
from __future__ import annotations

CONTACT = 60
BEAM_PER_DOF = 65
BEAM_PER_CONTACT = 36
PANTOGRAPH_PER_COORD = 10


def flops_per_instance_step(model) -> int:
    """Flops of one IMEX step of one instance of ``model`` (table in the module docstring)."""
    k, n, n_p = model.n_contacts, model.line.n_dof, model.n_coords
    acc = model.pantograph.acc_flops
    return 2 * (CONTACT * k + acc) + BEAM_PER_DOF * n + BEAM_PER_CONTACT * k + PANTOGRAPH_PER_COORD * n_p
