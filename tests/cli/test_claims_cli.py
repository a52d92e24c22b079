import json
import subprocess
import sys

from reliefkit.cli import main

TINY = ["--material", "sine", "--theta", "70", "--texture-size", "32", "--resolution", "16",
        "--size", "16", "--quiet"]


def test_claims_prints_verdicts_with_numbers():
    done = subprocess.run([sys.executable, "-m", "reliefkit", "claims", *TINY],
                          capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr
    for number in (1, 2, 3, 4):
        assert f"Claim {number}:" in done.stdout
    assert done.stdout.count("verdict:") == 4
    assert "%" in done.stdout


def test_claims_json_and_target(capsys):
    assert main(["claims", *TINY, "--json"]) == 0
    parsed = json.loads(capsys.readouterr().out)
    assert [c["claim"] for c in parsed] == [1, 2, 3, 4]
    assert main(["claims", "--target", *TINY[:8], "--quiet"]) == 0
    out = capsys.readouterr().out
    assert "sine" in out and "target met in" in out


def test_claims_bad_input_is_one_line(capsys):
    assert main(["claims", "--material", "nosuch", "--quiet"]) == 2
    err = capsys.readouterr().err
    assert "unknown material 'nosuch'" in err and err.count("\n") == 1
    assert main(["claims", "--texture-size", "0", "--quiet"]) == 2
    assert "--texture-size" in capsys.readouterr().err
    assert main(["claims", "--size", "0", "--quiet"]) == 2
    assert "--size" in capsys.readouterr().err
