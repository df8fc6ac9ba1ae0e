"""Numerical hygiene of trained weights.

Adam with weight decay leaves many weights at magnitudes like 1e-38..1e-41: float32
*denormals*, or values whose products with activations are denormal. x86 cores compute with
denormals many times slower (the shipped scorer's 64->128 layer took 42 ms instead of 3 ms on
38k points), and the threads of BLAS do not inherit ``torch.set_flush_denormal``. Such
weights are far below float32's resolution of any sum they join, so setting them to 0 leaves
every output the same (the tests compare).
"""

from __future__ import annotations

#: weights of smaller magnitude are set to 0 (a product with an activation of any
#: plausible size stays below 1e-7 of an O(1) sum, float32's resolution)
TINY_WEIGHT = 1e-20


def flush_tiny_weights(module, below: float = TINY_WEIGHT) -> int:
    """Sets the floating-point parameters of a torch module whose magnitude is below
    ``below`` (but not 0) to 0, in place; returns how many were changed."""
    changed = 0
    for p in module.parameters():
        if not p.is_floating_point():
            continue
        tiny = (p.detach().abs() < below) & (p.detach() != 0)
        n = int(tiny.sum())
        if n:
            p.data[tiny] = 0.0
            changed += n
    return changed
