"""``hybrid-opt reproduce``: figures, index.html and report.md in one folder; bad figure ids
are one line, exit 2 and nothing written."""

import io
import sys
from html.parser import HTMLParser

import pytest

import hybrid_opt.report.build as report
from hybrid_opt.cli import main
from hybrid_opt.report.ledger import cached_ledger
from symbolic.errata import counts
from symbolic.numeric import mode_stability, numeric_model

try:
    from hybrid_opt.figures.stability import FIGURES as _STAB

    STABILITY = "2.3" in _STAB
except ImportError:
    STABILITY = False

_VOID = {"meta", "img", "br", "hr", "link", "input"}


class _Balance(HTMLParser):
    """Tag nesting check: every non-void element is closed in order."""

    def __init__(self):
        super().__init__(convert_charrefs=True)
        self.stack, self.errors, self.imgs = [], [], []

    def handle_starttag(self, tag, attrs):
        if tag == "img":
            self.imgs.append(dict(attrs))
        if tag not in _VOID:
            self.stack.append(tag)

    def handle_endtag(self, tag):
        if not self.stack or self.stack[-1] != tag:
            self.errors.append(f"</{tag}> closes {self.stack[-1:] or 'nothing'}")
        else:
            self.stack.pop()


@pytest.fixture
def no_studies(monkeypatch):
    """Skip the design studies and the digital-loop section (they have their own tests) in
    reproduce runs; the section then takes the report's failed-section path.  The
    stability-boundary section computes one table (delta = 50 ms) instead of five: the
    tests using this fixture look at figures, not at the boundaries (the shared ``run``
    and the golden reproduce_fast case have all five)."""
    from hybrid_opt.report import digital_loop as report_digital
    from hybrid_opt.report import studies as report_studies

    def skipped(*args, **kwargs):
        raise RuntimeError("skipped in this test")

    monkeypatch.setattr(report_studies, "STUDIES", ())
    monkeypatch.setattr(report, "BOUNDARY_DELTAS", (0.05,))
    monkeypatch.setattr(report_digital, "digital_section", skipped)


@pytest.fixture(scope="module")
def run(tmp_path_factory):
    """One ``reproduce --fast`` run shared by this file's report tests.  Of the design
    studies only the adaptive one runs (the cheapest with a table, a figure and findings:
    what :func:`test_design_studies_in_both_reports` checks in both reports); every study's
    content, the gamma study's finding included, is compared in full by the golden
    ``reproduce_fast`` case of test_golden.py and computed by the studies' own tests."""
    from hybrid_opt.report import studies as report_studies

    out = tmp_path_factory.mktemp("report") / "new" / "dir"  # created if missing
    capture = pytest.MonkeyPatch()
    err = io.StringIO()
    capture.setattr(sys, "stderr", err)
    capture.setattr(report_studies, "STUDIES", (report_studies.adaptive_study,))
    # a --figure run builds only the figure's sections; these tests read every section
    capture.setattr(report, "FIGURE_SECTIONS", report.SECTIONS)
    try:
        rc = main(["reproduce", "--fast", "--out", str(out), "--figure", "3.5",
                   "--figure", "2.3"])
    finally:
        capture.undo()
    return rc, out, err.getvalue()


@pytest.mark.slow
def test_writes_figures_and_reports(run):
    rc, out, err = run
    assert rc == 0
    png = (out / "fig-3.5.png").read_bytes()
    assert png[:8] == b"\x89PNG\r\n\x1a\n" and len(png) > 1000
    assert (out / "index.html").is_file() and (out / "report.md").is_file()
    assert "\r" not in err  # no progress line when stderr is not a TTY
    assert not [p.name for p in out.iterdir() if p.name.startswith(".")]  # no temp files left
    md = (out / "report.md").read_text()
    if STABILITY:
        assert (out / "fig-2.3.png").read_bytes()[:4] == b"\x89PNG"
        assert "![Figure 2.3](fig-2.3.png)" in md
    else:
        assert not (out / "fig-2.3.png").exists()
        assert "not available" in md and "Figure 2.3" in md
    assert sorted(p.name for p in out.glob("fig-*.png")) == (
        ["fig-2.3.png", "fig-3.5.png"] if STABILITY else ["fig-3.5.png"])


@pytest.mark.slow
def test_index_references_every_figure_and_is_well_formed(run):
    _, out, _ = run
    page = (out / "index.html").read_text()
    assert page.startswith("<!DOCTYPE html>") and '<meta charset="utf-8">' in page
    parser = _Balance()
    parser.feed(page)
    parser.close()
    assert parser.errors == [] and parser.stack == []
    srcs = {img["src"] for img in parser.imgs}
    written = {p.name for p in out.glob("*.png")}  # figures and design-study plots
    assert written and srcs == written
    assert all(img.get("alt") for img in parser.imgs)
    assert "http" not in " ".join(srcs) and "<style>" in page  # self-contained


