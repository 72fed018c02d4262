"""Every command the README and the documentation pages (``docs/``) show does what they say, from a
directory outside the repository (``examples`` importable, as from the repository root):

* ``deeprl.train``: composed and validated as its run would be, with ``--cfg job`` (which prints the
  config and trains nothing; a sweep's every value is validated, and its first run's config shown);
  a command a page shows refused (``$ command`` then its ``deeprl: error:`` line) prints that line;
* ``deeprl.evaluate`` runs, on a run made at the pages' example path; ``deeprl.tune`` checks its
  keys and its search space; ``deeprl.bench`` parses its arguments; ``deeprl.compare`` reaches its
  directories (a missing one is its own one-line refusal, not a usage error);
* ``python benchmarks/<script>.py`` answers ``--help``, ``bash benchmarks/<script>.sh`` parses; every
  extra a ``pip install`` names exists;
* every other shell command the README shows, in its blocks and its prose: each program answers
  ``--help`` with the arguments as written (a tool the project does not install fails here), each
  ``pip install`` names the torch that .ci/run installs and extras that exist.

Commands with placeholders (``<dir>``, ``...``) are not commands as written and are left out; the
examples' scripts are run by tests/test_examples_learn.py, ``deeprl.references`` (minutes of random
play) and the benchmarks themselves by hand. The pages type no benchmark figure: those come from
``benchmarks/results/`` through includes, which the strict docs build (``.ci/run``) resolves."""

import importlib.util
import re
import shlex
import subprocess
import sys
from importlib.metadata import metadata
from pathlib import Path

import pytest
from conftest import REPO, needs, run_cli

PAGES = {path.relative_to(REPO).as_posix(): path.read_text()
         for path in [REPO / "README.md", *sorted((REPO / "docs").rglob("*.md"))] if "_build" not in path.parts}
RUN_DIR = "runs/dqn-cartpole/2026-12-13_09-00-00-s0"  # the pages' example run directory
TINY_RUN = ["total_frames=256", "env.num_envs=2", "algo.frames_per_batch=64", "algo.warmup_frames=64",
            "algo.batch_size=16", "algo.updates_per_batch=1", "eval.episodes=2", "eval.video=false", "progress=off"]
# Commands that need what another test sets up: that test runs them
RUN_ELSEWHERE = {"python -m deeprl.train algo=myq": "tests/test_plugins.py (the example package installed)"}
# Refusals a page describes in prose: the command, the start of its one line
REFUSED_IN_PROSE = {
    "python -m deeprl.train -m hydra/sweeper=optuna": "deeprl: error: hydra/sweeper: Hydra's Optuna sweeper pins optuna<3",
}


def code_blocks(text: str) -> list[list[str]]:
    """The lines of each plain fenced block (no language, or a shell's), fences matched in pairs: a
    MyST directive's fence (```{include} ...) closes as any other."""
    blocks, current, info = [], None, ""
    for line in text.splitlines():
        fence = line.strip().startswith("```")
        if fence and current is None:
            current, info = [], line.strip()[3:].strip()
        elif fence:
            if info in ("", "bash", "console", "shell"):
                blocks.append([each.strip() for each in current])
            current = None
        elif current is not None:
            current.append(line)
    return blocks


def _commands(prefix: str) -> dict[str, str | None]:
    """Each command starting with ``prefix`` the pages show, with the error line shown after it (None: it runs)."""
    found: dict[str, str | None] = {}
    for text in PAGES.values():
        for lines in code_blocks(text):
            for i, line in enumerate(lines):
                command = re.split(r"\s{2,}#", line.removeprefix("$ "))[0].strip()
                if command.startswith(prefix):
                    after = lines[i + 1] if i + 1 < len(lines) else ""
                    found.setdefault(command, after if line.startswith("$ ") and after.startswith("deeprl: error:") else None)
        for span in re.findall(rf"`({re.escape(prefix)}[^`]*)`", text):
            span = " ".join(span.split())  # a span the prose wraps over two lines
            found.setdefault(span, REFUSED_IN_PROSE.get(span))
    return {c: e for c, e in found.items() if not re.search(r"<|\.\.\.|…|\|", c) and c not in RUN_ELSEWHERE}


COMMANDS = _commands("python -m deeprl.")


