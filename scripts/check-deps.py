#!/usr/bin/env python3
"""The dependency rules of docs/architecture.md, checked on the source tree.

  check-deps.py [ROOT]      check the tree at ROOT (default: this repository); exit 0 if every rule
                            holds, 1 naming each file or target that breaks one, 2 on bad usage or
                            a tree the check cannot read (so it never passes by finding nothing)
  check-deps.py --self-test build fake trees, one clean and one per kind of violation, and check
                            that the clean one passes and each broken one fails naming its culprit

Four kinds of rule (docs/architecture.md "Dependency rules"):
  include  the pure cores (plant/, actuator/, controller/ src and include) use the standard library,
           Eigen and each other's headers only: no DDS, no generated types, no spdlog, no I/O, no
           wall clock, no threads. The DDS-free libraries (the clock and campaign cores, common/
           except hil_dds, scenario/, the run folder hil_record, sim/, the report) never reach a
           Fast DDS or Cyclone header, also through the repository's own headers (followed
           transitively). The Cyclone plant never reaches a Fast DDS header.
  layer    common/ is the bottom plumbing: no file under common/ includes a repository header from
           outside common/ (a core's, the scenario's, the recorder's, the node framework's...), and
           no common/ target links a target defined outside common/ (but the IDL contract).
  node     a participant program (participants/plant, participants/actuator,
           participants/controller, participants/clock, participants/plant-cyclone) never includes
           another's files, nor builds them.
  link     target_link_libraries of every CMakeLists.txt and *.cmake against the allow-list below:
           a core links only Eigen and other cores; a DDS-free library's link closure holds no Fast
           DDS or Cyclone target; the Cyclone plant's holds no Fast DDS target and not the
           in-process runner; a node links only the plumbing of common/ and the node framework
           (participants/framework; the clock also its core); only hil-sim, the campaign,
           benchmarks and tests link the in-process runner; only the launcher, hil-rig-check and
           tests link a launcher library; the recorder links neither a launcher nor a monitor
           library; the launcher's library (hil_launcher) links neither the node runtime nor the
           recorder.

Standard library only (no packages): runs with any python3 >= 3.8.
"""

import os
import re
import shutil
import sys
import tempfile

# ---------------------------------------------------------------------------------------------
# The allow-list. Paths are relative to the repository root.

# Pure cores: every file under these folders, and the libraries defined in these folders'
# CMakeLists.txt.
PURE_CORE_FILE_DIRS = ["plant/src", "plant/include", "actuator/src", "actuator/include",
                       "controller/src", "controller/include"]
PURE_CORE_CMAKE_DIRS = ["plant", "actuator", "controller"]
# What a pure core may link directly (besides other pure cores).
PURE_CORE_LINKS = {"Eigen3::Eigen", "hil_warnings"}

# The standard headers a pure core may include. Left out on purpose: I/O (iostream, fstream,
# istream, ostream, cstdio, filesystem), the wall clock (chrono, ctime), threads (thread, mutex,
# future, condition_variable, shared_mutex, atomic), and every POSIX or system header. A core is a
# deterministic function of its inputs: that is what lets a distributed run equal hil-sim bit for
# bit (docs/lockstep.md).
PURE_STD_HEADERS = set("""
algorithm any array bitset cassert cctype cerrno cfenv cfloat charconv cinttypes climits cmath
complex cstddef cstdint cstdlib cstring deque exception functional initializer_list iterator
limits list map memory numeric optional queue random ratio set sstream stack stdexcept string
string_view tuple type_traits typeinfo unordered_map unordered_set utility valarray variant
vector
""".split())

# Libraries that must never reach DDS (link closure and include closure), by the folder whose
# CMake file defines them. None means every target defined there; a set names the ones that must.
DDS_FREE = {
    "common": None,  # except the DDS library below
    "scenario": None,
    "recorder": {"hil_record", "hil_record_fields", "hil-record-fields"},
    "clock": {"hil_clock_core"},
    "campaign": None,
    "sim": None,
    "monitor": {"hil_monitor_report", "hil_monitor_metrics", "hil_monitor_mcap",
                "hil_monitor_schemas", "hil_monitor_serve"},
    "tools": {"hil-plant-replay", "hil-keystore"},
}
DDS_LIBRARIES_IN_COMMON = {"hil_dds"}
# The clock core logs through a spdlog logger handed to it (no sinks, no files): its only
# permitted spdlog headers. The campaign core uses none.
SPDLOG_ALLOWED = {"hil_clock_core": ("spdlog/logger.h", "spdlog/fmt/")}
NO_SPDLOG = {"hil_campaign_core"}

FAST_DDS_TARGETS = {"fastrtps", "fastcdr", "fastdds", "hil_idl", "hil_dds", "hil_node"}
CYCLONE_TARGETS = {"CycloneDDS::ddsc", "hil_cyclone_idl", "hil_cyclone"}
CYCLONE_DIR = "participants/plant-cyclone"
CYCLONE_FORBIDDEN = FAST_DDS_TARGETS | {"hil_sim"}

# The bottom plumbing: its files include only its own headers of the repository, its targets link
# only its own targets and these folders' (the IDL contract, the warning flags).
COMMON_DIR = "common"
COMMON_MAY_LINK_DIRS = ["common", "idl", "cmake"]
# The node framework (hil_node): what a participant program links besides common/.
FRAMEWORK_DIR = "participants/framework"

