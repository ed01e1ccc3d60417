"""``bench --suite attack``: every headline promise of the scenarios whose ``[domain]`` has an
``attack`` table, searched with CMA-ES and with the random baseline at the same budget, on each
plant it names; the report's section "Promises under attack".

Every point a search runs is inside the domain's hypotheses (``Space.inside``), so a
counterexample found is one of the paper's own assumptions; each is written as a scenario file
and replayed, its margin checked bit for bit.
"""

import json
import time
from pathlib import Path

from formation_mj import falsify
from formation_mj.domain import Space
from formation_mj.errors import ScenarioError
from formation_mj.evaluate import json_safe
from formation_mj.formatting import cell, fmt
from formation_mj.schema import ScenarioSpec

SEED = 0  # the searches' seed: the suite's results are the same on every machine


def promises(spec: ScenarioSpec, duration: float | None) -> list[str]:
    """The headline claims an attack searches: those whose window opens before the runs end."""
    length = duration if duration is not None else spec.run.duration
    claims = {c.id: c for c in spec.claims}
    for k, c in enumerate(spec.domain.attack.claims):  # checked here: a file that extends one
        if c not in claims:  # with other claims inherits its attack, and is not attacked
            raise ScenarioError(spec.source, f"domain.attack.claims.{k}", f"no claim {c!r}")
    ids = spec.domain.attack.claims or spec.domain.headline(list(claims))
    return [
        c for c in ids
        if claims[c].check not in ("below_after", "above_after") or claims[c].after < length
    ]  # fmt: skip


def run(specs: list[ScenarioSpec], backend, workers: int, out: Path, figures: bool,
        progress=print) -> list[dict]:  # fmt: skip
    """Every attack of ``specs`` (each with a ``[domain.attack]``), its files into ``out``; one
    record per (scenario, plant, claim)."""
    records = []
    for spec in specs:
        attack = spec.domain.attack
        space = Space(spec)
        for plant, budget in attack.budgets().items():
            if plant not in spec.plants:  # a file that extends it may offer fewer
                continue
            start = time.perf_counter()
            finder = falsify.Falsifier(space, plant, attack.duration, workers, backend,
                                       attack.population, progress=progress)  # fmt: skip
            searches, mine = [], []
            for claim in promises(spec, attack.duration):
                pair = [finder.search(claim, opt, budget, SEED) for opt in falsify.OPTIMIZERS]
                searches += pair
                record = {"scenario": spec.name, "plant": plant, "claim": claim,
                          "budget": budget, "population": attack.population,
                          "duration": attack.duration, "elements": space.names,
                          "searches": {}}  # fmt: skip
                for x in pair:
                    entry = {k: v for k, v in x.as_dict().items() if k not in ("points",)}
                    if x.found is not None:
                        point = x.points[x.found]
                        name = f"{spec.name}-{plant}-{claim}-{x.optimizer}.toml"
                        falsify.replay(space, x, plant, attack.duration, out / name)
                        entry.update(counterexample=name, overrides=point["overrides"],
                                     values=dict(zip(space.names, point["values"], strict=True)),
                                     error=point["error"])  # fmt: skip
                    record["searches"][x.optimizer] = entry
                mine.append(record)
            figure = f"{spec.name}-{plant}-search.png"
            if figures and searches:
                falsify.draw_search(searches, out / figure)
            for r in mine:
                r["figure"] = figure if figures and searches else None
                r["wall_s"] = time.perf_counter() - start
            records += mine
    (out / "attack.json").write_text(json.dumps(json_safe(records), indent=1) + "\n")
    return records


def _result(entry: dict) -> str:
    if entry["falsified"]:
        return f"**falsified in {entry['runs_to_falsify']} runs** ({fmt(entry['best_margin'])})"
    return f"not falsified in {entry['runs']} runs (smallest margin {fmt(entry['best_margin'])})"


def section(records: list[dict], specs: dict[str, ScenarioSpec]) -> list[str]:
    """The report's "Promises under attack"."""
    if not records:
        return []
    lines = [
        "## Promises under attack",
        "",
        "Each headline promise searched for a point of its scenario's `[domain]` where it fails: "
        "`formation-mj falsify` with CMA-ES (`cma`, bounded, from the shipped point, candidates "
        "outside the domain's hypotheses drawn again) and with uniform random sampling at the "
        f"same budget, both from seed {SEED}. Every run is of a point inside the hypotheses, so "
        "a counterexample is the paper's own case, not a bug of the domain. Runs to falsify "
        "count from the search's first run; a search stops at its first failing run.",
        "",
        "| scenario | plant | promise | domain | budget | CMA-ES | random | counterexample |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for r in records:
        spec = specs[r["scenario"]]
        variables = ", ".join(v.name for v in spec.domain.variables)
        domain = f"{len(r['elements'])} values ({variables})"
        files = [f"[{e['optimizer']}]({e['counterexample']})" for e in r["searches"].values()
                 if e.get("counterexample")]  # fmt: skip
        lines.append(
            f"| {r['scenario']} | {r['plant']} | `{r['claim']}` | {cell(domain)} | "
            f"{r['budget']} | {_result(r['searches']['cma'])} | "
            f"{_result(r['searches']['random'])} | {', '.join(files) or '-'} |"
        )
    lines.append("")
    for figure in dict.fromkeys(r["figure"] for r in records if r.get("figure")):
        lines.append(f"![{figure}]({figure})")
    lines.append("")
    for r in records:
        for e in r["searches"].values():
            if e.get("values"):
                shown = ", ".join(f"{k} = {v:.6g}" for k, v in e["values"].items())
                if len(e["values"]) > 24:  # an arm team's every joint: the file says them
                    shown = f"{len(e['values'])} values, in {e['counterexample']}"
                what = f" (the run diverged: {e['error']})" if e.get("error") else ""
                lines.append(f"- {r['scenario']} on {r['plant']}, `{r['claim']}`, "
                             f"{e['optimizer']}{what}: {shown}")  # fmt: skip
    return [*lines, ""]
