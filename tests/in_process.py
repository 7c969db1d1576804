"""A script of ``scripts/`` run in this process: its ``main(argv)`` gets the command line a user would type, with no
new interpreter to start (seconds of imports per call), for the checks that refuse bad input before any work."""

from __future__ import annotations

import importlib.util
from pathlib import Path
from types import ModuleType

import pytest

SCRIPTS = Path(__file__).resolve().parent.parent / "scripts"


def load_script(name: str) -> ModuleType:
    """``scripts/<name>.py`` as a module (its ``main`` not run)."""
    spec = importlib.util.spec_from_file_location(f"{name}_script", SCRIPTS / f"{name}.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def refusal(name: str, argv: list[str], capsys: pytest.CaptureFixture, max_lines: int | None = 1) -> str:
    """Run ``scripts/<name>.py`` with ``argv``; assert that it exits with code 2 and at most ``max_lines`` lines on
    stderr (no traceback; None: argparse's own refusal, whose usage takes several), and return that stderr."""
    with pytest.raises(SystemExit) as exited:
        load_script(name).main([str(a) for a in argv])
    stderr = capsys.readouterr().err
    assert exited.value.code == 2, stderr
    assert stderr.strip() and (max_lines is None or len(stderr.strip().splitlines()) <= max_lines), stderr
    return stderr


def completed(name: str, argv: list[str], capsys: pytest.CaptureFixture) -> str:
    """Run ``scripts/<name>.py`` with ``argv``; assert that it returns exit code 0, and return its stdout."""
    code = load_script(name).main([str(a) for a in argv])
    out = capsys.readouterr()
    assert code in (0, None), out.err
    return out.out
