#!/usr/bin/env python3
"""Runs the shell examples of the documentation and compares what they print.

An example is a fenced block whose info string is `console`. In it, a line that
starts with `$ ` is a command; the lines after it, up to the next command or the
block's end, are what it prints (stdout and stderr together), compared line by
line with trailing spaces ignored. A line that is exactly `...` stands for any
number of lines. A command that exits non-zero must end its output with
`[exit N]`. The commands of one file run in order in one bash process, in a new
folder in which `build` links to the build directory. A file holding the comment
`<!-- doctest: server -->` gets a running imucald first, as `make run` starts it
(var/imucal.db, an admin key in var/admin.key), and every
`http://127.0.0.1:8080` in its commands names that server instead.

Usage: doc_examples.py --build BUILD_DIR FILE_OR_FOLDER...
"""
import argparse
import os
import pathlib
import re
import socket
import subprocess
import sys
import tempfile
import time
import urllib.request

FENCE = re.compile(r"^(\s*)(`{3,}|~{3,})\s*(\S*)\s*$")
SERVER_MARK = "<!-- doctest: server -->"
DEFAULT_URL = "http://127.0.0.1:8080"
COMMAND_SECONDS = 60


class Example:
    def __init__(self, path, line, command):
        self.path, self.line, self.command = path, line, command
        self.expected = []


def parse(path):
    """The commands of the file's console blocks, each with its expected lines."""
    examples, fence, current = [], None, None
    for number, text in enumerate(path.read_text(encoding="utf-8").splitlines(), 1):
        match = FENCE.match(text)
        if fence is None:
            if match:
                fence = (match.group(2), match.group(3) == "console", len(match.group(1)))
            continue
        if match and match.group(2).startswith(fence[0]) and not match.group(3):
            fence, current = None, None
            continue
        if not fence[1]:
            continue
        text = text[fence[2]:]
        if text.startswith("$ "):
            current = Example(path, number, text[2:])
            examples.append(current)
        elif current is None:
            raise SystemExit(f"{path}:{number}: a console block must start with a '$ ' command")
        else:
            current.expected.append(text.rstrip())
    if fence is not None:
        raise SystemExit(f"{path}: a fenced block is not closed")
    return examples


def matches(expected, actual):
    """Whether actual fits expected, where a `...` line stands for any lines."""
    if not expected:
        return not actual
    if expected[0] == "...":
        return any(matches(expected[1:], actual[i:]) for i in range(len(actual) + 1))
    return bool(actual) and expected[0] == actual[0] and matches(expected[1:], actual[1:])


def free_port():
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def start_server(build, folder):
    """imucald on a new var/imucal.db with an admin key in var/admin.key."""
    imucald = str(build / "server" / "imucald")
    (folder / "var").mkdir()
    db = str(folder / "var" / "imucal.db")
    key = subprocess.run([imucald, "keys", "add", "--db", db, "--scope", "admin", "--name", "make run"],
                         check=True, capture_output=True, text=True).stdout
    (folder / "var" / "admin.key").write_text(key)
    url = f"http://127.0.0.1:{free_port()}"
    server = subprocess.Popen([imucald, "serve", "--db", db, "--listen", url[len("http://"):]],
                              stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    deadline = time.monotonic() + 30
    while time.monotonic() < deadline:
        try:
            with urllib.request.urlopen(url + "/readyz", timeout=1) as answer:
                if answer.status == 200:
                    return server, url
        except OSError:
            time.sleep(0.1)
    server.kill()
    raise SystemExit("imucald did not become ready in 30 s")


def run_file(path, build):
    """Runs one file's examples; returns the list of failures (text)."""
    examples = parse(path)
    if not examples:
        return [], 0
    text = path.read_text(encoding="utf-8")
    with tempfile.TemporaryDirectory(prefix="imucal-doc-") as scratch:
        folder = pathlib.Path(scratch)
        (folder / "build").symlink_to(build)
        server, url = (start_server(build, folder) if SERVER_MARK in text else (None, DEFAULT_URL))
        try:
            return run_examples(examples, folder, url), len(examples)
        finally:
            if server:
                server.terminate()
                server.wait(timeout=30)


def run_examples(examples, folder, url):
    """The commands in one bash, each output framed by a marker with its exit code."""
    marker = f"--imucal-doc-{os.getpid()}--"
    script = []
    for example in examples:
        command = example.command.replace(DEFAULT_URL, url)
        script.append(f"{command}\n__status=$?; echo; echo \"{marker} $__status\"")
    bash = subprocess.Popen(["bash", "--noprofile", "--norc"], cwd=folder, stdin=subprocess.PIPE,
                            stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
                            env={**os.environ, "LC_ALL": "C.UTF-8"})
    try:
        output, _ = bash.communicate("\n".join(script) + "\n", timeout=COMMAND_SECONDS * len(examples))
    except subprocess.TimeoutExpired:
        bash.kill()
        return [f"{examples[0].path}: the examples did not finish in {COMMAND_SECONDS} s a command"]
    pieces = output.split(f"\n{marker} ")
    failures = []
    for i, example in enumerate(examples):
        where = f"{example.path}:{example.line}: $ {example.command}"
        if i + 1 >= len(pieces):
            failures.append(f"{where}\n  did not run (an earlier command ended the shell)")
            break
        printed = pieces[i].split("\n") if i == 0 else pieces[i].split("\n", 1)[1].split("\n")
        status = int(pieces[i + 1].split("\n", 1)[0])
        actual = [line.rstrip() for line in printed]
        if actual and actual[-1] == "":  # the echo before the marker
            actual.pop()
        if status != 0:
            actual.append(f"[exit {status}]")
        if not matches(example.expected, actual):
            failures.append(where + "\n  expected:\n" + "".join(f"    {l}\n" for l in example.expected)
                            + "  printed:\n" + "".join(f"    {l}\n" for l in actual))
    return failures


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--build", required=True, type=pathlib.Path)
    parser.add_argument("paths", nargs="+", type=pathlib.Path)
    args = parser.parse_args()
    files = []
    for path in args.paths:
        files += sorted(path.glob("*.md")) if path.is_dir() else [path]
    failures, count = [], 0
    for path in files:
        file_failures, file_count = run_file(path, args.build.resolve())
        failures += file_failures
        count += file_count
        print(f"{path}: {file_count} commands, {len(file_failures)} failed", flush=True)
    for failure in failures:
        print(failure, file=sys.stderr)
    if count == 0:
        print("no console examples found", file=sys.stderr)
        return 1
    print(f"{count - len(failures)} passed, {len(failures)} failed")
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
