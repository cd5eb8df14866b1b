"""Kept work: a folder per key, alive while a pending run can use it."""

from __future__ import annotations

from types import SimpleNamespace

from doe.core.study import load_study
from runners.kept import KeptWork
from runners.plan import cache_root
from runners.study_runner import run_study


def runs(*keys):
    return [SimpleNamespace(spec={"k": key}) for key in keys]


def test_a_folder_lives_until_its_last_pending_user_finishes(tmp_path):
    root = tmp_path / "kept"
    (root / "old").mkdir(parents=True)            # no pending run needs it
    (root / ".a.tmp").write_text("half-written")  # a copy killed half-way
    work = KeptWork(root, key=lambda spec: spec["k"], min_users=2)
    pending = runs("a", "a", "b")
    work.plan(pending)
    assert not list(root.iterdir())
    assert work.folder({"k": "a"}) == root / "a" and work.folder({"k": "b"}) is None
    (root / "a").mkdir()
    work.finished({"k": "a"})
    assert (root / "a").is_dir()
    work.finished({"k": "b"})                     # never kept: nothing to do
    work.finished({"k": "a"})
    assert not (root / "a").exists()


def test_enhanced_images_are_gone_when_the_study_is_done(tmp_path):
    path = tmp_path / "hist.yaml"
    path.write_text("""\
name: hist
seed: 3
sets:
  a: {synthetic: {preset: aerial_clean, images: 6, size: 480x360, turbidity: clear, seed: 1}}
factors:
  EN: [HIST]
  PYR: [1, 2]
""")
    study = load_study(path)
    stale = cache_root(study.output) / "0123456789abcdef01234567"
    stale.mkdir(parents=True)
    (stale / "x.npy").write_bytes(b"from an earlier grid")
    summary = run_study(study, jobs=1)
    # both runs read the kept images; whether SfM finds a model on 240x180 pixels is not the claim
    assert sum(summary.statuses.values()) == 2
    assert set(summary.statuses) <= {"ok", "no-model"}, summary.statuses
    assert not list(cache_root(study.output).iterdir())
