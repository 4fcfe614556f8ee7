"""The Docker files stay in step with the code they run.

No Docker engine runs here, so the files are read instead: every ``duplex`` command they use must
parse with ``app.cli.build_parser()``, every setting they name must be one ``app.config.Settings``
reads, every path they copy must exist and reach the build context, and the compose stack must
have the shape the service relies on (healthchecks, start order, a scalable worker).
"""

from __future__ import annotations

import argparse
import ast
import configparser
import contextlib
import importlib
import importlib.util
import io
import json
import posixpath
import re
import shlex
import tomllib
from collections.abc import Iterator, Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import pytest
import yaml
from pydantic import AliasChoices
from sqlalchemy.engine import make_url

from app.cli import build_parser
from app.config import Settings

REPO = Path(__file__).resolve().parents[2]
DOCKERFILE = REPO / "docker" / "Dockerfile"
COMPOSE = REPO / "docker" / "compose.yaml"
README = REPO / "docker" / "README.md"
DOCKERIGNORE = REPO / ".dockerignore"

DUPLEX_SERVICES = ("migrate", "api", "worker")
LLM_SETTINGS = tuple(
    f"DUPLEX_{side}_LLM_{part}" for side in ("FAST", "SLOW") for part in ("BASE_URL", "MODEL", "API_KEY")
)
SERVE = ["duplex", "serve", "--host", "0.0.0.0", "--port", "8000"]


# ---- what the code accepts --------------------------------------------------------------------


def settings_env_names() -> frozenset[str]:
    """The environment names Settings reads (upper case: it reads them case-insensitively)."""
    prefix = str(Settings.model_config.get("env_prefix", ""))
    names: set[str] = set()
    for field, info in Settings.model_fields.items():
        alias = info.validation_alias
        if isinstance(alias, AliasChoices):
            names.update(choice for choice in alias.choices if isinstance(choice, str))
        elif isinstance(alias, str):
            names.add(alias)
        else:
            names.add(prefix + field)
    return frozenset(name.upper() for name in names)


KNOWN_ENV = settings_env_names()


def is_service_env_name(name: str) -> bool:
    """Whether a name looks like one of ours, so a typo in it must not pass silently."""
    return name.upper().startswith("DUPLEX_") or name.upper() in {"DATABASE_URL", "REDIS_URL"}


def unknown_env_names(names: set[str]) -> set[str]:
    return {n for n in names if is_service_env_name(n) and n.upper() not in KNOWN_ENV}


def cli_commands() -> dict[str, argparse.ArgumentParser]:
    """The subcommands of ``duplex``, read from the parser itself."""
    for action in build_parser()._actions:
        if isinstance(action, argparse._SubParsersAction):
            return dict(action.choices)
    raise AssertionError("duplex has no subcommands")


def cli_error(argv: list[str]) -> str | None:
    """Return why ``duplex`` would refuse ``argv`` (argv[0] is 'duplex'), or None."""
    if not argv or argv[0] != "duplex":
        return f"not a duplex command: {argv}"
    commands = cli_commands()
    if len(argv) < 2 or argv[1] not in commands:
        return f"{argv}: no such command; duplex has: {', '.join(sorted(commands))}"
    stderr = io.StringIO()
    try:
        with contextlib.redirect_stderr(stderr):
            build_parser().parse_args(argv[1:])
    except SystemExit as exc:
        if exc.code not in (0, None):
            return f"{argv}: {stderr.getvalue().strip()}"
    return None


# ---- reading the Dockerfile -------------------------------------------------------------------


@dataclass(frozen=True)
class Instruction:
    keyword: str
    args: str
    stage: int
    workdir: str
    """The WORKDIR in effect, against which relative destinations resolve."""


def dockerfile_instructions(text: str) -> list[Instruction]:
    """Return the instructions, continuation lines joined and comments dropped."""
    logical: list[str] = []
    pending = ""
    for raw in text.splitlines():
        line = raw.strip()
        if not line or line.startswith("#"):
            continue  # a comment inside a continuation is dropped too, as Docker does
        if line.endswith("\\"):
            pending += line[:-1] + " "
            continue
        logical.append(pending + line)
        pending = ""
    assert not pending, "the Dockerfile ends inside a continuation"
    out: list[Instruction] = []
    stage, workdir = -1, "/"
    for line in logical:
        keyword, _, args = line.partition(" ")
        keyword, args = keyword.upper(), args.strip()
        if keyword == "FROM":
            stage, workdir = stage + 1, "/"
        elif keyword == "WORKDIR":
            workdir = posixpath.join(workdir, args)
        out.append(Instruction(keyword, args, stage, workdir))
    return out


