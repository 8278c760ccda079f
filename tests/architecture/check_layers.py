#!/usr/bin/env python3
"""The include rules of docs/architecture.md, checked on the source tree.

Every project include is written <dqp/...>, its prefix names the folder the
header lives in, and a folder includes only the layers below it:

    core     core
    config   core, config
    hal      core, hal
    targets  core, config, hal, targets, board
    host     core, config, hal, host
    sim      core, config, hal, host, sim
    tools    core, config, hal, host, tools, board

The core and its option declarations also include no OS or allocating
standard header, every include directory a library exports is an include/
folder (or the generated board header's), and every source of hal/ is built
into the one onboard library dqp-node links.

usage: check_layers.py ROOT       exit 0 clean, 1 with one line per violation
       check_layers.py --self-test   plants one violation of each kind in a
                                     scratch tree and fails unless each is caught
"""
import re
import sys
import tempfile
from pathlib import Path

# Where each include prefix lives, and the layer it belongs to.
PREFIXES = [  # (prefix under dqp/, folder holding dqp/, layer); first match wins
    ("config/", "core/include", "config"),
    ("hal/", "hal/include", "hal"),
    ("target/", "targets/node/include", "targets"),
    ("host/", "sim_host/host/include", "host"),
    ("sim/", "sim_host/sim/include", "sim"),
    ("tools/", "sim_host/tools/include", "tools"),
    ("test/", "tests/support/include", "test"),
    ("", "core/include", "core"),
]
GENERATED = {"dqp/board.hpp": "board"}  # written into the build tree by targets/board.cmake

FOLDERS = [  # (source folder, layer); first match wins
    ("core/include/dqp/config", "config"),
    ("core/src/config", "config"),
    ("core", "core"),
    ("hal", "hal"),
    ("targets", "targets"),
    ("sim_host/host", "host"),
    ("sim_host/sim", "sim"),
    ("sim_host/tools", "tools"),
]
ALLOWED = {
    "core": {"core"},
    "config": {"core", "config"},
    "hal": {"core", "hal"},
    "targets": {"core", "config", "hal", "targets", "board"},
    "host": {"core", "config", "hal", "host"},
    "sim": {"core", "config", "hal", "host", "sim"},
    "tools": {"core", "config", "hal", "host", "tools", "board"},
}
# Standard headers the allocation-free, OS-free layers may not include.
CORE_FORBIDDEN = re.compile(
    r"^(string|vector|map|set|unordered_\w+|list|deque|memory|functional|iostream|[io]?fstream|sstream|"
    r"thread|mutex|condition_variable|future|chrono|regex|stdexcept|exception|any|typeinfo|"
    r"\w+\.h|sys/.*|linux/.*)$")

INCLUDE = re.compile(r'^\s*#\s*include\s*([<"])([^>"]+)[>"]')
SOURCES = (".cpp", ".hpp", ".h", ".c")


def layer_of_file(rel):
    for folder, layer in FOLDERS:
        if rel == folder or rel.startswith(folder + "/"):
            return layer
    return None


def resolve(root, header):
    """(layer, path a reader opens) of a <dqp/...> include."""
    if header in GENERATED:
        return GENERATED[header], None
    rest = header[len("dqp/"):]
    for prefix, home, layer in PREFIXES:
        if rest.startswith(prefix):
            return layer, root / home / header
    return None, None


def check_includes(root, path, layer, problems):
    rel = path.relative_to(root).as_posix()
    for number, line in enumerate(path.read_text(errors="replace").splitlines(), 1):
        m = INCLUDE.match(line)
        if not m:
            continue
        quote, header = m.groups()
        where = f"{rel}:{number}"
        if quote == '"':
            problems.append(f'{where}: #include "{header}": write the path a reader can follow, <dqp/...>')
            continue
        if not header.startswith("dqp/"):
            if layer in ("core", "config") and CORE_FORBIDDEN.match(header):
                problems.append(f"{where}: <{header}> in {layer}: no OS or allocating header here")
            continue
        target_layer, file = resolve(root, header)
        if file is not None and not file.is_file():
            problems.append(f"{where}: <{header}> is not at {file.relative_to(root).as_posix()}")
        elif target_layer not in ALLOWED[layer]:
            problems.append(f"{where}: <{header}> is {target_layer}; {layer} may include "
                            f"{', '.join(sorted(ALLOWED[layer]))}")


