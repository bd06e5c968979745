"""The encoder's convolution, with a gradient that XLA's CPU backend runs fast inside loops.

XLA's CPU compiler rewrites a convolution's gradient (the filter gradient, whose batch and
feature dimensions are swapped, and the input gradient, whose kernel is flipped) into the
canonical NHWC x HWIO form that its fast convolution kernels take, but not inside a loop body
(`lax.scan`, `fori_loop`), where training runs: there those convolutions fall back to a slow
generic kernel. `conv_general_dilated` here writes the gradient as canonical forward
convolutions with explicit transposes on the CPU, and leaves it to autodiff on other
platforms (`lax.platform_dependent`), where cuDNN takes every form. The forward pass is
`lax.conv_general_dilated` everywhere. Measured: `experiments/cpu_conv_bench.py`.
"""

from __future__ import annotations

import functools

import jax
import jax.numpy as jnp
from jax import lax

_NHWC = ("NHWC", "HWIO", "NHWC")


def _forward(x, w, strides):
    return lax.conv_general_dilated(x, w, strides, "VALID", dimension_numbers=_NHWC)


def _grads_autodiff(strides, x, w, g):
    return jax.vjp(lambda x, w: _forward(x, w, strides), x, w)[1](g)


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


@functools.partial(jax.custom_vjp, nondiff_argnums=(2,))
def _conv(x, w, strides):
    return _forward(x, w, strides)


def _conv_fwd(x, w, strides):
    return _forward(x, w, strides), (x, w)


def _conv_bwd(strides, res, g):
    x, w = res
    return lax.platform_dependent(
        x, w, g, cpu=functools.partial(_grads_canonical, strides),
        default=functools.partial(_grads_autodiff, strides))


_conv.defvjp(_conv_fwd, _conv_bwd)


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


def conv_general_dilated(lhs, rhs, window_strides, padding, lhs_dilation=None,
                         rhs_dilation=None, dimension_numbers=None, feature_group_count=1,
                         precision=None, **kw):
    """`lax.conv_general_dilated` (for `nn.Conv(conv_general_dilated=...)`); a VALID,
    undilated NHWC x HWIO convolution of 4-d arrays gets the CPU-friendly gradient."""
    if (lhs.ndim == 4 and precision is None and not kw
            and _is_nhwc_valid(padding, lhs_dilation, rhs_dilation, dimension_numbers,
                               feature_group_count)):
        return _conv(lhs, rhs, tuple(window_strides))
    return lax.conv_general_dilated(lhs, rhs, window_strides, padding, lhs_dilation=lhs_dilation,
                                    rhs_dilation=rhs_dilation,
                                    dimension_numbers=dimension_numbers,
                                    feature_group_count=feature_group_count, precision=precision,
                                    **kw)
