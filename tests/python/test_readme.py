"""The README's Python quick start: five lines, run as they are written."""
import os
import re
import subprocess

from conftest import PYTHON, SOURCE_DIR


def test_the_readme_quick_start_runs_as_written(tmp_path):
    readme = open(os.path.join(SOURCE_DIR, "README.md")).read()
    match = re.search(r"<!-- test: python quick start[^\n]*-->\n```python\n(.*?)```", readme, re.S)
    assert match, "README.md lacks the Python quick start block and its marker"
    code = match.group(1)
    lines = [line for line in code.splitlines() if line.strip()]
    assert len(lines) == 5, code
    r = subprocess.run([PYTHON, "-c", code], cwd=tmp_path, capture_output=True, text=True, env=os.environ)
    assert r.returncode == 0, r.stderr
    assert "(16,)" in r.stdout, r.stdout