def split_flags(args: str) -> tuple[dict[str, str], str]:
    """Split leading ``--name=value`` flags off an instruction's arguments."""
    flags: dict[str, str] = {}
    while args.startswith("--"):
        flag, _, args = args.partition(" ")
        name, _, value = flag[2:].partition("=")
        flags[name] = value
        args = args.strip()
    return flags, args


def command_argv(args: str) -> list[str]:
    """The argv of an exec-form (JSON) or shell-form command."""
    return list(json.loads(args)) if args.startswith("[") else shlex.split(args)


def env_pairs(args: str) -> dict[str, str]:
    tokens = shlex.split(args)
    if tokens and "=" not in tokens[0]:  # the legacy form: ENV NAME VALUE
        return {tokens[0]: " ".join(tokens[1:])}
    return dict(token.split("=", 1) for token in tokens)


def python_snippets(argv: list[str]) -> list[str]:
    return [argv[i + 1] for i in range(len(argv) - 1)
            if argv[i] == "-c" and posixpath.basename(argv[i - 1]).startswith("python")]


@dataclass(frozen=True)
class Copy:
    sources: tuple[str, ...]
    dest: str
    """Absolute, resolved against the WORKDIR."""
    from_stage: str | None
    stage: int


def copies(instructions: list[Instruction]) -> list[Copy]:
    out = []
    for ins in instructions:
        if ins.keyword not in {"COPY", "ADD"}:
            continue
        flags, rest = split_flags(ins.args)
        *sources, dest = command_argv(rest)
        dest = posixpath.normpath(posixpath.join(ins.workdir, dest))
        out.append(Copy(tuple(sources), dest, flags.get("from"), ins.stage))
    return out


@pytest.fixture(scope="module")
def instructions() -> list[Instruction]:
    return dockerfile_instructions(DOCKERFILE.read_text(encoding="utf-8"))


@pytest.fixture(scope="module")
def final_stage(instructions: list[Instruction]) -> list[Instruction]:
    last = instructions[-1].stage
    return [ins for ins in instructions if ins.stage == last]


def _only(stage: list[Instruction], keyword: str) -> Instruction:
    found = [ins for ins in stage if ins.keyword == keyword]
    assert len(found) == 1, f"expected one {keyword} in the final stage, found {len(found)}"
    return found[0]


def test_every_stage_builds_on_python_311_slim(instructions: list[Instruction]) -> None:
    bases = [ins.args.split()[0] for ins in instructions if ins.keyword == "FROM"]
    assert bases and all(base == "python:3.11-slim" for base in bases), bases


def test_the_project_is_installed_with_pip_install_dot(instructions: list[Instruction]) -> None:
    runs = [shlex.split(ins.args) for ins in instructions if ins.keyword == "RUN"]
    assert any("pip" in argv and "install" in argv and "." in argv for argv in runs)


def test_the_dependencies_are_the_service_lock_installed_with_hashes(
    instructions: list[Instruction],
) -> None:
    runs = [shlex.split(ins.args) for ins in instructions if ins.keyword == "RUN"]
    installs = [argv for argv in runs if argv[:2] == ["pip", "install"]]
    locked = [argv for argv in installs if "requirements/service.lock" in argv]
    assert locked and all("--require-hashes" in argv for argv in locked), installs
    # Everything else installs only the project itself, nothing resolved on the build day.
    for argv in installs:
        assert argv in locked or ("--no-deps" in argv and "--no-build-isolation" in argv), argv
    first_lock_run = next(i for i, ins in enumerate(instructions)
                          if ins.keyword == "RUN" and "requirements/service.lock" in ins.args)
    copied = {src for c in copies(instructions[:first_lock_run]) for src in c.sources}
    assert "requirements/service.lock" in copied


