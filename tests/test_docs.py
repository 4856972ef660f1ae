"""The documentation holds to the package: every public name in the API reference, and
no file of the project pointing to notes outside it."""

import pathlib
import re

import adaptive_nn_control as anc

ROOT = pathlib.Path(__file__).parent.parent


def api_names():
    """The names the API reference documents: its autosummary entries and its constants."""
    text = (ROOT / "docs" / "api.rst").read_text()
    entries = set()
    for block in re.findall(r"\.\. autosummary::\n(?:   :.*\n)*\n((?:   \S.*\n)+)", text):
        entries |= {line.strip() for line in block.splitlines()}
    constants = set(re.findall(r"``([A-Z][A-Z0-9_]+)``", text))
    return entries, constants


def test_every_public_name_is_in_the_api_reference():
    entries, constants = api_names()
    public = set(anc.__all__)
    assert entries | constants == public, {"missing": sorted(public - entries - constants),
                                           "unknown": sorted((entries | constants) - public)}
    for name in constants:                    # constants are data, everything else documented
        obj = getattr(anc, name)
        assert not callable(obj) or isinstance(obj, dict), name


def _project_files():
    """The project's own text files (sources, tests, examples, docs), not what tools make."""
    skip = {".venv", ".git", "out", "build", "__pycache__", "generated", "gallery"}
    for path in ROOT.rglob("*"):
        parts = path.relative_to(ROOT).parts
        if (path.is_file() and path.suffix in {".py", ".md", ".rst", ".toml", ".txt", ".cfg"}
                and not any(p in skip or p.startswith(".") or p.endswith(".egg-info")
                            for p in parts)):
            yield path


def test_every_document_the_project_names_by_path_is_in_the_project():
    """A user has the project and nothing else: every Markdown file a source, test, example
    or page names by its path exists in the project, and no such path leaves it."""
    root = ROOT.resolve()
    bad = []
    for path in _project_files():
        for ref in re.findall(r"[\w./-]*/[\w.-]*\.md\b", path.read_text(errors="ignore")):
            if pathlib.PurePosixPath(ref).name.startswith("."):
                continue                                  # an extension, as in '.csv/.md'
            found = [c for c in ((ROOT / ref).resolve(), (path.parent / ref).resolve())
                     if c.is_file() and root in c.parents]
            if not found:
                bad.append(f"{path.relative_to(ROOT)}: {ref}")
    assert not bad, bad


def test_the_law_points_to_the_theory_page_and_its_sections_exist():
    """The law's modules send the reader to the theory page (not to notes outside the
    project), and every section they name by its title is a heading of that page."""
    law = ROOT / "src" / "adaptive_nn_control" / "law"
    for name in ("gains", "analysis", "kernel", "networks", "controller", "build"):
        assert "docs/theory.md" in (law / f"{name}.py").read_text(), name
    named = 0
    for path in (ROOT / "src").rglob("*.py"):
        text = path.read_text()
        for page, title in re.findall(r"``docs/(\w+)\.md``, \"([^\"]+)\"", text):
            title = " ".join(title.split())
            headings = [" ".join(h.split()) for h in
                        re.findall(r"^#+ (.+)$", (ROOT / "docs" / f"{page}.md").read_text(),
                                   re.M)]
            assert any(h.startswith(title) for h in headings), (path.name, page, title)
            named += 1
    assert named >= 4                         # gains, analysis, networks, build name one