# The participant programs: name -> the paths that are that program's own. A node's executable is
# the target its folder's CMake file defines.
NODES = {
    "plant node": ["participants/plant"],
    "actuator node": ["participants/actuator"],
    "controller node": ["participants/controller"],
    "clock main": ["participants/clock/clock_main.cpp"],
    "Cyclone plant": ["participants/plant-cyclone"],
    "pass-through actuator": ["participants/passthrough-actuator"],
}
NODE_TARGETS = {"hil-plant": "plant node", "hil-actuator": "actuator node",
                "hil-controller": "controller node", "hil-clock": "clock main",
                "hil-actuator-passthrough": "pass-through actuator"}
# A Fast DDS node links the plumbing of common/ and the node framework only; the clock also its
# core.
NODE_EXTRA_LINKS = {"hil-clock": {"hil_clock_core"}, "*": {"hil_warnings"}}

# Who may link what (by the folder that defines the linking target; "tests" covers tests/*).
MAY_LINK = {
    "hil_sim": ["sim", "campaign", "bench", "tests"],
    "launcher/*": ["launcher", "tools/rig-check", "tests"],
}
RECORDER_FORBIDDEN_DIRS = ["launcher", "monitor"]

SKIP_DIRS = {".git", "build", "node_modules", ".cache"}


# ---------------------------------------------------------------------------------------------
# Reading CMake.

def cmake_commands(text):
    """Yield (name, [args]) of every command in a CMake file; comments and quotes handled."""
    i, n = 0, len(text)
    while i < n:
        c = text[i]
        if c == "#":
            if text.startswith("#[[", i) or text.startswith("#[=", i):
                end = text.find("]]", i)
                i = n if end < 0 else end + 2
            else:
                end = text.find("\n", i)
                i = n if end < 0 else end
            continue
        m = re.compile(r"[A-Za-z_][A-Za-z0-9_]*\s*\(").match(text, i)
        if not m or (i > 0 and (text[i - 1].isalnum() or text[i - 1] == "_")):
            i += 1
            continue
        name = m.group(0).rstrip("( \t\n").lower()
        i = m.end()
        args, cur, depth = [], "", 0
        while i < n:
            c = text[i]
            if c == '"':
                j = i + 1
                while j < n and text[j] != '"':
                    j += 2 if text[j] == "\\" else 1
                cur += text[i + 1:j]
                i = j + 1
                continue
            if c == "#":
                end = text.find("\n", i)
                i = n if end < 0 else end
                continue
            if c == "(":
                depth += 1
            elif c == ")":
                if depth == 0:
                    i += 1
                    break
                depth -= 1
            if c.isspace():
                if cur:
                    args.append(cur)
                cur = ""
            else:
                cur += c
            i += 1
        if cur:
            args.append(cur)
        yield name, args


class Target:
    def __init__(self, name, kind, cmake_file, cmake_dir):
        self.name, self.kind = name, kind
        self.cmake_file, self.dir = cmake_file, cmake_dir
        self.links = []  # (item, cmake file)
        self.sources = []  # repo-relative paths


KEYWORDS = {"PUBLIC", "PRIVATE", "INTERFACE", "STATIC", "SHARED", "MODULE", "OBJECT",
            "EXCLUDE_FROM_ALL", "IMPORTED", "GLOBAL", "WIN32", "MACOSX_BUNDLE", "LINK_PUBLIC",
            "LINK_PRIVATE", "LINK_INTERFACE_LIBRARIES", "debug", "optimized", "general"}


def cmake_files(root):
    for dirpath, dirnames, filenames in os.walk(root):
        dirnames[:] = sorted(d for d in dirnames if d not in SKIP_DIRS and not d.startswith("build"))
        for f in sorted(filenames):
            if f == "CMakeLists.txt" or f.endswith(".cmake"):
                yield os.path.join(dirpath, f)


