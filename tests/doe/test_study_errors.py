"""Each invalid study gives one exact line: file, line, key path, message (exit code 2)."""

from __future__ import annotations

import pytest

from doe.cli import main

VALID = """\
name: t
sets:
  s1: {path: images}
  s2: {path: images}
factors:
  EN: [OR, PCA]
  PYR: [1, 2]
  CH: [RGB, G]
  SET: [s1, s2]
constraints:
  - {when: {EN: PCA}, then: {CH: [RGB]}}
analyses:
  - {name: main, responses: [pct_oriented], model: 2}
"""

# (old text, new text, expected error after "Error: {file}:")
CASES = [
    ("EN: [OR, PCA]", "EN: [OR, PCAA]",
     "6: factors.EN[1]: unknown method 'PCAA' (did you mean 'PCA'?) (known: {methods})"),
    ("name: t", "name: t\nnmae: x",
     "2: nmae: unknown key 'nmae' (did you mean 'name'?) (allowed: {top})"),
    ("name: t\n", "",
     "missing required key 'name'"),
    ("PYR: [1, 2]", "PYR: [1, two]",
     "7: factors.PYR[1]: pyramid level must be an integer ≥ 0, got 'two'"),
    ("CH: [RGB, G]", "CH: [RGB, GG]",
     "8: factors.CH[1]: unknown channel 'GG' (did you mean 'G'?) (choose from RGB, R, G, B, G_raw)"),
    ("SET: [s1, s2]", "SET: [s1, s3]",
     "9: factors.SET[1]: unknown image set 's3' (sets: s1, s2)"),
    ("then: {CH: [RGB]}", "then: {CH: [RBG]}",
     "11: constraints[0].then.CH: CH has no level 'RBG' (did you mean 'RGB'?) (levels: RGB, G)"),
    ("when: {EN: PCA}", "when: {ENN: PCA}",
     "11: constraints[0].when.ENN: unknown factor 'ENN' (did you mean 'EN'?) "
     "(factors: EN, PYR, CH, SET)"),
    ("  - {when: {EN: PCA}, then: {CH: [RGB]}}\n", "  - {reason: nothing}\n",
     "11: constraints[0]: a constraint has `exclude`, or `when` with `then`"),
    ("constraints:\n  - {when: {EN: PCA}, then: {CH: [RGB]}}\n", "",
     "constraints: EN=PCA gives a single band, so CH=G cannot exist; add the constraint "
     "{{when: {{EN: PCA}}, then: {{CH: [RGB]}}}}"),
    ("  - {when: {EN: PCA}, then: {CH: [RGB]}}\n",
     "  - {exclude: {PYR: [1, 2]}}\n",
     "10: constraints: the constraints remove every run: the grid is empty"),
    ("responses: [pct_oriented]", "responses: [pct_orientd]",
     "13: analyses[0].responses[0]: unknown response 'pct_orientd' (did you mean 'pct_oriented'?) "
     "(responses: {responses})"),
    ("model: 2}", "model: 2, sstype: 4}",
     "13: analyses[0].sstype: unknown value 4 (expected 1, 2 or 3)"),
    ("s2: {path: images}", "s2: {path: missing}",
     "4: sets.s2.path: no such folder: {tmp}/missing"),
    ("s2: {path: images}", "s2: {folder: images}",
     "4: sets.s2.folder: unknown key 'folder' (allowed: path, synthetic, video, frames, camera, "
     "ground_truth, reference_image, masks, description, stack, pattern, stereo)"),
    ("s2: {path: images}", "s2: {}",
     "4: sets.s2: an image set has `path` (a folder), `synthetic` or `video`"),
    ("name: t", "name: t\nreplicates: 0",
     "2: replicates: input should be greater than or equal to 1"),
    ("name: t", "name: t\nsfm: {extraction: {sift: {max_num_featres: 10}}}",
     "2: sfm.extraction.sift.max_num_featres: unknown option 'max_num_featres' (did you mean "
     "'max_num_features'?) (allowed: {sift})"),
    ("name: t", "name: t\nsfm: {matcher: exhaustiv}",
     "2: sfm.matcher: unknown value 'exhaustiv' (did you mean 'exhaustive'?) "
     "(choose from exhaustive, sequential, spatial)"),
    ("name: t", "name: t\nsfm: {mapping: {num_threads: 4}}",
     "2: sfm.mapping.num_threads: 'num_threads' is set by the runner for reproducibility; "
     "remove it"),
    ("EN: [OR, PCA]", "EN: [OR, {PCA: {gamma: 2}}]",
     "6: factors.EN[1].gamma: PCA has no parameter 'gamma' (parameters: {pca_params})"),
    ("EN: [OR, PCA]", "EN: [OR, OR]", "6: factors.EN[1]: duplicate level 'OR'"),
    ("EN: [OR, PCA]", "EN: [{ACE: {alpha: 0}}, PCA]",
     "6: factors.EN[0].alpha: expected a number in [1, 20], got 0"),
    ("  SET: [s1, s2]\n", "",
     "5: factors: 2 image sets but no SET factor; add `SET: [s1, s2]`"),
    ("name: t", "name: 't/../x'",
     "1: name: string should match pattern '^[A-Za-z0-9_.-]+$'"),
    ("analyses:", "selection: {goals: {pct_oriented: {goal: target}}}\nanalyses:",
     "12: selection.goals.pct_oriented: goal 'target' needs a 'target' value"),
    ("model: 2}", "model: 2, random: [SET], factors: [EN, SET]}",
     "13: analyses[0].random[0]: random factor 'SET' is also a fixed factor of this analysis; "
     "list it in `random` or in `factors`, not both"),
    ("model: 2}", "model: 2, random: [SETT]}",
     "13: analyses[0].random[0]: unknown factor 'SETT' (did you mean 'SET'?)"),
    ("model: 2}", "model: 2, ddf: kenward-roger}",
     "13: analyses[0].ddf: ddf is the mixed model's: it needs `random:` (e.g. random: [SET])"),
    ("model: 2}", "model: 2, control: {EN: ORR}}",
     "13: analyses[0].control.EN: EN has no level 'ORR' (did you mean 'OR'?) (levels: OR, PCA)"),
    ("model: 2}", "model: 2, control: {ENN: OR}}",
     "13: analyses[0].control.ENN: unknown factor 'ENN' (did you mean 'EN'?) (factors: EN, PYR, "
     "CH, SET)"),
    ("responses: [pct_oriented]", "responses: [pct_oriented, reproj_error_px], family: binomial",
     "13: analyses[0].responses[1]: family binomial needs a count response (successes of "
     "trials); 'reproj_error_px' declares no trials (count responses: pct_oriented)"),
    ("model: 2}", "model: 2, family: binomial, random: [SET]}",
     "13: analyses[0].random: random blocks with family binomial would need a generalised "
     "linear mixed model, which sfm-doe does not fit; use family gaussian, auto or art with "
     "random"),
    ("model: 2}", "model: 2, random_interactions: true}",
     "13: analyses[0].random_interactions: random_interactions needs `random:` (e.g. "
     "random: [SET])"),
    ("model: 2}", "model: 2, family: logit}",
     "13: analyses[0].family: unknown value 'logit' (expected 'auto', 'gaussian', 'binomial', "
     "'quasibinomial' or 'art')"),
    ("name: t", "name: t\n  bad: [",
     "{bad_yaml_line}: invalid YAML: "),
]


