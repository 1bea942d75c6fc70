"""The import graph of hcdamp: layers in one direction and no import circle anywhere.

(a) The import-linter contracts of ``pyproject.toml`` (``[tool.importlinter]``): ``validation``
above ``ema | expansion | dem`` above ``data``, and ``ema``, ``expansion``, ``dem`` independent.
(b) No cycle between any two modules of hcdamp, found on the module graph grimp builds
(every ``import`` statement counts, those inside functions too: a lazy import is still a
dependency, it only hides the circle until run time).
"""

from pathlib import Path
import subprocess
import sys

import grimp  # the test extra installs import-linter, which brings grimp: missing, the test fails
import pytest

ROOT = Path(__file__).resolve().parents[1]


def module_cycles(graph):
    """Strongly connected components of more than one module (or a module importing itself).

    Tarjan's algorithm, iterative (no networkx dependency for one graph walk).

    Returns
    -------
    list of list of str
        Each component's modules, sorted; components sorted by their first module.
    """
    nodes = sorted(graph.modules)
    succ = {m: sorted(graph.find_modules_directly_imported_by(m)) for m in nodes}
    index, low, on_stack, stack, out = {}, {}, set(), [], []
    counter = 0
    for root in nodes:
        if root in index:
            continue
        work = [(root, iter(succ[root]))]
        index[root] = low[root] = counter
        counter += 1
        stack.append(root)
        on_stack.add(root)
        while work:
            v, it = work[-1]
            for w in it:
                if w not in index:
                    index[w] = low[w] = counter
                    counter += 1
                    stack.append(w)
                    on_stack.add(w)
                    work.append((w, iter(succ[w])))
                    break
                if w in on_stack:
                    low[v] = min(low[v], index[w])
            else:
                work.pop()
                if work:
                    low[work[-1][0]] = min(low[work[-1][0]], low[v])
                if low[v] == index[v]:
                    comp = []
                    while True:
                        w = stack.pop()
                        on_stack.discard(w)
                        comp.append(w)
                        if w == v:
                            break
                    if len(comp) > 1 or v in succ[v]:
                        out.append(sorted(comp))
    return sorted(out)


def _one_circle(graph, component):
    """One closed import chain through `component`, as ``a -> b -> ... -> a``."""
    first = component[0]
    best = None
    for nxt in sorted(graph.find_modules_directly_imported_by(first)):
        if nxt not in component:
            continue
        back = graph.find_shortest_chain(importer=nxt, imported=first)
        if back and (best is None or len(back) < len(best)):
            best = (first,) + tuple(back)
    return " -> ".join(best or component)


#: Circles tolerated for now, each with the change that removes it (empty: none is).  Each entry
#: must still be a circle (the test fails when it is gone, so the entry is removed with it) and
#: no other circle is tolerated.
KNOWN_CIRCLES = []


@pytest.fixture(scope="module")
def graph():
    return grimp.build_graph("hcdamp", cache_dir=None)


def test_cycle_finder_finds_a_known_circle():
    """The finder on a hand-made graph: a -> b -> c -> a and d -> d are circles, e -> a is not."""
    g = grimp.ImportGraph()
    for m in "abcde":
        g.add_module(m)
    for a, b in (("a", "b"), ("b", "c"), ("c", "a"), ("d", "d"), ("e", "a")):
        g.add_import(importer=a, imported=b)
    assert module_cycles(g) == [["a", "b", "c"], ["d"]]


def test_no_import_circle(graph):
    cycles = [c for c in module_cycles(graph) if c not in KNOWN_CIRCLES]
    assert not cycles, "import circles in hcdamp:\n" + "\n".join(_one_circle(graph, c) for c in cycles)


def test_known_circles_are_still_there(graph):
    """An entry of :data:`KNOWN_CIRCLES` whose circle is gone must be removed from the list."""
    gone = [c for c in KNOWN_CIRCLES if c not in module_cycles(graph)]
    assert not gone, f"no longer circles, remove from KNOWN_CIRCLES: {gone}"


def _lint_imports(config):
    """Run ``lint-imports`` on the config file `config`; return (exit status, output)."""
    code = ("import sys; from importlinter.cli import lint_imports; "
            f"sys.exit(lint_imports(config_filename={str(config)!r}, no_cache=True, no_logo=True))")
    run = subprocess.run([sys.executable, "-c", code], cwd=ROOT, capture_output=True, text=True, timeout=300)
    return run.returncode, run.stdout + run.stderr


def test_import_linter_contracts():
    """The ``[tool.importlinter]`` contracts of ``pyproject.toml`` (layers, independence) are kept."""
    status, text = _lint_imports(ROOT / "pyproject.toml")
    assert "kept, 0 broken" in text, text
    assert status == 0, text


def test_import_linter_catches_a_broken_layer(tmp_path):
    """The linter does check: the layers upside down (data above validation) are reported broken."""
    config = tmp_path / ".importlinter"
    config.write_text("[importlinter]\nroot_package = hcdamp\n\n[importlinter:contract:upside-down]\n"
                      "name = upside down\ntype = layers\nlayers =\n    hcdamp.data\n    hcdamp.validation\n")
    status, text = _lint_imports(config)
    assert status != 0 and "BROKEN" in text, text