def read_targets(root):
    targets, aliases = {}, {}
    for path in cmake_files(root):
        rel = os.path.relpath(path, root)
        cdir = os.path.dirname(rel)
        with open(path, encoding="utf-8", errors="replace") as fh:
            commands = list(cmake_commands(fh.read()))
        variables = {}
        for name, args in commands:
            if name == "set" and args:
                variables.setdefault(args[0], []).extend(
                    a for a in args[1:] if a not in ("CACHE", "PARENT_SCOPE"))

        def expand(token):
            out = []
            for part in [token]:
                g = re.fullmatch(r"\$<(?:BUILD_INTERFACE|LINK_ONLY):(.*)>", part)
                if g:
                    part = g.group(1)
                if part.startswith("$<"):
                    continue
                v = re.fullmatch(r"\$\{([A-Za-z0-9_]+)\}", part)
                if v:
                    out.extend(variables.get(v.group(1), []))
                    continue
                if "${" in part:
                    part = (part.replace("${CMAKE_CURRENT_SOURCE_DIR}", cdir or ".")
                            .replace("${CMAKE_CURRENT_LIST_DIR}", cdir or ".")
                            .replace("${PROJECT_SOURCE_DIR}", ".")
                            .replace("${CMAKE_SOURCE_DIR}", "."))
                    if "${" in part:
                        continue
                    out.append(("abs", part))
                    continue
                out.append(part)
            return out

        def add_sources(target, items):
            for a in items:
                for e in expand(a):
                    if e in KEYWORDS:
                        continue
                    p = e[1] if isinstance(e, tuple) else os.path.join(cdir, e)
                    target.sources.append(os.path.normpath(p))

        for name, args in commands:
            if name in ("add_library", "add_executable") and args:
                tname = args[0]
                if "${" in tname:
                    continue
                if len(args) >= 3 and args[1] == "ALIAS":
                    aliases[tname] = args[2]
                    continue
                kind = "executable" if name == "add_executable" else (
                    "interface" if "INTERFACE" in args[1:2] else "library")
                if "IMPORTED" in args:
                    continue
                t = targets.setdefault(tname, Target(tname, kind, rel, cdir))
                add_sources(t, args[1:])
            elif name == "target_sources" and args and args[0] in targets:
                add_sources(targets[args[0]], args[1:])
            elif name == "target_link_libraries" and args:
                tname = args[0]
                if "${" in tname:
                    continue  # inside a function (e.g. hil_add_gtest): the tests link freely
                t = targets.get(tname)
                if t is None:
                    t = targets.setdefault(tname, Target(tname, "unknown", rel, cdir))
                for a in args[1:]:
                    for e in expand(a):
                        if isinstance(e, tuple) or e in KEYWORDS or e.startswith("-"):
                            continue
                        t.links.append((e, rel))
    for t in targets.values():
        t.links = [(aliases.get(item, item), where) for item, where in t.links]
    return targets, aliases


def closure(targets, name):
    """Every item reachable through target_link_libraries from name, with the path to it."""
    seen, stack = {}, [(name, [name])]
    while stack:
        cur, path = stack.pop()
        t = targets.get(cur)
        if t is None:
            continue
        for item, _ in t.links:
            if item not in seen:
                seen[item] = path + [item]
                stack.append((item, path + [item]))
    return seen


def under(path, folder):
    return path == folder or path.startswith(folder + "/")


# ---------------------------------------------------------------------------------------------
# Reading includes.

INCLUDE_RE = re.compile(r'^\s*#\s*include\s*([<"])([^">]+)[">]', re.M)


def includes_of(path):
    """[(line number, '<' or '"', header)] of a source file, block comments skipped."""
    with open(path, encoding="utf-8", errors="replace") as fh:
        text = fh.read()
    text = re.sub(r"/\*.*?\*/", lambda m: "\n" * m.group(0).count("\n"), text, flags=re.S)
    out = []
    for m in INCLUDE_RE.finditer(text):
        out.append((text.count("\n", 0, m.start()) + 1, m.group(1), m.group(2)))
    return out


def include_dirs(root):
    out = []
    for dirpath, dirnames, _ in os.walk(root):
        dirnames[:] = sorted(d for d in dirnames if d not in SKIP_DIRS and not d.startswith("build"))
        if os.path.basename(dirpath) == "include":
            out.append(os.path.relpath(dirpath, root))
    return out


def resolve(root, incdirs, including, header):
    """The repository file an include names, or None (a system or generated header)."""
    for base in [os.path.dirname(including)] + incdirs:
        p = os.path.normpath(os.path.join(base, header))
        if not p.startswith("..") and os.path.isfile(os.path.join(root, p)):
            return p
    return None


def classify(header):
    """What a header is, for the rules: 'fastdds', 'cyclone', 'spdlog' or None."""
    if re.match(r"(fastdds|fastrtps|fastcdr)/", header):
        return "fastdds"
    if re.fullmatch(r"hil/[A-Z][A-Za-z0-9_]*\.h", header):
        return "fastdds"  # a type fastddsgen generates from idl/hil/*.idl (X.h, XPubSubTypes.h)
    if re.match(r"(dds|hil_c)/", header):
        return "cyclone"
    if header.startswith("spdlog/"):
        return "spdlog"
    return None


def source_files(root, folder):
    full = os.path.join(root, folder)
    if os.path.isfile(full):
        return [folder]
    out = []
    for dirpath, dirnames, filenames in os.walk(full):
        dirnames[:] = sorted(d for d in dirnames if d not in SKIP_DIRS)
        for f in sorted(filenames):
            if f.endswith((".cpp", ".hpp", ".h", ".cc", ".hh", ".cxx", ".c")):
                out.append(os.path.relpath(os.path.join(dirpath, f), root))
    return out


# ---------------------------------------------------------------------------------------------
# The rules.

def dds_free_targets(targets):
    out = []
    for t in targets.values():
        if t.kind == "unknown":
            continue
        for folder, names in DDS_FREE.items():
            if t.dir != folder:
                continue
            if folder == "common" and t.name in DDS_LIBRARIES_IN_COMMON:
                continue
            if names is None or t.name in names:
                out.append(t)
    return out


class TreeError(Exception):
    """A tree the check cannot read: exit 2, never a pass."""


