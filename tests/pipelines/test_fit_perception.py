"""objnav-fit perception on tiny real cases: the fit moves towards its target, and is
reproducible and resumable."""

from __future__ import annotations

import json

import pytest

from objnav_env.evaluation.paper import paper_key
from objnav_env.perception.standin import StandinConfig, search_space
from objnav_env.pipelines import fit_perception as fp

TINY = fp.FitBudget(
    trials=4,
    startup=2,
    select_episodes=2,
    score_episodes=3,
    calibration_episodes=1,
    candidates=2,
    max_steps=150,
)
#: The model whose own table is the target, and a start far from it.
TRUE = StandinConfig(confusion=0.45, false_positive_blobs=2.0, overconfidence=4.0)
START = StandinConfig(confusion=0.0, false_positive_blobs=0.0, systematic=0.0, region_errors=0.0)


@pytest.fixture(scope="module")
def tiny_target() -> fp.Target:
    select, score, calibration = fp.episode_sets(TINY, 1200)
    calib = fp.calibration_of(TRUE, fp.collect_frames(calibration, TINY.max_steps))
    table = fp.measure_table(
        StandinConfig(**{**TRUE.to_dict(), "temperature": calib["temperature"]}),
        select,
        score,
        TINY.candidates,
        TINY.max_steps,
    )
    return fp.Target(
        "emsanet",
        {paper_key(row): {"SR": row["SR"], "FPR": row["FPR"]} for row in table},
        {"ece_before": 100 * calib["ece_before"], "ece_after": 100 * calib["ece_after"]},
    )


def test_a_tiny_fit_lands_nearer_its_target_than_its_start(tiny_target):
    record = fp.fit("emsanet", TINY, seed=0, progress=False, start=START, target=tiny_target)
    history = {entry["trial"]: entry["objective"] for entry in record["history"]}
    assert len(history) == TINY.trials
    assert record["objective"] < history[0]  # trial 0 is the start
    assert record["objective"] == min(history.values())
    assert set(search_space()) <= set(record["params"])
    assert {row["method"] for row in record["rows"]} == {spec.key for spec in fp.FIT_ROWS}


def test_the_objective_is_zero_on_the_target_itself_apart_from_calibration(tiny_target):
    rows = [
        {
            "method": spec.key,
            "calibrated": spec.calibrated,
            "uncertainty_found": bool(spec.uncertainty_found),
            **tiny_target.rows[fp._key(spec)],
        }
        for spec in fp.FIT_ROWS
    ]
    calibration = {
        "temperature": 3.0,
        "ece_before": tiny_target.calibration["ece_before"] / 100,
        "ece_after": tiny_target.calibration["ece_after"] / 100,
    }
    value, parts = fp.objective(rows, calibration, tiny_target)
    assert parts["sr"] == parts["fpr"] == parts["calibration"] == 0
    assert value == pytest.approx(parts["rank"])  # tied SRs can keep tau below 1


def test_the_paper_targets_have_every_fit_row():
    for network in ("emsanet", "segformer"):
        target = fp.Target.from_paper(network)
        assert set(target.rows) == {fp._key(spec) for spec in fp.FIT_ROWS}
    with pytest.raises(ValueError, match="unknown network"):
        fp.Target.from_paper("resnet")


def test_episode_sets_are_disjoint_training_episodes():
    select, score, calibration = fp.episode_sets(fp.FitBudget(), 1200)
    assert not set(select) & set(score) and not set(calibration) & set(select + score)
    with pytest.raises(ValueError, match="training episodes"):
        fp.episode_sets(fp.FitBudget(select_episodes=1000, score_episodes=300), 1200)


def test_threshold_candidates_are_the_defaults_then_seeded_draws_in_range():
    spec = next(spec for spec in fp.FIT_ROWS if spec.method == "hits_views")
    sets = fp.threshold_candidates(spec, 4, seed=0)
    assert sets[0] == {} and len(sets) == 4
    assert sets == fp.threshold_candidates(spec, 4, seed=0)
    space = fp.method_search_space(spec)
    for draw in sets[1:]:
        for name, (_, low, high) in space.items():
            assert low <= draw[name] <= high


@pytest.mark.parametrize("bad", [{"trials": 0}, {"candidates": 0}, {"max_steps": 5}])
def test_a_bad_budget_is_refused(bad):
    with pytest.raises(ValueError, match=next(iter(bad))):
        fp.FitBudget(**bad)


@pytest.mark.slow
def test_the_same_seed_and_budget_give_the_same_fit_and_a_resumed_fit_goes_on(
    tiny_target, tmp_path
):
    budget = fp.FitBudget(**{**TINY.__dict__, "trials": 4, "startup": 2})
    whole = fp.fit("emsanet", budget, seed=1, progress=False, start=START, target=tiny_target)
    again = fp.fit("emsanet", budget, seed=1, progress=False, start=START, target=tiny_target)
    assert whole["params"] == again["params"]
    storage = f"sqlite:///{tmp_path / 'fit.db'}"
    part = fp.FitBudget(**{**budget.__dict__, "trials": 2})
    fp.fit(
        "emsanet", part, seed=1, storage=storage, progress=False, start=START, target=tiny_target
    )
    resumed = fp.fit(
        "emsanet",
        fp.FitBudget(**{**part.__dict__, "trials": 4}),
        seed=1,
        storage=storage,
        progress=False,
        start=START,
        target=tiny_target,
    )
    assert json.dumps(resumed["history"]) == json.dumps(whole["history"])


@pytest.mark.slow  # four tiny fit trials (~20 s; the CPU budget)
def test_a_warm_start_is_tried_next_in_a_study_that_has_trials(tiny_target, tmp_path):
    storage = f"sqlite:///{tmp_path / 'fit.db'}"
    one = fp.FitBudget(**{**TINY.__dict__, "trials": 1, "startup": 1})
    fp.fit("emsanet", one, storage=storage, progress=False, start=START, target=tiny_target)
    two = fp.FitBudget(**{**one.__dict__, "trials": 2})
    fp.fit("emsanet", two, storage=storage, progress=False, start=TRUE, target=tiny_target)
    import optuna

    (summary,) = optuna.get_all_study_summaries(storage)
    study = optuna.load_study(study_name=summary.study_name, storage=storage)
    assert study.trials[1].params == {name: getattr(TRUE, name) for name in search_space()}
    again = fp.fit("emsanet", two, storage=storage, progress=False, start=TRUE, target=tiny_target)
    assert len(again["history"]) == 2  # tried already: not enqueued twice
