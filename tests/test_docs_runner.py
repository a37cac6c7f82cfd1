"""The runner of the docs' code blocks (tests/_docs.py) fails a page that is wrong.

Each test writes a small Markdown page, parses it with the same Sybil the suite uses for
README.md and docs/*.md, and evaluates its examples.
"""

from __future__ import annotations

import os
from pathlib import Path
from unittest import SkipTest

import pytest
from _docs import docs_sybil, shell_commands
from sybil.example import SybilFailure


def evaluate(tmp_path: Path, text: str) -> None:
    """Run every example of a page made of ``text``, as the suite runs a docs page."""
    page = tmp_path / "page.md"
    page.write_text(text)
    sybil = docs_sybil(["page.md"], path=str(tmp_path))
    document = sybil.parse(page)
    cwd = os.getcwd()
    sybil.setup(document.namespace)
    try:
        for example in document:
            example.evaluate()
    finally:
        sybil.teardown(document.namespace)
        assert os.getcwd() == cwd


def test_shell_commands_split_prompts_continuations_and_output():
    source = "$ echo a \\\n    b\na b\n$ true\n$ printf 'x\\ny\\n'\nx\ny\n"
    assert shell_commands(source) == [
        ("echo a \\\n    b", "a b\n"),
        ("true", None),
        ("printf 'x\\ny\\n'", "x\ny\n"),
    ]
    assert shell_commands("cd somewhere\nls\n") == [("cd somewhere\nls\n", None)]


def test_console_output_is_checked(tmp_path):
    evaluate(tmp_path, "```console\n$ echo 'step 50 took 2.1 s'\nstep 50 took ... s\n```\n")
    with pytest.raises(SybilFailure, match="expected"):
        evaluate(tmp_path, "```console\n$ echo captured\nescaped\n```\n")


def test_a_failing_command_fails_the_page(tmp_path):
    with pytest.raises(AssertionError, match="exit status 3"):
        evaluate(tmp_path, "```bash\ntrue\nexit 3\necho never\n```\n")


def test_python_blocks_share_a_namespace_and_doctests_are_checked(tmp_path):
    evaluate(tmp_path, "```python\nx = 2\n```\n\n```python\n>>> x + 1\n3\n\n```\n")
    with pytest.raises(SybilFailure):
        evaluate(tmp_path, "```python\n>>> 1 + 1\n3\n\n```\n")


def test_files_are_written_in_a_temporary_directory(tmp_path):
    evaluate(tmp_path, "```yaml file=scene.yaml\nname: x\n```\n\n```console\n$ cat scene.yaml\nname: x\n```\n")
    assert not (tmp_path / "scene.yaml").exists()
    assert not Path("scene.yaml").exists()


def test_skip_needs_a_reason_and_reports_it(tmp_path):
    with pytest.raises(SkipTest, match="needs a robot"):
        evaluate(tmp_path, '<!-- skip: next "needs a robot" -->\n```bash\nexit 1\n```\n')


def test_pip_install_is_checked_not_run(tmp_path):
    # The environment the tests run in has the test extra; an extra that does not exist fails.
    evaluate(tmp_path, '```bash\npip install -e ".[test]" && echo installed\n```\n')
    with pytest.raises(AssertionError, match="no extra"):
        evaluate(tmp_path, '```bash\npip install -e ".[nonexistent]"\n```\n')
