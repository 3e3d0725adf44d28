"""Policies: the interface every harness drives (``base``), trained actors and policy
files (``learned``; the shipped weights ``*.pt`` sit beside it) and the episode
harness (``harness``)."""

from hrlnav.policies.base import Policy, SubgoalRule, option_pace, replan_mask
from hrlnav.policies.harness import Episode, play, run_episodes, success_rate
from hrlnav.policies.learned import (
    BASELINE_KINDS,
    DEPLOYMENT_SETTINGS,
    HIERARCHICAL_KINDS,
    INFERENCE_ROWS,
    SHIPPED,
    LearnedPolicy,
    deployed_config,
    deployment_settings,
    export_policy,
    infer,
    load_policy_file,
    shipped_file,
    shipped_policy,
)

__all__ = [
    "BASELINE_KINDS",
    "DEPLOYMENT_SETTINGS",
    "HIERARCHICAL_KINDS",
    "INFERENCE_ROWS",
    "SHIPPED",
    "Episode",
    "LearnedPolicy",
    "Policy",
    "SubgoalRule",
    "deployed_config",
    "deployment_settings",
    "export_policy",
    "infer",
    "load_policy_file",
    "option_pace",
    "play",
    "replan_mask",
    "run_episodes",
    "shipped_file",
    "shipped_policy",
    "success_rate",
]
