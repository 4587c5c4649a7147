"""The README's Python example runs and prints what it says."""

import contextlib
import io
import re

from conftest import REPO


def test_readme_example_runs():
    text = (REPO / "README.md").read_text()
    section = text.split("## From Python", 1)[1]
    code = re.search(r"```python\n(.*?)```", section, re.S).group(1)
    out = io.StringIO()
    with contextlib.redirect_stdout(out):
        exec(compile(code, "README.md", "exec"), {})
    lines = out.getvalue().splitlines()
    status, sigma = lines[0].split()[:2]
    assert status == "solved" and abs(float(sigma) - 2.0) <= 2e-6
    assert lines[-1].startswith("solved") and lines[-1].endswith("(10000, 2, 3)")
