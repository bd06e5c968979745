"""One module per task: its env class (a `FrankaTaskEnv` with its `TaskSpec`), named by the
task's line in `mjx_envs.registry`."""