def check(root):
    """[violation text], and a summary; raises TreeError if the tree is not this project's."""
    v = []
    targets, _ = read_targets(root)
    incdirs = include_dirs(root)
    cores = [t for t in targets.values() if t.dir in PURE_CORE_CMAKE_DIRS and t.kind != "unknown"]
    core_files = [f for d in PURE_CORE_FILE_DIRS for f in source_files(root, d)]
    if not cores or not core_files:
        raise TreeError("found no pure-core library or file under %s: not this project's tree?"
                        % root)
    core_names = {t.name for t in cores}

    # include: the pure cores.
    for f in core_files:
        for line, kind, header in includes_of(os.path.join(root, f)):
            what = classify(header)
            if what:
                v.append("[include] %s:%d: a pure core includes %s%s%s (%s)"
                         % (f, line, kind, header, ">" if kind == "<" else '"', what))
                continue
            if kind == "<" and (header in PURE_STD_HEADERS or header.startswith("Eigen/")):
                continue
            r = resolve(root, incdirs, f, header)
            if r and any(under(r, d) for d in PURE_CORE_FILE_DIRS):
                continue
            v.append("[include] %s:%d: a pure core includes %s%s%s: not the standard library "
                     "(without I/O, clocks, threads), Eigen or a core header"
                     % (f, line, kind, header, ">" if kind == "<" else '"'))

    # include: the DDS-free libraries and the Cyclone plant, through the repository's headers. A
    # source is named with the include that leads to the forbidden header (and where that is).
    def first_bad(f, is_bad, memo, visiting):
        """(file, line, header) of the first forbidden include reached from f, or None."""
        if f in memo:
            return memo[f]
        if f in visiting or not os.path.isfile(os.path.join(root, f)):
            return None
        visiting.add(f)
        found = None
        for line, _, header in includes_of(os.path.join(root, f)):
            if is_bad(header):
                found = (f, line, header)
                break
            r = resolve(root, incdirs, f, header)
            if r:
                found = first_bad(r, is_bad, memo, visiting)
                if found:
                    break
        visiting.discard(f)
        memo[f] = found
        return found

    def check_closure(t, forbidden):
        def is_bad(header):
            what = classify(header)
            if what == "spdlog":
                allowed = SPDLOG_ALLOWED.get(t.name)
                return t.name in NO_SPDLOG or (allowed is not None
                                               and not header.startswith(allowed))
            return what in forbidden

        memo = {}
        for f in [s for s in t.sources if os.path.isfile(os.path.join(root, s))]:
            for line, _, header in includes_of(os.path.join(root, f)):
                r = resolve(root, incdirs, f, header)
                if is_bad(header):
                    v.append("[include] %s:%d: includes <%s> (%s), in %s (%s), which must not "
                             "reach it" % (f, line, header, classify(header), t.name,
                                           t.cmake_file))
                elif r:
                    bad = first_bad(r, is_bad, memo, set())
                    if bad:
                        v.append("[include] %s:%d: includes \"%s\", which reaches <%s> (%s) at "
                                 "%s:%d, in %s (%s), which must not reach it"
                                 % (f, line, header, bad[2], classify(bad[2]), bad[0], bad[1],
                                    t.name, t.cmake_file))

    for t in dds_free_targets(targets):
        check_closure(t, {"fastdds", "cyclone"})
    for t in targets.values():
        if under(t.dir, CYCLONE_DIR) and t.kind != "unknown":
            check_closure(t, {"fastdds"})

    # layer: common/ is the bottom plumbing. Its files include no repository header from outside it
    # (followed by checking every file of common/), its targets link none defined outside it.
    common_files = (source_files(root, COMMON_DIR)
                    if os.path.isdir(os.path.join(root, COMMON_DIR)) else [])
    for f in common_files:
        for line, kind, header in includes_of(os.path.join(root, f)):
            r = resolve(root, incdirs, f, header)
            if r and not under(r, COMMON_DIR):
                v.append("[layer] %s:%d: includes %s%s%s (%s): common/ is the bottom plumbing and "
                         "includes no header from above it"
                         % (f, line, kind, header, ">" if kind == "<" else '"', r))
    for t in sorted(targets.values(), key=lambda t: t.name):
        if t.kind == "unknown" or not under(t.dir, COMMON_DIR):
            continue
        for item, where in t.links:
            owner = targets.get(item)
            if (owner and owner.kind != "unknown"
                    and not any(under(owner.dir, d) for d in COMMON_MAY_LINK_DIRS)):
                v.append("[layer] %s (%s) links %s (defined in %s): common/ is the bottom plumbing "
                         "and links nothing above it" % (t.name, where, item, owner.cmake_file))

    # node: a node never includes, nor builds, another node's files.
    for node, paths in NODES.items():
        others = [(n, p) for n, ps in NODES.items() if n != node for p in ps]
        for f in [f for p in paths for f in source_files(root, p)]:
            for line, kind, header in includes_of(os.path.join(root, f)):
                r = resolve(root, incdirs, f, header)
                for other, p in others:
                    if r and under(r, p) and not any(under(r, own) for own in paths):
                        v.append("[node] %s:%d: the %s includes %s, a file of the %s"
                                 % (f, line, node, r, other))
    for tname, node in NODE_TARGETS.items():
        t = targets.get(tname)
        if not t:
            continue
        for s in t.sources:
            if not any(under(s, p) for p in NODES[node]) and not s.endswith(".hpp"):
                for other, ps in NODES.items():
                    if other != node and any(under(s, p) for p in ps):
                        v.append("[node] %s (%s) builds %s, a file of the %s"
                                 % (tname, t.cmake_file, s, other))

    # link: the allow-list.
    common_libs = {t.name for t in targets.values() if t.kind != "unknown"
                   and (under(t.dir, COMMON_DIR) or under(t.dir, FRAMEWORK_DIR))}
    for t in sorted(targets.values(), key=lambda t: t.name):
        direct = [(item, where) for item, where in t.links]
        if t.name in core_names:
            for item, where in direct:
                if item not in PURE_CORE_LINKS and item not in core_names:
                    v.append("[link] %s (%s) links %s: a pure core links only Eigen and other "
                             "cores" % (t.name, where, item))
        if t.name in NODE_TARGETS:
            allowed = common_libs | NODE_EXTRA_LINKS["*"] | NODE_EXTRA_LINKS.get(t.name, set())
            for item, where in direct:
                if item not in allowed:
                    v.append("[link] %s (%s) links %s: a node links only the plumbing of "
                             "common/ and the node framework%s"
                             % (t.name, where, item,
                                " and its core" if t.name == "hil-clock" else ""))
        for item, where in direct:
            owner = targets.get(item)
            if item == "hil_sim" and not any(under(t.dir, d) for d in MAY_LINK["hil_sim"]):
                v.append("[link] %s (%s) links hil_sim: only hil-sim, the campaign, the "
                         "benchmarks and tests link the in-process runner" % (t.name, where))
            if (owner and owner.kind != "unknown" and under(owner.dir, "launcher")
                    and not any(under(t.dir, d) for d in MAY_LINK["launcher/*"])):
                v.append("[link] %s (%s) links %s: only hil-run, hil-rig-check and tests link "
                         "a launcher library" % (t.name, where, item))

    def forbid_closure(t, forbidden, why, checked=()):
        for item, path in sorted(closure(targets, t.name).items()):
            # Named at the first forbidden hop only (hil_dds, not also the fastrtps behind it),
            # and not again above a library that is itself checked and named.
            if (item in forbidden and not any(p in forbidden for p in path[1:-1])
                    and not any(p in checked for p in path[1:-1])):
                v.append("[link] %s (%s) reaches %s (%s): %s"
                         % (t.name, t.cmake_file, item, " -> ".join(path), why))

    dds_free = {t.name for t in dds_free_targets(targets)}
    cyclone = {t.name for t in targets.values() if under(t.dir, CYCLONE_DIR) and t.kind != "unknown"}
    for t in dds_free_targets(targets):
        forbid_closure(t, FAST_DDS_TARGETS | CYCLONE_TARGETS, "a DDS-free library", dds_free)
    for name in sorted(cyclone):
        forbid_closure(targets[name], CYCLONE_FORBIDDEN,
                       "the Cyclone plant links neither Fast DDS nor the in-process runner",
                       cyclone | dds_free)
    rec = targets.get("hil_recorder")
    if rec:
        bad = {n for n, t in targets.items()
               if t.kind != "unknown" and any(under(t.dir, d) for d in RECORDER_FORBIDDEN_DIRS)}
        forbid_closure(rec, bad, "the recorder links neither a launcher nor a monitor library")
    launcher = targets.get("hil_launcher")
    if launcher:
        forbid_closure(launcher, {"hil_node", "hil_recorder"},
                       "the launcher's library neither links the node runtime nor the recorder "
                       "(hil-run, the recorder's process, does)")

    summary = "%d targets, %d core files, %d DDS-free libraries" % (
        len([t for t in targets.values() if t.kind != "unknown"]), len(core_files),
        len(dds_free_targets(targets)))
    return v, summary


