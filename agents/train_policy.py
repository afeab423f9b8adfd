"""Where the networks lived before 0.2: model files saved then name ``agents.train_policy``.

SB3 pickles a model's policy class by its import path, so an older ``model.zip`` (or an
rl-zoo model trained with the old ``configs/rl_zoo/ppo.yml``) asks for
``agents.train_policy.MirrorPolicy`` when it is unpickled. The classes live in
:mod:`agents.ppo.networks`; this module only keeps that old path working.
"""

from agents.ppo.networks import MirrorPolicy, ScaledMlpPolicy, ScaledObservation

__all__ = ["MirrorPolicy", "ScaledMlpPolicy", "ScaledObservation"]
