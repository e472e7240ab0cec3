"""Registration of the environments with Gymnasium, by string entry points (nothing heavy is
imported until an environment is made)."""

from __future__ import annotations

import gymnasium

#: Scenario name (as on the command line) → registered environment id.
ENV_IDS: dict[str, str] = {
    "single-object": "scaffolding/SingleObject-v0",
    "extension-of-reach": "scaffolding/ExtensionOfReach-v0",
    "tool-centered": "scaffolding/ToolCentered-v0",
}

_CLASSES = {
    "single-object": "SingleObject",
    "extension-of-reach": "ExtensionOfReach",
    "tool-centered": "ToolCentered",
}


def register_envs() -> None:
    """Registers the three environments (idempotent; runs on ``import scaffolding``).

    The environments truncate episodes themselves (argument ``max_steps``), so no
    ``TimeLimit`` is added.
    """
    for scenario, env_id in ENV_IDS.items():
        if env_id in gymnasium.registry:
            continue
        name = _CLASSES[scenario]
        gymnasium.register(
            id=env_id,
            entry_point=f"scaffolding.envs:{name}Env",
            vector_entry_point=f"scaffolding.vector:{name}VectorEnv",
        )
