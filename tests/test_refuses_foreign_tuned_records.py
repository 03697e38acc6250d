"""`tune --check` refuses a tuned.yaml that is no record of `quadsim tune` (a hand-edited or foreign
file): one line naming the file, exit 2, no traceback; nothing rewritten."""
import pytest

from .conftest import ROOT
from .refusals import assert_refused, edited, write

TUNED = (ROOT / "results" / "tuned-turn" / "tuned.yaml").read_text()


@pytest.mark.parametrize("text", [
    "a: 1\n",
    "- 1\n- 2\n",
    edited(TUNED, "\nseed: ", "\nseed: .inf\nx_seed: "),
    TUNED + "seed: 1\n",
], ids=["foreign_mapping", "list", "seed_inf", "seed_twice"])
def test_tune_check_refuses_foreign_record(cli, tmp_path, text):
    f = write(tmp_path, "tuned.yaml", text)
    assert_refused(cli("tune", "--gait", "turn", "--check", "--out", tmp_path), f)
    assert f.read_text() == text and sorted(p.name for p in tmp_path.iterdir()) == ["tuned.yaml"]
