"""Tiny files cannot ask for unbounded work: alias bombs, deep nesting, huge seed counts
and grid products are one-line errors before any work (and fast)."""

import pytest

from encircle.errors import InputError
from encircle.experiments.spec import MAX_TRIALS, load_experiment
from encircle.world.loader import MAX_DEPTH, MAX_VALUES, read_mapping


def _bomb(levels: int = 9) -> str:
    """``levels`` anchors, each a list of nine aliases of the one before: 9**levels values."""
    lines = ['l0: &l0 ["x", "x", "x", "x", "x", "x", "x", "x", "x"]']
    lines += [f"l{i}: &l{i} [{', '.join([f'*l{i - 1}'] * 9)}]" for i in range(1, levels)]
    return "\n".join(lines) + "\nname: bomb\n"


def test_an_alias_bomb_is_refused_by_its_expanded_size(tmp_path):
    path = tmp_path / "bomb.yaml"
    path.write_text(_bomb())
    assert len(path.read_bytes()) < 2000  # a kilobyte asking for 9**9 ≈ 3.9e8 values
    with pytest.raises(InputError, match=f"more than {MAX_VALUES:,} values"):
        read_mapping(path)
    small = tmp_path / "small.yaml"  # aliases themselves are fine: merge keys use them
    small.write_text(_bomb(levels=3))
    assert len(read_mapping(small)["l2"]) == 9


@pytest.mark.parametrize("suffix", [".yaml", ".json"])
def test_deep_nesting_is_refused(tmp_path, suffix):
    for depth in (MAX_DEPTH + 1, 100_000):
        path = tmp_path / f"deep{depth}{suffix}"
        body = "[" * depth + "]" * depth
        path.write_text(f'{{"a": {body}}}' if suffix == ".json" else f"a: {body}\n")
        with pytest.raises(InputError, match="nested more than"):
            read_mapping(path)


def test_seed_counts_and_grid_products_are_bounded(tmp_path):
    seeds = tmp_path / "seeds.yaml"
    seeds.write_text("name: x\nscenarios: open\nseeds: 1000000000\n")
    with pytest.raises(InputError, match=f"a count of seeds must be at most {MAX_TRIALS:,}"):
        load_experiment(seeds)
    grid = tmp_path / "grid.yaml"  # every axis under the range cap, the product 1e13
    grid.write_text(
        "name: x\nscenarios:\n  fig5:\n    obstacles: {from: 0, to: 999}\n    pursuers: {from: 1, to: 1000}\n"
        "pursuers:\n  oa-ecbvc:\n    shrink_gain: {from: 1, to: 1000}\n    min_box_half: {from: 1, to: 1000}\n"
        "seeds: 10\n"
    )
    with pytest.raises(InputError, match=f"asks for 10,000,000,000,000 trials.*at most {MAX_TRIALS:,}"):
        load_experiment(grid)