def test_every_package_of_the_project_is_copied_before_the_install(
    instructions: list[Instruction],
) -> None:
    pyproject = tomllib.loads((REPO / "pyproject.toml").read_text(encoding="utf-8"))
    patterns = pyproject["tool"]["setuptools"]["packages"]["find"]["include"]
    packages = {p.rstrip("*") for p in patterns}
    install = next(i for i, ins in enumerate(instructions)
                   if ins.keyword == "RUN" and re.search(r"pip install\b.* \.$", ins.args))
    copied = {src.rstrip("/") for c in copies(instructions[:install]) for src in c.sources}
    assert packages | {"pyproject.toml"} <= copied, packages | {"pyproject.toml"} - copied


def test_the_image_runs_as_a_user_it_creates_not_root(final_stage: list[Instruction]) -> None:
    users = [ins.args for ins in final_stage if ins.keyword == "USER"]
    assert users, "the final stage has no USER line: the container would run as root"
    user = users[-1].split(":")[0]
    assert user not in {"root", "0"}
    created = [ins for ins in final_stage if ins.keyword == "RUN" and "useradd" in ins.args]
    assert any(shlex.split(ins.args)[-1] == user for ins in created), f"no useradd for {user}"
    last_user = max(i for i, ins in enumerate(final_stage) if ins.keyword == "USER")
    assert final_stage[-1].keyword == "CMD" and last_user < len(final_stage) - 1


def test_copied_paths_exist_and_reach_the_build_context(instructions: list[Instruction]) -> None:
    ignore = DockerIgnore.read(DOCKERIGNORE)
    local = [c for c in copies(instructions) if c.from_stage is None]
    assert local
    for copy in local:
        for source in copy.sources:
            path = REPO / source
            assert path.exists(), f"COPY {source}: no such path in the repository"
            files = [path] if path.is_file() else [p for p in path.rglob("*") if p.is_file()]
            needed = [f.relative_to(REPO).as_posix() for f in files
                      if "__pycache__" not in f.parts and f.suffix != ".pyc"]
            assert needed, f"COPY {source}: nothing to copy"
            excluded = [f for f in needed if ignore.excludes(f)]
            assert not excluded, f".dockerignore drops what COPY {source} needs: {excluded[:5]}"


def test_the_service_finds_its_data_folders_where_they_are_copied(
    final_stage: list[Instruction],
) -> None:
    env: dict[str, str] = {}
    for ins in final_stage:
        if ins.keyword == "ENV":
            env.update(env_pairs(ins.args))
    dest = {c.sources[0].rstrip("/"): c.dest for c in copies(final_stage) if c.from_stage is None}
    assert env["DUPLEX_DOMAINS_DIR"] == dest["domains"]
    assert env["DUPLEX_MIGRATIONS_DIR"] == dest["migrations"]
    # alembic.ini finds the migrations through %(here)s: it must sit next to them.
    ini = configparser.ConfigParser(interpolation=None)
    ini.read(REPO / "alembic.ini")
    assert ini["alembic"]["script_location"] == "%(here)s/migrations"
    assert posixpath.join(posixpath.dirname(dest["alembic.ini"]), "migrations") == dest["migrations"]


def test_dockerfile_env_names_are_settings(instructions: list[Instruction]) -> None:
    names = {name for ins in instructions if ins.keyword == "ENV" for name in env_pairs(ins.args)}
    assert "DUPLEX_DOMAINS_DIR" in names
    assert not unknown_env_names(names), unknown_env_names(names)


def test_default_cmd_serves_on_all_interfaces(final_stage: list[Instruction]) -> None:
    argv = command_argv(_only(final_stage, "CMD").args)
    assert argv == SERVE
    assert cli_error(argv) is None, cli_error(argv)
    assert _only(final_stage, "EXPOSE").args.split() == [argv[argv.index("--port") + 1]]


def test_healthcheck_requests_healthz_on_the_served_port(final_stage: list[Instruction]) -> None:
    flags, rest = split_flags(_only(final_stage, "HEALTHCHECK").args)
    assert {"interval", "timeout", "retries"} <= set(flags)
    keyword, _, command = rest.partition(" ")
    assert keyword == "CMD"
    check_healthcheck_argv(command_argv(command), port=SERVE[-1])


