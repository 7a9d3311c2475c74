"""The jail image when two runs (or two Dask workers on one machine) build it at once."""

import os

from autograder.jail import image as jail


def test_an_image_built_meanwhile_by_another_run_is_used(tmp_path, monkeypatch):
    """The loser of the race meets a non-empty folder (ENOTEMPTY) and takes the winner's."""
    monkeypatch.setattr(jail, "IMAGES", tmp_path / "images")
    real_rename = os.rename
    raced = []

    def rename_after_the_other_run(source, target):
        # The other run finishes first: its image is complete at the same path.
        os.makedirs(target)
        (target / "built-by-the-other-run").write_text("")
        raced.append(source)
        return real_rename(source, target)  # raises ENOTEMPTY, as rename(2) does

    monkeypatch.setattr(jail.os, "rename", rename_after_the_other_run)
    image = jail.build_image()
    assert raced, "the image was not built through rename"
    assert (image / "built-by-the-other-run").exists()
    assert not os.path.exists(raced[0]), "the loser's half-built folder was left behind"
    monkeypatch.setattr(jail.os, "rename", real_rename)
    assert jail.build_image() == image  # and later runs find it
