"""The thesis' experiments, rerun and printed next to its numbers.

* ``python -m scaffolding.experiments.table_12_1`` — HAM accuracy for 1–10 glances on the
  grid dataset and on the live simulator (Tab. 12.1, Fig. 12.5).
* ``python -m scaffolding.experiments.table_c1`` — HAM on the floating-sensor dataset,
  learned vs random locations (Tab. C.1).
* ``python -m scaffolding.experiments.table_11_1`` — RAA3C's best ⟨R⟩ for 3–10 glimpses,
  learned vs random locations (Tab. 11.1, Fig. 11.3/11.4); ``fig_11_5`` (context image size)
  and ``fig_11_6`` (the LSTM the context starts).

``python -m scaffolding.experiments TABLE`` runs any of them by name (``table-12-1``…). Every
table's runs go through :mod:`scaffolding.experiments._executor`: local processes
(``--jobs N``) or a Ray cluster (``--ray ADDRESS``), each run's result stored as it finishes,
``--resume`` for the rest. The thesis' numbers live in :mod:`scaffolding.thesis`.
These modules need the ``torch`` extra.
"""
