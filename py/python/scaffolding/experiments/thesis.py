"""The thesis' published numbers — HAM accuracy and RAA3C ⟨R⟩ as (mean, standard error of the
mean), what §11.2 reads off its figures — and the setup each table was measured with.

A table prints the thesis' numbers only beside runs of the same setup (see
:func:`scaffolding.experiments._runs.setup_differences`): every entry of a ``*_SETUP`` is a
setting as the table's command line names it and the thesis' value.
"""

from __future__ import annotations

#: Tab. 12.1's setup (§12.3): 10⁴ training steps, accuracy on 100 fresh batches, glances
#: recorded by the arm's sensor on the 41 × 41 pose grid of §12.1.4 (4 objects × 41²).
TABLE_12_1_SETUP: dict[str, object] = {
    "--steps": 10_000,
    "--eval-batches": 100,
    "--dataset": "arm sensor, 6724 glances",
}

#: Tab. 12.1: glances → accuracy on the recorded grid dataset (10 repeats of 10⁴ steps).
TABLE_12_1_DATASET: dict[int, tuple[float, float]] = {
    1: (0.849, 0.001),
    2: (0.969, 0.001),
    3: (0.988, 0.001),
    6: (0.994, 0.001),
    8: (0.997, 0.000),
    10: (0.998, 0.000),
}

#: Tab. 12.1: glances → accuracy of the best dataset-trained model in the simulation
#: (4 trials of 20 classifications per object).
TABLE_12_1_SIMULATION: dict[int, tuple[float, float]] = {
    1: (0.803, 0.0709),
    2: (0.906, 0.0225),
    3: (0.941, 0.014),
    6: (0.978, 0.018),
    8: (0.997, 0.005),
    10: (0.978, 0.018),
}

#: Tab. C.1's setup (App. C, §12.1.4): 10⁴ training steps, 100 fresh batches, the floating
#: sensor's dataset of 161·10³ glances (``tactile record --floating`` records 4 × 201²).
TABLE_C1_SETUP: dict[str, object] = {
    "--steps": 10_000,
    "--eval-batches": 100,
    "--dataset": "floating sensor, 161604 glances",
}

#: Tab. C.1: glances → accuracy on the floating-sensor dataset after 10⁴ steps, with learned
#: locations (π_LSTM).
TABLE_C1_LEARNED: dict[int, tuple[float, float]] = {
    1: (0.547, 0.002),
    2: (0.831, 0.002),
    3: (0.910, 0.001),
    4: (0.942, 0.001),
    6: (0.977, 0.001),
    8: (0.988, 0.001),
    10: (0.994, 0.001),
}

#: Tab. C.1: the same with random locations (π_rloc).
TABLE_C1_RANDOM: dict[int, tuple[float, float]] = {
    1: (0.547, 0.002),
    2: (0.753, 0.002),
    3: (0.858, 0.001),
    4: (0.917, 0.001),
    6: (0.971, 0.001),
    8: (0.990, 0.000),
    10: (0.995, 0.000),
}

#: Tab. 11.1: glimpses → highest ⟨R⟩ of RAA3C with the learned location policy π_loc (mean ±
#: SEM over four runs of 8000 episodes, 6 glimpses with a 40 × 40 context image).
TABLE_11_1_LEARNED: dict[int, tuple[float, float]] = {
    3: (0.24, 0.078),
    6: (0.788, 0.063),
    8: (0.465, 0.154),
    10: (0.168, 0.011),
}

#: Tab. 11.1: the same with random glimpse locations π_rloc.
TABLE_11_1_RANDOM: dict[int, tuple[float, float]] = {
    3: (0.194, 0.028),
    6: (0.383, 0.116),
    8: (0.480, 0.156),
    10: (0.243, 0.069),
}

#: Fig. 11.5 (6 glimpses): context image → the ⟨R⟩ the text of §11.2 reads off the figure
#: ("≈"; no errors given).
FIG_11_5: dict[str, str] = {"none": "≈ 0.18", "10": "≈ 0.3", "20": "≈ 0.5", "40": "≈ 0.8"}

#: Fig. 11.6 (6 glimpses, 40 × 40 context): the LSTM the context starts → the thesis' words
#: ("a performance drop of about 25 % and more" for LSTM 1 and 2).
FIG_11_6: dict[str, str] = {
    "lstm1": "≈ 25 % or more below LSTM 3",
    "lstm2": "≈ 25 % or more below LSTM 3",
    "lstm3": "≈ 0.8",
}
