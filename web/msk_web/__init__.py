"""The browser dashboard: static files served by ``msk serve`` (no build step, no CDN)."""

from pathlib import Path

STATIC_DIR = Path(__file__).with_name("static")
"""index.html, the scripts, styles and vendored libraries."""
