"""The collision model's sampled set-up (pairs that can meet, each link's reach) is read from the
cache on a second start: exactly what sampling gives; a corrupt or stale entry is sampled again."""

from __future__ import annotations

import numpy as np
import pytest

from telesim_gui.core.config.registry import load_profile
from telesim_gui.core.model.srdf import disabled_pairs
from telesim_gui.core.twin import collision_cache
from telesim_gui.core.twin.collision import CollisionModel
from telesim_gui.core.twin.kinematics import ArmKinematics
from telesim_gui.core.twin.world import TwinWorld


@pytest.fixture(scope="module")
def loaded():
    return load_profile("ur3_t42", deep=False)


def _model(loaded):
    world = TwinWorld(loaded.profile, loaded.urdf_path)
    kin = ArmKinematics(world)
    return CollisionModel(world, kin, disabled=disabled_pairs(loaded.profile, loaded.path.parent))


def _entries(user_dirs):
    return sorted((user_dirs / "cache" / "collision").glob("*.json"))


def _same(a: CollisionModel, b: CollisionModel) -> None:
    assert a.pairs == b.pairs and a.pairs
    assert a.excluded_at_home == b.excluded_at_home
    assert a._reach.keys() == b._reach.keys()
    for link in a._reach:
        assert np.array_equal(a._reach[link], b._reach[link])
    assert np.array_equal(a.lever_rows, b.lever_rows)
    assert np.array_equal(a.world.arm_positions(), b.world.arm_positions())


def _sampling_counter(monkeypatch) -> list:
    calls = []
    sample = CollisionModel._pairs

    def counted(self, samples):
        calls.append(samples)
        return sample(self, samples)

    monkeypatch.setattr(CollisionModel, "_pairs", counted)
    return calls


def test_a_second_start_reads_what_sampling_gave(loaded, user_dirs, monkeypatch):
    calls = _sampling_counter(monkeypatch)
    sampled = _model(loaded)
    assert calls == [300] and len(_entries(user_dirs)) == 1
    read = _model(loaded)
    assert calls == [300]  # not sampled again
    _same(sampled, read)
    sampled.world.close(), read.world.close()


@pytest.mark.parametrize("damage", ["{not json", '{"format": 1}', "truncate", "foreign links"])
def test_a_corrupt_entry_is_sampled_again(loaded, user_dirs, monkeypatch, damage):
    calls = _sampling_counter(monkeypatch)
    sampled = _model(loaded)
    entry = _entries(user_dirs)[0]
    whole = entry.read_text()
    if damage == "truncate":
        entry.write_text(whole[: len(whole) // 2])
    elif damage == "foreign links":
        entry.write_text(whole.replace('"pairs": [[', '"pairs": [[9999, 9998], ['))
    else:
        entry.write_text(damage)
    again = _model(loaded)
    assert calls == [300, 300]
    _same(sampled, again)
    assert entry.read_text() == whole  # written again, whole
    sampled.world.close(), again.world.close()


def test_the_key_follows_the_robot_and_the_sampling(loaded, tmp_path):
    model = _model(loaded)
    key = collision_cache.setup_key(model, 300)
    assert key == collision_cache.setup_key(model, 300)
    assert collision_cache.setup_key(model, 301) != key
    edited = tmp_path / "edited.urdf"
    edited.write_text(loaded.urdf_path.read_text().replace("<robot", "<robot ", 1))
    model.world.urdf_path = edited
    assert collision_cache.setup_key(model, 300) != key
    model.world.urdf_path = loaded.urdf_path
    model.world.set_arm(model.kin.home + 0.1)  # another starting configuration
    assert collision_cache.setup_key(model, 300) != key
    model.world.close()
