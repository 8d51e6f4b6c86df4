"""The variant probe: started early on a thread of its own (issue 24), asked for again by the
run, and run once."""

from __future__ import annotations

import subprocess
import threading

from mukade.render import backend


def test_a_probe_started_early_is_waited_for_and_run_once(tmp_path, monkeypatch):
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path))        # no cached answer
    monkeypatch.setattr(backend, "_probed", {})
    monkeypatch.setattr(backend, "_soon", set())
    calls, started, release = [], threading.Event(), threading.Event()

    def fake_run(args, **kwargs):
        calls.append(args[-1])
        started.set()
        release.wait(10)                       # the run asks while this probe still runs
        return subprocess.CompletedProcess(args, 0, "mukade-probe-ok\n", "")

    monkeypatch.setattr(backend.subprocess, "run", fake_run)
    backend.choose_soon("llvm_ad_rgb")
    backend.choose_soon("llvm_ad_rgb")          # once is enough
    assert started.wait(10)
    answer = []
    asker = threading.Thread(target=lambda: answer.append(backend.choose_variant("llvm_ad_rgb")))
    asker.start()
    asker.join(0.2)
    assert asker.is_alive()                     # it waits for the probe under way
    release.set()
    asker.join(10)
    assert answer == ["llvm_ad_rgb"]
    assert calls == ["llvm_ad_rgb"]             # one subprocess, not two
    assert (tmp_path / "mukade" / "variants.json").is_file()
