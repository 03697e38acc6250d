"""Named gait variants: parameter overrides over the default gait file (a tagged registry)."""
from __future__ import annotations

import itertools
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path

from quadsim.common.errors import InputError
from quadsim.common.fileio import read_yaml, repo_relative
from quadsim.gait.walk import DEFAULT_GAIT_FILE, GaitParams, load_gait_params, params_from_mapping
from quadsim.common.resources import data_path
from quadsim.model.robot import check_name
from quadsim.common.yamlio import shown

VARIANTS_FILE = data_path("gaits/variants.yaml")


def variant_label(variant: str, params_file) -> str:
    """What reports call a gait: the variant, or the parameter file it was run from."""
    if params_file is None:
        return variant
    # "thesis" adds no overrides, so the file alone names the gait.
    return repo_relative(params_file) if variant == "thesis" else f"{variant} over {repo_relative(params_file)}"


def params_from_file(ref, source: str, field: str) -> dict:
    """The whole parameter dict of the gait file a variant's ``params_from`` names (relative to the
    package data root, which mirrors the checkout: ``gaits/...``, ``results/tuned-turn/tuned.yaml``);
    a missing file is an InputError naming ``source`` and ``field``."""
    gait_file = data_path(str(ref))
    if not gait_file.is_file():
        raise InputError(source, field, f"no such gait file: {ref}")
    return load_gait_params(gait_file).to_dict()


VARIANT_KEYS = ("description", "base", "params", "params_from")


@dataclass(frozen=True)
class Variant:
    """A named gait: its full parameters and the overrides (over the defaults) that define it."""

    name: str
    description: str
    params: GaitParams
    overrides: dict


def _entry(spec, source: str, field: str, bases: Mapping[str, dict], bases_are: str) -> tuple[str, dict]:
    """(description, overrides) of one variant entry ``{description, base, params, params_from}``.

    ``base`` names an entry of ``bases`` (name -> its overrides), which ``bases_are`` describes for the
    message; the overrides are the base's, then the ``params_from`` file's, then ``params``."""
    if not isinstance(spec, Mapping):
        raise InputError(source, field, f"must be a mapping with {', '.join(VARIANT_KEYS)}, got {shown(spec)}")
    bad = [k for k in spec if k not in VARIANT_KEYS]
    if bad:
        raise InputError(source, f"{field}.{bad[0]}", f"unknown key; expected {', '.join(VARIANT_KEYS)}")
    description = spec.get("description", "")
    if description is None:
        description = ""
    if not isinstance(description, str):
        raise InputError(source, f"{field}.description", f"must be text, got {shown(description)}")
    base = {}
    if spec.get("base") is not None:
        name = spec["base"]
        if not isinstance(name, str):
            raise InputError(source, f"{field}.base", f"must be a variant name, got {shown(name)}")
        if name not in bases:
            raise InputError(source, f"{field}.base", f"unknown variant {shown(name)}; {bases_are}: {sorted(bases)}")
        base = dict(bases[name])
    whole = {}
    if "params_from" in spec:
        ref = spec["params_from"]
        if not isinstance(ref, str):
            raise InputError(source, f"{field}.params_from", f"must be a gait file's path, got {shown(ref)}")
        whole = params_from_file(ref, source, f"{field}.params_from")
    params = spec.get("params") or {}
    if not isinstance(params, Mapping):
        raise InputError(source, f"{field}.params", f"must be a mapping of gait parameters, got {shown(params)}")
    return description, {**base, **whole, **{str(k): v for k, v in params.items()}}


def _names(section, source: str, field: str) -> Mapping:
    """A ``variants`` section: a mapping whose every key is an allowed name."""
    if not isinstance(section, Mapping):
        raise InputError(source, field, f"must be a mapping of variant names, got {shown(section)}")
    for name in section:
        check_name(name, source, f"{field}.{name}")
    return section


def load_variants(path: str | Path = VARIANTS_FILE) -> dict[str, dict]:
    """Variant name -> {"description": str, "params": {overrides}} from a variants YAML file.

    A variant gives ``params`` (overrides over gaits/default.yaml) or ``params_from`` (a complete gait
    file, e.g. a tuned.yaml, repo-relative), so a tuned gait is registered without copying it; ``base``
    (a variant registered above it in the file) starts its ``params`` from that variant's, so a variant
    of a variant names only what it changes.
    """
    path = Path(path)
    src = str(path)
    data = read_yaml(path)
    if not isinstance(data, Mapping) or "variants" not in data:
        raise InputError(src, "variants", "must be a mapping of variant names")
    extra = [k for k in data if k not in ("variants", RECOMMENDED_KEY)]
    if extra:
        raise InputError(src, str(extra[0]), f"unknown section; a registry has only 'variants' and '{RECOMMENDED_KEY}'")
    out: dict[str, dict] = {}
    base = load_gait_params(DEFAULT_GAIT_FILE)
    for name, spec in _names(data["variants"], src, "variants").items():
        above = {n: v["params"] for n, v in out.items()}
        description, params = _entry(spec, src, f"variants.{name}", above, "registered above it")
        params_from_mapping(params, src, base=base, prefix=f"variants.{name}.params.")
        out[name] = {"description": description, "params": params}
    _check_recommended(data, src, out)
    return out


# The variants file's key naming the turn the project recommends (README, docs/results.md).
RECOMMENDED_KEY = "recommended_turn"


