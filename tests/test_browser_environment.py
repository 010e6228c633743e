"""biped.viewer.browser.chromium_environment: a TMPDIR short enough for Chromium's singleton socket (no browser needed).

With a TMPDIR of 63 characters or more Chromium aborts before it opens DevTools (its socket path
passes the 107 bytes a Unix socket allows); tests/test_browser_cleanup.py opens a real Chromium
from pytest-xdist's 72-character tmp_path, which is how this was found.
"""

import pytest

from biped.errors import BipedError
from biped.viewer import browser


def _tmpdir(length: int) -> str:
    return "/" + "t" * (length - 1)


def test_a_short_tmpdir_is_kept_and_nothing_else_changes():
    env = {"TMPDIR": "/tmp/short", "HOME": "/root"}
    assert browser.chromium_environment(env) == env
    assert browser.chromium_environment(env) is not env  # a copy: the caller's environment is left alone


@pytest.mark.parametrize("length", [browser.SHORT_ENOUGH + 1, browser.MAX_TMPDIR + 10])
def test_a_long_tmpdir_is_swapped_for_the_first_writable_short_folder(monkeypatch, tmp_path, length):
    (tmp_path / "a_file").write_text("")
    monkeypatch.setattr(browser, "SHORT_TMPDIRS", (str(tmp_path / "missing"), str(tmp_path / "a_file"), str(tmp_path)))
    env = browser.chromium_environment({"TMPDIR": _tmpdir(length), "HOME": "/root"})
    assert env == {"TMPDIR": str(tmp_path), "HOME": "/root"}  # neither a missing folder nor a file


def test_a_long_tmpdir_with_no_short_folder_is_kept_while_chromium_takes_it_and_refused_past(monkeypatch, tmp_path):
    monkeypatch.setattr(browser, "SHORT_TMPDIRS", (str(tmp_path / "missing"),))
    fits = _tmpdir(browser.MAX_TMPDIR)
    assert browser.chromium_environment({"TMPDIR": fits})["TMPDIR"] == fits
    long = _tmpdir(browser.MAX_TMPDIR + 1)
    with pytest.raises(BipedError) as info:
        browser.chromium_environment({"TMPDIR": long})
    assert str(info.value) == (f"the temporary folder {long} is 63 characters long and Chromium's socket path allows 62; "
                               "set TMPDIR to a shorter writable folder")
