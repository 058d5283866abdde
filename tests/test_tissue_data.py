"""The cited tissue and gait-event data files: models/tendons.toml, the `anatomical` set of models/limits.toml and
models/stance_events.toml.  Every entry is cited and physical, the loaders return the files' values (re-derived here
from the cited entries, independently of the loaders), and a bad file fails with an InputError naming the file and
the field.  Fast: TOML and one model build."""

from __future__ import annotations

import math
import shutil
import tomllib
from pathlib import Path

import numpy as np
import pytest

from drake_runner.errors import InputError
from drake_runner.gait.stance_events import load_stance_events, stance_event_fraction
from drake_runner.literature import pooled_mean
from drake_runner.model.human import build_human
from drake_runner.model.tendons import load_tendons, tendon_stiffness_Nm_per_rad

MODELS = Path(__file__).resolve().parents[1] / "models"
ANATOMICAL_QS = [f"Q{n}" for n in range(36, 50)]


def _toml(name: str) -> dict:
    return tomllib.loads((MODELS / name).read_text())


def _corrupt(tmp_path: Path, name: str, old: str, new: str) -> Path:
    text = (MODELS / name).read_text()
    assert old in text, f"test fixture: {old!r} not in {name}"
    path = tmp_path / name
    path.write_text(text.replace(old, new, 1))
    return path


def _weighted(entries: list[dict], key: str) -> float:
    """n-weighted mean of the pooled entries (unweighted if one lacks n), computed here without the library."""
    chosen = [e for e in entries if e["pooled"]]
    weights = [e.get("n") for e in chosen]
    weights = [1.0] * len(chosen) if None in weights else weights
    return sum(w * e[key] for w, e in zip(weights, chosen)) / sum(weights)


# ------------------------------------------------------------------------------------------------------------ tendons
def test_every_tendon_entry_is_cited_and_physical():
    doc = _toml("tendons.toml")
    assert doc["reference"]["scaling"] == "none" and doc["reference"]["body_mass_kg"] == pytest.approx(70.49)
    assert {t["exertion"] for t in doc["tendon"]} == {"ankle_plantarflexion", "knee_extension", "ankle_dorsiflexion"}
    for t in doc["tendon"]:
        for kind in ("stiffness", "moment_arm", "context"):
            for e in t.get(kind, []):
                assert isinstance(e["source"], str) and len(e["source"]) > 20, (t["exertion"], kind, e)
        assert 50.0 <= t["tendon_stiffness_N_per_mm"] <= 5000.0, t["exertion"]      # in vivo human tendons
        assert 20.0 <= t["moment_arm_mm"] <= 80.0, t["exertion"]                    # ankle and knee moment arms
        assert 50.0 <= t["k_theta_Nm_per_rad"] <= 5000.0, t["exertion"]
        assert t["note"].strip() and t["tendon"].strip()


def test_tendon_values_follow_the_file_rule():
    for t in _toml("tendons.toml")["tendon"]:
        k_t, r = _weighted(t["stiffness"], "mean_N_per_mm"), _weighted(t["moment_arm"], "mean_mm")
        assert t["tendon_stiffness_N_per_mm"] == pytest.approx(k_t, abs=5e-3), t["exertion"]
        assert t["moment_arm_mm"] == pytest.approx(r, abs=5e-3), t["exertion"]
        assert t["k_theta_Nm_per_rad"] == pytest.approx(k_t * r * r / 1000.0, rel=1e-4), t["exertion"]


def test_loader_returns_the_file_values_with_strength_exertion_names_and_signs():
    raw = {t["exertion"]: t for t in _toml("tendons.toml")["tendon"]}
    assert tendon_stiffness_Nm_per_rad() == {name: t["k_theta_Nm_per_rad"] for name, t in raw.items()}
    strength = _toml("strength_measured.toml")
    rows = {r["exertion"]: r for r in strength["surface"] + strength["isometric"]}
    for name, tendon in load_tendons().items():
        assert set(tendon.dofs) == set(rows[name]["dofs"]) and tendon.direction == rows[name]["bounds"]
        assert tendon.moment_arm_mm == raw[name]["moment_arm_mm"]