def _check_recommended(data: Mapping, src: str, names) -> None:
    """InputError unless the file's ``recommended_turn`` (when it has one) names one of its variants."""
    if RECOMMENDED_KEY in data and data[RECOMMENDED_KEY] not in names:
        raise InputError(src, RECOMMENDED_KEY, f"must name a variant of the file, got {shown(data[RECOMMENDED_KEY])}; "
                                               f"known: {sorted(names)}")


def recommended_turn(path: str | Path = VARIANTS_FILE) -> str:
    """The name of the recommended turn: the registry's ``recommended_turn``."""
    load_variants(path)  # the whole file checked, so the name is a registered variant
    data = read_yaml(Path(path))
    if RECOMMENDED_KEY not in data:
        raise InputError(str(path), RECOMMENDED_KEY, "missing: the registry names the recommended turn")
    return str(data[RECOMMENDED_KEY])


def load_variants_file(path: str | Path) -> list[Variant]:
    """Variants of a YAML file, in file order; raises InputError naming file, variant and key.

    Shape::

        variants:                      # by list
          NAME: {description: ..., base: REGISTERED_NAME, params: {KEY: VALUE, ...}}
          NAME2: {params_from: results/tuned-turn/tuned.yaml}   # a complete gait file
        include: [thesis, body_shift]  # registered variants (gaits/variants.yaml) by name
        grids:                         # by grid: one variant per combination
          - {name: PREFIX, base: REGISTERED_NAME, params: {KEY: [V1, V2], ...}}

    Names are 1 to 64 of ``A-Z a-z 0-9 _ . -`` (they reach tables and file names).
    """
    path = Path(path)
    src = str(path)
    data = read_yaml(path)
    if not isinstance(data, Mapping):
        raise InputError(src, "(top level)", "must be a mapping with 'variants', 'include' or 'grids'")
    unknown = [k for k in data if k not in ("variants", "include", "grids", RECOMMENDED_KEY)]
    if unknown:
        raise InputError(src, str(unknown[0]), f"unknown section; expected variants, include, grids or {RECOMMENDED_KEY}")
    defaults = load_gait_params(DEFAULT_GAIT_FILE)
    registered = load_variants(VARIANTS_FILE)
    reg_params = {n: v["params"] for n, v in registered.items()}
    out: list[Variant] = []
    include = data.get("include") or []
    if not isinstance(include, list):
        raise InputError(src, "include", f"must be a list of registered variant names, got {shown(include)}")
    for i, name in enumerate(include):
        if not isinstance(name, str) or name not in registered:
            raise InputError(src, "include", f"unknown variant {shown(name)} (entry {i}); registered: {sorted(registered)}")
        ov = dict(registered[name]["params"])
        out.append(Variant(name, registered[name]["description"],
                           params_from_mapping(ov, src, base=defaults, prefix=f"include.{name}."), ov))
    for name, spec in _names(data.get("variants") or {}, src, "variants").items():
        field = f"variants.{name}"
        description, ov = _entry(spec, src, field, reg_params, "registered")
        out.append(Variant(name, description, params_from_mapping(ov, src, base=defaults, prefix=f"{field}.params."), ov))
    grids = data.get("grids") or []
    if not isinstance(grids, list):
        raise InputError(src, "grids", f"must be a list of grids, got {shown(grids)}")
    for gi, grid in enumerate(grids):
        field = f"grids[{gi}]"
        if not isinstance(grid, Mapping) or "name" not in grid or not isinstance(grid.get("params"), Mapping):
            raise InputError(src, field, "must be a mapping with 'name' and 'params' (KEY: [values])")
        prefix = check_name(grid["name"], src, f"{field}.name")
        axes_spec = grid["params"]
        description, base = _entry({k: v for k, v in grid.items() if k not in ("name", "params")}, src, field,
                                   reg_params, "registered")
        keys = [str(k) for k in axes_spec]
        axes = []
        for k, vals in axes_spec.items():
            if not isinstance(vals, list) or not vals:
                raise InputError(src, f"{field}.params.{k}", "must be a non-empty list of values")
            axes.append(vals)
        for combo in itertools.product(*axes):
            ov = {**base, **dict(zip(keys, combo))}
            name = f"{prefix}[" + ",".join(f"{k}={v}" for k, v in zip(keys, combo)) + "]"
            out.append(Variant(name, description, params_from_mapping(ov, src, base=defaults, prefix=f"{field}.params."), ov))
    names = [v.name for v in out]
    dup = sorted({n for n in names if names.count(n) > 1})
    if dup:
        raise InputError(src, f"variants.{dup[0]}", "defined twice")
    if not out:
        raise InputError(src, "variants", "defines no variant")
    _check_recommended(data, src, names)
    return out


def find_variant(variants_file: str | Path, name: str) -> Variant:
    """The variant called ``name`` in a variants file (list, include or grid); an unknown name is an
    InputError naming the file."""
    variants = load_variants_file(variants_file)
    for v in variants:
        if v.name == name:
            return v
    raise InputError(str(variants_file), "variant", f"unknown variant {shown(name)}; known: {[v.name for v in variants]}")


def resolve_params(variant: str = "thesis", params_file: str | Path | None = None,
                   variants_file: str | Path = VARIANTS_FILE) -> GaitParams:
    """Gait parameters: the defaults (or ``params_file``) with the named variant's overrides on top."""
    base = load_gait_params(params_file or DEFAULT_GAIT_FILE)
    variants = load_variants(variants_file)
    if variant not in variants:
        raise InputError(str(variants_file), "variant", f"unknown variant {shown(variant)}; known: {sorted(variants)}")
    return params_from_mapping(variants[variant]["params"], str(variants_file), base=base,
                               prefix=f"variants.{variant}.params.")
