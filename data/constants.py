"""Physical constants shared across hcdamp (SI units), defined once.

The lowest layer: it imports nothing of hcdamp, so every package (``ema``, ``expansion``,
``dem``, ``validation``) can use it without an import circle.
"""

#: Standard gravity, m/s^2 (CGPM 1901, exact): the "g" of accelerations written in g.
G = 9.80665

#: One inch, m (exact by definition).
INCH = 0.0254

#: One pound-force, N (exact by definition: 0.45359237 kg x standard gravity).
LBF = 4.4482216152605

__all__ = ["G", "INCH", "LBF"]
