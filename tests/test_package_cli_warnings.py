"""A unit slip met on the command line (issue 27) is one line, once: ``jaxsusp: warning:``
with the likely unit and the fix, not the package's source line, and not again when the
spec's car is rebuilt from its description."""

import numpy as np

from jaxsusp import cli

H = np.linspace(0.12, 0.21, 10)
AREA = 0.0167 - 0.11 * (H - 0.165)
VOLUME = 0.0029 + 0.0169 * (H - 0.165)
P = np.array([2e5, 4e5, 6e5])


def test_a_datasheet_in_litres_warns_once_in_one_line(tmp_path, capsys):
    sheet = tmp_path / "sheet.csv"
    rows = [f"{h},{1000 * v},{','.join(str(p * a) for p in P)}" for h, a, v in zip(H, AREA, VOLUME)]
    sheet.write_text("height, volume, F@2 bar, F@4 bar, F@6 bar\n" + "\n".join(rows) + "\n")
    spec = tmp_path / "si.toml"
    spec.write_text(
        '[axes]\nV_20 = [0.008, 0.012]\n[fixed]\nC = 5e-9\n[car]\ndatasheet = "sheet.csv"\n'
    )
    out = tmp_path / "si.npz"
    assert cli.main(["sweep", str(spec), "-o", str(out), "--no-progress"]) == 0
    err = capsys.readouterr().err.splitlines()
    assert len(err) == 1, err
    assert err[0].startswith("jaxsusp: warning: ") and "litres: divide by 1000" in err[0], err
    assert ".py:" not in err[0]