# ---------------------------------------------------------------------------------------------
# The self-test: a clean fake tree, then one violation of each kind.

FAKE_TREE = {
    "cmake/HilWarnings.cmake": "add_library(hil_warnings INTERFACE)\n"
                               "add_library(hil::warnings ALIAS hil_warnings)\n",
    "plant/CMakeLists.txt": "add_library(hil_plant_core src/plant.cpp)\n"
                            "add_library(hil::plant_core ALIAS hil_plant_core)\n"
                            "target_link_libraries(hil_plant_core PUBLIC Eigen3::Eigen"
                            " PRIVATE hil::warnings)\n",
    "plant/include/hil/plant/plant.hpp": "#include <cmath>\n#include <Eigen/Core>\n",
    "plant/src/plant.cpp": '#include "hil/plant/plant.hpp"\n#include <vector>\n',
    "actuator/CMakeLists.txt": "add_library(hil_actuator_core src/chain.cpp)\n"
                               "add_library(hil::actuator_core ALIAS hil_actuator_core)\n",
    "actuator/include/hil/actuator/chain.hpp": "#include <memory>\n",
    "actuator/src/chain.cpp": '#include "hil/actuator/chain.hpp"\n',
    "controller/CMakeLists.txt": "add_library(hil_controller_core src/dsc.cpp)\n"
                                 "add_library(hil::controller_core ALIAS hil_controller_core)\n"
                                 "target_link_libraries(hil_controller_core PUBLIC Eigen3::Eigen)\n",
    "controller/include/hil/controller/dsc.hpp": '#include "hil/plant/plant.hpp"\n',
    "controller/src/dsc.cpp": '#include "hil/controller/dsc.hpp"\n',
    "common/CMakeLists.txt":
        "add_library(hil_process STATIC src/process.cpp)\n"
        "target_include_directories(hil_process PUBLIC include)\n"
        "target_link_libraries(hil_process PUBLIC CLI11::CLI11 spdlog::spdlog)\n"
        "add_library(hil::process ALIAS hil_process)\n"
        "include(${CMAKE_CURRENT_SOURCE_DIR}/dds.cmake)\n",
    "common/dds.cmake":
        "add_library(hil_dds STATIC src/dds/participant.cpp)\n"
        "target_link_libraries(hil_dds PUBLIC hil::idl hil::process fastrtps)\n"
        "add_library(hil::dds ALIAS hil_dds)\n",
    "common/include/hil/common/process.hpp": "#include <spdlog/logger.h>\n",
    "common/src/process.cpp": '#include "hil/common/process.hpp"\n',
    "common/src/dds/participant.cpp": "#include <fastdds/dds/domain/DomainParticipant.hpp>\n",
    "idl/CMakeLists.txt": "add_library(hil_idl STATIC generated.cpp)\n"
                          "target_link_libraries(hil_idl PUBLIC fastrtps)\n"
                          "add_library(hil::idl ALIAS hil_idl)\n",
    "scenario/CMakeLists.txt": "add_library(hil_scenario STATIC src/scenario_load.cpp)\n"
                               "target_include_directories(hil_scenario PUBLIC include)\n"
                               "target_link_libraries(hil_scenario PUBLIC hil::plant_core"
                               " hil::actuator_core hil::controller_core)\n"
                               "add_library(hil::scenario ALIAS hil_scenario)\n",
    "scenario/include/hil/scenario/scenario.hpp": '#include "hil/plant/plant.hpp"\n'
                                                  '#include "hil/actuator/chain.hpp"\n',
    "scenario/src/scenario_load.cpp": '#include "hil/scenario/scenario.hpp"\n',
    "participants/framework/CMakeLists.txt":
        "add_library(hil_node STATIC src/node.cpp)\n"
        "target_link_libraries(hil_node PUBLIC hil::dds hil::scenario)\n"
        "add_library(hil::node ALIAS hil_node)\n"
        "add_library(hil_node_options INTERFACE)\n"
        "target_link_libraries(hil_node_options INTERFACE hil::dds)\n"
        "add_library(hil::node_options ALIAS hil_node_options)\n",
    "participants/framework/include/hil/framework/node.hpp":
        '#include "hil/ClockTick.h"\n#include <fastdds/dds/topic/Topic.hpp>\n'
        '#include "hil/scenario/scenario.hpp"\n',
    "participants/framework/src/node.cpp": '#include "hil/framework/node.hpp"\n',
    "clock/CMakeLists.txt": "add_library(hil_clock_core STATIC src/clock_core.cpp)\n"
                            "target_link_libraries(hil_clock_core PUBLIC hil::process)\n"
                            "add_library(hil::clock_core ALIAS hil_clock_core)\n",
    "clock/src/clock_core.cpp": '#include "hil/common/process.hpp"\n#include <spdlog/fmt/fmt.h>\n',
    "participants/clock/CMakeLists.txt":
        "add_executable(hil-clock clock_main.cpp)\n"
        "target_link_libraries(hil-clock PRIVATE hil::clock_core hil::node)\n",
    "participants/clock/clock_main.cpp": '#include "hil/framework/node.hpp"\n',
    "participants/plant/CMakeLists.txt": "add_executable(hil-plant plant_node.cpp)\n"
                                         "target_link_libraries(hil-plant PRIVATE hil::node)\n",
    "participants/plant/plant_node.cpp": '#include "hil/framework/node.hpp"\n',
    "participants/plant/plant_helpers.hpp": "#include <cmath>\n",
    "participants/actuator/CMakeLists.txt":
        "add_executable(hil-actuator actuator_node.cpp)\n"
        "target_link_libraries(hil-actuator PRIVATE hil::node)\n",
    "participants/actuator/actuator_node.cpp": '#include "hil/framework/node.hpp"\n',
    "participants/controller/CMakeLists.txt":
        "add_executable(hil-controller controller_node.cpp)\n"
        "target_link_libraries(hil-controller PRIVATE hil::node)\n",
    "participants/controller/controller_node.cpp": '#include "hil/framework/node.hpp"\n',
    "participants/plant-cyclone/CMakeLists.txt":
        "add_library(hil_cyclone STATIC src/support.cpp)\n"
        "target_link_libraries(hil_cyclone PUBLIC CycloneDDS::ddsc hil::plant_core hil::process)\n"
        "add_library(hil::cyclone ALIAS hil_cyclone)\n",
    "participants/plant-cyclone/src/support.cpp": "#include <dds/dds.h>\n",
    "sim/CMakeLists.txt": "add_library(hil_sim STATIC src/runner.cpp)\n"
                          "target_link_libraries(hil_sim PUBLIC hil::plant_core)\n"
                          "add_library(hil::sim ALIAS hil_sim)\n",
    "sim/src/runner.cpp": '#include "hil/plant/plant.hpp"\n',
    "campaign/CMakeLists.txt": "add_library(hil_campaign_core STATIC src/campaign.cpp)\n"
                               "target_link_libraries(hil_campaign_core PUBLIC hil::sim)\n",
    "campaign/src/campaign.cpp": "#include <fstream>\n",
    "recorder/CMakeLists.txt": "add_library(hil_record STATIC src/run_record.cpp)\n"
                               "target_include_directories(hil_record PUBLIC include)\n"
                               "target_link_libraries(hil_record PUBLIC hil::scenario)\n"
                               "add_library(hil::record ALIAS hil_record)\n"
                               "add_library(hil_recorder STATIC src/recorder.cpp)\n"
                               "target_link_libraries(hil_recorder PUBLIC hil::node hil::record)\n"
                               "add_library(hil::recorder ALIAS hil_recorder)\n",
    "recorder/include/hil/recorder/run_record.hpp": '#include "hil/scenario/scenario.hpp"\n',
    "recorder/src/run_record.cpp": '#include "hil/recorder/run_record.hpp"\n',
    "recorder/src/recorder.cpp": '#include "hil/framework/node.hpp"\n'
                                 '#include "hil/recorder/run_record.hpp"\n',
    "launcher/CMakeLists.txt": "add_library(hil_launcher STATIC src/supervisor.cpp)\n"
                               "target_link_libraries(hil_launcher PUBLIC hil::node_options)\n"
                               "add_library(hil::launcher ALIAS hil_launcher)\n"
                               "add_executable(hil-run src/main.cpp)\n"
                               "target_link_libraries(hil-run PRIVATE hil::launcher hil::recorder)\n",
    "monitor/CMakeLists.txt": "add_executable(hil-monitor src/main.cpp)\n"
                              "# a comment that names hil::launcher is not a link\n"
                              "target_link_libraries(hil-monitor PRIVATE hil::recorder)\n",
}

