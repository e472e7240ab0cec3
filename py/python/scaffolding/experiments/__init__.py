"""The thesis' experiments, rerun and printed next to its numbers, by family.

``python -m scaffolding.experiments TABLE`` runs any of them by name:

* :mod:`~scaffolding.experiments.linear` — the linear learners' tables built by the Rust
  package: ``table-9`` (Tab. 9.1/9.2), ``table-10`` (Tab. 10.1/10.2) and the search
  ``tune-linear``.
* :mod:`~scaffolding.experiments.dqn` — ``table-10-3``, the deep Q-learner's skill-transfer
  table (Tab. 10.3, Fig. 10.5).
* :mod:`~scaffolding.experiments.raa3c` — ``table-11-1``, RAA3C's best ⟨R⟩ for 3–10 glimpses,
  learned vs random locations (Tab. 11.1, Fig. 11.3/11.4); ``fig-11-5`` (context image size)
  and ``fig-11-6`` (the LSTM the context starts).
* :mod:`~scaffolding.experiments.ham` — ``table-12-1``, HAM accuracy for 1–10 glances on the
  grid dataset and on the live simulator (Tab. 12.1, Fig. 12.5); ``table-c1``, HAM on the
  floating-sensor dataset, learned vs random locations (Tab. C.1).

Every table's runs go through :mod:`scaffolding.experiments._executor`: local processes
(``--jobs N``) or a Ray cluster (``--ray ADDRESS``), each run's result stored as it finishes,
``--resume`` for the rest; :mod:`scaffolding.experiments._runs` holds what the tables of the
learners in Python share. The thesis' numbers live in :mod:`scaffolding.thesis`. The tables of
the DQN, RAA3C and HAM need the ``torch`` extra.
"""