def test_python_run_by_the_build_imports_names_that_exist(instructions: list[Instruction]) -> None:
    snippets = [s for ins in instructions if ins.keyword == "RUN"
                for s in python_snippets(shlex.split(ins.args))]
    assert snippets
    for snippet in snippets:
        for module, name in imported_names(snippet):
            if name is None:
                # Found, not imported: importing the whole app is the build's job, not this
                # test's, and would tie it to every module's import time.
                assert importlib.util.find_spec(module) is not None, f"no module {module}"
            else:
                assert hasattr(importlib.import_module(module), name), f"{module} has no {name}"


def imported_names(code: str) -> Iterator[tuple[str, str | None]]:
    for node in ast.walk(ast.parse(code)):
        if isinstance(node, ast.Import):
            yield from ((alias.name, None) for alias in node.names)
        elif isinstance(node, ast.ImportFrom) and node.module:
            yield from ((node.module, alias.name) for alias in node.names)


def check_healthcheck_argv(argv: list[str], *, port: str) -> None:
    """A healthcheck is a python one-liner that requests /healthz on ``port``."""
    snippets = python_snippets(argv)
    assert len(snippets) == 1, argv
    ast.parse(snippets[0])
    urls = re.findall(r"https?://[^'\"\s]+", snippets[0])
    assert urls == [f"http://127.0.0.1:{port}/healthz"], urls


# ---- .dockerignore ----------------------------------------------------------------------------


@dataclass(frozen=True)
class DockerIgnore:
    """Docker's rules, as far as this repository uses them: ``*``, ``?``, ``**``, ``!``; a
    pattern that matches a folder excludes what is inside it; the last matching pattern wins."""

    rules: tuple[tuple[bool, re.Pattern[str]], ...]

    @staticmethod
    def read(path: Path) -> DockerIgnore:
        rules = []
        for raw in path.read_text(encoding="utf-8").splitlines():
            line = raw.strip()
            if not line or line.startswith("#"):
                continue
            include = line.startswith("!")
            pattern = posixpath.normpath(line.lstrip("!").strip().lstrip("/"))
            rules.append((include, _glob_regex(pattern)))
        return DockerIgnore(tuple(rules))

    def excludes(self, relative: str) -> bool:
        excluded = False
        for include, regex in self.rules:
            if regex.fullmatch(relative):
                excluded = not include
        return excluded


def _glob_regex(pattern: str) -> re.Pattern[str]:
    out, i = [], 0
    while i < len(pattern):
        if pattern.startswith("**/", i):
            out.append("(?:.*/)?")
            i += 3
        elif pattern.startswith("**", i):
            out.append(".*")
            i += 2
        else:
            out.append({"*": "[^/]*", "?": "[^/]"}.get(pattern[i], re.escape(pattern[i])))
            i += 1
    return re.compile("".join(out) + "(?:/.*)?")


def test_dockerignore_keeps_local_state_out_of_the_context() -> None:
    ignore = DockerIgnore.read(DOCKERIGNORE)
    for path in (".venv/bin/python", ".git/HEAD", "duplex.db", "app/__pycache__/cli.cpython-311.pyc",
                 "docker/.env", ".env"):
        assert ignore.excludes(path), path
    for path in ("app/cli.py", "domains/blocksworld/domain.pddl", "migrations/env.py"):
        assert not ignore.excludes(path), path


def test_dockerignore_matcher_follows_negation_and_folders(tmp_path: Path) -> None:
    file = tmp_path / ".dockerignore"
    file.write_text("domains\n!domains/blocksworld\n**/*.yaml\n")
    ignore = DockerIgnore.read(file)
    assert ignore.excludes("domains/barman/domain.pddl")
    assert not ignore.excludes("domains/blocksworld/domain.pddl")
    assert ignore.excludes("domains/blocksworld/domain.yaml")


# ---- compose.yaml -----------------------------------------------------------------------------

_INTERPOLATION = re.compile(
    r"\$\$|\$\{(?P<name>[A-Za-z_]\w*)(?:(?P<op>:?[-?+])(?P<arg>[^}]*))?\}|\$(?P<bare>[A-Za-z_]\w*)"
)


