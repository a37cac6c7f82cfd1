"""The README's and docs/*.md's code blocks run as tests (Sybil).

- ```python blocks run in one namespace per page, top to bottom; a block that starts
  with ``>>>`` is a doctest and its output is checked.
- ```console blocks: each ``$ `` line (with ``\\`` continuations) is one command; the
  lines after it, up to the next ``$ ``, are its expected output, checked as a doctest
  checks (``...`` matches anything, whitespace is normalised). No lines: not checked.
- ```bash and ```sh blocks are scripts of plain commands; their output is not checked.
- ```yaml file=NAME blocks are written to NAME, for the commands after them to read.
- ``<!-- skip: next "reason" -->`` before a block skips it with that reason;
  ``<!-- skip: next if(not LONG_DOCS, "reason") -->`` skips it unless the environment
  variable ``ENCIRCLE_LONG_DOCS`` is set.

Every page runs in its own temporary directory, which links the checkout's
``benchmarks/`` and ``examples/`` (the recipes come with the package), so blocks that write files write
them there. A ``pip install`` command is not run: it is checked to be satisfied by the
environment the tests run in (every requirement of the named extras installed, at a
matching version), since the suite runs after that very install.
"""

from __future__ import annotations

import doctest
import importlib.util
import os
import re
import shlex
import shutil
import subprocess
import sys
import tempfile
from importlib import metadata
from pathlib import Path
from unittest import SkipTest

from _programs import in_ci
from packaging.requirements import Requirement
from sybil import Example, Region, Sybil
from sybil.parsers.markdown import ClearNamespaceParser, CodeBlockParser, PythonCodeBlockParser, SkipParser
from sybil.parsers.markdown.lexers import RawFencedCodeBlockLexer

ROOT = Path(__file__).resolve().parent.parent
LINKED = ("benchmarks", "examples")
COMMAND_TIMEOUT = 600  # [s] a command that hangs fails instead of blocking the suite
CHECK = doctest.OutputChecker()
CHECK_FLAGS = doctest.ELLIPSIS | doctest.NORMALIZE_WHITESPACE


def shell_commands(source: str) -> list[tuple[str, str | None]]:
    """Split a block into (command, expected output or None), one per command.

    With ``$ `` prompts, each prompt starts a command and the lines up to the next prompt
    are its output; without, the whole block is one script and nothing is checked.
    """
    lines = source.rstrip("\n").split("\n")
    if not any(line.startswith("$ ") for line in lines):
        return [(source, None)]
    commands: list[tuple[str, str | None]] = []
    index = 0
    while index < len(lines):
        if not lines[index].startswith("$ "):
            raise ValueError(f"output before the first '$ ' prompt: {lines[index]!r}")
        command = [lines[index][2:]]
        while command[-1].endswith("\\") and index + 1 < len(lines):
            index += 1
            command.append(lines[index])
        index += 1
        output = []
        while index < len(lines) and not lines[index].startswith("$ "):
            output.append(lines[index])
            index += 1
        commands.append(("\n".join(command), "\n".join(output) + "\n" if output else None))
    return commands


def encircle_requirements(extras: list[str]) -> list[Requirement]:
    """The requirements ``pip install ".[extras]"`` asks for: the base ones and the extras'."""
    requirements = []
    for text in metadata.requires("encircle") or []:
        requirement = Requirement(text)
        marker = requirement.marker
        if marker is None or any(marker.evaluate({"extra": extra}) for extra in extras):
            requirement.marker = None
            requirements.append(requirement)
    return requirements


def check_pip_install(command: str) -> None:
    """Check that ``pip install ARGS`` would change nothing here; SkipTest when it would."""
    options = ("-e", "--editable", "-q", "--quiet", "-U", "--upgrade")
    words = [word for word in shlex.split(command, comments=True)[2:] if word not in options]
    for word in words:
        match = re.fullmatch(r"(\.|encircle)(?:\[([\w,-]+)\])?", word)
        if match:
            extras = match.group(2).split(",") if match.group(2) else []
            known = set(metadata.metadata("encircle").get_all("Provides-Extra") or [])
            unknown = sorted(set(extras) - known)
            assert not unknown, f"{command}: encircle has no extra {unknown} (it has {sorted(known)})"
            requirements = encircle_requirements(extras)
        else:
            requirements = [Requirement(word)]
        for requirement in requirements:
            try:
                version = metadata.version(requirement.name)
            except metadata.PackageNotFoundError:
                version = None
            if version is None or not requirement.specifier.contains(version, prereleases=True):
                found = "not installed" if version is None else f"{version} installed"
                message = f"{command}: {requirement.name} {requirement.specifier} asked, {found} here"
                if in_ci():
                    raise AssertionError(f"{message} (CI is set, so a missing extra is a failure)")
                raise SkipTest(message)