# (what, file, text to append to it, strings the failure must name)
VIOLATIONS = [
    ("a core includes spdlog", "plant/src/plant.cpp", "#include <spdlog/spdlog.h>\n",
     ["plant/src/plant.cpp:3", "spdlog"]),
    ("a core header includes Fast DDS", "controller/include/hil/controller/dsc.hpp",
     "#include <fastdds/dds/topic/Topic.hpp>\n",
     ["controller/include/hil/controller/dsc.hpp:2", "fastdds"]),
    ("a core includes a generated type", "actuator/src/chain.cpp",
     '#include "hil/ActuatorCommandPubSubTypes.h"\n', ["actuator/src/chain.cpp:2"]),
    ("a core does file I/O", "actuator/src/chain.cpp", "#include <fstream>\n",
     ["actuator/src/chain.cpp:2", "<fstream>"]),
    ("a core includes the plumbing", "plant/src/plant.cpp", '#include "hil/common/process.hpp"\n',
     ["plant/src/plant.cpp:3", "hil/common/process.hpp"]),
    ("the clock core reaches DDS through a header", "clock/src/clock_core.cpp",
     '#include "hil/framework/node.hpp"\n', ["hil_clock_core", "hil/ClockTick.h"]),
    ("the clock core sets up logging sinks", "clock/src/clock_core.cpp",
     "#include <spdlog/sinks/basic_file_sink.h>\n", ["hil_clock_core", "basic_file_sink"]),
    ("the Cyclone plant includes Fast DDS", "participants/plant-cyclone/src/support.cpp",
     "#include <fastdds/dds/topic/Topic.hpp>\n",
     ["participants/plant-cyclone/src/support.cpp:2", "hil_cyclone"]),
    ("common includes a core header", "common/src/process.cpp", '#include "hil/plant/plant.hpp"\n',
     ["[layer] common/src/process.cpp:2", "plant/include/hil/plant/plant.hpp"]),
    ("common includes the scenario", "common/include/hil/common/process.hpp",
     '#include "hil/scenario/scenario.hpp"\n',
     ["[layer] common/include/hil/common/process.hpp:2",
      "scenario/include/hil/scenario/scenario.hpp"]),
    ("common includes the run record", "common/src/dds/participant.cpp",
     '#include "hil/recorder/run_record.hpp"\n',
     ["[layer] common/src/dds/participant.cpp:2", "recorder/include/hil/recorder/run_record.hpp"]),
    ("common includes the node framework", "common/src/process.cpp",
     '#include "hil/framework/node.hpp"\n',
     ["[layer] common/src/process.cpp:2", "participants/framework/include/hil/framework/node.hpp"]),
    ("common links the scenario", "common/CMakeLists.txt",
     "target_link_libraries(hil_process PUBLIC hil::scenario)\n",
     ["[layer] hil_process", "hil_scenario", "scenario/CMakeLists.txt"]),
    ("the scenario reaches DDS through a link", "scenario/CMakeLists.txt",
     "target_link_libraries(hil_scenario PRIVATE hil::node)\n", ["hil_scenario", "hil_node"]),
    ("the run record reaches DDS through a header", "recorder/src/run_record.cpp",
     '#include "hil/framework/node.hpp"\n', ["recorder/src/run_record.cpp:2", "hil_record"]),
    ("a node links the scenario", "participants/plant/CMakeLists.txt",
     "target_link_libraries(hil-plant PRIVATE hil::scenario)\n", ["hil-plant", "hil_scenario"]),
    ("a node includes another node", "participants/actuator/actuator_node.cpp",
     '#include "../plant/plant_helpers.hpp"\n',
     ["participants/actuator/actuator_node.cpp:2", "participants/plant/plant_helpers.hpp"]),
    ("a node builds another node's file", "participants/controller/CMakeLists.txt",
     "target_sources(hil-controller PRIVATE ../actuator/actuator_node.cpp)\n",
     ["hil-controller", "participants/actuator/actuator_node.cpp"]),
    ("a core links spdlog", "plant/CMakeLists.txt",
     "target_link_libraries(hil_plant_core PRIVATE spdlog::spdlog)\n",
     ["hil_plant_core", "spdlog::spdlog"]),
    ("a core links the plumbing", "controller/CMakeLists.txt",
     "target_link_libraries(hil_controller_core PRIVATE hil::process)\n",
     ["hil_controller_core", "hil_process"]),
    ("hil_process links Fast DDS", "common/CMakeLists.txt",
     "target_link_libraries(hil_process PRIVATE fastrtps)\n", ["hil_process", "fastrtps"]),
    ("the Cyclone plant links hil::dds", "participants/plant-cyclone/CMakeLists.txt",
     "target_link_libraries(hil_cyclone PRIVATE hil::dds)\n", ["hil_cyclone", "hil_dds"]),
    ("the Cyclone plant links the in-process runner", "participants/plant-cyclone/CMakeLists.txt",
     "target_link_libraries(hil_cyclone PRIVATE hil::sim)\n", ["hil_cyclone", "hil_sim"]),
    ("the in-process runner links DDS", "sim/CMakeLists.txt",
     "target_link_libraries(hil_sim PRIVATE hil::node)\n", ["hil_sim", "hil_node"]),
    ("the campaign core reaches DDS through a link", "campaign/CMakeLists.txt",
     "target_link_libraries(hil_campaign_core PRIVATE hil::recorder)\n",
     ["hil_campaign_core", "hil_recorder -> hil_node"]),
    ("a node links the in-process runner", "participants/plant/CMakeLists.txt",
     "target_link_libraries(hil-plant PRIVATE hil::sim)\n", ["hil-plant", "hil_sim"]),
    ("hil-monitor links the launcher", "monitor/CMakeLists.txt",
     "target_link_libraries(hil-monitor PRIVATE hil::launcher)\n", ["hil-monitor", "hil_launcher"]),
    ("the launcher's library links the node runtime", "launcher/CMakeLists.txt",
     "target_link_libraries(hil_launcher PRIVATE hil::node)\n", ["hil_launcher", "hil_node"]),
    ("the recorder links the launcher", "recorder/CMakeLists.txt",
     "target_link_libraries(hil_recorder PRIVATE hil::launcher)\n",
     ["hil_recorder", "hil_launcher"]),
]