def interpolate(value: str, env: Mapping[str, str]) -> str:
    """Compose's variable substitution (``$$``, ``${X}``, ``${X:-d}``, ``${X-d}``, ``${X:?e}``,
    ``${X:+r}``), so the values the containers get can be checked."""

    def one(match: re.Match[str]) -> str:
        if match.group(0) == "$$":
            return "$"
        name = match.group("name") or match.group("bare")
        op, arg = match.group("op") or "", match.group("arg") or ""
        present = name in env and (bool(env[name]) or not op.startswith(":"))
        if op.endswith("-"):
            return env[name] if present else arg
        if op.endswith("?"):
            if not present:
                raise KeyError(f"${{{name}}} is required: {arg}")
            return env[name]
        if op.endswith("+"):
            return arg if present else ""
        return env.get(name, "")

    return _INTERPOLATION.sub(one, value)


def interpolated_names(value: str) -> set[str]:
    return {m.group("name") or m.group("bare") for m in _INTERPOLATION.finditer(value)
            if m.group(0) != "$$"}


def environment(service: Mapping[str, Any]) -> dict[str, str | None]:
    """A service's environment; None for a name passed through from the host unset."""
    raw = service.get("environment", {})
    if isinstance(raw, list):
        return {k: (v if sep else None) for k, sep, v in (item.partition("=") for item in raw)}
    return {k: None if v is None else str(v) for k, v in raw.items()}


def _strings(node: Any) -> Iterator[str]:
    if isinstance(node, str):
        yield node
    elif isinstance(node, Mapping):
        for key, value in node.items():
            yield from _strings(key)
            yield from _strings(value)
    elif isinstance(node, list):
        for item in node:
            yield from _strings(item)


@pytest.fixture(scope="module")
def compose() -> dict[str, Any]:
    data: dict[str, Any] = yaml.safe_load(COMPOSE.read_text(encoding="utf-8"))
    return data


@pytest.fixture(scope="module")
def services(compose: dict[str, Any]) -> dict[str, dict[str, Any]]:
    found: dict[str, dict[str, Any]] = compose["services"]
    return found


def _condition(service: Mapping[str, Any], dependency: str) -> str | None:
    depends = service.get("depends_on", {})
    if isinstance(depends, list):
        return "service_started" if dependency in depends else None
    entry = depends.get(dependency)
    return None if entry is None else str(entry.get("condition", "service_started"))


def test_compose_has_the_stack(services: dict[str, dict[str, Any]]) -> None:
    assert {"postgres", "redis", *DUPLEX_SERVICES} <= set(services)


def test_duplex_services_share_one_image_built_from_the_dockerfile(
    services: dict[str, dict[str, Any]],
) -> None:
    images = {services[name].get("image") for name in DUPLEX_SERVICES}
    assert len(images) == 1 and None not in images, images
    for name in DUPLEX_SERVICES:
        build = services[name]["build"]
        context = (COMPOSE.parent / build["context"]).resolve()
        assert context == REPO
        assert (context / build["dockerfile"]).resolve() == DOCKERFILE


def test_every_duplex_command_in_compose_parses(services: dict[str, dict[str, Any]]) -> None:
    expected = {"migrate": ["duplex", "migrate"], "api": SERVE, "worker": ["duplex", "worker"]}
    for name, argv in expected.items():
        command = services[name]["command"]
        assert (command if isinstance(command, list) else shlex.split(command)) == argv
        assert cli_error(argv) is None, cli_error(argv)


def test_postgres_is_healthchecked_and_keeps_its_data(
    compose: dict[str, Any], services: dict[str, dict[str, Any]],
) -> None:
    postgres = services["postgres"]
    assert "pg_isready" in postgres["healthcheck"]["test"]
    volume, _, target = next(v for v in postgres["volumes"] if ":" in v).partition(":")
    assert target == "/var/lib/postgresql/data" and volume in compose["volumes"]
    assert "ports" not in postgres


def test_redis_is_healthchecked(services: dict[str, dict[str, Any]]) -> None:
    assert services["redis"]["healthcheck"]["test"][-2:] == ["redis-cli", "ping"]


def test_migrate_runs_once_postgres_is_healthy(services: dict[str, dict[str, Any]]) -> None:
    migrate = services["migrate"]
    assert _condition(migrate, "postgres") == "service_healthy"
    assert migrate.get("restart", "no") == "no"  # a one-shot that restarts would loop forever


