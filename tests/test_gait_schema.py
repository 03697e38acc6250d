"""GaitParams is the one schema of the gait parameters: the C struct, its defaults, the walk_params.h
macros and the binding's struct all follow its fields, names, C types and order."""
from __future__ import annotations

import dataclasses
import re

import numpy as np
import pytest

from quadsim.firmware import codegen as firmware
from quadsim.firmware.binding import INCLUDE_DIR, _ffi, library, params_struct
from quadsim.gait.walk import BOOL_KEYS, OPTIONAL_PARAMS, PARAM_BOUNDS, GaitParams
from quadsim.gait.variants import resolve_params

WALKSCRIPT_H = INCLUDE_DIR / "walkscript.h"


def struct_fields(header_text: str, name: str = "ws_params_t") -> list[tuple[str, str, int | None]]:
    """(C type, field, array length or None) of the fields of ``typedef struct {...} name;``, in order."""
    body = re.search(r"typedef struct \{([^}]*)\} " + name + ";", header_text)
    assert body, f"no {name} struct"
    text = re.sub(r"/\*.*?\*/", "", body.group(1), flags=re.DOTALL)
    out = []
    for decl in filter(None, (d.strip() for d in text.split(";"))):
        m = re.fullmatch(r"(\w+)\s+(\w+)(?:\[(\d+)\])?", decl)
        assert m, f"unexpected declaration in {name}: {decl!r}"
        out.append((m.group(1), m.group(2), int(m.group(3)) if m.group(3) else None))
    return out


def test_ws_params_t_declares_the_gait_params_fields_in_order():
    assert struct_fields(WALKSCRIPT_H.read_text()) == firmware.c_fields()


def test_the_struct_check_fails_on_swapped_fields_of_one_type():
    text = WALKSCRIPT_H.read_text()
    swapped = text.replace("float belly_y_mm;", "float @;").replace("float leg_lift_mm;", "float belly_y_mm;")
    swapped = swapped.replace("float @;", "float leg_lift_mm;")
    assert swapped != text
    assert struct_fields(swapped) != firmware.c_fields()


def test_walk_params_h_has_a_macro_for_every_field_and_no_other():
    macros = set(re.findall(r"^#define (WALK_\w+) ", firmware.WALK_HEADER.read_text(), re.MULTILINE))
    want = {f"WALK_{f.name.upper()}" for f in dataclasses.fields(GaitParams)}
    assert want <= macros
    assert macros - want == {"WALK_TURN_LEG_ORDER_COUNT"}


def test_ws_params_init_fills_every_field_by_name():
    text = firmware.PARAMS_INIT_HEADER.read_text()
    assert re.findall(r"^\s+\.(\w+) = WALK_(\w+), \\$", text, re.MULTILINE) == \
        [(f.name, f.name.upper()) for f in dataclasses.fields(GaitParams)]


def test_schema_tables_come_from_the_fields():
    names = {f.name for f in dataclasses.fields(GaitParams)}
    assert set(OPTIONAL_PARAMS) <= names and set(BOOL_KEYS) <= names
    assert set(PARAM_BOUNDS) - names == {"max_turn_at_once_deg"}
    for f in dataclasses.fields(GaitParams):
        assert f.metadata["c_doc"], f.name
        assert (f.metadata["bounds"] is not None) == (f.type == "float"), f.name


@pytest.mark.slow  # needs the C host build
def test_the_binding_struct_has_the_library_layout_and_every_value():
    lib = library()
    assert lib.fw_api_params_size() == _ffi.sizeof("ws_params_t")
    p = resolve_params("sweep_hold")
    s = params_struct(p)
    for f in dataclasses.fields(p):
        want = getattr(p, f.name)
        got = getattr(s, f.name)
        if f.type == "tuple":
            assert list(got) == list(want)
        elif f.type == "bool":
            assert got == int(want)
        else:
            assert got == float(np.float32(want)), f.name
