"""SAIN-D in InternNav's IIGN dialogue evaluator (VL-LN instance dialogue), as an InternNav
eval config. From the root of an InternNav checkout, with sain_nav installed in its Python
environment:

    python scripts/eval/eval.py --config path/to/sain_eval_cfg.py

Paths are relative to that root. See docs/internnav.md.
"""

from internnav.configs.agent import AgentCfg
from internnav.configs.evaluator import EnvCfg, EvalCfg, TaskCfg

from sain_nav.adapters import internnav as sain_internnav

# SAIN joins InternNav's agent registry as model_name "sain"; InternNav itself is not edited.
sain_internnav.register()

eval_cfg = EvalCfg(
    eval_type="habitat_dialog",
    eval_settings={
        # Questions answered per episode; the agent plans with the same cap (see the end).
        "turn": 5,
        "eval_split": "easy_same",
        "max_steps_per_episode": 500,
        "output_path": "./logs/habitat/sain_dialog",
        "epoch": 0,
        "save_video": False,
        # The NPC that answers the questions: an OpenAI-compatible chat server, the file
        # holding its API key, and the per-scene object and region summaries it reads.
        "model_name": "gpt-4o",
        "base_url": "https://api.openai.com/v1",
        "openai_api_key": "api_key.txt",
        "scene_summary": "projects/VL-LN-Bench/raw_data/mp3d/scene_summary",
        # One process per GPU under torchrun; a single process otherwise.
        "dist_url": "env://",
        "port": "2333",
    },
    agent=AgentCfg(
        model_name="sain",
        model_settings={
            "variant": "sain-d",
            # SAIN's model servers (perception and VLM over HTTP); see sain-models.toml.
            "config": "sain-models.toml",
            # Read by the evaluator: the NPC gets the scene summaries.
            "dialog_enabled": True,
        },
    ),
    env=EnvCfg(
        env_type="habitat_vlln",
        env_settings={"habitat_config_path": "scripts/eval/configs/instance_dialog.yaml"},
    ),
    task=TaskCfg(task_name="instance_dialog"),
)

# The evaluator's "turn" becomes the agent's question cap too (InternNav gives the agent only
# eval_cfg.agent).
sain_internnav.link_question_cap(eval_cfg)
