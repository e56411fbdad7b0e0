"""The documentation site: every Python code block runs, every registered id has its page, and
(slow) the site builds with zero warnings and every page and internal link answers 200."""

from __future__ import annotations

import html.parser
import importlib.util
import re
import sys
import threading
import urllib.error
import urllib.parse
import urllib.request
from functools import partial
from http.server import SimpleHTTPRequestHandler, ThreadingHTTPServer
from pathlib import Path

import gymnasium as gym
import pytest

ROOT = Path(__file__).resolve().parents[1]
DOCS = ROOT / "docs"
_BLOCK = re.compile(r"^```(python|py|python3)\s*\n(.*?)^```", re.S | re.M)


def _gen():
    """docs/_ext/nh_docs_gen.py, the generator of the site's pages."""
    if str(DOCS / "_ext") not in sys.path:
        sys.path.insert(0, str(DOCS / "_ext"))
    spec = importlib.util.spec_from_file_location("nh_docs_gen", DOCS / "_ext" / "nh_docs_gen.py")
    assert spec is not None and spec.loader is not None
    mod = importlib.util.module_from_spec(spec)
    sys.modules.setdefault("nh_docs_gen", mod)
    spec.loader.exec_module(mod)
    return mod


@pytest.fixture(scope="module")
def generated(tmp_path_factory):
    """The generated pages, written into a scratch copy of the docs' layout."""
    out = tmp_path_factory.mktemp("docs")
    (out / "index.md").write_text((DOCS / "index.md").read_text(encoding="utf-8"), encoding="utf-8")
    written = _gen().generate(out)
    return out, written


def _pages() -> list[Path]:
    """The hand-written pages (the generated ones are checked through ``generated``)."""
    return sorted(
        p
        for p in DOCS.rglob("*.md")
        if not p.relative_to(DOCS).parts[0].startswith(("_", "envs", "api"))
    )


def _blocks(path: Path) -> list[str]:
    return [m.group(2) for m in _BLOCK.finditer(path.read_text(encoding="utf-8"))]


def _run(blocks: list[str], label: str) -> None:
    namespace: dict = {"__name__": "__docs__"}
    for i, block in enumerate(blocks):  # later blocks continue from earlier ones, as a reader would
        exec(compile(block, f"{label} block {i}", "exec"), namespace)


PAGES_WITH_CODE = [p for p in _pages() if _blocks(p)]


def test_the_site_has_code_to_run():
    names = {p.name for p in PAGES_WITH_CODE}
    assert {"getting-started.md", "environments.md", "agents.md", "plugins.md"} <= names


@pytest.mark.parametrize("page", PAGES_WITH_CODE, ids=lambda p: str(p.relative_to(DOCS)))
def test_page_code_blocks_run(page):
    _run(_blocks(page), str(page.relative_to(ROOT)))


def test_generated_pages_code_blocks_run(generated):
    out, _ = generated
    pages = sorted(out.rglob("*.md"))
    assert pages
    for page in pages:
        _run(_blocks(page), str(page.relative_to(out)))


def test_every_registered_id_has_its_page(generated):
    out, written = generated
    ids = [i for i in gym.registry if i.startswith("nh_envs/")]
    assert ids and written["envs"] == ids
    gen = _gen()
    for env_id in ids:
        page = out / "envs" / f"{gen.slug(env_id)}.md"
        assert page.is_file(), env_id
        text = page.read_text(encoding="utf-8")
        assert f"# `{env_id}`" in text
        for name in gym.make(env_id).unwrapped.observation_names:
            assert f"`{name}`" in text, (env_id, name)
    # the Environments page lists the generated pages
    assert "envs/*" in (DOCS / "environments.md").read_text(encoding="utf-8")
    index = (out / "_generated" / "env_index.md").read_text(encoding="utf-8")
    assert all(f"envs/{gen.slug(i)}.md" in index for i in ids)


def test_every_env_kwarg_has_type_default_and_meaning():
    gen = _gen()
    rows = gen.env_kwarg_rows()
    from nh_envs.sim.config import ENV_KWARGS

    assert [r[0] for r in rows] == list(ENV_KWARGS)
    for name, typ, default, meaning in rows:
        assert typ and default and meaning, name


def test_every_baseline_agent_and_subcommand_has_its_place(generated):
    import baselines
    from agents.files.load import shipped
    from nh_envs.bench.cli.parser import build_parser

    out, _ = generated
    text = (out / "_generated" / "baselines.md").read_text(encoding="utf-8")
    assert all(f"### `{name}`" in text for name in baselines.BASELINES)
    text = (out / "_generated" / "agents.md").read_text(encoding="utf-8")
    assert all(f"### `{name}`" in text for name in shipped())
    text = (out / "_generated" / "cli.md").read_text(encoding="utf-8")
    subs = _gen()._subcommands(build_parser())
    assert subs and all(f"## `nh-envs {name}`" in text for name in subs)


