"""Fig. 11.6: RAA3C with 6 glimpses when the context network (40 × 40) starts LSTM 1, 2 or 3,
next to what §11.2 says of the thesis' figure.

    python -m scaffolding.experiments fig-11-6 --repeats 4 --out DIR
"""

from __future__ import annotations

from collections.abc import Sequence

from scaffolding import _cli, thesis
from scaffolding.experiments.raa3c import _raa3c

LSTMS = ("lstm1", "lstm2", "lstm3")


def main(argv: Sequence[str] | None = None) -> None:
    """Runs the figure's experiment."""
    _raa3c.context_sweep(
        argv,
        "fig_11_6",
        __doc__,
        argument="context_init",
        values=LSTMS,
        label=lambda k: f"context into {k}",
        header=["context starts", "best ⟨R⟩ (ours)", "thesis (§11.2)"],
        title="Fig. 11.6: the LSTM the context starts, 6 glimpses",
        thesis=thesis.FIG_11_6,
    )


if __name__ == "__main__":
    _cli.run(main)
