"""Write the format table of docs/formats.md from the format registry
(meshtool.formats.registry.markdown_table), between its `<!-- formats:table -->` markers.

    python tools/format_table.py [--check]     --check: exit 1 if the page differs (what the test asks)
"""

import re
import sys
from pathlib import Path

PAGE = Path(__file__).resolve().parent.parent / "docs" / "formats.md"
BLOCK = re.compile(r"(<!-- formats:table -->\n).*?(<!-- /formats:table -->\n)", re.S)


def updated(text: str) -> str:
    from meshtool.formats.registry import markdown_table

    if not BLOCK.search(text):
        raise SystemExit(f"{PAGE}: no <!-- formats:table --> ... <!-- /formats:table --> block")
    return BLOCK.sub(lambda m: m.group(1) + markdown_table() + m.group(2), text)


def main(argv) -> int:
    text = PAGE.read_text()
    new = updated(text)
    if "--check" in argv:
        return int(new != text)
    PAGE.write_text(new)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