INCLUDE_DIRS = re.compile(r"target_include_directories\(\s*(\S+)([^)]*)\)", re.S)


def check_include_dirs(root, cmake, problems):
    rel = cmake.relative_to(root).as_posix()
    for m in INCLUDE_DIRS.finditer(cmake.read_text()):
        words = m.group(2).split()
        if "SYSTEM" in words:
            continue  # third-party headers (Eigen, CLI11, OMPL)
        for word in words:
            if word in ("PUBLIC", "PRIVATE", "INTERFACE", "BEFORE", "AFTER"):
                continue
            if word.rstrip("/").endswith("include") or word == "${CMAKE_BINARY_DIR}/generated":
                continue
            problems.append(f"{rel}: {m.group(1)} exports {word}: only include/ folders, so every "
                            "include names its folder")


def check_hal_is_onboard(root, problems):
    cmake = (root / "hal/CMakeLists.txt").read_text()
    libraries = re.findall(r"add_library\((\w+)", cmake)
    if libraries != ["dqp_hal"]:
        problems.append(f"hal/CMakeLists.txt: libraries {libraries}: hal builds one, dqp_hal, what dqp-node flies with")
    for source in sorted((root / "hal/src").glob("*")):
        if f"src/{source.name}" not in cmake:
            problems.append(f"hal/src/{source.name}: not in dqp_hal: hal holds onboard backends only")


def check(root):
    problems = []
    for folder in ("core", "hal", "targets", "sim_host"):
        for path in sorted((root / folder).rglob("*")):
            if path.suffix in SOURCES:
                layer = layer_of_file(path.relative_to(root).as_posix())
                if layer is None:
                    problems.append(f"{path.relative_to(root).as_posix()}: in no layer of docs/architecture.md")
                else:
                    check_includes(root, path, layer, problems)
            elif path.name == "CMakeLists.txt":
                check_include_dirs(root, path, problems)
    check_hal_is_onboard(root, problems)
    return problems


def self_test():
    """Each kind of violation, planted in a scratch tree, must be reported."""
    plants = {
        "sim_host/sim/src/wrong_way.cpp": ("#include <dqp/target/node.hpp>\n", "is targets; sim may include"),
        "core/src/upward.cpp": ("#include <dqp/hal/clock.hpp>\n", "is hal; core may include"),
        "hal/src/quoted.cpp": ('#include "clock.hpp"\n', "write the path a reader can follow"),
        "core/src/heap.cpp": ("#include <vector>\n", "no OS or allocating header"),
        "targets/node/src/missing.cpp": ("#include <dqp/target/nowhere.hpp>\n", "is not at"),
    }
    failures = 0
    with tempfile.TemporaryDirectory() as scratch:
        root = Path(scratch)
        (root / "targets/node/include/dqp/target").mkdir(parents=True)
        (root / "targets/node/include/dqp/target/node.hpp").write_text("#pragma once\n")
        (root / "hal/include/dqp/hal").mkdir(parents=True)
        (root / "hal/include/dqp/hal/clock.hpp").write_text("#pragma once\n")
        (root / "hal/CMakeLists.txt").write_text("add_library(dqp_hal STATIC src/quoted.cpp)\n")
        (root / "sim_host").mkdir()
        (root / "sim_host/CMakeLists.txt").write_text("target_include_directories(dqp_sim PUBLIC src)\n")
        for rel, (text, _) in plants.items():
            (root / rel).parent.mkdir(parents=True, exist_ok=True)
            (root / rel).write_text(text)
        problems = check(root)
        expected = [(rel, why) for rel, (_, why) in plants.items()] + [("sim_host/CMakeLists.txt", "exports src")]
        for rel, why in expected:
            if not any(p.startswith(rel) and why in p for p in problems):
                print(f"self-test: {rel} ({why}) was not reported", file=sys.stderr)
                failures += 1
    print(f"self-test: {len(expected) - failures} of {len(expected)} planted violations reported")
    return 1 if failures else 0


def main():
    if sys.argv[1:] == ["--self-test"]:
        return self_test()
    if len(sys.argv) != 2 or sys.argv[1].startswith("-"):
        print(__doc__, file=sys.stderr)
        return 2
    root = Path(sys.argv[1])
    problems = check(root)
    for p in problems:
        print(p)
    print(f"{len(problems)} include-rule violations" if problems else "include rules: ok")
    return 1 if problems else 0


if __name__ == "__main__":
    sys.exit(main())
