"""The reproduction report: one self-contained ``report/index.html`` from a results folder.

For every chapter and scenario: the dissertation's claims beside the measured values with pass
or fail, the figures (PNG embedded as data URIs, so the file opens from disk with no server and
no network), the parameters used, and the corrections, readings and stand-ins of the reference
notes where they apply. Built from the ``summary.json`` and PNG files that
:func:`robustctl.output.run_and_write` leaves, so ``robustctl report results`` rebuilds it.
"""
from __future__ import annotations

import base64
import json
from datetime import datetime, timezone
from html import escape
from pathlib import Path

import tomli_w

from .notes import for_scenario

CHAPTERS = {
    2: "Background tools: LTI feedback, linearization, backstepping, adaptive control, VSC, SMC, RISE, "
       "equivalent control, Filippov",
    3: "Sequential sliding mode control of an underactuated single-input system (cart-pole)",
    4: "RISE attitude and altitude tracking of a quadrotor with uncertain input gain",
    5: "RISE tracking of an aircraft driven by synthetic jet actuators (stand-in model)",
    6: "Self-reconfigurable sliding mode control for an unknown control direction",
}

CSS = """
body{font-family:system-ui,-apple-system,Segoe UI,Roboto,sans-serif;margin:0;color:#1d232a;background:#f6f7f9}
main{max-width:1180px;margin:0 auto;padding:1.5rem 2rem 4rem}
h1{font-size:1.6rem;margin:.2rem 0} h2{margin-top:2.5rem;border-bottom:2px solid #2b6cb0;padding-bottom:.3rem}
h3{margin:0 0 .3rem} .scenario{background:#fff;border:1px solid #dde1e6;border-radius:8px;padding:1rem 1.2rem;
margin:1.2rem 0} .meta{color:#5b6570;font-size:.9rem} table{border-collapse:collapse;width:100%;margin:.6rem 0}
th,td{border:1px solid #dde1e6;padding:.35rem .5rem;text-align:left;vertical-align:top;font-size:.92rem}
th{background:#eef2f7} .pass{background:#e3f5e8;color:#17632f;font-weight:600;white-space:nowrap}
.fail{background:#fde7e7;color:#9b1c1c;font-weight:600;white-space:nowrap}
figure{margin:.8rem 0;text-align:center} figure img{max-width:100%;height:auto;border:1px solid #eee}
figcaption{font-size:.85rem;color:#5b6570} pre{background:#f1f3f5;padding:.6rem;overflow:auto;font-size:.8rem}
.note{border-left:4px solid #d69e2e;background:#fffaf0;padding:.4rem .7rem;margin:.4rem 0;font-size:.9rem}
.note.stand-in{border-color:#c53030;background:#fff5f5} .note.finding{border-color:#2b6cb0;background:#ebf4ff}
.kind{font-weight:700;text-transform:uppercase;font-size:.75rem;letter-spacing:.04em;margin-right:.4rem}
nav ul{columns:2;font-size:.9rem} .badge{display:inline-block;padding:.05rem .45rem;border-radius:4px}
"""


def _figure(folder: Path, name: str) -> str:
    data = base64.b64encode((folder / name).read_bytes()).decode("ascii")
    stem = name.rsplit(".", 1)[0]
    return (f'<figure><img src="data:image/png;base64,{data}" alt="{escape(stem)}" data-figure="{escape(stem)}">'
            f"<figcaption>{escape(stem)}</figcaption></figure>")


def _claims(claims: list[dict]) -> str:
    rows = "".join(
        f"<tr><td><b>{escape(c['name'])}</b></td><td>{escape(c['claim'])}</td><td>{escape(c['measured'])}</td>"
        f"<td class=\"{'pass' if c['passed'] else 'fail'}\">{'pass' if c['passed'] else 'FAIL'}</td></tr>"
        for c in claims)
    return ("<table class=\"claims\"><thead><tr><th>claim</th><th>the dissertation (or the theory)</th>"
            f"<th>measured here</th><th>result</th></tr></thead><tbody>{rows}</tbody></table>")


def _params(s: dict) -> str:
    try:
        text = tomli_w.dumps(_strip_none(s["parameters"]))
    except (TypeError, ValueError):
        text = json.dumps(s["parameters"], indent=2)
    over = (f"<p class=\"meta\">overrides of the defaults: <code>{escape(json.dumps(s['overrides']))}</code></p>"
            if s.get("overrides") else "")
    return (f"<details><summary>parameters used (seed {s['seed']})</summary>{over}"
            f"<pre>{escape(text)}</pre></details>")