@pytest.fixture
def study_dir(tmp_path):
    from tests.conftest import write_images

    write_images(tmp_path / "images")
    return tmp_path


def _expected(template: str, tmp) -> str:
    import pycolmap

    from doe.core.responses import RESPONSES
    from doe.core.schema import StudyFile
    from doe.core.sfm_options import RESERVED
    from enhancement import METHODS

    sift = sorted(k for k in pycolmap.SiftExtractionOptions().todict() if k not in RESERVED)
    pca = ", ".join(METHODS["PCA"].defaults()) or "none"
    return template.format(methods=", ".join(METHODS), top=", ".join(StudyFile.model_fields),
                           responses=", ".join(RESPONSES), tmp=tmp, sift=", ".join(sift),
                           pca_params=pca, bad_yaml_line="{bad_yaml_line}")


@pytest.mark.parametrize("old,new,expected", CASES, ids=[c[2][:40] for c in CASES])
def test_invalid_study_gives_one_exact_line(study_dir, capsys, old, new, expected):
    assert old in VALID
    path = study_dir / "study.yaml"
    path.write_text(VALID.replace(old, new, 1))
    code = main(["validate", str(path)])
    err = capsys.readouterr().err
    assert code == 2
    assert err.count("\n") == 1 and "Traceback" not in err
    want = _expected(expected, study_dir)
    prefix = f"Error: {path}:"
    if want.startswith("{bad_yaml_line}"):
        assert err.startswith(f"{prefix}2: invalid YAML: mapping values are not allowed")
    elif want[0].isdigit():
        assert err == f"{prefix}{want}\n"
    else:
        assert err == f"Error: {path}: {want}\n"


def test_valid_study_passes(study_dir, capsys):
    path = study_dir / "study.yaml"
    path.write_text(VALID)
    assert main(["validate", str(path)]) == 0
    out = capsys.readouterr().out
    # 2 EN × 2 PYR × 2 CH × 2 SET = 16, minus PCA with CH=G (2 PYR × 2 SET) = 12 cells
    assert "12 cells × 1 replicate(s) = 12 runs" in out


def test_missing_file_is_one_line(tmp_path, capsys):
    assert main(["validate", str(tmp_path / "nope.yaml")]) == 2
    assert capsys.readouterr().err == f"Error: {tmp_path / 'nope.yaml'}: no such file\n"


def test_unreadable_image_is_named(study_dir, capsys):
    (study_dir / "images" / "broken.jpg").write_bytes(b"not a jpeg")
    path = study_dir / "study.yaml"
    path.write_text(VALID)
    assert main(["validate", str(path)]) == 2
    err = capsys.readouterr().err
    assert err == (f"Error: {path}:3: sets.s1.path: 1 unreadable image: broken.jpg (not an image "
                   f"file) in {study_dir}/images\n")


def test_yaml_is_loaded_safely(study_dir, capsys):
    path = study_dir / "study.yaml"
    path.write_text("!!python/object/apply:os.system ['echo pwned']\n")
    assert main(["validate", str(path)]) == 2
    err = capsys.readouterr().err
    assert err.startswith(f"Error: {path}") and "pwned" not in capsys.readouterr().out
