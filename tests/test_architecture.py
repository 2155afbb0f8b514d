"""The layers of docs/architecture.md hold: import-linter's contracts in pyproject.toml."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import grimp
import pytest

ROOT = Path(__file__).resolve().parents[1]
LINT = Path(sys.executable).with_name("lint-imports")


def test_import_contracts_are_kept():
    if not LINT.exists():  # pragma: no cover - installed with the test extra
        pytest.fail(f"lint-imports not found beside {sys.executable}: pip install -e '.[test]'")
    run = subprocess.run([str(LINT), "--no-cache"], cwd=ROOT, capture_output=True, text=True,
                         timeout=120)
    assert run.returncode == 0, run.stdout + run.stderr
    assert "2 kept, 0 broken" in run.stdout


def test_no_module_of_src_is_in_an_import_cycle():
    graph = grimp.build_graph("suspensim", include_external_packages=False)
    cycles = [(a, b) for a in graph.modules for b in graph.find_modules_directly_imported_by(a)
              if a != b and graph.chain_exists(importer=b, imported=a)
              and not b.startswith(a + ".") and not a.startswith(b + ".")]
    assert cycles == []


def test_the_web_app_never_imports_the_command_line():
    graph = grimp.build_graph("suspensim", include_external_packages=False)
    assert not graph.chain_exists(importer="suspensim.web", imported="suspensim.cli",
                                  as_packages=True)


def test_the_core_never_imports_faces_or_figures():
    graph = grimp.build_graph("suspensim", include_external_packages=False)
    # SimulationResult.plot() imports the figure when it is called, by design
    graph.remove_import(importer="suspensim.simulation", imported="suspensim.plots")
    faces = ("suspensim.cli", "suspensim.web", "suspensim.plots")
    core = [m for m in graph.modules if m.count(".") == 1
            and m.split(".")[1] not in ("cli", "web", "plots", "reproduction", "studies")]
    for module in core:
        for face in faces:
            chain = graph.find_shortest_chain(importer=module, imported=face, as_packages=True)
            assert chain is None, chain


def test_examples_import_only_the_public_api():
    import ast

    import suspensim

    for path in sorted((ROOT / "examples").glob("*.py")):
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.ImportFrom) and (node.module or "").startswith("suspensim"):
                assert node.module == "suspensim", f"{path.name} imports {node.module}"
                missing = [a.name for a in node.names if a.name not in suspensim.__all__]
                assert missing == [], f"{path.name}: {missing} not in suspensim.__all__"


def test_the_public_api_offers_every_controller_family_of_the_cli():
    import suspensim
    from suspensim.controllers.registry import _FAMILIES

    for family in _FAMILIES.values():
        assert family.__name__ in suspensim.__all__
    for name in ("make_controller", "simulate", "compare", "stationary_stats",
                 "frequency_response", "comfort", "comfort_of_signal", "RealTimeController",
                 "reproduce", "run_study", "load_study"):
        assert name in suspensim.__all__ and hasattr(suspensim, name)
