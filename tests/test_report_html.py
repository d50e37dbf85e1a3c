"""report.html is rendered by markdown-it-py: tables are <table>, emphasis is markup (no literal
asterisks), a wrapped sentence stays a paragraph, and every image is embedded."""

import base64
from html.parser import HTMLParser

import pytest

from hsv_jsbsim.report.document import markdown_to_html

PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"


class Page(HTMLParser):
    """Tables, images and the visible text outside <code>/<pre> of an HTML page."""

    def __init__(self):
        super().__init__()
        self.tables, self.rows, self.imgs, self.text, self._code = 0, 0, [], [], 0
        self.tags = []

    def handle_starttag(self, tag, attrs):
        self.tags.append(tag)
        if tag == "table":
            self.tables += 1
        elif tag == "tr":
            self.rows += 1
        elif tag == "img":
            self.imgs.append(dict(attrs))
        elif tag in ("code", "pre"):
            self._code += 1

    def handle_endtag(self, tag):
        if tag in ("code", "pre"):
            self._code -= 1

    def handle_data(self, data):
        if not self._code:
            self.text.append(data)


def parse(html):
    p = Page()
    p.feed(html)
    return p


def check_page(html, n_tables):
    """The checks every rendered report must pass; returns the parsed page."""
    page = parse(html)
    assert page.tables == n_tables
    assert "*" not in "".join(page.text), "a literal asterisk (unrendered emphasis) in the text"
    assert page.imgs, "no image"
    for img in page.imgs:
        src = img.get("src", "")
        assert src.startswith("data:image/png;base64,"), src[:60]
        assert base64.b64decode(src.split(",", 1)[1]).startswith(PNG_SIGNATURE)
        assert img.get("alt")
    return page


@pytest.fixture
def png(tmp_path):
    from PIL import Image

    path = tmp_path / "fig.png"
    Image.new("RGB", (4, 3), "white").save(path)
    return path


def test_markdown_features(tmp_path, png):
    md = """# Title

A sentence wrapped so that its second line starts with a bar:
|Ixz| is the magnitude, and this stays a paragraph.

| a | b |
| --- | --- |
| 1 | 2 |
| 3 | 4 |

1. *An emphasised claim.* **holds-like bold**: the numbers.
2. *Another claim.* k_jsbsim - k_mathieu stays as written.

![fig](fig.png)
"""
    html = markdown_to_html(md, tmp_path)
    page = check_page(html, n_tables=1)
    assert page.rows == 3
    assert "<em>An emphasised claim.</em>" in html and "<strong>holds-like bold</strong>" in html
    assert "<ol>" in html and "k_jsbsim - k_mathieu" in html
    assert "|Ixz| is the magnitude" in html  # inside the paragraph, not a table


def test_missing_image_is_an_error(tmp_path):
    with pytest.raises(FileNotFoundError):
        markdown_to_html("![x](absent.png)\n", tmp_path)
