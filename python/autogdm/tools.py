"""autogdm bench and autogdm evolve from Python: the tools run as child processes, their
summaries come back as dicts."""

import json
import os
import shutil
import subprocess
import tempfile

from . import _core

try:
    from . import _paths
except ImportError:  # pragma: no cover
    _paths = None


def tool(name):
    """The path of autogdm-NAME: this package's build, then the installed prefix, then PATH."""
    exe = "autogdm-" + name
    for folder in (getattr(_paths, "BUILD_BIN", None), getattr(_paths, "INSTALL_BIN", None)):
        if folder and os.access(os.path.join(folder, exe), os.X_OK):
            return os.path.join(folder, exe)
    found = shutil.which(exe)
    if not found:
        raise _core.Error("%s not found (scripts/setup.sh builds and installs it)" % exe)
    return found


def _args(options):
    out = []
    for key, value in options.items():
        flag = "--" + key.replace("_", "-")
        if value is True:
            out.append(flag)
        elif value is False:
            out.append("--no-" + key.replace("_", "-"))
        elif isinstance(value, (list, tuple)):
            for v in value:
                out += [flag, str(v)]
        else:
            out += [flag, str(value)]
    return out


def _run(cmd, quiet):
    proc = subprocess.run(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    if not quiet and proc.stderr:
        import sys

        sys.stderr.write(proc.stderr)
    return proc


def bench(dataset, controllers, out=None, quiet=True, **options):
    """Runs `autogdm bench --dataset DATASET --controller C ... --out OUT [--option value ...]`
    and returns summary.json as a dict (with "report" the folder it wrote). Options are bench's
    (underscores or dashes). Exit status 3 (some runs failed, the report is complete) returns the
    summary; any other failure raises autogdm.Error with bench's message."""
    if isinstance(controllers, str):
        controllers = [controllers]
    keep = out is not None
    out = os.fspath(out) if keep else tempfile.mkdtemp(prefix="autogdm-bench-")
    cmd = [tool("bench"), "--dataset", os.fspath(dataset), "--out", out]
    for c in controllers:
        cmd += ["--controller", c]
    if quiet:
        cmd.append("--quiet")
    cmd += _args(options)
    proc = _run(cmd, quiet)
    if proc.returncode not in (0, 3):
        raise _core.Error("autogdm bench failed (exit %d): %s" % (
            proc.returncode, proc.stderr.strip()[-2000:]))
    with open(os.path.join(out, "summary.json"), encoding="utf-8") as f:
        summary = json.load(f)
    summary["report"] = out
    if not keep:
        shutil.rmtree(out, ignore_errors=True)
        summary["report"] = None
    return summary


def evolve(dataset, controller, out, quiet=True, **options):
    """Runs `autogdm evolve --dataset DATASET --controller C --out OUT.json ...` and returns the
    best parameters' JSON as a dict."""
    cmd = [tool("evolve"), "--dataset", os.fspath(dataset), "--controller", controller,
           "--out", os.fspath(out)] + _args(options)
    proc = _run(cmd, quiet)
    if proc.returncode != 0:
        raise _core.Error("autogdm evolve failed (exit %d): %s" % (
            proc.returncode, proc.stderr.strip()[-2000:]))
    with open(os.fspath(out), encoding="utf-8") as f:
        return json.load(f)