def test_api_starts_after_migration_and_redis(services: dict[str, dict[str, Any]]) -> None:
    api = services["api"]
    assert _condition(api, "migrate") == "service_completed_successfully"
    assert _condition(api, "redis") == "service_healthy"
    port = SERVE[-1]
    assert any(str(p).split(":")[-1] == port for p in api["ports"])
    check_healthcheck_argv(api["healthcheck"]["test"], port=port)


def test_worker_scales(services: dict[str, dict[str, Any]]) -> None:
    worker = services["worker"]
    assert "container_name" not in worker and "ports" not in worker
    assert _condition(worker, "migrate") == "service_completed_successfully"
    assert _condition(worker, "redis") == "service_healthy"
    # The image's HTTP healthcheck would mark every worker unhealthy: it serves no HTTP.
    assert worker["healthcheck"] == {"disable": True}


def test_compose_env_names_are_settings(compose: dict[str, Any]) -> None:
    named: set[str] = set()
    for name in DUPLEX_SERVICES:
        named |= set(environment(compose["services"][name]))
    for text in _strings(compose):
        named |= interpolated_names(text)
    assert set(LLM_SETTINGS) <= named
    assert not unknown_env_names(named), unknown_env_names(named)


def test_compose_env_points_at_the_stack_and_loads_as_settings(
    services: dict[str, dict[str, Any]], monkeypatch: pytest.MonkeyPatch,
) -> None:
    postgres = {k: interpolate(str(v), {}) for k, v in environment(services["postgres"]).items()}
    envs = [environment(services[name]) for name in DUPLEX_SERVICES]
    assert all(env == envs[0] for env in envs)
    # As containers started from a shell that sets nothing: pass-through names stay unset.
    values = {k: interpolate(v, {}) for k, v in envs[0].items() if v is not None}
    database = make_url(values["DATABASE_URL"])
    assert database.drivername == "postgresql+asyncpg" and database.host == "postgres"
    assert (database.username, database.password, database.database) == (
        postgres["POSTGRES_USER"], postgres["POSTGRES_PASSWORD"], postgres["POSTGRES_DB"])
    redis = make_url(values["REDIS_URL"])
    assert redis.drivername == "redis" and redis.host == "redis"

    import os

    for name in list(os.environ):
        if is_service_env_name(name):
            monkeypatch.delenv(name)
    for name, value in values.items():
        monkeypatch.setenv(name, value)
    settings = Settings()
    assert settings.database_url == values["DATABASE_URL"]
    assert settings.redis_url == values["REDIS_URL"]
    assert settings.fast_llm() is None and settings.slow_llm() is None


def test_interpolation_follows_compose() -> None:
    env = {"SET": "x", "EMPTY": ""}
    assert interpolate("${SET:-d}/${EMPTY:-d}/${EMPTY-d}/${NONE-d}/$$HOME/${SET:+r}", env) == (
        "x/d//d/$HOME/r")
    with pytest.raises(KeyError):
        interpolate("${NONE:?set it}", env)


# ---- README -----------------------------------------------------------------------------------


def readme_commands() -> list[list[str]]:
    """The ``duplex ...`` commands in the README's shell blocks (after ``run --rm api`` etc.)."""
    text = README.read_text(encoding="utf-8")
    out = []
    for block in re.findall(r"```(?:sh|bash|console)\n(.*?)```", text, flags=re.S):
        for line in block.replace("\\\n", " ").splitlines():
            tokens = shlex.split(line, comments=True)
            if "duplex" in tokens:
                out.append(tokens[tokens.index("duplex"):])
    return out


def test_readme_commands_parse_and_create_a_key_first() -> None:
    commands = readme_commands()
    assert commands
    for argv in commands:
        assert cli_error(argv) is None, cli_error(argv)
    assert any(argv[1] == "keys" and "--admin" in argv for argv in commands)


def test_cli_check_rejects_what_duplex_would_refuse() -> None:
    assert cli_error(["duplex", "no-such-command"]) is not None
    assert cli_error(["duplex", "solve", "blocksworld", "p.pddl", "--no-such-option"]) is not None
    assert cli_error(["duplex", "solve", "blocksworld", "p.pddl", "--time-limit", "5"]) is None
    assert unknown_env_names({"DUPLEX_FAST_LLM_MODLE", "DATABASE_URL", "PATH"}) == {
        "DUPLEX_FAST_LLM_MODLE"}
