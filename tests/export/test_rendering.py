"""Templates and their renderer: exactly the named values, no more and no fewer."""
from __future__ import annotations

import re

import pytest

from ncskit.design import aux_layout, controller_layout, pendulum_design
from ncskit.design.codegen import fill_placeholders
from ncskit.export import EXPORT_FILES, HOST_TEMPLATES, TARGETS, export_c, render_template, template_names
from ncskit.export.fmu import FMU_TEMPLATES
from ncskit.export.render import template_placeholders


def test_fill_refuses_missing_and_unused_values():
    assert fill_placeholders("a @X@ b @Y_2@ @X@", {"X": 1, "Y_2": "z"}) == "a 1 b z 1"
    with pytest.raises(ValueError, match=r"without a value \['Y'\]"):
        fill_placeholders("@X@ @Y@", {"X": 1})
    with pytest.raises(ValueError, match=r"without a placeholder \['Z'\]"):
        fill_placeholders("@X@", {"X": 1, "Z": 2})
    assert fill_placeholders("$@ $< a@b.c", {}) == "$@ $< a@b.c"  # make's automatic variables are no placeholders
    assert fill_placeholders("@X@", {"X": "@Y@"}) == "@Y@"  # a value is inserted once, never re-expanded


def test_every_template_is_used_by_an_export():
    used = set(HOST_TEMPLATES.values())
    for target in TARGETS.values():
        used |= set(target.templates.values()) | {t for t in (target.makefile_rules, target.cmake_rules) if t}
    used |= set(FMU_TEMPLATES.values())
    assert sorted(used) == list(template_names())
    assert set(HOST_TEMPLATES) <= set(EXPORT_FILES)
    with pytest.raises(ValueError, match="no such template"):
        render_template("nope.in", {})
    names = template_placeholders("CMakeLists.txt.in")
    with pytest.raises(ValueError, match="without a value"):
        render_template("CMakeLists.txt.in", {})
    assert "@" not in render_template("CMakeLists.txt.in", {n: "x" for n in names}).replace("$@", "")


def test_header_defines_every_layout_field(tmp_path):
    d = pendulum_design().with_(timing={"T": 0.002}, predictor={"kind": "smith", "blocks": 4})
    export_c(d, tmp_path, compute_certificate=False)
    header = (tmp_path / "ncs_controller.h").read_text()
    defines = dict(re.findall(r"^#define (NCS_(?:STATE|AUX)_\w+)\s+(\d+)", header, re.M))
    for prefix, lay in (("NCS_STATE", controller_layout(d)), ("NCS_AUX", aux_layout(d.n))):
        assert int(defines[f"{prefix}_SIZE"]) == lay.size
        for name in lay.names:
            sl = lay.slice(name)
            assert int(defines[f"{prefix}_{name.upper()}_OFFSET"]) == sl.start, name
            assert int(defines[f"{prefix}_{name.upper()}_LEN"]) == sl.stop - sl.start, name
    wrapper = (tmp_path / "ncs_controller.c").read_text() + (tmp_path / "main.c").read_text()
    assert "ZBUF" not in wrapper and "ZBUF" not in header.split("typedef struct ncs_state")[1]