@pytest.mark.slow
def test_ledger_counts_and_disagreeing_rows(run):
    _, out, _ = run
    page = (out / "index.html").read_text()
    md = (out / "report.md").read_text()
    rows = cached_ledger(None)
    for verdict, n in counts(rows).items():
        assert f"{verdict}: {n}" in page and f"{verdict}: {n}" in md
    agreeing = sum(r.verdict == "agrees" for r in rows)
    assert f"{agreeing} entries agree" in page
    bad = [r for r in rows if r.verdict != "agrees"]
    assert md.count("| thesis-typo |") + md.count("| ocr-artefact |") + md.count(
        "| unexplained |") == len(bad)


@pytest.mark.slow
def test_report_has_disagreement_section_from_computed_facts(run):
    _, out, _ = run
    md = (out / "report.md").read_text()
    assert "## Where the toolkit disagrees with the thesis" in md
    adm = mode_stability(numeric_model("flexible-1dof", preset="5.58")[2])["admittance"]
    assert not adm["stable"]
    assert f"largest real part {adm['max_real_part']:.6g}" in md
    assert "Figure 3.5" in md.split("## Where the toolkit disagrees")[1]
    for section in ("## Errata ledger", "## Stability boundaries", "### delta = 50 ms",
                    "## Design: Moore-Penrose", "rigid-1dof-pd, preset 3.26",
                    "flexible-1dof-pd, default parameters, desired passive"):
        assert section in md


@pytest.mark.slow
def test_boundary_table_matches_api(run):
    import hybrid_opt

    _, out, _ = run
    (b,) = hybrid_opt.boundary("rigid-1dof", delta=0.05, n=[0.5], ke_range=(1, 1e7),
                               preset="2.33")
    md = (out / "report.md").read_text()
    table = md.split("### delta = 50 ms")[1].split("###")[0]
    assert f"| 0.5 | {b.critical_ke:.6g} | {len(b.crossings)} | {len(b.stable_intervals)} |" \
        in table


@pytest.mark.parametrize("existing", [False, True])
def test_unknown_figure_is_one_line_exit_2_nothing_written(tmp_path, capsys, existing):
    out = tmp_path / "out"
    if existing:
        out.mkdir()
    rc = main(["reproduce", "--fast", "--out", str(out), "--figure", "5.3", "--figure", "9.9"])
    cap = capsys.readouterr()
    assert rc == 2 and cap.out == ""
    lines = cap.err.strip().splitlines()
    assert len(lines) == 1 and "9.9" in lines[0] and "valid ids" in lines[0]
    assert "5.3" in lines[0] and "2.5" in lines[0] and "2.3" in lines[0]
    assert (list(out.iterdir()) == []) if existing else not out.exists()


def test_out_that_is_a_file_is_an_error(tmp_path, capsys):
    f = tmp_path / "file"
    f.write_text("x")
    assert main(["reproduce", "--out", str(f), "--figure", "3.5"]) == 2
    assert len(capsys.readouterr().err.strip().splitlines()) == 1
    assert f.read_text() == "x"


@pytest.mark.slow
def test_stability_figures_missing_are_not_available(tmp_path, monkeypatch, no_studies):
    monkeypatch.setitem(sys.modules, "hybrid_opt.figures.stability", None)
    reg = report.registries()
    from hybrid_opt.figures.lwr import UNAVAILABLE  # 6.4, 6.11: no gravity-free law

    assert set(report.STABILITY_IDS) <= set(reg.ids) and set(reg.unavailable) == set(
        report.STABILITY_IDS) | set(UNAVAILABLE)
    data = report.reproduce(["2.4"], tmp_path, fast=True, progress=False)
    assert data["figures"][0]["status"] == "not available"
    assert not (tmp_path / "fig-2.4.png").exists()
    assert "not available" in (tmp_path / "report.md").read_text()
    assert "not available" in (tmp_path / "index.html").read_text()


@pytest.mark.slow
def test_failing_figure_is_reported_and_exits_2(tmp_path, monkeypatch, capsys, no_studies):
    def broken(out_path, *, fast=False):
        raise RuntimeError("boom <b>")

    reg = report.Registry(figures={"2.5": broken}, captions={"2.5": "c"},
                          kinds={"2.5": "simulation"})
    monkeypatch.setattr(report, "registries", lambda: reg)
    assert main(["reproduce", "--fast", "--out", str(tmp_path), "--figure", "2.5"]) == 2
    assert "2.5" in capsys.readouterr().err
    page = (tmp_path / "index.html").read_text()
    assert "boom &lt;b&gt;" in page and "boom <b>" not in page
    assert [p.name for p in tmp_path.iterdir()] and not list(tmp_path.glob("*.png"))
    assert not [p.name for p in tmp_path.iterdir() if p.name.startswith(".")]


