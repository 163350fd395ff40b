"""RL Zoo's tuned hyperparameters as ``[learner]`` options (``hyperparams = "zoo"``).

rl-baselines3-zoo ships one YAML file per algorithm (``rl_zoo3/hyperparams/ppo.yml``...), one
entry per env id. :func:`zoo_settings` reads the entry for an ``acg`` learner and a gymnasium id
from the installed ``rl_zoo3`` package (the extra ``acg[zoo]``) and translates it into the
options :func:`acg_sb3.options.validate_options` takes; :func:`merge` lays the user's own keys
over it and says where each resolved value came from, for ``acg config check --show``.

The files are read, never the package imported: ``import rl_zoo3`` takes seconds and imports
torch, SB3, sb3-contrib and huggingface_hub, and a config is checked in the main process,
which must import none of them. The zoo's Python-in-strings (``policy_kwargs: "dict(net_arch=
[64, 64], activation_fn=nn.Tanh)"``, ``normalize: "{'norm_obs': False}"``) is parsed with
:mod:`ast` into plain values, never evaluated: a call other than ``dict(...)`` is refused.

What the zoo's ``ExperimentManager`` does with each key, and what it becomes here:

- ``learning_rate``, ``clip_range``, ``clip_range_vf``: a number, or ``"lin_<x>"`` (linear from x
  to 0), kept as that string (``acg`` takes it).
- ``policy_kwargs``: a ``dict(...)`` string into a table; ``activation_fn=nn.ReLU`` into
  ``"relu"``; a class (``optimizer_class=RMSpropTFLike``) cannot be given in TOML: not
  translated, nor the keywords that belong to it.
- ``n_envs``, ``normalize`` (true, or a table of VecNormalize's keywords; its ``gamma`` is the
  learner's, as in the zoo), ``noise_type`` and ``noise_std`` (both on SB3's scaled action, so
  the same numbers): ``acg`` options of the same names.
- ``env_wrapper``: the gymnasium parametriser's ``wrappers`` (the same form);
  ``frame_stack``: not translated (the zoo stacks on the vectorised env).
- ``n_timesteps``: the suggested budget, shown, never applied (``acg``'s budgets are the run's).
- ``env_kwargs``, ``monitor_kwargs``, ``callback``, ``vec_env_wrapper``, ``replay_buffer_class``
  and ``replay_buffer_kwargs``: not translated, each with why.

An env id the file has no entry for is an :class:`OptionError` naming the ids near it; the zoo's
own ``default`` entry (for ids it does not list) is not used, and its ``atari`` entry only for
an env registered with gymnasium's ``AtariEnv`` entry point.
"""

from ._literal import NotALiteral, parse_literal
from ._merge import SB3_DEFAULTS, ResolvedOption, merge, show_lines, zoo_defaults
from ._resolve import ZooResolution, resolve_hyperparams
from ._settings import INSTALL, ZooSettings, zoo_settings

__all__ = [
    "INSTALL",
    "SB3_DEFAULTS",
    "NotALiteral",
    "ResolvedOption",
    "ZooResolution",
    "ZooSettings",
    "merge",
    "parse_literal",
    "resolve_hyperparams",
    "show_lines",
    "zoo_defaults",
    "zoo_settings",
]
