"""Fig. 11.5: RAA3C with 6 glimpses and a context image of 10 × 10, 20 × 20 or 40 × 40 pixels,
or without the context network (LSTM 3 starts from zeros), next to what §11.2 reads off the
thesis' figure.

    python -m scaffolding.experiments fig-11-5 --repeats 4 --out DIR
"""

from __future__ import annotations

from collections.abc import Sequence

from scaffolding import _cli, thesis
from scaffolding.experiments.raa3c import _raa3c

SIZES = ("10", "20", "40", "none")


def main(argv: Sequence[str] | None = None) -> None:
    """Runs the figure's experiment."""
    _raa3c.context_sweep(
        argv,
        "fig_11_5",
        __doc__,
        argument="context_size",
        values=SIZES,
        label=lambda s: f"context {s}",
        header=["context image", "best ⟨R⟩ (ours)", "⟨R⟩ (thesis, read off Fig. 11.5)"],
        title="Fig. 11.5: context image size, 6 glimpses",
        thesis=thesis.FIG_11_5,
    )


if __name__ == "__main__":
    _cli.run(main)