@pytest.mark.slow
def test_design_studies_in_both_reports(run):
    rc, out, _ = run
    md, page = (out / "report.md").read_text(), (out / "index.html").read_text()
    assert "## Design studies beyond the thesis's figures" in md
    assert 'id="study-adaptive"' in page and 'src="study-adaptive.png"' in page
    assert (out / "study-adaptive.png").stat().st_size > 1000
    assert "### Adaptive hybrid control" in md and "| scenario " in md  # its table
    # a computed finding of the study in both disagreement sections
    finding = "Adaptive hybrid control: estimation, schedule, scenarios"
    assert f"- **{finding}.** Certificate of the " in md.split("Design choices of the thesis")[1]
    assert f"<strong>{finding}</strong></a>. Certificate of the " in page.split(
        "Design choices of the thesis")[1]


def test_failing_study_is_reported_and_the_rest_runs(tmp_path):
    from hybrid_opt.report import studies as report_studies

    def broken_study(out_dir, fast):
        """A study that fails."""
        raise RuntimeError("no <solve>")

    def fine_study(out_dir, fast):
        return {"id": "fine", "title": "Fine", "text": "t", "columns": ["a"], "rows": [["1"]],
                "findings": ["f"]}

    got = report_studies.studies_section(tmp_path, True, None, (broken_study, fine_study))
    assert [s["status"] for s in got] == ["failed", "ok"]
    assert got[0]["title"] == "A study that fails." and "no <solve>" in got[0]["reason"]
    from hybrid_opt.report.html import _html_studies, _md_studies

    page = "\n".join(_html_studies(got))
    assert "no &lt;solve&gt;" in page and "no <solve>" not in page
    assert "**failed** - RuntimeError: no <solve>" in "\n".join(_md_studies(got))


@pytest.mark.slow
def test_written_files_have_the_users_mode(run):
    import stat

    from hybrid_opt.runtime.cache import user_mode

    _, out, _ = run
    for p in [*out.glob("*.png"), out / "index.html", out / "report.md"]:
        assert stat.S_IMODE(p.stat().st_mode) == user_mode(), p.name


@pytest.mark.slow
def test_findings_are_the_captions_own_sentences(run):
    """The disagreement section states the figures' structured ``findings``: the thesis's
    claim and the toolkit's measurement are the caption's own sentences, not re-worded."""
    _, out, _ = run
    md = (out / "report.md").read_text()
    figures, dis = md.split("## Where the toolkit disagrees with the thesis")
    dis = dis.split("\n## ")[0]
    lines = figures.splitlines()  # "![Figure N](fig-N.png)", "", caption
    captions = {line[len("![Figure "):line.index("]")]: lines[i + 2]
                for i, line in enumerate(lines) if line.startswith("![Figure ")}
    said = [line for line in dis.splitlines() if line.startswith("- **Figure 3.5.**")]
    assert len(said) == 1
    thesis, toolkit = said[0][len("- **Figure 3.5.** Thesis: "):].split(" Toolkit: ")
    cap = captions["3.5"]
    assert thesis and f"Thesis: {thesis} Simulation: " in cap
    assert "under the thesis's setting" in toolkit or f"Simulation: {toolkit}" in cap
    whys = [line for line in dis.splitlines() if "Why they differ:" in line]
    assert whys and all(line.split(": ", 1)[1] in cap for line in whys if "3.5" in line)
    if STABILITY:
        said = [line for line in dis.splitlines() if line.startswith("- **Figure 2.3.**")]
        claim = said[0][len("- **Figure 2.3.** "):]
        cap = captions["2.3"]
        i = claim.index(" Measured")
        assert claim.startswith("The text claims") and claim[:i] in cap
        assert cap.endswith(claim[i + 1:])


class _Terminal(io.StringIO):
    """A stderr that says it is a terminal (where bars are drawn by default)."""

    def isatty(self) -> bool:
        return True


def _probe_registry(seen: list):
    """A registry of one cheap figure that records whether a bar would be drawn inside
    it and draws one of its own if allowed (what the studies' executors do)."""
    from hybrid_opt.runtime.progress import Progress, is_enabled

    def figure(out_path, *, fast=False):
        seen.append(is_enabled())
        with Progress(3, "inner") as bar:
            for _ in range(3):
                bar.step()
        from hybrid_opt.figures import save_figure, subplots

        fig, ax = subplots()
        ax.plot([0, 1], [0, 1])
        save_figure(fig, out_path)
        return {"caption": "Figure 2.5: probe.", "facts": {}}

    return report.Registry(figures={"2.5": figure}, captions={"2.5": "c"},
                           kinds={"2.5": "simulation"})