def readme_commands() -> list[str]:
    """Every shell command the README shows: each line of its shell blocks and each inline span that
    starts with a program's name, split at ``&&``, its comment and its ``$ `` prompt cut."""
    readme = PAGES["README.md"]
    lines = [line for block in code_blocks(readme) for line in block if not line.startswith("deeprl: error:")]
    lines += [span for span in re.findall(r"`([^`\n]+)`", readme) if re.fullmatch(r"[a-z][\w.-]* .+", span)]
    commands = [part.strip() for line in lines for part in re.split(r"\s{2,}#", line.removeprefix("$ "))[0].split("&&")]
    return list(dict.fromkeys(c for c in commands if c))


CI_TORCH = re.search(r"pip install torch==([\d.]+)", (REPO / ".ci" / "run").read_text())[1]
PROGRAM_EXTRA = {"sphinx-build": "docs"}  # a program an extra installs: its command skips without it


def _pip_install_is_the_projects(args: list[str]) -> None:
    """``pip install`` of the torch .ci/run installs (from PyPI or PyTorch's CPU index), or of deeprl with extras that exist."""
    assert args[0] == "install", args
    extras = set(metadata("deeprl").get_all("Provides-Extra"))
    if args[1].startswith("torch=="):
        assert args[1] == f"torch=={CI_TORCH}" and args[2:] in ([], ["--index-url", "https://download.pytorch.org/whl/cpu"]), args
        return
    assert args[1] == "-e" and len(args) == 3, args
    target = re.fullmatch(r"\.(?:\[([a-z,-]+)\])?", args[2])
    assert target and set((target[1] or "").split(",")) - {""} <= extras, args


