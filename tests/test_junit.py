"""JUnit XML for CI systems: bench's and sweep's reports parse, in pytest's schema, and their
counts match report.json and sweep.json."""

import json
import xml.etree.ElementTree as ET

from formation_mj import spec
from formation_mj.cli import main


def counts(path) -> dict:
    suite = ET.parse(path).getroot().find("testsuite")
    cases = suite.findall("testcase")
    seen = {k: sum(c.find(k) is not None for c in cases) for k in ("failure", "skipped", "error")}
    assert int(suite.get("tests")) == len(cases)
    for k, n in seen.items():  # the suite's attributes say what its cases hold
        assert int(suite.get(f"{k}s" if k != "skipped" else k)) == n
    return {"tests": len(cases), **seen}


def test_bench_writes_junit_whose_counts_match_its_report(tmp_path, capsys):
    out, xml = tmp_path / "reports", tmp_path / "bench.xml"
    argv = ["bench", "--suite", "front-point", "--out", str(out), "--duration", "0.1",
            "--workers", "1", "--no-figures", "--no-fragility", "--junit-xml", str(xml)]  # fmt: skip
    main(argv)
    report = json.loads((out / "report.json").read_text())
    claims = [c for g in report["scenarios"] for r in g["runs"] for c in r["claims"]]
    assert counts(xml) == {
        "tests": len(claims) + len(report["stopped"]),
        "failure": sum(c["passed"] is False for c in claims),
        "skipped": sum(c["passed"] is None for c in claims),
        "error": len(report["stopped"]),
    }
    first = ET.parse(xml).getroot().find("testsuite").find("testcase")
    name, plant = first.get("classname").split(".")
    assert plant in spec.load(name).plants and first.get("name")
    # a second report replaces the first; a file of another kind is never replaced
    main(argv)
    foreign = tmp_path / "notes.xml"
    foreign.write_text("<notes/>")
    capsys.readouterr()
    assert main([*argv[:-1], str(foreign)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "--junit-xml" in err[0] and "is not a JUnit report" in err[0]
    assert foreign.read_text() == "<notes/>"


def test_sweep_writes_junit_whose_counts_match_its_rows(planted, tmp_path):
    xml = tmp_path / "sweep.xml"
    out = tmp_path / "sw"
    main(["sweep", str(planted), "--domain", "6", "--workers", "1", "--out", str(out),
          "--junit-xml", str(xml)])  # fmt: skip
    rows = json.loads((out / "sweep.json").read_text())["runs"]
    claims = [c for r in rows for c in r["claims"]]
    got = counts(xml)
    assert got["tests"] == len(claims) + sum(bool(r["error"]) for r in rows)
    assert got["failure"] == sum(c["passed"] is False for c in claims)
    names = {c.get("classname") for c in ET.parse(xml).getroot().iter("testcase")}
    assert len(names) == 6  # one per run: its seed and its point
