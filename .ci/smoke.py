"""CI's verdict on the smoke bench: every run ran (none stopped), and its report is whole.

python .ci/smoke.py FOLDER STATUS   (the bench's folder and exit status)
"""

import json
import sys
import xml.etree.ElementTree as ET
from pathlib import Path

folder, status = Path(sys.argv[1]), int(sys.argv[2])
files = ("report.md", "report.html", "report.json", "junit.xml")
missing = [name for name in files if not (folder / name).is_file()]
if status not in (0, 1) or missing:
    sys.exit(f"smoke bench: exit status {status}, missing {', '.join(missing) or 'nothing'}")
report = json.loads((folder / "report.json").read_text())
if report["stopped"]:
    stops = "; ".join(f"{r['scenario']} on {r['plant']}: {r['error']}" for r in report["stopped"])
    sys.exit(f"smoke bench: runs stopped: {stops}")
suite = ET.parse(folder / "junit.xml").getroot().find("testsuite")
runs = sum(len(g["runs"]) for g in report["scenarios"])
print(
    f"smoke bench: {runs} runs in {report['wall_time_s']:.0f} s, none stopped; "
    f"{suite.get('tests')} claims, {suite.get('failures')} failed at reduced length, "
    f"{suite.get('skipped')} n/a (exit {status}); reports in {folder}"
)
