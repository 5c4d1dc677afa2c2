"""Every shell and YAML example of README.md and docs/*.md runs as written
(issue 35).

    run_doc_examples.py SOURCE_DIR QCD_BINARY [FILE.md ...]

Fenced blocks tagged sh, bash or shell run with bash (-e -o pipefail) from
the source tree, with the built qcd first on PATH. Blocks tagged yaml are
cases: each is written beside the source tree's root (its relative paths
resolve from there, as the shell examples' do) and given to the command it
implies — `identification:` → qcd identify, `certify:` → qcd certify,
`synthesis:` → qcd synthesize, `falsification:` → qcd falsify, `bound:` →
qcd bound, a gains file (gains and no vehicle) → qcd export, otherwise qcd
simulate — which must exit 0.

An HTML comment on the line before a block changes what is done with it:
  <!-- no-run: why -->         not run (a reason is required)
  <!-- fragment: why -->       YAML that is part of a case: parsed only
  <!-- run: qcd COMMAND -->    the YAML case given to this command instead
The exit status README.md's table documents must be the one `qcd --help`
and every command's --help state. Every fenced block in the files this project writes (not the copies
docs/SPEC.md and docs/ARCHITECTURE.md) names its language (text for
synopses), so that no example escapes the check untagged.
"""
import os
import re
import shlex
import subprocess
import sys
import tempfile
import time

import yaml

SHELL = {"sh", "bash", "shell", "console"}
COPIES = {"docs/SPEC.md", "docs/ARCHITECTURE.md"}
TIMEOUT = 300  # s per block

source = os.path.abspath(sys.argv[1])
qcd = os.path.abspath(sys.argv[2])
files = sys.argv[3:] or ["README.md"] + sorted(
    os.path.join("docs", f) for f in os.listdir(os.path.join(source, "docs")) if f.endswith(".md"))


def blocks(rel):
    """(line, language, marker kind, marker text, body) of each fenced block."""
    with open(os.path.join(source, rel), encoding="utf-8") as f:
        lines = f.read().split("\n")
    out, i = [], 0
    while i < len(lines):
        m = re.match(r"^(\s*)(```+|~~~+)\s*([\w+-]*)", lines[i])
        if not m:
            i += 1
            continue
        indent, fence, lang = len(m.group(1)), m.group(2), m.group(3).lower()
        start = i
        body = []
        i += 1
        while i < len(lines) and not lines[i].strip().startswith(fence):
            body.append(lines[i][indent:] if lines[i][:indent].strip() == "" else lines[i])
            i += 1
        i += 1
        prev = next((lines[j].strip() for j in range(start - 1, -1, -1) if lines[j].strip()), "")
        mk = re.match(r"^<!--\s*(no-run|fragment|run)\s*:\s*(.*?)\s*-->$", prev)
        out.append((start + 1, lang, mk.group(1) if mk else None, mk.group(2) if mk else "", "\n".join(body) + "\n"))
    return out


def command_for(doc):
    if not isinstance(doc, dict):
        return None
    if "identification" in doc:
        return ["identify"]
    if "certify" in doc:
        return ["certify"]
    if "synthesis" in doc:
        return ["synthesize"]
    if "falsification" in doc:
        return ["falsify", "--no-plots"]
    if "bound" in doc:
        return ["bound"]
    if "vehicle" not in doc and ("gains" in doc or "controller" in doc):
        return ["export", "--target", "c"]
    return ["simulate", "--no-plots"]


env = dict(os.environ)
env["PATH"] = os.path.dirname(qcd) + os.pathsep + env.get("PATH", "")
failures, counts = [], {"ran": 0, "parsed": 0, "skipped": 0}
for rel in files:
    for line, lang, marker, note, body in blocks(rel):
        where = f"{rel}:{line}"
        if not lang:
            if rel not in COPIES:
                failures.append(f"{where}: a fenced block without a language (sh, yaml, text, python, …)")
            continue
        if marker in ("no-run", "fragment") and not note:
            failures.append(f"{where}: <!-- {marker}: … --> needs a reason")
            continue
        if lang not in SHELL and lang != "yaml":
            continue
        if marker == "no-run":
            counts["skipped"] += 1
            print(f"{where}: {lang}, not run: {note}")
            continue
        start = time.monotonic()
        with tempfile.TemporaryDirectory(prefix="qcd-doc-") as tmp:
            if lang in SHELL:
                script = os.path.join(tmp, "example.sh")
                with open(script, "w") as f:
                    f.write(body)
                cmd, what = ["bash", "-e", "-o", "pipefail", script], "sh"
            else:
                try:
                    doc = yaml.safe_load(body)
                except yaml.YAMLError as e:
                    failures.append(f"{where}: not YAML: {e}")
                    continue
                if marker == "fragment":
                    counts["parsed"] += 1
                    print(f"{where}: yaml fragment, parsed ({note})")
                    continue
                args = shlex.split(note)[1:] if marker == "run" else command_for(doc)
                if args is None:
                    failures.append(f"{where}: a YAML block that is no case (mark it <!-- fragment: … -->)")
                    continue
                case = os.path.join(source, f".doc-example-{os.getpid()}-{line}.yaml")
                with open(case, "w") as f:
                    f.write(body)
                out = os.path.join(tmp, "out")
                cmd, what = [qcd, args[0], case, "--out", out, *args[1:]], "qcd " + args[0]
            try:
                done = subprocess.run(cmd, cwd=source, env=env, stdin=subprocess.DEVNULL, capture_output=True,
                                      text=True, timeout=TIMEOUT)
                rc, text = done.returncode, done.stdout + done.stderr
            except subprocess.TimeoutExpired:
                rc, text = "timeout", f"still running after {TIMEOUT} s"
            except OSError as e:
                rc, text = "not started", str(e)
            finally:
                if lang == "yaml" and os.path.exists(case):
                    os.remove(case)
        seconds = time.monotonic() - start
        counts["ran"] += 1
        print(f"{where}: {what}: exit {rc}, {seconds:.1f} s", flush=True)
        if rc != 0:
            failures.append(f"{where}: {what} exited {rc}:\n{body}\n--- output (end) ---\n{text[-3000:]}")

# The exit status the README documents is what `qcd --help` and every command's --help say.
top = subprocess.run([qcd, "--help"], capture_output=True, text=True).stdout
footer = next((l for l in top.splitlines() if l.startswith("Exit status:")), "")
codes = re.findall(r"(?:: |, )(\d) ", footer)
with open(os.path.join(source, "README.md"), encoding="utf-8") as f:
    table = re.findall(r"^\| (\d) \| ", f.read(), re.M)
if codes != ["0", "2", "3", "1"] or sorted(table) != sorted(codes):
    failures.append(f"exit status: qcd --help says {codes} ({footer!r}), README's table {table}")
commands = re.findall(r"^  ([a-z]+) {2,}", top.split("Subcommands:", 1)[-1], re.M)
for c in commands:
    if footer not in subprocess.run([qcd, c, "--help"], capture_output=True, text=True).stdout:
        failures.append(f"qcd {c} --help does not end with the exit status ({footer!r})")
print(f"exit status {codes} in qcd --help, README and the --help of {len(commands)} commands")

print(f"{counts['ran']} blocks run, {counts['parsed']} fragments parsed, {counts['skipped']} marked not run")
if failures:
    print("\n\n".join(failures), file=sys.stderr)
    sys.exit(1)
