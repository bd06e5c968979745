"""fac_jax.conv: the encoder's convolution gradient, equal to autodiff's and, on the CPU,
compiled to canonical convolutions inside a loop body."""

import re

import jax
import jax.numpy as jnp
import numpy as np
import pytest
from jax import lax

from fac_jax.conv import (EVERYWHERE, GPU_FORMS, _grads_canonical, _grads_patches, _space_to_depth,
                          conv_general_dilated, make_conv)
from fac_jax.networks import Encoder
from mjx_envs.names import ACTION_SIZE

NHWC = ("NHWC", "HWIO", "NHWC")


@pytest.mark.parametrize("shape,cin,stride", [((9, 11), 5, 1), ((17, 14), 3, 2),
                                              ((84, 84), 9, 2), ((41, 41), 32, 1)])
def test_gradient_equals_autodiff(shape, cin, stride):
    """The CPU's canonical gradient and the im2col form compute autodiff's numbers."""
    k = jax.random.split(jax.random.key(0), 3)
    x = jax.random.normal(k[0], (2, *shape, cin))
    w = jax.random.normal(k[1], (3, 3, cin, 4))
    s = (stride, stride)
    ref = lambda x, w: lax.conv_general_dilated(  # noqa: E731
        x, w, s, "VALID", dimension_numbers=NHWC)
    ours = lambda x, w: conv_general_dilated(x, w, s, "VALID", dimension_numbers=NHWC)  # noqa: E731
    g = jax.random.normal(k[2], ref(x, w).shape)
    np.testing.assert_array_equal(np.asarray(ours(x, w)), np.asarray(ref(x, w)))
    want = jax.vjp(ref, x, w)[1](g)
    im2col = lambda x, w: make_conv("im2col")(x, w, s, "VALID", dimension_numbers=NHWC)  # noqa: E731
    np.testing.assert_allclose(np.asarray(im2col(x, w)), np.asarray(ref(x, w)), rtol=1e-5,
                               atol=1e-4)
    for got, tol in ((jax.vjp(ours, x, w)[1](g), 1e-4), (_grads_canonical(s, x, w, g), 1e-4),
                     (jax.vjp(im2col, x, w)[1](g), 1e-3)):  # im2col sums in another order
        for a, b in zip(got, want):
            assert a.shape == b.shape
            np.testing.assert_allclose(np.asarray(a), np.asarray(b), rtol=1e-4, atol=tol)


@pytest.mark.parametrize("shape,cin", [((17, 14), 3), ((84, 84), 9), ((9, 10), 2)])
def test_gpu_forms_equal_lax(shape, cin):
    """The space-to-depth forward and the patches filter gradient compute lax's numbers."""
    k = jax.random.split(jax.random.key(1), 3)
    x = jax.random.normal(k[0], (2, *shape, cin))
    w = jax.random.normal(k[1], (3, 3, cin, 4))
    ref = lambda x, w: lax.conv_general_dilated(  # noqa: E731
        x, w, (2, 2), "VALID", dimension_numbers=NHWC)
    y = ref(x, w)
    np.testing.assert_allclose(np.asarray(_space_to_depth(x, w, (2, 2))), np.asarray(y),
                               rtol=1e-5, atol=1e-4)
    g = jax.random.normal(k[2], y.shape)
    want = jax.vjp(ref, x, w)[1](g)
    s2d = jax.vjp(lambda x, w: _space_to_depth(x, w, (2, 2)), x, w)[1](g)
    for got in (_grads_patches((2, 2), x, w, g), s2d):
        for a, b in zip(got, want):
            assert a.shape == b.shape
            np.testing.assert_allclose(np.asarray(a), np.asarray(b), rtol=1e-4, atol=1e-3)
    for name, (fwd, grads) in GPU_FORMS.items():  # each form's pair, as make_conv wires it
        np.testing.assert_allclose(np.asarray(fwd(x, w, (2, 2))), np.asarray(y), rtol=1e-5,
                                   atol=1e-4, err_msg=name)
        for a, b in zip(grads((2, 2), x, w, g), want):
            np.testing.assert_allclose(np.asarray(a), np.asarray(b), rtol=1e-4, atol=1e-3,
                                       err_msg=name)


def test_make_conv_refuses_an_unknown_form():
    from fac_jax.config import ENCODER_CONVS

    assert ENCODER_CONVS == (*GPU_FORMS, *EVERYWHERE)  # the config's names are the forms
    with pytest.raises(ValueError, match="gpu must be one of"):
        make_conv("fft")


