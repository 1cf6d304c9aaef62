"""The load a wheel carries: constant, or a test rig's that falls with the wheel's sinkage."""

from __future__ import annotations

import numpy as np


def rig_load_law(h, W0, k):
    r"""The load of a passively loaded test wheel that falls with its sinkage:

    .. math:: W = \max(W_0 - k\,h,\ 10^{-6} W_0)

    h the rim sinkage [m], W0 the load at zero sinkage [N], k the weight the rig takes up per
    metre of sinkage [N/m] (a counterweight, spring or cable), floored at 10⁻⁶ W0 so that the
    wheel always carries some load. Empirical: in the CMU testbed the measured Fz falls by
    0.14 N per mm of sinkage over the conditions, while from trial to trial it scatters by 1.1 N
    without moving the sinkage (deriv.; the cause ``rig_load`` of the diagnosis). The kernel
    solves the sinkage under it directly (``KernelParams.k_load``)."""
    return np.maximum(W0 - k * np.asarray(h), 1e-6 * W0)
