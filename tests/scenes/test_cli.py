from doe.cli import main
from scenes import generate


def test_synth_writes_a_set(tmp_path, capsys):
    code = main(["synth", str(tmp_path / "s"), "--images", "2", "--size", "64x48",
                 "--turbidity", "T2", "--seed", "1"])
    assert code == 0
    assert sorted(p.name for p in (tmp_path / "s/images").iterdir()) == ["img_000.jpg", "img_001.jpg"]
    assert f"Wrote {tmp_path / 's'}" in capsys.readouterr().out


def test_bad_turbidity_is_one_error_line(tmp_path, capsys):
    code = main(["synth", str(tmp_path / "s"), "--turbidity", "T9"])
    assert code == 1
    assert capsys.readouterr().err == (
        "Error: turbidity: unknown value 'T9'; one of clear, T1, T2, T2.5, T3, T3.5, T4\n")
    assert not (tmp_path / "s").exists()


def test_misspelt_preset_gets_a_suggestion(tmp_path, capsys):
    assert main(["synth", str(tmp_path / "s"), "--preset", "far_obliqe"]) == 1
    assert "(did you mean 'far_oblique'?)" in capsys.readouterr().err


def test_bad_size_is_reported(tmp_path, capsys):
    assert main(["synth", str(tmp_path / "s"), "--size", "big"]) == 1
    assert capsys.readouterr().err.startswith("Error: size: expected WIDTHxHEIGHT")


def test_montage_has_one_tile_per_preset_and_level(tmp_path, monkeypatch):
    import cv2

    # Two presets that share the default scene keep this fast; the real montage has seven rows.
    monkeypatch.setattr(generate, "PRESETS", {"far_oblique": {}, "wall_oblique": {}})
    assert main(["synth", str(tmp_path), "--montage", "--size", "64x48"]) == 0
    image = cv2.imread(str(tmp_path / "montage.png"))
    assert image.shape == (2 * 48, 7 * 64, 3)  # clear, T1, T2, T2.5, T3, T3.5, T4