def test_other_convolutions_pass_through_to_lax():
    x = jax.random.normal(jax.random.key(0), (1, 8, 8, 3))
    w = jax.random.normal(jax.random.key(1), (3, 3, 3, 2))
    for kw in ({"padding": "SAME"}, {"padding": "VALID", "rhs_dilation": (2, 2)}):
        np.testing.assert_array_equal(
            np.asarray(conv_general_dilated(x, w, (1, 1), dimension_numbers=NHWC, **kw)),
            np.asarray(lax.conv_general_dilated(x, w, (1, 1), dimension_numbers=NHWC, **kw)))


def _labels_in_loop(conv) -> set[str]:
    enc = Encoder(conv=conv)
    obs = jnp.zeros((2, 4, 84, 84, 9), jnp.uint8)
    params = enc.init(jax.random.key(0), obs[0])

    def run(p):
        def step(p, x):
            g = jax.grad(lambda q: jnp.sum(enc.apply(q, x) ** 2))(p)
            return jax.tree.map(lambda a, b: a - b, p, g), None
        return jax.lax.scan(step, p, obs)[0]

    hlo = jax.jit(run).lower(params).compile().as_text()
    return set(re.findall(r"dim_labels=([\w>-]+)", hlo))


@pytest.mark.skipif(jax.default_backend() != "cpu", reason="the CPU compiler's behaviour")
def test_cpu_loop_body_keeps_every_convolution_canonical():
    assert _labels_in_loop(conv_general_dilated) == {"b01f_01io->b01f"}
    # what it avoids: autodiff's gradient stays non-canonical inside the loop (if XLA ever
    # canonicalises it there too, fac_jax.conv is no longer needed)
    assert _labels_in_loop(lax.conv_general_dilated) != {"b01f_01io->b01f"}


def test_im2col_batches_vmapped_runs_as_matrix_products_not_grouped_convolutions():
    """The encoder vmapped over runs, each with its own filters: with im2col its value and
    filter gradient are each run's alone, and the compiled program has no convolution (autodiff's
    form under vmap is one grouped convolution, feature_group_count = runs)."""
    runs, images = 3, jax.random.randint(jax.random.key(3), (3, 2, 20, 20, 9), 0, 255,
                                         dtype=jnp.int32).astype(jnp.uint8)
    enc = {f: Encoder(conv=make_conv(f)) for f in ("autodiff", "im2col")}
    params = jax.vmap(lambda k: enc["im2col"].init(k, images[0]))(
        jax.random.split(jax.random.key(4), runs))

    def loss(f):
        return lambda p, x: jnp.sum(enc[f].apply(p, x) ** 2)

    grad_runs = jax.jit(jax.vmap(jax.value_and_grad(loss("im2col"))))
    got = grad_runs(params, images)
    for r in range(runs):
        one = jax.value_and_grad(loss("autodiff"))(jax.tree.map(lambda a: a[r], params),
                                                   images[r])
        for a, b in zip(jax.tree.leaves(one), jax.tree.leaves(jax.tree.map(lambda a: a[r], got))):
            np.testing.assert_allclose(np.asarray(b), np.asarray(a), rtol=1e-4, atol=1e-3)
    hlo = grad_runs.lower(params, images).compile().as_text()
    assert "convolution(" not in hlo and " dot(" in hlo
    grouped = jax.jit(jax.vmap(jax.value_and_grad(loss("autodiff")))).lower(params, images)
    assert "feature_group_count" in grouped.as_text()  # what im2col avoids


def test_agent_networks_batch_vmapped_runs_with_im2col_and_loop_them_otherwise():
    """Networks(vmapped_runs=True) encodes each run as it would alone: once per run
    (`per_run`) for the GPU forms, batched across runs for im2col."""
    from fac_jax.agent import Networks
    from fac_jax.config import AgentConfig

    images = jax.random.randint(jax.random.key(5), (2, 3, 20, 20, 9), 0, 255,
                                dtype=jnp.int32).astype(jnp.uint8)
    nets = {f: Networks(AgentConfig(encoder_conv=f), pixels=True, action_dim=ACTION_SIZE,
                          vmapped_runs=True)
            for f in ("autodiff", "im2col")}
    params = jax.vmap(lambda k: nets["im2col"].encoder.init(k, images[0]))(
        jax.random.split(jax.random.key(6), 2))
    looped = jax.vmap(nets["autodiff"].encode)(params, images)
    batched = jax.vmap(nets["im2col"].encode)(params, images)
    np.testing.assert_allclose(np.asarray(batched), np.asarray(looped), rtol=1e-4, atol=1e-4)
    assert nets["im2col"]._encode == nets["im2col"].encoder.apply  # no per-run loop
    assert nets["autodiff"]._encode != nets["autodiff"].encoder.apply  # per_run's loop
