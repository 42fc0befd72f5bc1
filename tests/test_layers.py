"""The pure core stays pure: no module in the attn_drake/ folder imports pydrake."""

import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def _pure_modules() -> list[str]:
    core = ROOT / "attn_drake"
    names = []
    for path in sorted(core.rglob("*.py")):
        parts = path.relative_to(ROOT).with_suffix("").parts
        names.append(".".join(p for p in parts if p != "__init__"))
    return names


def test_core_modules_exist():
    modules = _pure_modules()
    assert "attn_drake.lwr" in modules and "attn_drake.assessment" in modules


def test_attn_drake_folder_imports_no_pydrake():
    modules = _pure_modules()
    code = (
        "import importlib, sys\n"
        f"for name in {modules!r}:\n"
        "    importlib.import_module(name)\n"
        "bad = sorted(m for m in sys.modules if m == 'pydrake' or m.startswith('pydrake.'))\n"
        "print(','.join(bad))\n"
    )
    result = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, cwd=ROOT, check=True
    )
    assert result.stdout.strip() == "", f"pydrake imported by the core: {result.stdout}"


def test_no_top_level_systems_package_installed():
    """DESIGN.md: never install top-level packages named systems, diagrams or sims."""
    code = (
        "import importlib.util, sys\n"
        "sys.path = [p for p in sys.path if p not in ('', '.')]\n"
        "print([n for n in ('systems', 'diagrams', 'sims') if importlib.util.find_spec(n)])\n"
    )
    result = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, cwd="/", check=True
    )
    assert result.stdout.strip() == "[]"
