"""``python -m scaffolding.agents.raa3c``: the CLI of :func:`scaffolding.agents.raa3c.main`."""

from scaffolding import _cli
from scaffolding.agents.raa3c import main

if __name__ == "__main__":
    _cli.run(main)
