"""Agent classes for external evaluators; neither habitat-lab nor InternNav is imported.

- :class:`SainDialogAgent`: InternNav's IIGN dialogue evaluator (VL-LN,
  ``habitat_dialog_evaluator.py``): ``reset(env)``, ``step(obs, env, info=...)`` returning an
  action id, questions through ``question`` and ``obs["npc_answer"]``.
  :mod:`sain_nav.adapters.internnav` registers it in InternNav's agent registry.
- :class:`SainObjectNavAgent`: habitat-lab's ``Benchmark.local_evaluate`` contract,
  ``reset()`` and ``act(observations)``.

Both convert the evaluator's observations back to what the SAIN agent needs: depth in metres,
the odometry pose from GPS and compass, the intrinsics from the field of view.
"""

from .convert import HM3D_OBJECTNAV_CAMERA, HabitatCamera, from_habitat_observation, to_habitat_observation
from .habitat import HM3D_OBJECTNAV_CATEGORIES, SainObjectNavAgent
from .iign import IIGN_ACTIONS, INTERNNAV_NO_ANSWER, INTERNNAV_QUESTION_LIMIT_ANSWER, SainDialogAgent

__all__ = [
    "HM3D_OBJECTNAV_CAMERA",
    "HM3D_OBJECTNAV_CATEGORIES",
    "HabitatCamera",
    "IIGN_ACTIONS",
    "INTERNNAV_NO_ANSWER",
    "INTERNNAV_QUESTION_LIMIT_ANSWER",
    "SainDialogAgent",
    "SainObjectNavAgent",
    "from_habitat_observation",
    "to_habitat_observation",
]
