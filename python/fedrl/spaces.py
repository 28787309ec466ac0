"""The two action and observation spaces fedrl's environments need, after Gymnasium's (an
environment may use Gymnasium's own spaces instead: fedrl reads only n, shape, low and high)."""

import numpy as np


class Discrete:
    """n values, 0 to n - 1."""

    def __init__(self, n):
        if int(n) < 1:
            raise ValueError("Discrete(n) needs n >= 1")
        self.n = int(n)
        self.shape = ()

    def sample(self, rng=None):
        return int((rng or np.random.default_rng()).integers(self.n))

    def __repr__(self):
        return f"Discrete({self.n})"


class Box:
    """Real vectors of `shape` between low and high (scalars or arrays of that shape)."""

    def __init__(self, low, high, shape=None, dtype=np.float32):
        if shape is None:
            shape = np.shape(low)
        self.shape = tuple(int(s) for s in shape)
        self.dtype = dtype
        self.low = np.broadcast_to(np.asarray(low, dtype=np.float64), self.shape).copy()
        self.high = np.broadcast_to(np.asarray(high, dtype=np.float64), self.shape).copy()

    def __repr__(self):
        return f"Box(shape={self.shape})"
