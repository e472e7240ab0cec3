"""Gymnasium environments of the mediated-interaction tool-use world.

The world is the one of "Scaffolding for learning from reinforcement" (§8): a disc-shaped
target, an L-shaped tool and a goal area in a walled 30 × 30 plane, manipulated through
picking locations with eleven discrete actions. The physics runs in Rust (``world2d`` on
rapier2d); this package wraps it as Gymnasium environments::

    import gymnasium as gym
    import scaffolding  # registers the environments

    env = gym.make("scaffolding/ExtensionOfReach-v0", frame="target-tool-goal")
    envs = gym.make_vec("scaffolding/ExtensionOfReach-v0", num_envs=64,
                        vectorization_mode="vector_entry_point")

Registered ids: ``scaffolding/SingleObject-v0``, ``scaffolding/ExtensionOfReach-v0`` and
``scaffolding/ToolCentered-v0``; see :class:`scaffolding.envs.ScaffoldingEnv` for the
keyword arguments and :class:`scaffolding.vector.ScaffoldingVectorEnv` for the native vector
environment.

:mod:`scaffolding.tactile` executes haptic glances of a 16 × 16 taxel array onto four
stimulus objects (``Simulator.glance(object, x, phi)`` → pressure image, event).

:mod:`scaffolding.infotheory` ranks action sets by mutual information (K-Means,
nearest-centroid cells, per-state estimates, the whole ``scaffolding rank-actions`` pipeline)
on numpy arrays. :mod:`scaffolding.tactile` reads and writes tactile glance datasets (MCAP).

:mod:`scaffolding.plots` draws every figure of the project from the JSON files that hold its
data (``python -m scaffolding.plots FILE.json --out FILE.png``; needs matplotlib).

Errors: everything this package raises on purpose derives from :class:`ScaffoldingError`;
invalid values raise subclasses that are also :class:`ValueError` (``InvalidActionError``,
``InvalidTaskError``, ``InvalidConfigError``, ``UnknownNameError``, ``BufferLengthError``,
``InvalidStateError``, and for :mod:`scaffolding.infotheory` ``InvalidDataError``,
``TooManyClustersError``, ``NoEstimableCellsError``; for :mod:`scaffolding.tactile`
``InvalidPoseError``; a learner's NaN or infinite observation or reward
``NonFiniteInputError``; an unreadable training checkpoint ``CheckpointError``; an exported
policy that is not one this package writes ``PolicyError``), a broken physics state raises
``NonFiniteStateError`` and a failed tactile simulator call ``SimulatorError`` (both also
:class:`RuntimeError`), an unreadable transitions file
``TransitionsFileError`` (also an :class:`OSError`); MCAP recordings raise subclasses of
``RecordingError`` (see :mod:`scaffolding.tactile`). Bad reset seeds raise Gymnasium's own
``gymnasium.error.Error``.

Importing this package never imports torch. ``gym.make("scaffolding:scaffolding/...")``
imports it on the fly.

Choices made here (the thesis leaves them open):

* Images are ``uint8`` of shape ``(84, 84, 1)``, the convention of Stable-Baselines3 and the
  Atari wrappers; ``normalize_image=True`` gives the thesis' float image (byte / 255).
* Defaults are the Rust ``WorldConfig``'s for every scenario (frame Target-Tool-Goal,
  r_goal 10, no contact reward, action noise 0.1, 100 steps); RAA3C's Tool-Centered setting
  (r_goal 1, contact reward) is asked for explicitly.
* The distance space is bounded by the walls: |MiT| ≤ 30√2, |MiO| ≤ 15√2, one-hot in [0, 1].
* The Rust seed of a world is ``np_random.integers(2**64)`` right after
  ``super().reset(seed=seed)``; ``reset()`` without a seed continues the world's own stream
  (as the native vector environment's autoreset does), so single and vector environments
  agree for the same seeds.
* ``info`` holds ``executed_action``, ``first_contact``, ``task`` (current poses) and
  ``action_mask`` (the valid actions A(s), for masked policies) after a step, ``task`` and
  ``action_mask`` after a reset; the vector environment reports them with Gymnasium's masks.
* The native vector environment runs on its own rayon pool, whose worker 0 is Python's main
  thread (so a step from the main thread starts without a thread hand-off); a forked child
  builds a fresh pool. ``set_num_threads`` before the first step chooses its size.
"""

from scaffolding import infotheory, tactile
from scaffolding._native import (
    AGENT_SIZE,
    DISTANCE_DIM,
    FRAMES,
    RENDER_SIZE,
    SCENARIOS,
    BufferLengthError,
    CheckpointError,
    CorruptRecordingError,
    InvalidActionError,
    InvalidConfigError,
    InvalidDataError,
    InvalidPoseError,
    InvalidStateError,
    InvalidTaskError,
    NoEstimableCellsError,
    NoGlancesError,
    NonFiniteInputError,
    NonFiniteStateError,
    PolicyError,
    RecordingError,
    RecordingFileError,
    RecordingSchemaError,
    ScaffoldingError,
    SimulatorError,
    TooManyClustersError,
    TransitionsFileError,
    TruncatedRecordingError,
    UnknownNameError,
    num_threads,
    set_num_threads,
)
from scaffolding._registration import ENV_IDS, register_envs

__version__ = "0.1.0"

__all__ = [
    "AGENT_SIZE",
    "DISTANCE_DIM",
    "ENV_IDS",
    "FRAMES",
    "RENDER_SIZE",
    "SCENARIOS",
    "BufferLengthError",
    "CheckpointError",
    "CorruptRecordingError",
    "InvalidActionError",
    "InvalidConfigError",
    "InvalidDataError",
    "InvalidPoseError",
    "InvalidStateError",
    "InvalidTaskError",
    "NoEstimableCellsError",
    "NoGlancesError",
    "NonFiniteInputError",
    "NonFiniteStateError",
    "PolicyError",
    "RecordingError",
    "RecordingFileError",
    "RecordingSchemaError",
    "ScaffoldingError",
    "SimulatorError",
    "TooManyClustersError",
    "TransitionsFileError",
    "TruncatedRecordingError",
    "UnknownNameError",
    "infotheory",
    "num_threads",
    "register_envs",
    "set_num_threads",
    "tactile",
]

register_envs()