@pytest.mark.slow
def test_quiet_draws_no_bar_on_a_terminal(tmp_path, monkeypatch, capsys):
    """``reproduce --quiet`` with stderr a terminal: no bar at all, neither the run's nor
    one inside a figure or study (issue 21); without it, one bar, never a nested one."""
    seen = []
    monkeypatch.setattr(report, "registries", lambda: _probe_registry(seen))
    term = _Terminal()
    monkeypatch.setattr(sys, "stderr", term)
    # the cached ledger only (the mode checks' derivation is not what this test is about)
    assert main(["reproduce", "--quiet", "--fast", "--out", str(tmp_path / "q"),
                 "--figure", "2.5", "--sections", "ledger"]) == 0
    assert term.getvalue() == "" and seen == [False]
    term = _Terminal()
    monkeypatch.setattr(sys, "stderr", term)
    assert main(["reproduce", "--fast", "--out", str(tmp_path / "b"), "--figure", "2.5",
                 "--sections", "ledger"]) == 0
    assert "reproduce" in term.getvalue() and "inner" not in term.getvalue()
    assert seen == [False, False]
    assert "probe." in (tmp_path / "b" / "report.md").read_text()


@pytest.mark.slow
def test_figure_run_builds_only_what_the_figure_needs(tmp_path, monkeypatch):
    """``--figure``: the figure, the ledger and the mode checks; no boundary table, design
    table, design study or digital section is computed, and the report says so."""
    from hybrid_opt.report import digital_loop as report_digital
    from hybrid_opt.report import mujoco as report_mujoco
    from hybrid_opt.report import studies as report_studies

    def forbidden(*args, **kwargs):
        raise AssertionError("built for a --figure run")

    monkeypatch.setattr(report, "registries", lambda: _probe_registry([]))
    for mod, name in ((report, "boundary_section"), (report, "design_section"),
                      (report_studies, "studies_section"),
                      (report_digital, "digital_section"),
                      (report_mujoco, "mujoco_section")):
        monkeypatch.setattr(mod, name, forbidden)
    data = report.reproduce(["2.5"], tmp_path, fast=True, progress=False)
    assert data["omitted"] == ["boundaries", "design", "studies", "digital", "mujoco"]
    assert data["ledger"]["total"] > 0 and data["modes"]
    md, page = (tmp_path / "report.md").read_text(), (tmp_path / "index.html").read_text()
    assert "Sections not built in this run" in md and "design studies" in md
    assert "## Stability boundaries" not in md and 'href="#studies"' not in page
    assert "## Errata ledger" in md and 'href="#ledger"' in page
    assert sorted(p.name for p in tmp_path.iterdir()) == ["fig-2.5.png", "index.html",
                                                          "report.md"]
    with pytest.raises(report.ReproduceError, match="unknown section.*valid: ledger"):
        report.reproduce(["2.5"], tmp_path / "x", sections=["ledger", "nope"])
    assert not (tmp_path / "x").exists()


@pytest.mark.parametrize("number, caption, shown", [
    ("5.6", "Figure 5.6: Stiff contact response.", "Stiff contact response."),
    ("2.4", "Fig. 2.4 - Stability boundaries.", "Stability boundaries."),
    ("2.4", "Fig. 2.3 - another figure's label.", "Fig. 2.3 - another figure's label."),
    ("2.3-digital", "Fig. 2.3 for the digital loop - rho.", "Fig. 2.3 for the digital loop - rho."),
    ("6.10", "Figure 6.10. Free space.", "Free space."),
])
def test_caption_label_not_repeated(number, caption, shown):
    from hybrid_opt.report.html import caption_text

    assert caption_text(number, caption) == shown


def test_tables_scroll_and_ledger_expressions_wrap():
    """Every table sits in a scrolling box (a phone-width page never widens), the
    ledger's printed and derived expressions are <code> (which may break anywhere)."""
    from hybrid_opt.report.html import _CSS, render_html

    row = {"model": "m", "equation": "2.21", "entry": "A[1,1]", "printed": "a" * 300,
           "derived": "b**2*c" * 50, "verdict": "thesis-typo", "reason": "r"}
    data = {"fast": True, "seconds": 1.0, "figures": [], "omitted": [],
            "ledger": {"counts": {"thesis-typo": 1}, "total": 1, "agreeing": 0,
                       "disagreeing": [row]},
            "boundaries": None, "design": [], "studies": [], "digital": None, "modes": [],
            "disagreements": {"simulation": [], "why": [], "stability": [], "modes": [],
                              "ledger": None, "design": []}}
    page = render_html(data)
    assert page.count("<table>") == page.count('<div class="tw"><table>') == 2
    assert f"<td><code>{'a' * 300}</code></td>" in page
    assert ".tw{overflow-x:auto" in _CSS and "code{" in _CSS and "overflow-wrap:anywhere" in _CSS
    parser = _Balance()
    parser.feed(page)
    assert parser.errors == [] and parser.stack == []
