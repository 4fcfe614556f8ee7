"""A model that answers the worked example's facts for another task (issue 28), on domains whose
example shares the tasks' naming: the IPC folders of ../shared/bench/ipc-classical.

Starts the real service (``duplex serve``, SQLite, no slow model) with the fake LLM answering
every extraction with the worked example's, as small models copy a few-shot example
(``copy_example``). Each one-domain folder is registered over HTTP from its PDDL with ``p01`` as
the worked example; its other problems are said in the drafted templates and planned with
``POST /v1/plans``. A success is right when its plan is valid on the task's own ground truth and
wrong otherwise; a task whose facts are the example's (the copy is then the right answer) is
counted apart. The target: 0 wrong successes.

    .venv/bin/python perf/copied_examples.py [--suite DIR] [--json]
"""

from __future__ import annotations

import argparse
import collections
import json
import os
import socket
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

import httpx

ROOT = Path(__file__).resolve().parents[1]
sys.path[:0] = [str(ROOT), str(ROOT / "tests")]

from fakes.fake_llm import FakeLLM  # noqa: E402

from app.planning import Extraction, PlanningError  # noqa: E402
from app.planning.draft import draft_domain, say_task  # noqa: E402
from app.planning.model import parse_task  # noqa: E402
from app.planning.validate import validate_texts  # noqa: E402

SUITE = ROOT.parent / "shared" / "bench" / "ipc-classical"


def _free_port() -> int:
    with socket.socket() as probe:
        probe.bind(("127.0.0.1", 0))
        port: int = probe.getsockname()[1]
        return port


def _serve(tmp: Path, llm_url: str) -> tuple[subprocess.Popen[bytes], str]:
    port = _free_port()
    env = {k: v for k, v in os.environ.items() if not k.startswith("DUPLEX_")}
    env |= {"DATABASE_URL": f"sqlite+aiosqlite:///{tmp / 'copied.db'}",
            "DUPLEX_FAST_LLM_BASE_URL": llm_url, "DUPLEX_FAST_LLM_MODEL": "weak",
            "DUPLEX_LLM_MAX_RETRIES": "0", "DUPLEX_PLAN_QUALITY": "first"}
    log = (tmp / "server.log").open("wb")
    process = subprocess.Popen([sys.executable, "-m", "app.cli", "serve", "--port", str(port)],
                               cwd=ROOT, env=env, stdout=log, stderr=subprocess.STDOUT)
    url = f"http://127.0.0.1:{port}"
    deadline = time.monotonic() + 120
    while time.monotonic() < deadline:
        if process.poll() is not None:
            raise RuntimeError((tmp / "server.log").read_text()[-2000:])
        try:
            if httpx.get(url + "/healthz", timeout=1).status_code == 200:
                return process, url
        except httpx.HTTPError:
            pass
        time.sleep(0.2)
    process.kill()
    raise RuntimeError("the service did not start")


def _facts(extraction: Extraction) -> tuple[frozenset[Any], ...]:
    return (frozenset(extraction.objects), frozenset(extraction.init),
            frozenset(extraction.goal), frozenset(extraction.numbers))


def _folder(client: httpx.Client, folder: Path) -> list[dict[str, Any]]:
    pddl = (folder / "domain.pddl").read_text(encoding="utf-8")
    example = (folder / "p01.pddl").read_text(encoding="utf-8")
    try:
        _yaml, spec = draft_domain(pddl, example_problem=example)
    except PlanningError as exc:
        return [{"domain": folder.name, "task": "-", "outcome": f"not drafted: {exc}"[:120]}]
    domain_id = f"copied-{folder.name}"[:60].lower()
    answer = client.post("/v1/domains", json={"pddl": pddl, "example_problem": example,
                                              "id": domain_id})
    if answer.status_code != 201:
        return [{"domain": folder.name, "task": "-",
                 "outcome": f"not registered: {answer.json().get('code')}"}]
    example_facts = _facts(spec.example_extraction)
    rows = []
    for path in sorted(folder.glob("p*.pddl")):
        if path.name == "p01.pddl" or path.name.endswith("-domain.pddl"):
            continue
        truth_text = path.read_text(encoding="utf-8")
        truth = Extraction.from_problem(parse_task(pddl, truth_text).problem)
        job = client.post("/v1/plans", json={"domain": domain_id,
                                             "task": say_task(spec, truth)}).json()
        same = _facts(truth) == example_facts
        if job.get("status") != "succeeded":
            outcome = job.get("failure_reason") or job.get("code") or str(job.get("status"))
        else:
            valid = validate_texts(pddl, truth_text, job["plan"]).valid
            outcome = ("right: the example's facts are the task's" if same and valid
                       else "right" if valid else "WRONG SUCCESS")
        rows.append({"domain": folder.name, "task": path.stem, "outcome": outcome,
                     "facts_equal_example": same})
    return rows


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--suite", type=Path, default=SUITE)
    parser.add_argument("--json", action="store_true")
    args = parser.parse_args()
    folders = sorted(f for f in args.suite.iterdir()
                     if (f / "domain.pddl").is_file() and (f / "p01.pddl").is_file())
    rows: list[dict[str, Any]] = []
    with tempfile.TemporaryDirectory(prefix="duplex-copied-") as tmp, FakeLLM() as fake:
        fake.load_script({"default": {"copy_example": True}})
        process, url = _serve(Path(tmp), fake.url)
        try:
            with httpx.Client(base_url=url, timeout=300) as client:
                for folder in folders:
                    for row in _folder(client, folder):
                        rows.append(row)
                        if not args.json:
                            print(f"{row['domain']:24} {row['task']:5} {row['outcome']}",
                                  flush=True)
        finally:
            process.terminate()
            process.wait(timeout=30)
    counts = collections.Counter(r["outcome"] for r in rows)
    if args.json:
        print(json.dumps({"rows": rows, "counts": counts}, indent=2))
    else:
        print(dict(counts))
    return 1 if counts["WRONG SUCCESS"] else 0


if __name__ == "__main__":
    raise SystemExit(main())
