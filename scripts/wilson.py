"""The 95 % Wilson score interval of a success rate, for the scripts' tables."""
import math


def wilson(k, n, z=1.96):
    """Returns (rate, low, high) in percent for k successes in n runs."""
    p = k / n
    centre = (p + z * z / (2 * n)) / (1 + z * z / n)
    half = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / (1 + z * z / n)
    return 100 * p, 100 * (centre - half), 100 * (centre + half)
