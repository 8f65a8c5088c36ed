#!/usr/bin/env python3
"""The layering test: every #include "folder/..." in the library's folders names its own folder or a layer
below it (README "Architecture"; the CMake targets of the top-level CMakeLists.txt link the same way):

    core <- grid <- engine <- integrators, models <- validation <- apps, python

Usage: layering_check.py SOURCE_DIR. Prints each include against the order and exits 1 if there is any."""
import pathlib
import re
import sys

# Each folder and the folders it may include, its own besides.
BELOW = {
    "core": set(),
    "grid": {"core"},
    "engine": {"core", "grid"},
    "integrators": {"core"},
    "models": {"core", "grid", "engine"},
    "validation": {"core", "grid", "engine", "integrators", "models"},
    "apps": {"core", "grid", "engine", "integrators", "models", "validation"},
    "python": {"core", "grid", "engine", "integrators", "models", "validation", "apps"},
}
INCLUDE = re.compile(r'^\s*#\s*include\s+"([a-z_]+)/')


def violations(folder, lines):
    """(line number, included folder) of each include in `folder`'s file that goes against the order."""
    out = []
    for n, line in enumerate(lines, 1):
        m = INCLUDE.match(line)
        if m and m.group(1) in BELOW and m.group(1) != folder and m.group(1) not in BELOW[folder]:
            out.append((n, m.group(1)))
    return out


def cmake_layers(text):
    """Each folder's layers below it, transitively, from the forcelab_layer(NAME BELOW...) calls."""
    direct = {m.group(1): m.group(2).split() for m in re.finditer(r"^forcelab_layer\((\w+)([^)]*)\)", text, re.M)}

    def closure(name, path=()):
        if name in path:
            sys.exit(f"CMakeLists.txt's layers link in a circle: {' -> '.join(path + (name,))}")
        out = set()
        for b in direct[name]:
            out |= {b} | closure(b, path + (name,))
        return out

    return {name: closure(name) for name in direct}


def main():
    root = pathlib.Path(sys.argv[1])
    # The CMake targets link as this order says (the Python module links the whole library).
    layers = cmake_layers((root / "CMakeLists.txt").read_text())
    expected = {k: v for k, v in BELOW.items() if k != "python"}
    if layers != expected:
        print(f"CMakeLists.txt's layers {layers} are not the order {expected}")
        return 1
    # The rule itself: a core file including the grid is caught, a grid file including core is not.
    assert violations("core", ['#include "grid/uniform_grid.h"']) == [(1, "grid")]
    assert violations("grid", ['#include "core/particle_set.h"']) == []
    bad, files = [], 0
    for folder in BELOW:
        for path in sorted((root / folder).rglob("*")):
            if path.suffix not in (".h", ".cpp"):
                continue
            files += 1
            for n, included in violations(folder, path.read_text().splitlines()):
                bad.append(f"{path.relative_to(root)}:{n}: includes {included}/, a layer above {folder}/")
    for b in bad:
        print(b)
    print(f"layering: {files} files, {len(bad)} includes against the order")
    return 1 if bad or files == 0 else 0


if __name__ == "__main__":
    sys.exit(main())