def test_achilles_series_stiffness_is_near_the_direct_joint_measurement():
    """k_t r^2 from tendon studies against Hof (1998)'s controlled-release measurement of the whole triceps surae
    series elasticity, 250-400 N m/rad: the tendon alone must be stiffer, but not by more than a factor of two."""
    achilles = next(t for t in _toml("tendons.toml")["tendon"] if t["exertion"] == "ankle_plantarflexion")
    lo, hi = next(c["k_theta_range_Nm_per_rad"] for c in achilles["context"] if "Hof 1998" in c["source"])
    assert lo < achilles["k_theta_Nm_per_rad"] < 2.0 * hi


@pytest.mark.parametrize("old, new, field", [
    ("k_theta_Nm_per_rad = 532.33", "k_theta_Nm_per_rad = 600.0", "tendon[ankle_plantarflexion].k_theta_Nm_per_rad"),
    ("tendon_stiffness_N_per_mm = 1364.0", "tendon_stiffness_N_per_mm = 1400.0",
     "tendon[knee_extension].tendon_stiffness_N_per_mm"),
    ('exertion = "ankle_dorsiflexion"', 'exertion = "ankle_dorsi"', "tendon[2].exertion"),
    ('direction = "negative"', 'direction = "positive"', "tendon[knee_extension].dofs"),
    ('source = "Hof 1998, J Biomech 31:793-800, abstract"', 'source = ""', "tendon[ankle_plantarflexion].context[0].source"),
    ("mean_mm = 47.93", "mean_mm = -47.93", "tendon[ankle_plantarflexion].moment_arm.mean_mm"),
])
def test_bad_tendon_file_names_file_and_field(tmp_path, old, new, field):
    path = _corrupt(tmp_path, "tendons.toml", old, new)
    with pytest.raises(InputError) as err:
        load_tendons(path)
    assert str(path) in str(err.value) and field in str(err.value)


def test_unreadable_tendon_file_names_the_file(tmp_path):
    path = tmp_path / "tendons.toml"
    path.write_text("[[tendon]\n")
    with pytest.raises(InputError, match="tendons.toml: cannot read tendon data"):
        load_tendons(path)


# ---------------------------------------------------------------------------------------------------- limit set
def test_anatomical_limit_set_loads_and_equals_the_file():
    doc = _toml("limits.toml")
    table = doc["anatomical"]
    assert table["base"] == "running" and len(table["source"]) > 100
    assert sorted(k for k in table if k.startswith("Q")) == ANATOMICAL_QS
    model = build_human(limit_set="anatomical")
    for q in (f"Q{n:02d}" for n in range(1, 50)):
        lo, hi = table.get(q, doc["running"][q])
        i = model.thesis_index[q]
        assert model.q_lower[i] == pytest.approx(math.radians(lo), abs=1e-12), q
        assert model.q_upper[i] == pytest.approx(math.radians(hi), abs=1e-12), q


def test_anatomical_ranges_are_physical_and_symmetric():
    table = _toml("limits.toml")["anatomical"]
    for right in range(36, 43):
        lo, hi = table[f"Q{right}"]
        assert table[f"Q{right + 7}"] == [lo, hi], f"Q{right} and its left mirror Q{right + 7} differ"
        assert -90.0 <= lo < 0.0 < hi <= 160.0, f"Q{right} = {[lo, hi]}: every one of these joints moves both ways"
    assert table["Q37"][1] > 120.0 and table["Q39"][1] > 135.0           # hip and knee flexion beyond 120 / 135 deg
    assert table["Q40"][0] < -20.0 and table["Q40"][1] > 40.0            # ankle: real dorsi- and plantar flexion


# ------------------------------------------------------------------------------------------------ stance events
def test_every_stance_event_is_cited_and_physical():
    events = _toml("stance_events.toml")["event"]
    assert {(e["id"], e["gait"]) for e in events} == {(i, g) for i in ("foot_flat_fraction", "heel_off_fraction")
                                                     for g in ("running", "walking")}
    for e in events:
        assert len(e["citation"]) > 20 and e["note"].strip() and e["population"].strip(), e
        assert 0.0 < e["mean"] < 1.0 and (e["id"] == "heel_off_fraction" or e["mean"] < 0.4), e
        assert e.get("sd", 0.1) > 0.0 and e.get("n", 1) >= 1
    for source, gait, speed in {(e["citation"], e["gait"], e["speed_mps"]) for e in events}:
        ids = {e["id"]: e["mean"] for e in events if (e["citation"], e["gait"], e["speed_mps"]) == (source, gait, speed)}
        assert len(ids) == 1 or ids["foot_flat_fraction"] < ids["heel_off_fraction"], (source, speed)


