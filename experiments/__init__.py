"""Scripts that use the product (`fac_jax`, `priors`, `mjx_envs`): the paper's experiment
grids beyond the built-in ones (`grids/`), rate and cross-check scripts, GPU call scripts
(`gpu/`) and their results (`results/`)."""
