"""The package stands in floors, a folder each (demtriax.core.imports.LAYERS), and no module
imports from a floor above its own."""

from demtriax.core import imports


def test_every_module_is_in_a_layer_folder_or_at_the_top():
    layers = {name for floor in imports.LAYERS for name in floor}
    loose = [m for m in imports.graph() if m not in imports.TOP
             and imports.layer_of(m) not in layers]
    assert not loose, f"modules outside the layer folders: {loose}"
    assert all(imports.layer_of(m) for m in imports.graph() if m not in imports.TOP)


def test_no_module_imports_from_a_floor_above_it():
    assert imports.upward_imports() == []


def test_the_check_sees_an_upward_import(monkeypatch):
    graph = dict(imports.graph())
    graph["demtriax.physics.bm"] = graph["demtriax.physics.bm"] | {"demtriax.data.gather"}
    graph["demtriax.run.runner"] = graph["demtriax.run.runner"] | {"demtriax.report.figures"}
    graph["demtriax.core.files"] = graph["demtriax.core.files"] | {"demtriax"}   # the face
    monkeypatch.setattr(imports, "graph", lambda: graph)
    assert imports.upward_imports() == [("demtriax.core.files", "demtriax"),
                                        ("demtriax.physics.bm", "demtriax.data.gather"),
                                        ("demtriax.run.runner", "demtriax.report.figures")]
