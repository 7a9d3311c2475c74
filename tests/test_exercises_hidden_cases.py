"""Hidden cases never repeat a public one, whatever the course secret.

A part draws its hidden cases from a seed made with the course secret, which a fresh clone makes
at random; the shipped self-check data holds the public cases with their expected answers. An
angle rounded to 4 decimals can be drawn as a public case and a hidden one (about 1 in 4,000
students), which would hand that student a hidden answer and made
``test_every_part_has_public_cases_that_are_not_hidden_ones`` fail for some secrets.
"""

import json

from coursecheck import public, scoring
from coursecheck.generators import portable
from coursecheck.parts import PARTS
from coursecheck.seeding import rng_for

PART = "ps3_rotation_z"


def _first_draw(part_id: str, seed: int) -> list:
    """The cases a plain draw would give (what cases_for gave before it redrew)."""
    drawn = PARTS[part_id].make_cases(rng_for(seed))
    return portable(json.loads(json.dumps(drawn, allow_nan=False)))


def test_a_seed_whose_first_draw_holds_a_public_case_is_drawn_again():
    shown = public.public_cases(PART)
    seed = next(s for s in range(100_000) if any(c in shown for c in _first_draw(PART, s)))
    cases = scoring.cases_for(PART, seed)
    assert not any(case in shown for case in cases)
    assert cases == scoring.cases_for(PART, seed)  # still one set of cases per seed
    assert len(cases) == len(_first_draw(PART, seed))


def test_a_seed_without_a_collision_keeps_its_cases():
    shown = public.public_cases(PART)
    seed = next(s for s in range(1_000) if not any(c in shown for c in _first_draw(PART, s)))
    assert scoring.cases_for(PART, seed) == _first_draw(PART, seed)
