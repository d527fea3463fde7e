"""Taichi kernels of the semi-implicit ensemble scheme (docs/scheme.md), in named pieces.

Twin of the numpy physics (``model/contact.py``, ``dynamics.py``; each pantograph's own
piece comes from its interface, ``Pantograph.make_acc_piece``: ``model/multibody_kernel.py``,
the lumped chain in ``model/lumped.py``) and of the step in ``numpy_engine.py``: ``tests/test_taichi_engine.py``
checks parity of the right-hand side at random states, ``tests/test_step_parity.py`` of
whole steps from the same state and of the divergence test. One thread per *lane group* of
W instances (``lanes.py``; W = 1: one thread per instance, the scalar layout); each thread
runs many time steps per launch (NOTES-API: fastest layout on the CPU), keeping the
pantograph states in registers and the beam states in ndarrays of lanes ``x[g, dof]``
(dof-major, the W instances of a dof adjacent). Every piece is written once, over lanes,
and serves every W; ``tests/test_lanes.py`` checks that W lanes give the scalar results
bitwise.

Pieces (each a factory of ``ti.func``s taking the compile-time constants ``c`` from
``taichi_engine._constants``: what shapes the code — precision, W, the pantograph's variant and
joint geometry, whether the contact law is damped; Python ints and floats become compile-time
constants. The line, the contact stiffness and the pantograph's masses are runtime values:
the run vector ``layout.Run`` and the mesh arrays, so one compiled kernel serves every line):

- :mod:`.layout` — the design matrix, slots of the run vector, columns of an output row,
  the instances' lane slots (no Taichi import);
- :mod:`.arrays` — the kernel-array bundle, declared once (names, kinds, ndim, fills: the
  argpack types and the allocation come from it) and the named launch parameters;
- :mod:`.typedefs` — the types of one compilation (precision, lane width) and what the
  pieces read of the pantograph (its coordinates, design columns, body slots);
- :mod:`.lanes` — lane-wise gathers, scatters and the freezing of a diverged lane;
- :mod:`.contact` — moving contacts: positions, Hermite interpolation of the wire, penalty
  law, friction (SPEC §2.1, §2.3);
- :mod:`.pantograph` — uplift protocol and the pantograph's acceleration piece (the
  multibody one, ``model/multibody_kernel.py``: generalised force, joint constraints,
  reduced multiplier system, unrolled Cholesky, SPEC §2.1; the lumped chain, SPEC §6);
- :mod:`.beam` — banded mat-vec and solve, the implicit beam stage, the velocity correction;
- :mod:`.step` — one IMEX step, the divergence test (:mod:`..divergence`), a sample row;
- :mod:`.kernels` — :func:`~.kernels.make_kernels`: the ``advance`` and ``evaluate`` kernels.

This ``__init__`` imports nothing, so ``layout`` can be read without starting Taichi. The
kernel modules have no ``from __future__ import annotations``: Taichi reads the
annotations (``ti.template()``) as objects. Statement order matters to the last bit under
Taichi's fast math, which the engine therefore turns off (docs/scheme.md, "Layout and
backends"). Local vectors, matrices and the Python lists of lanes (``model/multibody_kernel.py``) are
passed to ``ti.func``s by value: passing them as ``ti.template()`` (by reference) saved
little compile time and changed the lumped variant's results with ``fast_math=False``
(Taichi 1.7.4); only the array bundle (an argpack of ndarrays) and its ndarrays are
templates.
"""
