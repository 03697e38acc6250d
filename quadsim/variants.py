"""Named gait variants: parameter overrides over the default gait file (a tagged registry)."""
from __future__ import annotations

from pathlib import Path

from .errors import InputError
from .fileio import read_yaml, repo_relative
from .gait import DEFAULT_GAIT_FILE, GaitParams, load_gait_params, params_from_mapping
from .robot import REPO_ROOT

VARIANTS_FILE = REPO_ROOT / "gaits" / "variants.yaml"


def variant_label(variant: str, params_file) -> str:
    """What reports call a gait: the variant, or the parameter file it was run from."""
    if params_file is None:
        return variant
    # "thesis" adds no overrides, so the file alone names the gait.
    return repo_relative(params_file) if variant == "thesis" else f"{variant} over {repo_relative(params_file)}"


def params_from_file(ref, source: str, field: str) -> dict:
    """The whole parameter dict of the gait file a variant's ``params_from`` names (repo-relative);
    a missing file is an InputError naming ``source`` and ``field``."""
    gait_file = REPO_ROOT / str(ref)
    if not gait_file.is_file():
        raise InputError(source, field, f"no such gait file: {ref}")
    return load_gait_params(gait_file).to_dict()


def load_variants(path: str | Path = VARIANTS_FILE) -> dict[str, dict]:
    """Variant name -> {"description": str, "params": {overrides}} from a variants YAML file.

    A variant gives ``params`` (overrides over gaits/default.yaml) or ``params_from`` (a complete gait
    file, e.g. a tuned.yaml, repo-relative), so a tuned gait is registered without copying it; ``base``
    (a variant registered above it in the file) starts its ``params`` from that variant's, so a variant
    of a variant names only what it changes.
    """
    path = Path(path)
    data = read_yaml(path)
    if not isinstance(data, dict) or not isinstance(data.get("variants"), dict):
        raise InputError(str(path), "variants", "must be a mapping of variant names")
    out = {}
    base = load_gait_params(DEFAULT_GAIT_FILE)
    for name, spec in data["variants"].items():
        if not isinstance(spec, dict):
            raise InputError(str(path), f"variants.{name}", "must be a mapping")
        bad = set(spec) - {"description", "base", "params", "params_from"}
        if bad:
            raise InputError(str(path), f"variants.{name}.{sorted(bad)[0]}",
                             "unknown key; expected description, base, params or params_from")
        if "params_from" in spec:
            params = params_from_file(spec["params_from"], str(path), f"variants.{name}.params_from")
        else:
            params = spec.get("params", {}) or {}
        if "base" in spec:
            if spec["base"] not in out:
                raise InputError(str(path), f"variants.{name}.base",
                                 f"unknown variant {spec['base']!r}; registered above it: {sorted(out)}")
            params = {**out[spec["base"]]["params"], **params}
        params_from_mapping(params, str(path), base=base, prefix=f"variants.{name}.params.")
        out[str(name)] = {"description": str(spec.get("description", "")), "params": dict(params)}
    return out


def resolve_params(variant: str = "thesis", params_file: str | Path | None = None,
                   variants_file: str | Path = VARIANTS_FILE) -> GaitParams:
    """Gait parameters: the defaults (or ``params_file``) with the named variant's overrides on top."""
    base = load_gait_params(params_file or DEFAULT_GAIT_FILE)
    variants = load_variants(variants_file)
    if variant not in variants:
        raise InputError(str(variants_file), "variant", f"unknown variant {variant!r}; known: {sorted(variants)}")
    return params_from_mapping(variants[variant]["params"], str(variants_file), base=base,
                               prefix=f"variants.{variant}.params.")
