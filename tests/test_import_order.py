"""roadmu's imports point down one layer order and form no cycle (tools/import_order.py, read with ast).

The order (estimator < paths < fmi < scenarios < data < cosim < evaluation < report, training <
bench, sweep < commands < cli) is the checker's LAYERS, shown in docs/architecture.md; the tests on
small made-up graphs show that the checker fails on what it must refuse.
"""

import importlib.util
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="module")
def checker():
    spec = importlib.util.spec_from_file_location("import_order", ROOT / "tools" / "import_order.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_roadmu_and_training_import_down_the_layers_without_cycles(checker):
    graph = checker.import_graph()
    assert {"roadmu.cosim.master", "roadmu.training.dataset", "roadmu.estimator.features"} <= set(graph)
    assert checker.problems(graph) == []


def test_an_added_upward_import_fails(checker):
    graph = {module: set(targets) for module, targets in checker.import_graph().items()}
    graph["roadmu.scenarios.catalogue"].add("roadmu.report.markdown")
    assert (
        "roadmu.scenarios.catalogue imports roadmu.report.markdown, a higher layer "
        "(roadmu.report is not below roadmu.scenarios)"
    ) in checker.problems(graph)


def test_a_cycle_is_named_module_by_module(checker):
    graph = {
        "roadmu.cosim.a": {"roadmu.cosim.b"},
        "roadmu.cosim.b": {"roadmu.cosim.c"},
        "roadmu.cosim.c": {"roadmu.cosim.a"},
    }
    assert checker.problems(graph) == [
        "import cycle: roadmu.cosim.a -> roadmu.cosim.b -> roadmu.cosim.c -> roadmu.cosim.a"
    ]


def test_peers_of_one_layer_import_neither_each_other_nor_upwards(checker):
    graph = {
        "roadmu.report.x": {"roadmu.training.y", "roadmu.evaluation.z"},
        "roadmu.training.y": set(),
        "roadmu.evaluation.z": {"roadmu.sweep.w"},
        "roadmu.sweep.w": set(),
    }
    assert checker.problems(graph) == [
        "roadmu.evaluation.z imports roadmu.sweep.w, a higher layer (roadmu.sweep is not below roadmu.evaluation)",
        "roadmu.report.x imports roadmu.training.y, a peer (roadmu.training is not below roadmu.report)",
    ]


def test_a_module_outside_every_layer_is_named(checker):
    assert checker.problems({"roadmu.newthing": set(), "roadmu": set()}) == [
        "roadmu.newthing: in no layer of LAYERS (tools/import_order.py)"
    ]


def test_lazy_relative_and_type_checking_imports_count(checker, tmp_path):
    source = tmp_path / "mod.py"
    source.write_text(
        "from typing import TYPE_CHECKING\n"
        "from . import sibling\n"
        "if TYPE_CHECKING:\n"
        "    from roadmu.data.signal_map import SignalMap\n"
        "def later():\n"
        "    import roadmu.report.plots\n"
        "    from roadmu.evaluation import scoring, not_a_module\n"
    )
    modules = dict.fromkeys(
        [
            "roadmu.cosim.mod",
            "roadmu.cosim.sibling",
            "roadmu.data.signal_map",
            "roadmu.report.plots",
            "roadmu.evaluation",
            "roadmu.evaluation.scoring",
        ],
        source,
    )
    assert checker.imports_of("roadmu.cosim.mod", source, modules) == {
        "roadmu.cosim.sibling",
        "roadmu.data.signal_map",
        "roadmu.report.plots",
        "roadmu.evaluation",
        "roadmu.evaluation.scoring",
    }


def test_the_architecture_doc_shows_the_checked_order(checker):
    assert checker.layer_line() in (ROOT / "docs" / "architecture.md").read_text()
