"""Stage 1: the machine and the build the report ran on."""
import datetime
import json
import os
import platform
import subprocess


def cpu_model():
    try:
        with open("/proc/cpuinfo") as f:
            for line in f:
                if line.startswith("model name"):
                    return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or "unknown"


def compiler_and_flags(build):
    """The compiler and the flags a model's file was compiled with, from compile_commands.json."""
    try:
        with open(os.path.join(build, "compile_commands.json")) as f:
            entry = next(e for e in json.load(f) if e["file"].endswith(".cpp")
                         and os.path.basename(os.path.dirname(e["file"])) == "models")
        words = entry["command"].split()
        compiler = subprocess.run([words[0], "--version"], capture_output=True, text=True).stdout.splitlines()[0]
    except (OSError, StopIteration, IndexError, KeyError):
        return "unknown", "unknown"
    skip, kept, drop = {"-o", "-c", "-MF", "-MT", "-I", "-isystem"}, [], False
    for w in words[1:]:
        if drop:
            drop = False
        elif w in skip:
            drop = True
        elif not (w.startswith(("-I", "-D", "-M")) or w.endswith((".cpp", ".o"))):
            kept.append(w)
    return compiler, " ".join(kept)


def describe(build, root, version, simd_target):
    """CPU, cores, threads, compiler, flags, SIMD target, commit and date."""
    compiler, flags = compiler_and_flags(build)
    git = subprocess.run(["git", "-C", root, "describe", "--always", "--dirty"], capture_output=True, text=True)
    return {"cpu": f"{cpu_model()}, {os.cpu_count()} logical cores",
            "threads": os.environ.get("OMP_NUM_THREADS", str(os.cpu_count())),
            "compiler": compiler, "flags": flags, "simd": simd_target, "version": version,
            "commit": git.stdout.strip() if git.returncode == 0 else "unknown (not a git checkout)",
            "date": datetime.datetime.now(datetime.timezone.utc).strftime("%Y-%m-%d %H:%M UTC")}
