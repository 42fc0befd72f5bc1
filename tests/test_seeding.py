"""One generator per run: `run_seeds` and the derived per-event streams."""

from attn_drake.diagrams.build import run_seeds
from attn_drake.diagrams.scenario import Scenario
from attn_drake.human_config import HumanConfig
from attn_drake.seeding import derive


def test_run_seeds_are_mt19937_draws_in_order_and_appending_a_human_keeps_the_others():
    one = Scenario(random_seed=5, humans=[HumanConfig(name="a")])
    two = Scenario(random_seed=5, humans=[HumanConfig(name="a"), HumanConfig(name="b")])
    # std::mt19937 seeded with 5: 953453411, 236996814, 3739766767, ...
    assert run_seeds(one) == (953453411, [(236996814, 3739766767)])
    planner, humans = run_seeds(two)
    assert (planner, humans[:1]) == run_seeds(one) and len(set(humans[1])) == 2
    assert run_seeds(Scenario(random_seed=6, humans=one.humans)) != run_seeds(one)


def test_derived_seeds_are_fixed_32_bit_and_distinct_where_sums_collide():
    assert derive(3, 1, 0) == derive(3, 1, 0) < 2**32
    # `seed * 1_000_003 + request_id` gave the same stream for (0, 1_000_003) and (1, 0)
    assert derive(0, 1_000_003, 0) != derive(1, 0, 0)
    assert len({derive(s, k) for s in range(20) for k in range(50)}) == 1000