def write_tree(root, extra=None):
    for rel, text in FAKE_TREE.items():
        path = os.path.join(root, rel)
        os.makedirs(os.path.dirname(path), exist_ok=True)
        with open(path, "w", encoding="utf-8") as fh:
            fh.write(text + (extra[1] if extra and extra[0] == rel else ""))


def self_test():
    failures = 0
    tmp = tempfile.mkdtemp(prefix="check-deps-")
    try:
        clean = os.path.join(tmp, "clean")
        write_tree(clean)
        found, _ = check(clean)
        if found:
            failures += 1
            print("FAIL clean tree: expected no violation, got:\n  " + "\n  ".join(found))
        else:
            print("ok   clean tree passes")
        for i, (what, rel, text, expect) in enumerate(VIOLATIONS):
            root = os.path.join(tmp, "case%02d" % i)
            write_tree(root, (rel, text))
            found, _ = check(root)
            # A line naming every culprit the case expects.
            hits = [line for line in found if all(s in line for s in expect)]
            if not hits:
                failures += 1
                print("FAIL %s: expected a violation naming %s, got:\n  %s"
                      % (what, expect, "\n  ".join(found) or "(none)"))
            else:
                print("ok   %s: %s" % (what, hits[0]))
        empty = os.path.join(tmp, "empty")
        os.makedirs(empty)
        if main(["check-deps.py", empty]) != 2:
            failures += 1
            print("FAIL an empty tree: expected exit 2")
        else:
            print("ok   an empty tree is refused (exit 2), not passed")
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    print("check-deps self-test: %s (%d cases)" % ("FAIL" if failures else "OK",
                                                  len(VIOLATIONS) + 2))
    return 1 if failures else 0


def main(argv):
    if argv[1:] == ["--self-test"]:
        return self_test()
    if len(argv) > 2 or (len(argv) == 2 and argv[1].startswith("-")):
        print(__doc__, file=sys.stderr)
        return 2
    root = argv[1] if len(argv) == 2 else os.path.join(os.path.dirname(os.path.abspath(__file__)),
                                                       "..")
    if not os.path.isdir(root):
        print("check-deps: %s is not a folder" % root, file=sys.stderr)
        return 2
    try:
        found, summary = check(os.path.normpath(root))
    except TreeError as e:
        print("check-deps: " + str(e), file=sys.stderr)
        return 2
    for line in found:
        print("check-deps: FAIL " + line)
    print("check-deps: %s (%s)" % ("FAIL, %d violations" % len(found) if found else "OK", summary))
    return 1 if found else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
