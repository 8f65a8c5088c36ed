"""The report's stages: a progress line on stderr as each starts, its progress and an estimate of the time
left on a terminal, and its result cached under the build folder, keyed by the build, the stage's inputs and
every option. Stage results are plain Python data (pickled); the files a stage writes are written from it,
so a cached stage leaves the same files."""
import datetime
import hashlib
import json
import os
import pickle
import sys
import time


def file_digest(*paths):
    """sha256 of the files' contents, in order (a folder: every file under it, sorted by path)."""
    h = hashlib.sha256()
    for path in paths:
        files = ([os.path.join(d, f) for d, _, fs in sorted(os.walk(path)) for f in sorted(fs)]
                 if os.path.isdir(path) else [path])
        for name in files:
            h.update(name.encode())
            with open(name, "rb") as f:
                for block in iter(lambda: f.read(1 << 20), b""):
                    h.update(block)
    return h.hexdigest()


def clock(seconds):
    seconds = int(round(seconds))
    return f"{seconds // 60}:{seconds % 60:02d}"


class Progress:
    """One stage's progress: on a terminal a line rewritten in place, with an estimate of the time left from
    the share of the stage's work done."""

    def __init__(self, label):
        self.label, self.start, self.tty = label, time.monotonic(), sys.stderr.isatty()

    def update(self, share, text):
        if not self.tty:
            return
        elapsed = time.monotonic() - self.start
        left = f", about {clock(elapsed * (1 - share) / share)} left" if 0 < share < 1 else ""
        print(f"\r      {self.label}: {text}, {clock(elapsed)} elapsed{left}\033[K", end="", file=sys.stderr,
              flush=True)

    def close(self):
        if self.tty:
            print("\r\033[K", end="", file=sys.stderr, flush=True)


class Stages:
    """Runs the named stages in order. `build` identifies the build (its version line and the digest of its
    binaries); a run's options (size, SIMD target) pick its own cache files, so that runs with other options
    keep theirs; `fresh` ignores the cache. `records` holds, per stage, its time and whether it came from
    the cache, and from which build."""

    def __init__(self, names, cache_dir, build, options, fresh=False):
        self.names, self.cache_dir, self.build, self.fresh = names, cache_dir, build, fresh
        self.options = options  # every option of the run: part of every key, and of the cache file's name
        self.slot = hashlib.sha256(json.dumps(options, sort_keys=True).encode()).hexdigest()[:12]
        self.records, self.k = [], 0
        os.makedirs(cache_dir, exist_ok=True)

    def _line(self, name, text):
        self.k += 1
        print(f"[{self.k}/{len(self.names)}] {name}: {text}", file=sys.stderr, flush=True)

    def run(self, name, what, inputs, work):
        """Stage `name`: work(progress) -> result, or the cached result where the build, `inputs` (anything
        JSON can write: options, file digests) and the stage are those of the cached one."""
        key = hashlib.sha256(json.dumps([name, self.build, self.options, inputs], sort_keys=True,
                                        default=str).encode()).hexdigest()
        path = os.path.join(self.cache_dir, f"{name}-{self.slot}.pickle")
        if not self.fresh and os.path.isfile(path):
            with open(path, "rb") as f:
                entry = pickle.load(f)
            if entry["key"] == key:
                self._line(name, f"{what}: from the cache (build {entry['version']}, {entry['when']})")
                self.records.append(dict(stage=name, seconds=entry["seconds"], cached=True,
                                         version=entry["version"], when=entry["when"]))
                return entry["result"]
        self._line(name, f"{what} ...")
        start = time.monotonic()
        progress = Progress(name)
        result = work(progress)
        progress.close()
        seconds = time.monotonic() - start
        print(f"      done in {seconds:.0f} s", file=sys.stderr, flush=True)
        when = datetime.datetime.now(datetime.timezone.utc).strftime("%Y-%m-%d %H:%M UTC")
        entry = dict(key=key, result=result, seconds=seconds, version=self.build["version"], when=when)
        with open(path + ".tmp", "wb") as f:
            pickle.dump(entry, f)
        os.replace(path + ".tmp", path)
        self.records.append(dict(stage=name, seconds=seconds, cached=False, version=self.build["version"],
                                 when=when))
        return result

    def uncached(self, name, what, work):
        """A stage that is always run (the machine's description, the document)."""
        self._line(name, f"{what} ...")
        start = time.monotonic()
        result = work()
        self.records.append(dict(stage=name, seconds=time.monotonic() - start, cached=False,
                                 version=self.build["version"], when=""))
        return result