def _check_readme_command(command: str) -> None:
    words = shlex.split(command)
    program, args = words[0], words[1:]
    if program == ".":  # the venv's activate script, which `python3 -m venv .venv` (the same line) made
        assert args == [".venv/bin/activate"], command
        return
    if program == "pip":
        return _pip_install_is_the_projects(args)
    if program in ("python", "python3") and args[1].startswith("deeprl."):
        # its own arguments are checked with the deeprl commands above; here, that the module exists
        assert importlib.util.find_spec(args[1]) is not None, command
        return
    args = [arg for arg in args if arg not in ("RUN",)]  # a placeholder: --help answers before it is read
    executable = Path(sys.executable).parent / program if program not in ("python", "python3") else Path(sys.executable)
    assert executable.exists(), f"{program}: not installed beside {sys.executable} ({command})"
    proc = subprocess.run([str(executable), *args, "--help"], cwd=REPO, capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, (command, proc.stderr[-2000:])


def test_the_readme_shows_the_commands_this_test_checks():
    commands = readme_commands()
    assert {"pip install -e .", "tensorboard --logdir runs", "pytest", "sphinx-build docs docs/_build"} <= set(commands)
    assert f"pip install torch=={CI_TORCH} --index-url https://download.pytorch.org/whl/cpu" in commands  # the CPU build anywhere


@pytest.mark.parametrize("command", [pytest.param(c, marks=needs(*[PROGRAM_EXTRA[w] for w in c.split()[:1] if w in PROGRAM_EXTRA]))
                                     for c in readme_commands()])
def test_a_shell_command_the_readme_shows_works_as_written(command):
    _check_readme_command(command)


# What a command needs installed beyond the core, by the override that asks for it
EXTRA_OF_OVERRIDE = {"env=atari": "atari", "env.backend=envpool": "envpool", "env=mujoco": "mujoco", "collector.backend=ray": "ray",
                     "logger=wandb": "wandb", "logger=mlflow": "mlflow", "hydra/launcher=joblib": "joblib",
                     "hydra/launcher=ray": "ray-launcher", "hydra/launcher=submitit_slurm": "submitit",
                     "env.imports=minigrid": "minigrid", "env.id=MiniGrid-DoorKey-5x5-v0": "minigrid",
                     "env.id=LunarLander-v3": "box2d", "env.id=LunarLanderContinuous-v3": "box2d"}


def _by_module(module: str) -> list:
    """The commands of ``deeprl.<module>``, each skipping, naming the extra, where one it needs is missing."""
    return [pytest.param(c, marks=needs(*{EXTRA_OF_OVERRIDE[a] for a in c.split() if a in EXTRA_OF_OVERRIDE}))
            for c in COMMANDS if c.split()[2] == f"deeprl.{module}"]


@pytest.fixture(scope="module")
def workdir(tmp_path_factory):
    """A directory outside the repository holding the run the pages' resume and evaluate commands name."""
    work = tmp_path_factory.mktemp("docs")
    proc = run_cli("deeprl.train", *TINY_RUN, f"hydra.run.dir={RUN_DIR}", cwd=work)
    assert proc.returncode == 0, proc.stderr
    return work


def test_the_pages_show_the_commands_this_test_checks():
    assert len(_by_module("train")) >= 40 and _by_module("evaluate") and _by_module("tune") and _by_module("bench")
    refused = [c for c, e in COMMANDS.items() if e]
    assert "python -m deeprl.train algo.lr=-1" in refused and len(refused) >= 5


def test_the_readme_fits_on_a_few_screens_and_shows_the_comparison():
    readme = PAGES["README.md"]
    assert len(readme.splitlines()) <= 200
    assert "](benchmarks/results/compare-cartpole-2026-12-15/curves.png)" in readme
    for link in re.findall(r"\]\((docs/[^)#]+)", readme):  # each link into the docs names a page that exists
        assert (REPO / link).is_file(), link


def test_every_extra_a_page_installs_exists():
    extras = set(metadata("deeprl").get_all("Provides-Extra"))
    named = {extra for text in PAGES.values() for group in re.findall(r'pip install -e "\.\[([a-z,-]+)\]"', text)
             for extra in group.split(",")}
    assert named and named - extras == set()


def test_no_page_types_a_dated_figure():
    """Benchmark figures are dated where they were measured, in benchmarks/results/; a page includes
    those files. A date on a page outside a results path or the example run directory is a figure
    typed by hand (or history, which belongs in the results files too)."""
    paths = r"benchmarks/results/[\w./*-]+|`[\w*.-]*\d{4}-\d\d-\d\d[\w*.,{}/-]*`|\d{4}-\d\d-\d\d_\d\d-\d\d-\d\d"
    dated = [(page, line) for page, text in PAGES.items() for line in text.splitlines()
             if re.search(r"\b20\d\d-\d\d-\d\d\b", re.sub(paths, "", line))]
    assert dated == []


@pytest.mark.slow
@pytest.mark.parametrize("command", _by_module("train"))
def test_a_train_command_composes_or_is_refused_as_the_page_says(command, workdir):
    import torch

    args = shlex.split(command)[3:]
    refusal = COMMANDS[command]
    if "device=cuda" in args and not torch.cuda.is_available():
        refusal = "deeprl: error: device: expected cpu or auto on this machine"
    proc = run_cli("deeprl.train", *args, *([] if refusal else ["--cfg", "job"]), cwd=workdir)
    if refusal:
        assert proc.returncode == 2 and proc.stderr.count("\n") == 1, proc.stderr
        assert proc.stderr.startswith(refusal.removesuffix("...").rstrip()), proc.stderr
    else:
        assert proc.returncode == 0, proc.stderr
        assert "algo:" in proc.stdout and "env:" in proc.stdout  # the composed config


@pytest.mark.slow
@pytest.mark.parametrize("command", _by_module("evaluate"))
def test_an_evaluate_command_runs(command, workdir):
    proc = run_cli("deeprl.evaluate", *shlex.split(command)[3:], cwd=workdir)
    assert proc.returncode == 0, proc.stderr


@pytest.mark.parametrize("command", _by_module("tune"))
def test_a_tune_command_s_keys_and_space_check(command):
    from deeprl.train import resolve_config
    from deeprl.tune import SWEEP_DIR, check_space, load_space, split_arguments

    settings, overrides = split_arguments(shlex.split(command)[3:])
    cfg = resolve_config(overrides)
    path = SWEEP_DIR / f"{cfg.algo.name}-{cfg.env.name}.yaml"
    check_space(load_space(path), overrides, path)
    assert settings["trials"] >= 1


@pytest.mark.parametrize("command", _by_module("bench"))
def test_a_bench_command_parses(command):
    from deeprl.bench import parse_arguments

    argv = shlex.split(command)[3:]
    args = parse_arguments(argv)  # argparse exits 2 on an argument it does not take
    given: dict[str, list[str]] = {}  # each flag the command names -> the words after it
    for word in argv:
        if word == "--":
            break
        if word.startswith("--"):
            given[word] = []
        elif given:
            given[list(given)[-1]].append(word)
    if not given:  # the bare command: what its line on the page says it runs (throughput, and CartPole's solves)
        assert args.sections == ["throughput", "solve"] and args.task == "cartpole", command
    assert args.overrides == argv[argv.index("--") + 1:] if "--" in argv else not args.overrides
    for flag, words in given.items():  # each one reached the namespace with the command's values
        value = getattr(args, flag[2:].replace("-", "_"))
        assert value is True if not words else [str(v) for v in (value if isinstance(value, list) else [value])] == words, flag


@pytest.mark.slow
@pytest.mark.parametrize("command", _by_module("compare"))
def test_a_compare_command_reaches_its_directories(command, tmp_path):
    proc = run_cli("deeprl.compare", *shlex.split(command)[3:], cwd=tmp_path)
    assert proc.returncode == 2 and proc.stderr.count("\n") == 1, proc.stderr  # nothing to compare here: one line
    assert proc.stderr.startswith(("deeprl.compare: error: directories: ", "deeprl.compare: error: --latest: ")), proc.stderr


@pytest.mark.slow
@pytest.mark.parametrize("script", sorted({c.split()[1] for c in _commands("python benchmarks/")}))
def test_a_benchmark_script_a_page_shows_answers_help(script):
    proc = subprocess.run([sys.executable, script, "--help"], cwd=REPO, capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0 and "usage:" in proc.stdout, proc.stderr


@pytest.mark.parametrize("script", sorted({c.split()[1] for c in _commands("bash benchmarks/")}))
def test_a_benchmark_shell_script_a_page_shows_parses(script):
    """``bash -n``: it parses (it runs where a GPU is lent: benchmarks/gpu.sh)."""
    proc = subprocess.run(["bash", "-n", script], cwd=REPO, capture_output=True, text=True, timeout=60)
    assert proc.returncode == 0, proc.stderr


def test_the_config_group_table_names_every_env_and_algorithm():
    from deeprl.algos import algorithms
    from deeprl.config.envs import COURSE_ENVS, ENV_KEYS

    training = PAGES["docs/training.md"]
    table = training[training.index("| group | options | module |"):]
    table = table[:table.index("\n\n")]
    envs = table[table.index("| `env` |"):table.index("| `network` |")]
    assert [name for name in [*ENV_KEYS, *COURSE_ENVS] if f"`{name}`" not in envs] == []
    algos = table[table.index("| `algo` |"):table.index("| `env` |")]
    assert [name for name in algorithms() if f"`{name}`" not in algos] == []


def test_each_algorithm_has_its_page_with_its_keys_and_its_module():
    from deeprl.algos import algorithms

    index = PAGES["docs/algorithms/index.md"]
    for name, cls in algorithms().items():
        page = re.search(rf"`{name}`[^\n]*\]\(([\w-]+\.md)\)", index)
        assert page, f"{name} has no row on docs/algorithms/index.md"
        text = PAGES[f"docs/algorithms/{page[1]}"]
        assert f"<!-- keys {cls.Config.__module__}:{cls.Config.__name__} algo -->" in text, (name, page[1])
        assert f"```{{automodule}} {cls.__module__}" in text, (name, page[1])  # its API reference, generated from the module



def _drawn_tree(page: str) -> dict[str, set[str]]:
    """The ``deeprl/`` tree a page draws: each directory drawn with its entries (``name/`` a package,
    ``<...>`` standing for several modules)."""
    block = re.search(r"```text\n(deeprl/\n.*?)```", PAGES[page], re.S)[1]
    drawn: dict[str, set[str]] = {"deeprl": set()}
    parents = ["deeprl"]
    for line in block.splitlines()[1:]:
        entry = re.match(r"^((?:│   |    )*)[├└]── (\S+)", line)
        depth = len(entry[1]) // 4
        parents[depth + 1:] = []
        name = entry[2]
        drawn[parents[depth]].add(name)
        if name.endswith("/"):
            path = f"{parents[depth]}/{name.rstrip('/')}"
            drawn.setdefault(path, set())
            parents.append(path)
    return drawn


def test_the_extending_page_draws_the_package_as_it_is():
    """Every module and package of deeprl/ at the top, and in each directory the page opens, every
    module (``__init__`` and ``__main__`` aside): a file added, moved or removed fails here."""
    for directory, drawn in _drawn_tree("docs/extending.md").items():
        path = REPO / directory
        actual = {p.name + ("/" if p.is_dir() else "") for p in path.iterdir()
                  if (p.suffix == ".py" and p.stem not in ("__init__", "__main__")) or (p / "__init__.py").is_file()}
        if directory == "deeprl" or drawn:
            stands_for = {name for name in drawn if name.startswith("<")}
            named = drawn - stands_for
            assert named <= actual, (directory, sorted(named - actual))
            assert stands_for or named == actual, (directory, sorted(actual - named))

def _course_rows() -> list[list[str]]:
    """The cells of each row of docs/course.md's table of worked examples."""
    text = PAGES["docs/course.md"]
    table = text[text.index("| deck | example |"):]
    table = table[:table.index("\n\n")]
    return [[cell.strip() for cell in row.strip("|").split(" | ")] for row in table.splitlines()[2:]]


def _test_functions(module: str) -> tuple[dict[str, str], dict[str, str]]:
    """A test module's functions and its top-level assignments, each name to its source."""
    import ast

    source = (REPO / module).read_text()
    functions, constants = {}, {}
    for node in ast.parse(source).body:
        if isinstance(node, ast.FunctionDef):
            functions[node.name] = ast.get_source_segment(source, node)
        elif isinstance(node, ast.Assign):
            constants.update({t.id: ast.get_source_segment(source, node) for t in node.targets if isinstance(t, ast.Name)})
    return functions, constants


@pytest.mark.parametrize("row", _course_rows(), ids=lambda row: row[1][:60])
def test_each_worked_example_s_numbers_are_in_the_test_the_course_page_names(row):
    """Every decimal the course page prints for a worked example appears in the test (or a constant it
    reads) that the row names: a number credited to a test that does not assert it is caught."""
    names = re.findall(r"`(?:(tests/[\w/]+\.py))?::(\w+)`", row[3])
    module = names[0][0]
    functions, constants = _test_functions(module)
    assert module and all(name in functions for _, name in names), row[3]
    body = "".join(functions[name] for _, name in names)
    body += "".join(source for constant, source in constants.items() if re.search(rf"\b{constant}\b", body))
    decimals = re.findall(r"\d*\.\d+", row[2].replace("−", "-"))
    assert [d for d in decimals if d not in body and d.lstrip("0") not in body] == [], row


# Which deck teaches what, read off the decks (../shared/course/): a page credits the deck whose slides
# hold the method, and says "beyond the decks" for what none of them teaches
DECK_CREDITS = [
    ("docs/algorithms/rlhf.md", "*CSE 478 Robot Autonomy* draws", "001", "A labeler ranks the outputs from best to worst"),
    ("deeprl/algos/rlhf.py", "*CSE 478 Robot Autonomy* draws", "001", "Optimize a policy against the reward model using the PPO"),
    ("docs/algorithms/active-adp.md", "*INFOB2KI*'s model-based learning", "003", "Learn an approximate model based on experiences"),
    ("deeprl/algos/active_adp.py", "*INFOB2KI*'s model-based", "003", "Solve for values, as if the learned model were correct"),
]
BEYOND_THE_DECKS = [("docs/algorithms/imitation.md", "`dagger`"), ("deeprl/algos/imitation.py", "``dagger``"),
                    ("docs/algorithms/gail.md", "`gail`"), ("docs/algorithms/irl.md", "`maxent_irl`")]


@pytest.mark.parametrize("path, credit, deck, slide", DECK_CREDITS, ids=lambda v: str(v)[:40])
def test_a_method_is_credited_to_the_deck_that_draws_it(path, credit, deck, slide):
    decks = {p.name[:3]: p.read_text() for p in (REPO.parent / "shared" / "course").glob("*.txt")}
    text = " ".join((REPO / path).read_text().split())
    assert credit in text, path
    if decks:  # the decks beside the checkout (a developer's; CI's clean checkout has none)
        assert slide in " ".join(decks[deck].split()), (deck, slide)


@pytest.mark.parametrize("path, method", BEYOND_THE_DECKS)
def test_a_method_no_deck_teaches_says_it_is_beyond_the_decks(path, method):
    text = " ".join((REPO / path).read_text().split())
    sentence = text[text.index(method):][:300]
    assert "beyond the decks" in sentence, (path, sentence)


# The decks' worked examples that once had neither a test nor a "Left out" line (INFOB2KI's Q-value grid is
# the converged grid Q-learning reaches)
PLACED = ["V* = 21.3", "Q-learning to crawl", "−0.01 per move", "| Q-learning reaches the converged grid (living reward 0)"]


@pytest.mark.parametrize("example", PLACED)
def test_the_course_page_places_each_worked_example_of_the_decks(example):
    """Each deck example is in the table of tests or under "Left out" with its reason."""
    course = PAGES["docs/course.md"]
    assert example in course, example
