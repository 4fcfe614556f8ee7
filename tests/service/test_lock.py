"""The locked installs (tools/lock.py): ./test runs on exactly the lock, and a stale lock fails.

A range changed in pyproject.toml without `./test --update-lock` must stop ./test with a message
that names the refresh command; what the suite runs on must be the pins of the lock ./test was
given (DUPLEX_TEST_LOCK: the committed one, or the candidate of an --update-lock run).
"""

from __future__ import annotations

import os
import re
import shutil
import subprocess
import sys
import tomllib
from importlib import metadata
from pathlib import Path

import pytest
from packaging.requirements import Requirement
from packaging.utils import canonicalize_name

from tools import lock

REPO = Path(__file__).resolve().parents[2]
PIN = re.compile(r"^([A-Za-z0-9_.\-]+)(?:\[[^\]]*\])?==([^\s;\\]+)")


def _pins(path: Path) -> dict[str, str]:
    found: dict[str, str] = {}
    for line in path.read_text(encoding="utf-8").splitlines():
        match = PIN.match(line)
        if match:
            found[canonicalize_name(match.group(1))] = match.group(2)
    return found


def _tested_lock() -> Path:
    return Path(os.environ.get("DUPLEX_TEST_LOCK", REPO / "requirements" / "test.lock"))


@pytest.fixture
def repo_copy(tmp_path: Path) -> Path:
    (tmp_path / "tools").mkdir()
    shutil.copy(REPO / "tools" / "lock.py", tmp_path / "tools" / "lock.py")
    shutil.copy(REPO / "pyproject.toml", tmp_path / "pyproject.toml")
    shutil.copytree(REPO / "requirements", tmp_path / "requirements")
    return tmp_path


def _check(root: Path) -> subprocess.CompletedProcess[str]:
    return subprocess.run([sys.executable, str(root / "tools" / "lock.py"), "check"],
                          capture_output=True, text=True, timeout=60)


def test_the_committed_locks_are_current() -> None:
    assert lock.stale_locks(REPO) == []


def test_a_copy_of_the_repository_checks_clean(repo_copy: Path) -> None:
    result = _check(repo_copy)
    assert result.returncode == 0, result.stderr


@pytest.mark.parametrize("edit", [
    pytest.param(lambda text: text.replace('"fastapi>=0.110"', '"fastapi>=0.111"'), id="range"),
    pytest.param(lambda text: text.replace('"pyyaml>=6.0",', '"pyyaml>=6.0",\n    "rich",'),
                 id="new-dependency"),
    pytest.param(lambda text: text.replace('    "types-PyYAML",\n', ""), id="extra-removed"),
    pytest.param(lambda text: text.replace('requires = ["setuptools>=68"]',
                                           'requires = ["setuptools>=70"]'), id="build-backend"),
])
def test_a_changed_dependency_table_fails_and_names_the_refresh(repo_copy: Path, edit: object) -> None:
    pyproject = repo_copy / "pyproject.toml"
    before = pyproject.read_text(encoding="utf-8")
    after = edit(before)  # type: ignore[operator]
    assert after != before, "the edit did not apply: the test would prove nothing"
    pyproject.write_text(after, encoding="utf-8")
    result = _check(repo_copy)
    assert result.returncode == 1
    assert lock.REFRESH_COMMAND in result.stderr
    for name in lock.LOCKS:
        assert f"requirements/{name} is not current" in result.stderr


def test_a_change_outside_the_dependency_tables_keeps_the_lock(repo_copy: Path) -> None:
    pyproject = repo_copy / "pyproject.toml"
    pyproject.write_text(pyproject.read_text(encoding="utf-8").replace("line-length = 110",
                                                                        "line-length = 100"))
    assert _check(repo_copy).returncode == 0


def test_a_lock_without_its_header_or_missing_is_stale(repo_copy: Path) -> None:
    service = repo_copy / "requirements" / "service.lock"
    service.write_text(service.read_text(encoding="utf-8").split("\n", 1)[1], encoding="utf-8")
    (repo_copy / "requirements" / "uv.lock").unlink()
    stale = {item.lock: item.reason for item in lock.stale_locks(repo_copy)}
    assert set(stale) == {"service.lock", "uv.lock"}
    assert stale["uv.lock"] == "missing"


def test_every_lock_pins_every_entry_with_hashes() -> None:
    for name in lock.LOCKS:
        text = (REPO / "requirements" / name).read_text(encoding="utf-8")
        entries = [block for block in re.split(r"\n(?=[A-Za-z0-9])", text) if PIN.match(block)]
        assert entries, name
        for entry in entries:
            assert "--hash=sha256:" in entry, f"{name}: {entry.splitlines()[0]} has no hash"


def test_the_locks_satisfy_every_range_of_pyproject_and_agree_with_each_other() -> None:
    project = tomllib.loads((REPO / "pyproject.toml").read_text(encoding="utf-8"))
    test_pins = _pins(REPO / "requirements" / "test.lock")
    service_pins = _pins(REPO / "requirements" / "service.lock")
    wanted = [*project["project"]["dependencies"], *project["build-system"]["requires"]]
    extras = [r for reqs in project["project"]["optional-dependencies"].values() for r in reqs]
    for text, pins in [(r, test_pins) for r in [*wanted, *extras]] + [(r, service_pins) for r in wanted]:
        requirement = Requirement(text)
        name = canonicalize_name(requirement.name)
        assert name in pins, f"{text} is not in the lock"
        assert requirement.specifier.contains(pins[name], prereleases=True), (text, pins[name])
    for name, version in service_pins.items():
        assert test_pins.get(name) == version, f"{name}: service {version}, test {test_pins.get(name)}"
    assert _pins(REPO / "requirements" / "uv.lock") == {"uv": test_pins["uv"]}


def test_the_suite_runs_on_exactly_the_lock_it_was_given() -> None:
    pins = _pins(_tested_lock())
    installed = {canonicalize_name(d.metadata["Name"]): d.version for d in metadata.distributions()}
    wrong = {name: (version, installed.get(name)) for name, version in pins.items()
             if installed.get(name) != version}
    assert not wrong, f"locked (pinned, installed): {wrong}"
    # The project itself and the pip that `python -m venv` seeds are the only packages beside it.
    extra = set(installed) - set(pins) - {"duplex", "pip"}
    assert not extra, f"installed but not locked: {sorted(extra)}"
