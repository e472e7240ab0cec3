"""Tab. 11.1 and Fig. 11.3/11.4: RAA3C's highest ⟨R⟩ with 3, 6, 8 and 10 glimpses, with the
learned location policy π_loc and with random locations π_rloc, next to the thesis' numbers.

    python -m scaffolding.experiments table-11-1 --repeats 4 --out DIR
    python -m scaffolding.experiments table-11-1 --episodes 1000 --repeats 3 --out DIR

``--episodes`` counts each worker's episodes (the thesis: 8000); the second line is one eighth
of the thesis' length. Each cell is the mean ± SEM (and the range) over ``--repeats`` runs of
the best evaluated ⟨R⟩ of a run, as the thesis lists it; the figure shows ⟨R⟩ over each
worker's training episodes.
"""

from __future__ import annotations

from collections.abc import Sequence

from scaffolding import _cli, thesis
from scaffolding.experiments import _runs
from scaffolding.experiments.raa3c import _raa3c

GLIMPSES = (3, 6, 8, 10)


def main(argv: Sequence[str] | None = None) -> None:
    """Runs the table."""
    options = _raa3c.parse(argv, "scaffolding.experiments table-11-1", __doc__)
    cells = [
        _raa3c.Cell(f"{policy}-g{g}", f"{g} glimpses, {policy} locations", overrides)
        for g in GLIMPSES
        for policy, overrides in (
            ("learned", {"glimpses": g}),
            ("random", {"glimpses": g, "random_locations": True}),
        )
    ]
    runs = _raa3c.run(options, cells)
    rows = [
        [
            str(g),
            _raa3c.best_cell(runs[f"learned-g{g}"]),
            _runs.thesis_cell(thesis.TABLE_11_1_LEARNED, g),
            _raa3c.best_cell(runs[f"random-g{g}"]),
            _runs.thesis_cell(thesis.TABLE_11_1_RANDOM, g),
        ]
        for g in GLIMPSES
    ]
    header = ["glimpses", "π_loc (ours)", "π_loc (thesis)", "π_rloc (ours)", "π_rloc (thesis)"]
    panels = [
        ("Fig. 11.3: learned locations", [f"learned-g{g}" for g in GLIMPSES]),
        (
            "Fig. 11.4: learned vs random",
            [f"{p}-g{g}" for g in (6, 8) for p in ("learned", "random")],
        ),
    ]
    _raa3c.report(options, "table-11-1", header, rows, runs, panels)


if __name__ == "__main__":
    _cli.run(main)
