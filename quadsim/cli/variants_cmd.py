"""``quadsim variants``: the registered gait variants, one a line, the recommended turn marked."""
from __future__ import annotations

# A line of the listing stays readable in an 100-column terminal; the whole text is in the file.
DESCRIPTION_CHARS = 80


def register(sub) -> None:
    p = sub.add_parser("variants", help="list the registered gait variants (gaits/variants.yaml), the recommended turn marked")
    p.set_defaults(func=run)


def first_sentence(text: str) -> str:
    """The description up to its first full stop, cut at a word to DESCRIPTION_CHARS."""
    import textwrap

    text = " ".join(text.split())
    cut = text.find(". ")
    if cut >= 0:
        text = text[:cut]
    return textwrap.shorten(text.rstrip("."), DESCRIPTION_CHARS, placeholder=" ...")


def listing(path=None) -> list[str]:
    """The lines `quadsim variants` prints for the registry at ``path`` (default gaits/variants.yaml)."""
    from quadsim.gait.variants import VARIANTS_FILE, load_variants, recommended_turn

    path = path or VARIANTS_FILE
    variants = load_variants(path)
    best = recommended_turn(path)
    width = max(len(n) for n in variants)
    lines = [f"{'*' if name == best else ' '} {name:<{width}}  {first_sentence(v['description'])}"
             for name, v in variants.items()]
    return lines + [f"* the recommended turn ({best}); run, report, tune, serve and panel take `--variant NAME`"]


def run(args) -> int:
    print("\n".join(listing()))
    return 0
