"""Deep agents in PyTorch (install the ``torch`` extra: ``pip install 'scaffolding[torch]'``).

* :mod:`scaffolding.agents.glances` — where haptic glances come from: a recorded dataset
  (nearest recorded pose), a live simulator, or analytic toy shapes. numpy only.
* :mod:`scaffolding.agents.checkpoints` — every trainer's checkpoints: atomic writes, and a
  :class:`scaffolding.CheckpointError` naming the file for a damaged one.
* :mod:`scaffolding.agents.rundir` — every trainer's ``--logdir``: the ``--resume`` and
  directory checks, the TensorBoard writer.
* :mod:`scaffolding.agents.finite` — ``check_finite``, which every trainer applies to what
  enters learning (a :class:`scaffolding.NonFiniteInputError` at the step it enters).
* :mod:`scaffolding.agents.ham` — the haptic attention model (§6.2, §12.2 of the thesis),
  ``python -m scaffolding.agents.ham --help``.
* :mod:`scaffolding.agents.raa3c` — the recurrent attention asynchronous advantage
  actor-critic (§5.1, §11), ``python -m scaffolding.agents.raa3c --help``.

Importing this package imports neither torch nor the submodules.
"""

import os

# OpenMP threads that spin while they wait starve each other on a busy machine (300 HAM steps
# on 2 threads took over 8 minutes instead of 40 s). Set here, before any agent imports torch
# and so OpenMP; spawned workers inherit it.
os.environ.setdefault("OMP_WAIT_POLICY", "PASSIVE")
