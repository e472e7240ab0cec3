"""The thesis' published numbers — HAM accuracy and RAA3C ⟨R⟩ as (mean, standard error of the
mean), what §11.2 reads off its figures, the deep Q-learner's Tab. 10.3 — and the setup each
table was measured with.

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

#: Tab. 10.3 (the deep Q-learner, 500·10³ steps, 20 runs): (strategy, metric, N_source) →
#: (R_global mean, its standard error, steps to 80 % success in 10³ steps or ``None`` where
#: the threshold was not reached). Regular learning is ``("none", None, 0)``.
TABLE_10_3: dict[tuple[str, str | None, int], tuple[float, float, int | None]] = {
    ("none", None, 0): (73.61, 17.47, None),
    ("strategy-1", None, 1): (43.54, 15.44, None),
    ("strategy-1", None, 15): (100.73, 17.88, None),
    ("strategy-1", None, 25): (122.87, 15.62, 400),
    ("strategy-1", None, 50): (139.33, 12.23, 330),
    ("strategy-1", None, 100): (125.165, 12.2, 300),
    ("strategy-1", None, 5000): (14.375, 7.38, None),
    ("strategy-2", None, 1): (56.43, 17.07, None),
    ("strategy-2", None, 15): (117.81, 17.11, None),
    ("strategy-2", None, 25): (114.97, 15.35, 420),
    ("strategy-2", None, 50): (120.82, 13.09, 350),
    ("strategy-2", None, 100): (130.15, 14.08, 370),
    ("strategy-2", None, 5000): (18.07, 8.06, None),
    ("strategy-3", "cos", 1): (91.77, 19.26, None),
    ("strategy-3", "cos", 15): (122.62, 18.09, None),
    ("strategy-3", "cos", 25): (139.685, 13.36, 280),
    ("strategy-3", "cos", 50): (142.07, 13.90, None),
    ("strategy-3", "cos", 100): (151.75, 8.90, 220),
    ("strategy-3", "cos", 5000): (33.81, 10.26, None),
    ("strategy-3", "pearson", 1): (84.665, 20.27, None),
    ("strategy-3", "pearson", 15): (124.02, 16.98, 360),
    ("strategy-3", "pearson", 25): (133.76, 16.99, 400),
    ("strategy-3", "pearson", 50): (116.42, 15.95, 360),
    ("strategy-3", "pearson", 100): (153.75, 8.39, 250),
    ("strategy-3", "pearson", 5000): (38.46, 12.34, None),
    ("strategy-4", "cos", 1): (58.28, 18.18, None),
    ("strategy-4", "cos", 15): (115.34, 17.78, None),
    ("strategy-4", "cos", 25): (129.93, 16.25, 280),
    ("strategy-4", "cos", 50): (144.1, 14.19, 300),
    ("strategy-4", "cos", 100): (152.59, 10.40, 260),
    ("strategy-4", "cos", 5000): (47.31, 16.77, None),
    ("strategy-4", "pearson", 1): (75.75, 19.36, None),
    ("strategy-4", "pearson", 15): (137.05, 16.50, 340),
    ("strategy-4", "pearson", 25): (147.745, 14.92, 280),
    ("strategy-4", "pearson", 50): (127.36, 16.43, 360),
    ("strategy-4", "pearson", 100): (133.19, 15.22, 340),
    ("strategy-4", "pearson", 5000): (47.84, 14.746, None),
}