def test_api_pages_cover_every_public_module(generated):
    out, written = generated
    mods = written["api"]
    assert {"nh_envs", "baselines", "agents"} <= set(mods)
    assert not [m for m in mods if any(p.startswith("_") for p in m.split("."))]
    assert all((out / "api" / f"{m}.md").is_file() for m in mods)


def test_a_new_top_level_page_appears_without_editing_the_index(tmp_path):
    (tmp_path / "index.md").write_text("```{toctree}\nalpha\n```\n", encoding="utf-8")
    for name in ("alpha", "beta"):
        (tmp_path / f"{name}.md").write_text(f"# {name}\n", encoding="utf-8")
    text = _gen().more_pages(tmp_path)
    assert "beta" in text and "alpha" not in text


def test_an_invalid_docstring_is_detected():
    gen = _gen()
    assert gen.rst_problems("fine ``code`` and :class:`~x.Y`") == []
    assert gen.rst_problems("a |x| b")  # an undefined substitution
    assert gen.rst_problems("a\n  b\nc")  # a definition list that ends without a blank line


def test_readme_is_a_landing_page():
    lines = (ROOT / "README.md").read_text(encoding="utf-8").splitlines()
    assert len(lines) <= 160
    text = "\n".join(lines)
    assert "make docs" in text and "http.server" in text
    for page in re.findall(r"\]\((docs/[^)#]+\.md)", text):
        assert (ROOT / page).is_file(), page


# -- the built site ---------------------------------------------------------------------------
class _Links(html.parser.HTMLParser):
    def __init__(self) -> None:
        super().__init__()
        self.links: list[str] = []
        self.ids: set[str] = set()

    def handle_starttag(self, tag, attrs):
        d = dict(attrs)
        for key in ("href", "src"):
            if d.get(key):
                self.links.append(d[key])
        if d.get("id"):
            self.ids.add(d["id"])


class _QuietHandler(SimpleHTTPRequestHandler):
    def log_message(self, format, *args):  # noqa: A002  (the test reports what failed)
        pass


def _build(out: Path) -> None:
    from sphinx.cmd.build import build_main

    rc = build_main(["-E", "-W", "--keep-going", "-q", "-b", "html", str(DOCS), str(out)])
    assert rc == 0, "the docs build has warnings (run make docs)"


@pytest.mark.slow
@pytest.mark.filterwarnings("ignore::DeprecationWarning", "ignore::PendingDeprecationWarning")
def test_site_builds_strictly_and_every_internal_link_answers(tmp_path):
    out = tmp_path / "html"
    _build(out)
    handler = partial(_QuietHandler, directory=str(out))
    server = ThreadingHTTPServer(("127.0.0.1", 0), handler)
    thread = threading.Thread(target=server.serve_forever, daemon=True)
    thread.start()
    base = f"http://127.0.0.1:{server.server_address[1]}/"
    try:
        pages = {base + str(p.relative_to(out)) for p in out.rglob("*.html")}
        seen: dict[str, _Links] = {}
        todo = [base + "index.html", *sorted(pages)]
        referrer: dict[str, str] = {}
        broken: list[str] = []
        anchors: list[tuple[str, str, str]] = []
        while todo:
            url = todo.pop()
            if url in seen:
                continue
            try:
                with urllib.request.urlopen(url, timeout=30) as r:
                    status, body = r.status, r.read()
            except urllib.error.HTTPError as exc:
                status, body = exc.code, b""
            if status != 200:
                broken.append(f"{url} -> {status} (linked from {referrer.get(url)})")
                seen[url] = _Links()
                continue
            parser = _Links()
            if url.endswith(".html"):
                parser.feed(body.decode("utf-8"))
            seen[url] = parser
            for link in parser.links:
                target = urllib.parse.urljoin(url, link)
                if not target.startswith(base):
                    continue  # external (MathJax CDN, GitHub, papers): not ours to check
                page, _, frag = target.partition("#")
                if page.endswith("/"):
                    page += "index.html"
                if frag and page.endswith(".html"):
                    anchors.append((url, page, frag))
                referrer.setdefault(page, url)
                todo.append(page)
        assert not broken, broken
        missing = [f"{src} -> {p}#{f}" for src, p, f in anchors if f not in seen[p].ids]
        assert not missing, missing[:20]
        assert pages <= set(seen)
        for env_id in (i for i in gym.registry if i.startswith("nh_envs/")):
            assert base + f"envs/{env_id.split('/', 1)[1]}.html" in seen
    finally:
        server.shutdown()
        server.server_close()
