"""Seeds derived, never computed by arithmetic.

A run draws every component's seed from one generator (`diagrams/build.py: run_seeds`, Drake's
`RandomGenerator(scenario.random_seed)`); a component that needs a stream per event derives it
here from its own seed and the event's key, with numpy's `SeedSequence`: independent streams
for distinct keys, where `seed * 1_000_003 + k` collides for some (seed, k) pairs.
"""

import numpy as np


def derive(seed: int, *key: int) -> int:
    """The 32-bit seed of stream `key` (non-negative integers) of `seed`."""
    return int(np.random.SeedSequence([int(seed), *map(int, key)]).generate_state(1)[0])