def _strip_none(v):
    if isinstance(v, dict):
        return {k: _strip_none(x) for k, x in v.items() if x is not None}
    if isinstance(v, list):
        return [_strip_none(x) for x in v]
    return v


def _notes(s: dict) -> str:
    out = [f'<div class="note {n.kind}"><span class="kind">{escape(n.kind)}</span><b>{escape(n.where)}</b>: '
           f"{escape(n.text)}</div>" for n in for_scenario(s["scenario"])]
    out += [f'<div class="note"><span class="kind">note</span>{escape(t)}</div>' for t in s.get("notes") or []]
    return "".join(out)


def _scenario(folder: Path, s: dict) -> str:
    figs = "".join(_figure(folder, f) for f in s["files"] if f.endswith(".png") and (folder / f).exists())
    status = '<span class="badge pass">all claims hold</span>' if s["passed"] else \
        '<span class="badge fail">some claims fail</span>'
    return (f'<section class="scenario" id="{escape(s["scenario"])}"><h3>{escape(s["title"])} {status}</h3>'
            f'<p class="meta"><code>robustctl run {escape(s["scenario"])}</code> &middot; '
            f'{s["elapsed_s"]:.1f} s &middot; robustctl {escape(str(s["robustctl_version"]))}</p>'
            f"{_notes(s)}{_claims(s['claims'])}{figs}{_params(s)}</section>")


def build_report(results: str | Path, *, order: list[str] | None = None, subtitle: str = "") -> Path:
    """Write ``results/report/index.html`` from the scenario folders in ``results``; returns its path.
    ``order``: scenario names in the order to show (default: every folder with a summary)."""
    from ..output import atomic_text
    results = Path(results)
    summaries = []
    names = order or sorted(p.parent.name for p in results.glob("*/summary.json"))
    for name in names:
        f = results / name / "summary.json"
        if f.exists():
            summaries.append(json.loads(f.read_text()))
    n_claims = sum(len(s["claims"]) for s in summaries)
    n_pass = sum(c["passed"] for s in summaries for c in s["claims"])
    nav, body = [], []
    for ch, title in CHAPTERS.items():
        here = [s for s in summaries if s["chapter"] == ch]
        if not here:
            continue
        body.append(f'<h2 id="chapter-{ch}">Chapter {ch}: {escape(title)}</h2>')
        body += [_scenario(results / s["scenario"], s) for s in here]
        nav.append(f'<li><a href="#chapter-{ch}">Chapter {ch}</a>: ' + ", ".join(
            f'<a href="#{escape(s["scenario"])}">{escape(s["scenario"])}</a>'
            f'{"" if s["passed"] else " (FAIL)"}' for s in here) + "</li>")
    when = datetime.now(timezone.utc).strftime("%Y-%m-%d %H:%M UTC")
    verdict = "every claim holds" if n_pass == n_claims else f"{n_claims - n_pass} claims FAIL"
    html = (f"<!DOCTYPE html><html lang=\"en\"><head><meta charset=\"utf-8\">"
            f"<meta name=\"viewport\" content=\"width=device-width, initial-scale=1\">"
            f"<title>robustctl reproduction report</title><style>{CSS}</style></head><body><main>"
            f"<h1>Reproduction of Ton (2013), <i>Robust Control Methods for Nonlinear Systems with Uncertain "
            f"Dynamics and Unknown Control Direction</i></h1>"
            f"<p class=\"meta\">robustctl reproduce &middot; {when} &middot; {len(summaries)} scenarios &middot; "
            f"<b id=\"verdict\">{n_pass} of {n_claims} claims hold: {verdict}</b>{escape(subtitle)}</p>"
            f"<p>Each scenario shows the dissertation's claims beside what this run measured, the figures, the "
            f"parameters used, and the corrections, readings and stand-ins of the reference notes that apply to "
            f"it. Tolerances that make a claim checkable are ours and are stated in the parameters.</p>"
            f"<nav><ul>{''.join(nav)}</ul></nav>{''.join(body)}</main></body></html>")
    out = results / "report" / "index.html"
    out.parent.mkdir(parents=True, exist_ok=True)
    atomic_text(out, html)
    return out

