"""The encoder's convolution, with a gradient that XLA's CPU backend runs fast inside loops.

XLA's CPU compiler rewrites a convolution's gradient (the filter gradient, whose batch and
feature dimensions are swapped, and the input gradient, whose kernel is flipped) into the
canonical NHWC x HWIO form that its fast convolution kernels take, but not inside a loop body
(`lax.scan`, `fori_loop`), where training runs: there those convolutions fall back to a slow
generic kernel. `conv_general_dilated` here writes the gradient as canonical forward
convolutions with explicit transposes on the CPU, and leaves it to autodiff on other
platforms (`lax.platform_dependent`), where cuDNN takes every form; its forward pass is
`lax.conv_general_dilated`. `make_conv(gpu=...)` picks other GPU forms of the strided first
layer (`GPU_FORMS`; the CPU path stays as it is), or `make_conv("im2col")` every convolution
as one matrix product of its input's patches with the filters, on every platform: under `vmap`
over runs, each with its own filters, that is one batched matrix product across the runs
(where a convolution becomes a grouped one, `feature_group_count` = runs, a slow path on
CUDA and the CPU). Measured: `experiments/conv_bench.py`.
"""

from __future__ import annotations

import functools

import jax
import jax.numpy as jnp
from jax import lax

from priors.learned import blocks

_NHWC = ("NHWC", "HWIO", "NHWC")


def _forward(x, w, strides):
    return lax.conv_general_dilated(x, w, strides, "VALID", dimension_numbers=_NHWC)


def _grads_autodiff(strides, x, w, g, forward=_forward):
    return jax.vjp(lambda x, w: forward(x, w, strides), x, w)[1](g)


def _grads_canonical(strides, x, w, g):
    """(dx, dw) of a VALID NHWC x HWIO convolution as forward convolutions in that form."""
    (kh, kw), (sh, sw) = w.shape[:2], strides
    (h, wd), (ho, wo) = x.shape[1:3], g.shape[1:3]
    # dw[i, j, c, o] = sum_{n,y,x} x[n, s*y + i, s*x + j, c] g[n, y, x, o]: channels of x as
    # the batch, its batch as the features, g as a kernel dilated by the stride
    dw = lax.conv_general_dilated(
        jnp.transpose(x, (3, 1, 2, 0)), jnp.transpose(g, (1, 2, 0, 3)), (1, 1),
        [(0, kh - h + sh * (ho - 1)), (0, kw - wd + sw * (wo - 1))],
        rhs_dilation=(sh, sw), dimension_numbers=_NHWC)
    dw = jnp.transpose(dw, (1, 2, 0, 3))
    if strides != (1, 1):  # only the first layer strides, and its input (pixels) needs none
        return _grads_autodiff(strides, x, w, g)[0], dw
    # dx: g fully padded, against the kernel flipped in space with in/out channels swapped
    dx = lax.conv_general_dilated(g, jnp.transpose(w[::-1, ::-1], (0, 1, 3, 2)), (1, 1),
                                  [(kh - 1, kh - 1), (kw - 1, kw - 1)], dimension_numbers=_NHWC)
    return dx, dw


def _space_to_depth(x, w, strides):
    """A 3x3 stride-2 VALID convolution as a 2x2 stride-1 one on 2x2 blocks of pixels (4x the
    channels) with the kernel zero-padded to 4x4: the same sums, a form cuDNN runs with its
    stride-1 kernels. Other shapes go to `_forward`."""
    (kh, kw), (h, wd, c) = w.shape[:2], x.shape[1:]
    if strides != (2, 2) or (kh, kw) != (3, 3):
        return _forward(x, w, strides)
    ho, wo = (h - kh) // 2 + 1, (wd - kw) // 2 + 1
    he, we = 2 * ho + 2, 2 * wo + 2  # the last row / column read only zero taps
    x = jnp.pad(x[:, :he, :we], ((0, 0), (0, he - min(h, he)), (0, we - min(wd, we)), (0, 0)))
    ws = jnp.pad(w, ((0, 1), (0, 1), (0, 0), (0, 0))).reshape(2, 2, 2, 2, c, -1)
    return _forward(blocks(x, 2), ws.transpose(0, 2, 1, 3, 4, 5).reshape(2, 2, 4 * c, -1), (1, 1))


def _grads_patches(strides, x, w, g):
    """(dx, dw) of a strided VALID convolution, dw as one matrix product of the input's
    patches (kh*kw strided slices) with g: cuDNN's filter gradient of the 9-channel stride-2
    first layer ran at a few % of the memory bound (docs/performance.md). dx is autodiff's
    (the encoder's input needs none, and XLA drops it)."""
    if strides == (1, 1):
        return _grads_autodiff(strides, x, w, g)
    (kh, kw), (sh, sw), (ho, wo) = w.shape[:2], strides, g.shape[1:3]
    patches = jnp.stack([x[:, i:i + sh * (ho - 1) + 1:sh, j:j + sw * (wo - 1) + 1:sw]
                         for i in range(kh) for j in range(kw)], axis=3)
    dw = jnp.einsum("nyxkc,nyxo->kco", patches, g.astype(patches.dtype),
                    preferred_element_type=jnp.float32)
    dx = _grads_autodiff(strides, x, w, g)[0]
    return dx, dw.reshape(w.shape).astype(w.dtype)


