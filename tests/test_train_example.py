"""examples/train_evader.py end to end on a few thousand PPO steps (the ``train`` extra).

Skipped with a reason when stable-baselines3 or torch is not installed, a failure when
``CI`` is set (``.ci/run`` installs the extra), as for the system programs."""

from __future__ import annotations

import importlib.util
import json
from pathlib import Path

import pytest
from _programs import require_module

ROOT = Path(__file__).resolve().parents[1]


def _example():
    spec = importlib.util.spec_from_file_location("train_evader", ROOT / "examples" / "train_evader.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


@pytest.mark.parametrize("extra, backend", [([], "BatchBackend"), (["--safe-actions", "--backend", "games"], "GameBatch")])
def test_train_evader_smoke(tmp_path, extra, backend):
    pytest.importorskip("gymnasium")
    require_module("torch", "the training example runs PPO on torch")
    require_module("stable_baselines3", "the training example runs Stable-Baselines3's PPO")
    plot, out = tmp_path / "curve.png", tmp_path / "curve.json"
    args = ["--timesteps", "3072", "--num-envs", "4", "--n-steps", "128", "--eval-seeds", "2",
            "--strategies", "oa-ecbvc", "greedy", *extra, "--plot", str(plot), "--json", str(out)]  # fmt: skip
    result = _example().main(args)
    assert result["timesteps"] >= 3072
    assert plot.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    saved = json.loads(out.read_text(encoding="utf-8"))
    assert saved["command"].endswith("--json " + str(out))
    assert saved["backend"] == backend  # safe actions run on the compiled batch ("auto")
    # One curve point per PPO rollout of 4 × 128 env-steps, each a fraction of episodes.
    assert [r["env_steps"] for r in saved["curve"]] == [512 * (i + 1) for i in range(len(saved["curve"]))]
    assert len(saved["curve"]) == result["timesteps"] // 512
    for row in saved["curve"]:
        if row["episodes"]:
            assert 0.0 <= row["escape_rate"] <= 1.0 and row["escape_rate"] + row["capture_rate"] <= 1.0
    assert set(saved["evaluation"]) == {"oa-ecbvc", "greedy"}
    for by_evader in saved["evaluation"].values():
        assert set(by_evader) == {"trained", "voronoi-centroid", "gap-seeking"}
        for s in by_evader.values():
            assert s["episodes"] == 2
            assert s["escaped"] + s["captured"] + s["timeout"] == pytest.approx(1.0)


@pytest.mark.parametrize("ci", ["", "true"])
def test_a_missing_module_skips_or_fails_in_ci(monkeypatch, ci):
    monkeypatch.setenv("CI", ci)
    expected = pytest.fail.Exception if ci else pytest.skip.Exception
    with pytest.raises(expected, match="needs encircle_absent_module: pip install it — why"):
        require_module("encircle_absent_module", "why")


def test_the_saved_model_is_the_policy_evader_of_the_evaluation(tmp_path):
    """--safe-actions --model: the saved policy, as the ``policy`` evader through
    ``simulate``, ends each held-out episode as the example's own evaluation did."""
    pytest.importorskip("gymnasium")
    require_module("torch", "the training example runs PPO on torch")
    require_module("stable_baselines3", "the training example runs Stable-Baselines3's PPO")
    import encircle

    model = tmp_path / "models" / "evader.zip"
    args = ["--timesteps", "1024", "--num-envs", "4", "--n-steps", "128", "--eval-seeds", "3", "--max-time", "10",
            "--strategies", "greedy", "--safe-actions", "--model", str(model),
            "--plot", str(tmp_path / "curve.png")]  # fmt: skip
    result = _example().main(args)
    meta = json.loads(model.with_suffix(".json").read_text(encoding="utf-8"))
    assert meta["env"] == {"normalize": True, "obstacle_slots": 4, "safe_actions": True, "max_time": 10.0}
    assert meta["training"]["timesteps"] == result["timesteps"]
    outcomes, times = [], []
    for seed in range(100_000, 100_003):
        r = encircle.simulate(
            encircle.load_scenario("open", seed=seed), "greedy", "policy",
            evader_params={"path": str(model)}, seed=seed, max_time=10.0,
        )  # fmt: skip
        outcomes.append(r.metrics.outcome)
        times.append(r.metrics.steps * r.trajectory.scenario.dt)
    trained = result["evaluation"]["greedy"]["trained"]
    assert trained["captured"] == outcomes.count("captured") / 3
    assert trained["escaped"] == outcomes.count("escaped") / 3
    assert trained["mean_time_s"] == pytest.approx(sum(times) / 3, abs=1e-12)
