"""JUnit XML, in the schema pytest's ``--junitxml`` writes, so that a CI system (GitHub Actions,
GitLab CI, Jenkins) shows each claim on each plant of each run as a test: ``classname`` the
scenario and plant (and seed, where a scenario has several runs), ``name`` the claim id. A failed
claim is a ``failure`` whose message gives measured, bound and margin; an n/a claim is
``skipped``; a run that stopped is an ``error`` with its divergence line.
"""

import socket
import time
import xml.etree.ElementTree as ET
from pathlib import Path

# The file's first bytes: what ``--junit-xml`` may replace (a report of ours, not another file).
HEAD = b'<?xml version="1.0" encoding="utf-8"?>\n<testsuites name="formation-mj"'


def case(classname: str, claim: dict) -> dict:
    """One claim (``ClaimResult.as_dict()``, or a sweep row's claim) as a test case."""
    out = {"classname": classname, "name": claim["id"]}
    if claim["passed"] is None:
        out["skipped"] = (
            f"n/a: the run ends before the claim can be judged (after {claim['after']} s)"
        )
    elif claim["passed"] is False:
        out["failure"] = (
            f"measured {claim['measured']}, bound {claim['bound']}, margin {claim['margin']} "
            f"({claim['check']}; {claim['source']})"
        )
    return out


def stopped(classname: str, error: str) -> dict:
    """A run that stopped (diverged, or raised) as a test case in error."""
    return {"classname": classname, "name": "run", "error": error}


def write(path: Path, suite: str, cases: list[dict], wall_s: float) -> None:
    """The cases as one ``testsuite`` of a ``testsuites`` document at ``path``."""
    counts = {k: sum(k in c for c in cases) for k in ("failure", "skipped", "error")}
    root = ET.Element("testsuites", name="formation-mj")
    top = ET.SubElement(
        root, "testsuite", name=suite, errors=str(counts["error"]),
        failures=str(counts["failure"]), skipped=str(counts["skipped"]), tests=str(len(cases)),
        time=f"{wall_s:.3f}", timestamp=time.strftime("%Y-%m-%dT%H:%M:%S"),
        hostname=socket.gethostname(),
    )  # fmt: skip
    for c in cases:
        node = ET.SubElement(top, "testcase", classname=c["classname"], name=c["name"], time="0")
        for kind in ("failure", "skipped", "error"):
            if kind in c:
                ET.SubElement(node, kind, message=c[kind]).text = c[kind]
    body = ET.tostring(root, encoding="unicode")
    path.write_text('<?xml version="1.0" encoding="utf-8"?>\n' + body, encoding="utf-8")
