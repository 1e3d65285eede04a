"""Flow parameters: the 1D affine optical flow U(x) = u0 + u1·x of the paper's eq. (6).

The Green's operator of eq. (9) has a bounded, oscillatory solution only for
2 − 2√2 < u1 < 2 (docs/operator.md, section 1); :class:`Flow1D` refuses anything else at
construction, so every operator downstream can assume a valid flow.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

#: Lower bound of u1: below it the characteristic roots of eq. (9) in log-distance are real.
U1_MIN = 2.0 - 2.0 * math.sqrt(2.0)
#: Upper bound of u1: at and above it the kernel no longer decays downstream (α ≥ 0).
U1_MAX = 2.0
U1_RANGE_TEXT = "(2 - 2*sqrt(2), 2) = (-0.8284, 2)"


@dataclass(frozen=True, slots=True)
class Flow1D:
    """An affine 1D flow U(x) = u0 + u1·x (eq. 6), immutable.

    Parameters
    ----------
    u0 : float
        Flow at x = 0, in pixels per frame.
    u1 : float, optional
        Flow gradient dU/dx. Must lie in (2 − 2√2, 2); 0 gives uniform flow (eq. 4).

    Raises
    ------
    ValueError
        If a parameter is not a finite real number or u1 is outside its range.

    Examples
    --------
    >>> from motionfx import Flow1D
    >>> Flow1D(2.0)                      # uniform flow: every sample moves 2 to the right
    Flow1D(u0=2.0, u1=0.0)
    >>> zoom = Flow1D.from_fixed_point(-4, 64)   # the paper's Fig. 8 case
    >>> zoom.u1, zoom.fixed_point
    (0.0625, 64.0)
    >>> zoom(0.0), zoom(64.0)            # U(x) = u0 + u1*x
    (-4.0, 0.0)
    >>> Flow1D(1.0, 3.0)
    Traceback (most recent call last):
        ...
    ValueError: u1 = 3 is outside (2 - 2*sqrt(2), 2) = (-0.8284, 2): ...
    """

    u0: float
    u1: float = 0.0

    def __post_init__(self) -> None:
        for name in ("u0", "u1"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, (int, float)):
                try:
                    value = float(value)
                except (TypeError, ValueError):
                    raise ValueError(f"{name} must be a real number, got {value!r}") from None
            value = float(value)
            if not math.isfinite(value):
                raise ValueError(f"{name} must be finite, got {value}")
            object.__setattr__(self, name, value)
        # The second test catches u1 within an ulp of U1_MIN, where 1 + u1 − u1²/4 (β² u1²)
        # rounds to ≤ 0 although u1 > U1_MIN as floats.
        if not (U1_MIN < self.u1 < U1_MAX and 1.0 + self.u1 - 0.25 * self.u1 * self.u1 > 0.0):
            raise ValueError(
                f"u1 = {self.u1:g} is outside {U1_RANGE_TEXT}: the Green's filter of eq. (9) "
                "has no bounded oscillatory solution there"
            )

    @classmethod
    def from_fixed_point(cls, u0: float, fixed_point: float) -> Flow1D:
        """Build the flow from u0 and its fixed point x_U = −u0/u1, i.e. u1 = −u0/x_U.

        Raises
        ------
        ValueError
            If u0 is 0 (no flow has a fixed point to place), x_U is 0 (u1 would be infinite),
            or the implied u1 is outside (2 − 2√2, 2).
        """
        u0 = float(u0)
        fixed_point = float(fixed_point)
        if not (math.isfinite(u0) and math.isfinite(fixed_point)):
            raise ValueError(f"u0 and the fixed point must be finite, got {u0}, {fixed_point}")
        if u0 == 0.0:
            raise ValueError("a fixed point needs u0 != 0 (u0 = 0 with u1 = 0 is no motion)")
        if fixed_point == 0.0:
            raise ValueError("the fixed point cannot be 0 with u0 != 0 (u1 = -u0/x_U is infinite)")
        return cls(u0, -u0 / fixed_point)

    @property
    def fixed_point(self) -> float | None:
        """x_U = −u0/u1, where U vanishes; None for uniform flow (u1 = 0)."""
        if self.u1 == 0.0:
            return None
        return -self.u0 / self.u1

    @property
    def is_identity(self) -> bool:
        """True when U ≡ 0: every operator returns its input."""
        return self.u0 == 0.0 and self.u1 == 0.0

    def __call__(self, x):
        """U(x) = u0 + u1·x."""
        return self.u0 + self.u1 * x

    def reversed(self, n: int) -> Flow1D:
        """The same motion seen on the reversed axis x' = n − 1 − x (U' = −U(n − 1 − x')).

        Used to express the paper's y-up flow on image rows, and for the mirror-symmetry test.
        """
        return Flow1D(-self.u0 - self.u1 * (n - 1), self.u1)
