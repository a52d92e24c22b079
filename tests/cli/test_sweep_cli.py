"""The sweep → results → report path as a user runs it, and the report in headless Chromium."""

import csv
import json
import subprocess
import sys

import pytest

import reliefkit as rk
from reliefkit.cli import main


def _cli(*args):
    return subprocess.run([sys.executable, "-m", "reliefkit", *args], capture_output=True,
                          text=True, timeout=300)


def _chromium():
    from selenium import webdriver
    from selenium.webdriver.chrome.service import Service

    options = webdriver.ChromeOptions()
    options.binary_location = "/usr/bin/chromium"
    for flag in ("--headless=new", "--no-sandbox", "--disable-gpu", "--disable-dev-shm-usage"):
        options.add_argument(flag)
    options.set_capability("goog:loggingPrefs", {"browser": "ALL"})
    return webdriver.Chrome(service=Service("/usr/bin/chromedriver"), options=options)


def check_page_in_chromium(page):
    """Load ``page`` offline: it renders, every image decodes, the console has no errors."""
    driver = _chromium()
    try:
        driver.get(page.resolve().as_uri())
        assert driver.execute_script("return document.readyState") == "complete"
        images = driver.execute_script(
            "return Array.from(document.images).map(i => [i.alt, i.complete, i.naturalWidth])")
        assert images, "the report has no images"
        broken = [alt for alt, complete, width in images if not complete or width == 0]
        assert not broken, f"images that did not load: {broken}"
        errors = [e for e in driver.get_log("browser") if e["level"] in ("SEVERE", "ERROR")]
        assert not errors, errors
        return driver.title, len(images)
    finally:
        driver.quit()


def test_tiny_sweep_end_to_end(tmp_path):
    db = tmp_path / "results.db"
    done = _cli("sweep", "-o", str(db), "--method", "iterative", "--method", "parallax",
                "--material", "bricks", "--theta", "45,75", "--resolution", "64",
                "--texture-size", "64", "--workers", "1", "--images")
    assert done.returncode == 0, done.stderr
    assert "4 cells measured, 0 already stored, 4 in the grid" in done.stdout
    again = _cli("sweep", "-o", str(db), "--method", "iterative", "--method", "parallax",
                 "--material", "bricks", "--theta", "45,75", "--resolution", "64",
                 "--texture-size", "64", "--workers", "1", "--quiet", "--images")
    assert "0 cells measured, 4 already stored" in again.stdout

    out_csv = tmp_path / "r.csv"
    done = _cli("results", str(db), "--method", "iterative", "-o", str(out_csv))
    assert done.returncode == 0, done.stderr
    rows = list(csv.DictReader(out_csv.open()))
    assert [(r["method"], float(r["theta"])) for r in rows] == [("iterative", 45.0),
                                                                ("iterative", 75.0)]
    assert all(0.0 <= float(r["share_over_1"]) <= 1.0 for r in rows)
    assert all(float(r["psnr"]) > 0 and 0 < float(r["ssim"]) < 1 and 0 < float(r["flip"]) < 1
               for r in rows)
    done = _cli("results", str(db), "--format", "json", "--where", "theta=75",
                "--columns", "method,theta,fetches_mean")
    parsed = json.loads(done.stdout)
    assert sorted(r["method"] for r in parsed) == ["iterative", "parallax"]
    assert {r["fetches_mean"] for r in parsed if r["method"] == "parallax"} == {1.0}

    report = tmp_path / "report"
    done = _cli("report", str(db), "-o", str(report))
    assert done.returncode == 0, done.stderr
    page = report / "index.html"
    text = page.read_text()
    assert "http://" not in text and "https://" not in text  # nothing fetched: readable offline
    assert "<th>trace (ms)</th>" in text and "<th>precompute (ms)</th>" in text
    for heading in ("Results", "Error against cost and angle", "Where methods fail",
                    "Convergence", "Rendered images against the exact reference", "Settings",
                    "Software"):
        assert heading in text
    assert 'alt="fronts per warp, ' in text  # error against 8×4 block-max fetches
    title, count = check_page_in_chromium(page)
    assert title == "reliefkit evaluation report"
    assert count >= 6 + 4 * 3  # plots, maps, histograms; image, reference, difference per cell
    assert _cli("report", str(db), "-o", str(report)).returncode == 2  # exists: needs --force
    assert _cli("report", str(db), "-o", str(report), "--force").returncode == 0