def _im2col(x, w, strides):
    """A VALID NHWC x HWIO convolution as patches [N, Ho, Wo, kh*kw*C] (strided slices, in
    the kernel's (i, j, c) order) times the filters [kh*kw*C, O]; autodiff's gradient is two
    more matrix products and the slices' transpose."""
    (kh, kw), (sh, sw) = w.shape[:2], strides
    ho, wo = (x.shape[1] - kh) // sh + 1, (x.shape[2] - kw) // sw + 1
    patches = jnp.concatenate([x[:, i:i + sh * (ho - 1) + 1:sh, j:j + sw * (wo - 1) + 1:sw]
                               for i in range(kh) for j in range(kw)], axis=-1)
    return jnp.einsum("nyxk,ko->nyxo", patches, w.reshape(-1, w.shape[-1]))


# how a convolution runs off the CPU: (forward, gradient), chosen by `make_conv(gpu=...)`
GPU_FORMS = {"autodiff": (_forward, _grads_autodiff),
             "s2d": (_space_to_depth,
                     functools.partial(_grads_autodiff, forward=_space_to_depth)),
             "patches": (_forward, _grads_patches)}


def _conv_of(form: str):
    fwd, grads = GPU_FORMS[form]

    def primal(x, w, strides):
        return lax.platform_dependent(x, w, cpu=lambda x, w: _forward(x, w, strides),
                                      default=lambda x, w: fwd(x, w, strides))

    @functools.partial(jax.custom_vjp, nondiff_argnums=(2,))
    def conv(x, w, strides):
        return primal(x, w, strides)

    def conv_fwd(x, w, strides):
        return primal(x, w, strides), (x, w)

    def conv_bwd(strides, res, g):
        x, w = res
        return lax.platform_dependent(
            x, w, g, cpu=functools.partial(_grads_canonical, strides),
            default=functools.partial(grads, strides))

    conv.defvjp(conv_fwd, conv_bwd)
    return conv


def _is_nhwc_valid(padding, lhs_dilation, rhs_dilation, dimension_numbers, groups) -> bool:
    plain = lambda d: d is None or all(v == 1 for v in d)  # noqa: E731
    if groups != 1 or not (plain(lhs_dilation) and plain(rhs_dilation)):
        return False
    if not (padding == "VALID" or (not isinstance(padding, str)
                                   and all(tuple(p) == (0, 0) for p in padding))):
        return False
    dn = dimension_numbers
    if isinstance(dn, tuple) and all(isinstance(s, str) for s in dn):
        return dn == _NHWC
    # flax passes lax.ConvDimensionNumbers: NHWC is (0, 3, 1, 2), HWIO (3, 2, 0, 1)
    return (isinstance(dn, lax.ConvDimensionNumbers) and dn.lhs_spec == (0, 3, 1, 2)
            and dn.rhs_spec == (3, 2, 0, 1) and dn.out_spec == (0, 3, 1, 2))


# forms beyond GPU_FORMS, the same on every platform
EVERYWHERE = {"im2col": _im2col}


def make_conv(gpu: str = "autodiff"):
    """-> a `lax.conv_general_dilated` (for `nn.Conv(conv_general_dilated=...)`) whose VALID,
    undilated NHWC x HWIO convolutions of 4-d arrays take the CPU-friendly gradient on the CPU
    and the `GPU_FORMS[gpu]` forward and gradient elsewhere, or `EVERYWHERE[gpu]` (autodiff's
    gradient) on every platform; other convolutions are lax's."""
    if gpu not in GPU_FORMS and gpu not in EVERYWHERE:
        raise ValueError(f"gpu must be one of {sorted(GPU_FORMS) + sorted(EVERYWHERE)}, "
                         f"got {gpu!r}")
    conv = EVERYWHERE[gpu] if gpu in EVERYWHERE else _conv_of(gpu)

    def conv_general_dilated(lhs, rhs, window_strides, padding, lhs_dilation=None,
                             rhs_dilation=None, dimension_numbers=None, feature_group_count=1,
                             precision=None, **kw):
        if (lhs.ndim == 4 and precision is None and not kw
                and _is_nhwc_valid(padding, lhs_dilation, rhs_dilation, dimension_numbers,
                                   feature_group_count)):
            return conv(lhs, rhs, tuple(window_strides))
        return lax.conv_general_dilated(
            lhs, rhs, window_strides, padding, lhs_dilation=lhs_dilation,
            rhs_dilation=rhs_dilation, dimension_numbers=dimension_numbers,
            feature_group_count=feature_group_count, precision=precision, **kw)

    return conv_general_dilated


conv_general_dilated = make_conv()