def logical_lines(script: str) -> list[str]:
    """The script's lines, with backslash-continued lines joined to the line they continue."""
    lines: list[str] = []
    for line in script.split("\n"):
        if lines and lines[-1].endswith("\\"):
            lines[-1] += "\n" + line
        else:
            lines.append(line)
    return lines


def without_pip_installs(line: str) -> str:
    """The line with its leading ``pip install ... &&`` commands checked and removed."""
    parts = re.split(r"\s*&&\s*", line.strip())
    if not parts[0].startswith("pip install"):
        return line
    while parts and parts[0].startswith("pip install"):
        check_pip_install(parts.pop(0))
    return " && ".join(parts)


def run_shell(script: str) -> str:
    """Run a command or script with bash in the page's directory; its stdout and stderr."""
    script = "\n".join(without_pip_installs(line) for line in logical_lines(script))
    if not script.strip():
        return ""
    env = dict(os.environ, PATH=f"{Path(sys.executable).parent}{os.pathsep}{os.environ.get('PATH', '')}")
    env.update(COLUMNS="100", NO_COLOR="1", MPLBACKEND="Agg")
    done = subprocess.run(
        ["bash", "-e", "-o", "pipefail", "-c", script],
        stdout=subprocess.PIPE,
        stderr=subprocess.STDOUT,
        text=True,
        env=env,
        timeout=COMMAND_TIMEOUT,
        check=False,
    )
    if done.returncode != 0:
        raise AssertionError(f"exit status {done.returncode}:\n{script}\n{done.stdout}")
    return done.stdout


def evaluate_shell(example: Example) -> str | None:
    for command, expected in shell_commands(str(example.parsed)):
        output = run_shell(command)
        if expected is not None and not CHECK.check_output(expected, output, CHECK_FLAGS):
            return f"$ {command}\nexpected:\n{expected}got:\n{output}"
    return None


class FileBlockParser:
    """```yaml file=NAME blocks: write the block to NAME in the page's directory."""

    lexer = RawFencedCodeBlockLexer(info_pattern=re.compile(r"(?P<language>\w+)[ \t]+file=(?P<file>\S+)$\n", re.M))

    def __call__(self, document):
        for region in self.lexer(document):
            name = region.lexemes["file"]
            yield Region(region.start, region.end, (name, str(region.lexemes["source"])), self.evaluate)

    @staticmethod
    def evaluate(example: Example) -> None:
        name, text = example.parsed
        Path(name).write_text(text)


def setup(namespace: dict) -> None:
    """Give the page its own working directory with the checkout's data linked in."""
    workdir = Path(tempfile.mkdtemp(prefix="encircle-docs-"))
    for name in LINKED:
        (workdir / name).symlink_to(ROOT / name, target_is_directory=True)
    (workdir / "docs" / "img").mkdir(parents=True)
    namespace["__workdir__"] = workdir
    namespace["__cwd__"] = os.getcwd()
    namespace["LONG_DOCS"] = bool(os.environ.get("ENCIRCLE_LONG_DOCS"))
    namespace["HAS_TRAIN"] = in_ci() or importlib.util.find_spec("stable_baselines3") is not None
    os.chdir(workdir)


def teardown(namespace: dict) -> None:
    os.chdir(namespace["__cwd__"])
    shutil.rmtree(namespace["__workdir__"], ignore_errors=True)


def docs_sybil(patterns: list[str], path: str = str(ROOT)) -> Sybil:
    """The Sybil that runs the pages matching ``patterns`` (relative to ``path``)."""
    return Sybil(
        parsers=[
            SkipParser(),
            ClearNamespaceParser(),
            PythonCodeBlockParser(doctest_optionflags=CHECK_FLAGS),
            CodeBlockParser(language="console", evaluator=evaluate_shell),
            CodeBlockParser(language="bash", evaluator=evaluate_shell),
            CodeBlockParser(language="sh", evaluator=evaluate_shell),
            FileBlockParser(),
        ],
        patterns=patterns,
        path=path,
        setup=setup,
        teardown=teardown,
    )
