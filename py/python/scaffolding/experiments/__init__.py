"""The thesis' experiments, rerun and printed next to its numbers.

* ``python -m scaffolding.experiments.table_12_1`` — HAM accuracy for 1–10 glances on the
  grid dataset and on the live simulator (Tab. 12.1, Fig. 12.5).
* ``python -m scaffolding.experiments.table_c1`` — HAM on the floating-sensor dataset,
  learned vs random locations (Tab. C.1).

The thesis' numbers live in :mod:`scaffolding.experiments.thesis`. These modules need the
``torch`` extra.
"""
