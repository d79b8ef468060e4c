"""The house rules the linter can check: ruff with ``[tool.ruff]`` of pyproject.toml on src, tests, benchmarks."""

import json
import shutil
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def _ruff() -> list[str]:
    exe = shutil.which("ruff", path=str(Path(sys.executable).parent)) or shutil.which("ruff")
    assert exe, "ruff is not installed: it is in the 'test' extra (pip install -e '.[test]')"
    return [exe]


def test_ruff_finds_nothing():
    r = subprocess.run([*_ruff(), "check", "--no-cache", "--output-format", "concise", "src", "tests", "benchmarks"],
                       cwd=ROOT, capture_output=True, text=True)
    assert r.returncode == 0, f"ruff findings (see [tool.ruff] in pyproject.toml):\n{r.stdout}{r.stderr}"


def test_ruff_reads_the_project_configuration():
    # the check above is only as strict as the configuration it runs with: one line over 120
    # characters (and an unused import) must be findings, a 120-character line must not
    code = "import os\n" + "x = '" + "a" * 114 + "'\n" + "y = '" + "b" * 115 + "'\n"
    r = subprocess.run([*_ruff(), "check", "--no-cache", "--output-format", "json", "--stdin-filename",
                        "src/camchar/_lint_probe.py", "-"], cwd=ROOT, input=code, capture_output=True, text=True)
    found = sorted((f["code"], f["location"]["row"]) for f in json.loads(r.stdout))
    assert found == [("E501", 3), ("F401", 1)], r.stdout + r.stderr
