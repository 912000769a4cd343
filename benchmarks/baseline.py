"""Today's code as a baseline: the project's packages at a git revision, importable beside HEAD.

`load_baseline(rev)` writes `services/` and `shared/` as they are at `rev` (git show) into a
temporary directory as the package `baseline_<rev>` (their imports of `services.` and
`shared.` rewritten to it) and returns its name, so a benchmark can time the old code and
the new on the same inputs in the same process, back to back. The old modules get the new
code's arguments (scenes, parameters): it works as long as their interfaces agree, which the
benchmark checks by comparing the answers.
"""

from __future__ import annotations

import atexit
import importlib
import re
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path
from types import ModuleType

REPO = Path(__file__).resolve().parents[1]
PACKAGES = ("services", "shared")
_IMPORT = re.compile(r"^(\s*)(from|import) (services|shared)\b", re.MULTILINE)


class BaselineError(RuntimeError):
    """The revision cannot be read (no git, no such revision)."""


def _git(*args: str) -> str:
    try:
        done = subprocess.run(
            ["git", "-C", str(REPO), *args], check=True, capture_output=True, text=True
        )
    except (OSError, subprocess.CalledProcessError) as exc:
        raise BaselineError(f"git {' '.join(args)}: {exc}") from None
    return done.stdout


def load_baseline(rev: str) -> str:
    """The package name under which `rev`'s `services` and `shared` can be imported."""
    commit = _git("rev-parse", "--short", f"{rev}^{{commit}}").strip()
    name = f"baseline_{commit}"
    if name in sys.modules:
        return name
    root = Path(tempfile.mkdtemp(prefix="cableroute-baseline-"))
    atexit.register(shutil.rmtree, root, True)
    files = _git("ls-tree", "-r", "--name-only", commit, "--", *PACKAGES).split()
    for path in files:
        if not path.endswith(".py"):
            continue
        text = _git("show", f"{commit}:{path}")
        out = root / name / path
        out.parent.mkdir(parents=True, exist_ok=True)
        out.write_text(_IMPORT.sub(rf"\1\2 {name}.\3", text), encoding="utf-8")
    (root / name / "__init__.py").write_text("", encoding="utf-8")
    sys.path.insert(0, str(root))
    importlib.invalidate_caches()
    return name


def baseline_module(rev: str, module: str) -> ModuleType:
    """`module` (e.g. 'services.shape_estimator.estimate') as it is at `rev`."""
    return importlib.import_module(f"{load_baseline(rev)}.{module}")