def test_loader_returns_the_file_entries():
    raw = _toml("stance_events.toml")["event"]
    loaded = load_stance_events()
    assert [(e.id, e.gait, e.speed_mps, e.mean, e.sd, e.n) for e in loaded] == \
        [(e["id"], e["gait"], e["speed_mps"], e["mean"], e.get("sd"), e.get("n")) for e in raw]


@pytest.mark.parametrize("event_id", ["foot_flat_fraction", "heel_off_fraction"])
@pytest.mark.parametrize("gait", ["running", "walking"])
def test_pooled_fraction_is_n_weighted_and_linear_in_speed(event_id, gait):
    entries = [e for e in _toml("stance_events.toml")["event"] if e["id"] == event_id and e["gait"] == gait]
    speeds = sorted({e["speed_mps"] for e in entries})
    at = {v: _weighted([dict(e, pooled=True) for e in entries if e["speed_mps"] == v], "mean") for v in speeds}
    for v in speeds:
        assert stance_event_fraction(event_id, gait, v) == pytest.approx(at[v], abs=1e-12)
    for a, b in zip(speeds[:-1], speeds[1:]):
        mid = 0.5 * (a + b)
        assert stance_event_fraction(event_id, gait, mid) == pytest.approx(0.5 * (at[a] + at[b]), abs=1e-12)
    assert stance_event_fraction(event_id, gait, speeds[0] - 0.2) == pytest.approx(at[speeds[0]], abs=1e-12)
    assert stance_event_fraction(event_id, gait, speeds[-1] + 0.2) == pytest.approx(at[speeds[-1]], abs=1e-12)


def test_running_fractions_at_the_default_case_speeds():
    """The model's running cases (3, 4, 5 m/s): the forefoot is down in the first quarter of stance and the heel
    lifts in its middle third, as in every source listed."""
    for v in (3.0, 4.0, 5.0):
        assert 0.1 < stance_event_fraction("foot_flat_fraction", "running", v) < 0.25
        assert 0.4 < stance_event_fraction("heel_off_fraction", "running", v) < 0.6


@pytest.mark.parametrize("old, new, field", [
    ("mean = 0.195", "mean = 1.95", "event[0].mean"),
    ('id = "heel_off_fraction"', 'id = "heel_lift"', "event[1].id"),
    ('gait = "walking"', 'gait = "hopping"', "event[2].gait"),
    ("n = 220", "n = 0", "event[0].n"),
    ("speed_mps = 1.37", "speed_mps = 13.7", "event[2].speed_mps"),
    ("mean = 0.448", "mean = 0.1", "event.mean"),
])
def test_bad_stance_event_file_names_file_and_field(tmp_path, old, new, field):
    path = _corrupt(tmp_path, "stance_events.toml", old, new)
    with pytest.raises(InputError) as err:
        load_stance_events(path)
    assert str(path) in str(err.value) and field in str(err.value)


def test_bad_stance_event_query_names_the_argument():
    with pytest.raises(InputError, match="event_id"):
        stance_event_fraction("toe_off_fraction", "running", 3.0)
    with pytest.raises(InputError, match="gait"):
        stance_event_fraction("heel_off_fraction", "skipping", 3.0)
    with pytest.raises(InputError, match="speed_mps"):
        stance_event_fraction("heel_off_fraction", "running", -1.0)


# ------------------------------------------------------------------------------------------------------ pooling
def test_pooled_mean_weights_by_n_and_falls_back_to_unweighted():
    assert pooled_mean([1.0, 4.0], [3, 1]) == pytest.approx(1.75)
    assert pooled_mean([1.0, 4.0], [3, None]) == pytest.approx(2.5)
    assert pooled_mean([2.0], [None]) == 2.0
    with pytest.raises(ValueError):
        pooled_mean([], [])
    assert np.isfinite(pooled_mean([0.2, 0.3], [17, 220]))


def test_data_files_copy_cleanly(tmp_path):
    """The loaders read a copied file as they read the shipped one (no hidden dependency on its location)."""
    for name in ("tendons.toml", "stance_events.toml"):
        shutil.copy(MODELS / name, tmp_path / name)
    assert tendon_stiffness_Nm_per_rad(tmp_path / "tendons.toml") == tendon_stiffness_Nm_per_rad()
    assert len(load_stance_events(tmp_path / "stance_events.toml")) == len(load_stance_events())