@pytest.mark.parametrize("args, message", [
    (["--method", "nosuch", "--material", "bricks", "--theta", "45"], "unknown method 'nosuch'"),
    (["--method", "pom!", "--material", "bricks", "--theta", "45"], "unknown method"),
    (["--method", "iterative", "--material", "nosuch", "--theta", "45"],
     "unknown material 'nosuch'"),
    (["--method", "iterative", "--material", "bricks", "--theta", "85:30:5"],
     "stop is below start"),
    (["--method", "iterative", "--material", "bricks", "--theta", "95"], "view angle"),
    (["--method", "iterative max_iterations=", "--material", "bricks", "--theta", "45"],
     "write name=values"),
    (["--method", "iterative", "--material", "bricks", "--theta", "45", "--scale", "0"],
     "scale must be a positive"),
    (["--method", "iterative", "--material", "bricks"], "--theta"),
    (["--method", "iterative", "--material", "bricks", "--theta", "45", "--workers", "0"],
     "--workers"),
])
def test_bad_sweep_specs_are_one_line_errors(tmp_path, capsys, args, message):
    db = tmp_path / "r.db"
    assert main(["sweep", "-o", str(db), *args]) == 2
    err = capsys.readouterr().err
    assert message in err and err.count("\n") == 1 and "Traceback" not in err
    assert not db.exists()  # nothing was started


def test_results_and_report_errors(tmp_path, capsys):
    assert main(["results", str(tmp_path / "none.db")]) == 2
    assert "no results database" in capsys.readouterr().err
    assert main(["report", str(tmp_path / "none.db"), "-o", str(tmp_path / "r")]) == 2
    assert "no results database" in capsys.readouterr().err


def test_sweep_on_a_dask_scheduler(tmp_path, capsys):
    from distributed import LocalCluster

    db = tmp_path / "dask.db"
    with LocalCluster(n_workers=1, threads_per_worker=1, processes=False,
                      dashboard_address=None) as cluster:
        assert main(["sweep", "-o", str(db), "--method", "parallax", "--method", "iterative",
                     "--material", "sine", "--theta", "60", "--resolution", "16",
                     "--texture-size", "32", "--no-images", "--quiet", "--scheduler",
                     cluster.scheduler_address]) == 0
    assert "2 cells measured, 0 already stored, 2 in the grid" in capsys.readouterr().out
    assert main(["results", str(db), "--format", "json", "--columns", "method"]) == 0
    assert sorted(r["method"] for r in json.loads(capsys.readouterr().out)) == [
        "iterative", "parallax"]


SMALL_GRID = ["--method", "parallax", "--material", "sine", "--theta", "60", "--resolution",
              "8", "--texture-size", "16", "--no-images", "--workers", "1"]


def test_sweep_progress_is_on_stderr_and_off_without_a_terminal(tmp_path):
    for name, extra in (("a.db", []), ("b.db", ["--progress"])):
        done = _cli("sweep", "-o", str(tmp_path / name), *SMALL_GRID, *extra)
        assert done.returncode == 0, done.stderr
        lines = done.stdout.splitlines()  # the summary alone: no bar on stdout
        assert len(lines) == 1 and lines[0].startswith("1 cells measured"), done.stdout
        if extra:  # asked for, without a terminal: a plain line per cell on stderr
            # the cell's label lists the method's resolved parameters, as registered
            defaults = sorted(rk.get("parallax").defaults().items())
            settings = " ".join(f"{k}={v}" for k, v in defaults)
            assert done.stderr.startswith(f"sweep: 1/1 parallax[{settings}] sine θ=60"), \
                done.stderr
        else:
            assert done.stderr == ""


def test_a_corrupt_material_leaves_no_database(tmp_path, capsys):
    broken = tmp_path / "broken.png"
    broken.write_bytes(b"\x89PNG\r\n\x1a\n" + b"\x00" * 40)
    db = tmp_path / "s.db"
    assert main(["sweep", "-o", str(db), "--method", "parallax", "--material", str(broken),
                 "--theta", "60", "--workers", "2"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "broken.png" in err
    assert sorted(p.name for p in tmp_path.iterdir()) == ["broken.png"]


def test_the_scale_defaults_to_each_materials_own(tmp_path, capsys):
    from reliefkit import materials

    db = tmp_path / "s.db"
    assert main(["sweep", "-o", str(db), "--method", "parallax", "--material", "sine",
                 "--material", "cones", "--theta", "60", "--resolution", "8", "--texture-size",
                 "16", "--no-images", "--workers", "1"]) == 0
    capsys.readouterr()
    assert main(["results", str(db), "--format", "json", "--columns", "material,scale,size"]) == 0
    rows = json.loads(capsys.readouterr().out)
    assert sorted((r["material"], r["scale"], r["size"]) for r in rows) == [
        ("cones", materials.builtin_scale("cones"), 16),
        ("sine", materials.builtin_scale("sine"), 16)]
    assert materials.builtin_scale("cones") != materials.builtin_scale("sine")


def test_the_old_size_option_still_works_with_one_warning(tmp_path, capsys):
    db = tmp_path / "s.db"
    assert main(["sweep", "-o", str(db), "--method", "parallax", "--material", "sine",
                 "--theta", "60", "--resolution", "8", "--size", "16", "--no-images",
                 "--workers", "1"]) == 0
    err = capsys.readouterr().err
    assert err == "reliefkit: warning: --size is deprecated here; use --texture-size\n"
    assert main(["results", str(db), "--format", "json", "--columns", "size"]) == 0
    assert json.loads(capsys.readouterr().out) == [{"size": 16}]
