import os
import subprocess
import sys

import pytest

import dlomimic


def test_version_matches_the_version_file(repo_root):
    assert dlomimic.__version__ == (repo_root / "VERSION").read_text().strip()


@pytest.mark.parametrize("name, builtin", [
    ("ParameterError", ValueError),
    ("InvalidSample", ValueError),
    ("SafetyError", RuntimeError),
    ("SimulationError", RuntimeError),
    ("RobotError", RuntimeError),
])
def test_errors_are_dlomimic_errors_and_builtins(name, builtin):
    cls = getattr(dlomimic, name)
    assert issubclass(cls, dlomimic.Error)
    assert issubclass(cls, builtin)


def test_cli_help_lists_the_subcommands():
    out = subprocess.run([sys.executable, "-m", "dlomimic.cli", "--help"], capture_output=True,
                         text=True, check=True).stdout
    assert "bench" in out


def test_import_dlomimic_loads_neither_opencv_nor_scipy_nor_the_simulator():
    code = ("import sys, dlomimic\n"
            "heavy = sorted(m for m in ('cv2', 'scipy', 'h5py', 'matplotlib', 'dlomimic.simulation.simulator', 'dlomimic.execution.simulated',"
            " 'dlomimic.perception.detection', 'dlomimic.recording.demonstration') if m in sys.modules)\n"
            "print(heavy)\n"
            "dlomimic.Demonstration, dlomimic.extract_plan\n"
            "print(sorted(m for m in ('h5py', 'dlomimic.recording.demonstration', 'dlomimic.plan', 'cv2') if m in sys.modules))\n"
            "dlomimic.execute\n"
            "print(sorted(m for m in ('cv2', 'scipy', 'dlomimic.simulation.simulator') if m in sys.modules))\n"
            "import dlomimic.perception.detection\n"
            "print(sorted(m for m in ('cv2', 'scipy') if m in sys.modules))\n")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    # The vision (the `vision` extra) loads with the first execution's look-and-move, not before.
    assert out.splitlines() == ["[]", "['dlomimic.plan', 'dlomimic.recording.demonstration', 'h5py']",
                                "['dlomimic.simulation.simulator']", "['cv2', 'scipy']"]


def test_the_options_and_the_command_line_load_no_simulator():
    """A fresh interpreter: the execution's typed options, the error model and the whole command
    parser need neither the simulator (dlomimic.simulation, mujoco), OpenCV, SciPy nor h5py; the
    simulator loads with the first `dlomimic.simulation` attribute (PEP 562)."""
    code = ("import sys, dlomimic, dlomimic.cli\n"
            "dlomimic.PerturbationModel().draw(0), dlomimic.ControlOptions(), dlomimic.RunOptions()\n"
            "dlomimic.cli.build_parser()\n"
            "print(sorted(m for m in ('cv2', 'scipy', 'h5py', 'mujoco', 'dlomimic.simulation.simulator', 'dlomimic.execution.simulated',"
            " 'dlomimic.perception.detection', 'dlomimic.recording.demonstration') if m in sys.modules))\n"
            "dlomimic.simulation.Simulator\n"
            "print(sorted(m for m in ('dlomimic.simulation.simulator', 'cv2') if m in sys.modules))\n")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    assert out.splitlines() == ["[]", "['dlomimic.simulation.simulator']"]


def test_the_face_is_at_most_25_names_and_the_core_holds_the_rest():
    """A fresh interpreter's `dir(dlomimic)`: the names a user scripts with, at most 25; every other
    public name of the compiled module (but its submodules sim, so3, remote) is in `dlomimic.core`."""
    code = ("import sys, dlomimic, dlomimic._core as c\n"
            "print(sorted(n for n in dir(dlomimic) if not n.startswith('_')))\n"
            "print(sorted(n for n in dir(c) if not n.startswith('_') and not isinstance(getattr(c, n), type(sys))))\n"
            "import dlomimic.core\n"
            "print(sorted(dlomimic.core.__all__))\n")
    face, compiled, core = (eval(line) for line in subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout.splitlines())
    assert len(face) <= 25 and face == sorted(dlomimic.__all__), face
    assert {"Demonstration", "extract_plan", "run_plan", "RobotInterface", "execute", "RunReason"} <= set(face)
    assert core == compiled
    for name in core:
        assert getattr(dlomimic.core, name) is getattr(dlomimic._core, name), name


def test_the_oracle_and_the_camera_pose_load_no_opencv():
    """Perception without detection: the true-marker locator and a camera's pose are pose maths
    (dlomimic.so3), so neither loads OpenCV, SciPy or the detection module."""
    code = ("import sys\n"
            "from dlomimic import simulation as sim\n"
            "from dlomimic.perception import OracleLocator\n"
            "s = sim.Simulator(); s.reset()\n"
            "plan = sim.grasp_and_lift_plan(s)\n"
            "OracleLocator(s).locate('left', plan.steps[0].left)\n"
            "camera = sim.SimCamera(s, 64, 48); camera.capture(); camera.pose()\n"
            "print(sorted(m for m in ('cv2', 'scipy', 'dlomimic.perception.detection', 'dlomimic.perception.axis_fit')\n"
            "             if m in sys.modules))\n")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    assert out.splitlines() == ["[]"]


def test_python_m_dlomimic_is_the_command():
    out = subprocess.run([sys.executable, "-m", "dlomimic", "--help"], capture_output=True, text=True, check=True)
    assert "execute" in out.stdout and out.stdout.startswith("usage: dlomimic ")


def test_every_public_name_resolves():
    for name in dlomimic.__all__:
        assert getattr(dlomimic, name) is not None, name
    assert set(dlomimic.__all__) <= set(dir(dlomimic))
    assert dlomimic.simulation.Simulator is not None  # a submodule that `import dlomimic` used to load
    with pytest.raises(AttributeError, match="module 'dlomimic' has no attribute 'no_such_name'"):
        dlomimic.no_such_name


def test_license_file_matches_the_metadata(repo_root):
    import tomllib

    meta = tomllib.loads((repo_root / "pyproject.toml").read_text())["project"]
    assert meta["license"] == {"text": "MIT"}
    assert (repo_root / "LICENSE").read_text().startswith("MIT License\n")


def test_every_package_of_the_tree_is_installed(repo_root):
    """pyproject's `packages` lists every directory of python/dlomimic that holds an __init__.py
    (a package missing there imports from a checkout but not from an installed wheel)."""
    import tomllib

    listed = tomllib.loads((repo_root / "pyproject.toml").read_text())["tool"]["setuptools"]["packages"]
    root = repo_root / "python"
    found = {".".join(init.parent.relative_to(root).parts) for init in (root / "dlomimic").rglob("__init__.py")}
    assert sorted(listed) == sorted(found)


def test_declared_dependencies_cover_the_top_level_imports(repo_root):
    """What `import dlomimic`, a Demonstration and the command import is in `dependencies`;
    OpenCV and SciPy (the executions' vision) are the `vision` extra."""
    import tomllib

    meta = tomllib.loads((repo_root / "pyproject.toml").read_text())["project"]
    names = lambda reqs: {r.split(">")[0].split("=")[0].split(";")[0].strip() for r in reqs}  # noqa: E731
    assert names(meta["dependencies"]) == {"numpy", "h5py", "matplotlib", "tqdm"}
    assert {"opencv-python", "scipy"} <= names(meta["optional-dependencies"]["vision"])
    code = ("import sys, dlomimic, dlomimic.cli\n"
            "dlomimic.cli.build_parser(); dlomimic.Demonstration\n"
            "top = {m.split('.')[0] for m in sys.modules}\n"
            "print(sorted(top & {'numpy', 'h5py', 'matplotlib', 'tqdm', 'cv2', 'scipy', 'distributed', 'IPython'}))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    # The command's parser and a Demonstration need no more than the declared dependencies; the
    # vision extra loads with the first execution.
    assert set(eval(out)) <= names(meta["dependencies"])


def _documented_offline_install(repo_root) -> list[str]:
    """The shell lines of the README's offline-install block (after `<!-- offline-install -->`)."""
    text = (repo_root / "README.md").read_text()
    block = text.split("<!-- offline-install -->", 1)[1].split("```sh\n", 1)[1].split("```", 1)[0]
    return [line.split("#")[0].strip() for line in block.splitlines() if line.split("#")[0].strip()]


def test_the_documented_offline_install_resolves_in_a_fresh_venv(repo_root, tmp_path):
    """The README's commands, in a fresh venv, offline; pip only resolves (--dry-run): the full
    install compiles the C++ module for minutes and runs in .ci/run (tools/check-install.sh)."""
    lines = _documented_offline_install(repo_root)
    assert lines[0] == "/usr/bin/python3 -m venv --system-site-packages venv"
    assert lines[1] == "venv/bin/pip install --no-build-isolation --no-deps ."
    assert lines[2].startswith("venv/bin/python -c ")
    subprocess.run(lines[0].split(), cwd=tmp_path, check=True, timeout=120)
    env = dict(os.environ, PIP_NO_INDEX="1", PIP_DISABLE_PIP_VERSION_CHECK="1")
    pip = [str(tmp_path / "venv/bin/pip"), *lines[1].split()[1:-1], "--dry-run", str(repo_root)]
    result = subprocess.run(pip, capture_output=True, text=True, env=env, timeout=300)
    assert result.returncode == 0, result.stdout + result.stderr
    version = (repo_root / "VERSION").read_text().strip()
    assert f"Would install dlomimic-{version}" in result.stdout
    # The check line imports what --no-deps did not verify: Debian's packages are all there.
    check = lines[2].split(" -c ", 1)[1].strip("\"'")
    subprocess.run([str(tmp_path / "venv/bin/python"), "-c", check.replace("import dlomimic, ", "import ")],
                   check=True, timeout=60)


def test_every_image_the_docs_show_is_in_git(repo_root):
    import re

    tracked = subprocess.run(["git", "ls-files"], cwd=repo_root, capture_output=True, text=True)
    if tracked.returncode != 0:
        pytest.skip("not a git checkout")
    files = set(tracked.stdout.splitlines())
    documents = [repo_root / "README.md", *sorted((repo_root / "docs").rglob("*.md"))]
    images = []
    for document in documents:
        for target in re.findall(r"!\[[^\]]*\]\(([^)\s]+)", document.read_text()):
            if "://" in target:
                continue
            path = (document.parent / target).resolve().relative_to(repo_root.resolve()).as_posix()
            images.append((document.name, path))
    assert images, "the README shows figures"
    missing = [(doc, path) for doc, path in images if path not in files]
    assert not missing, f"images referenced but not in git: {missing}"
    for _, path in images:
        assert (repo_root / path).read_bytes()[:4] == b"\x89PNG", path


def test_no_tracked_file_is_over_2_mib(repo_root):
    """The repository's limit per file: long studies' trial lines go into parts
    (`dlomimic.experiments.cache.PART_BYTES`), which stay under it."""
    from dlomimic.experiments.cache import PART_BYTES

    tracked = subprocess.run(["git", "ls-files", "-z"], cwd=repo_root, capture_output=True, text=True)
    if tracked.returncode != 0:
        pytest.skip("not a git checkout")
    assert PART_BYTES < 2 * 1024 * 1024
    sizes = {name: (repo_root / name).stat().st_size for name in tracked.stdout.split("\0")
             if name and (repo_root / name).is_file()}
    assert not {name: size for name, size in sizes.items() if size > 2 * 1024 * 1024}


def _readme_python_tour(repo_root) -> str:
    """The code of the README's "The Python API in 20 lines"."""
    text = (repo_root / "README.md").read_text()
    return text.split("## The Python API in 20 lines", 1)[1].split("```python\n", 1)[1].split("```", 1)[0]


def test_the_readmes_python_tour_names_real_api_and_prints_the_default_demonstrations_plan(repo_root, demo_path):
    """Every `dlomimic.NAME` of the README's Python tour exists, the tour compiles, and the plan it
    shows in a comment is what `print(plan)` gives on the default (offset-layout, seed-0)
    virtual-operator demonstration, up to the comment's "...". (It said 0.001-81.312 s after the
    layout had changed the demonstration to 110.6 s.)"""
    import re

    code = _readme_python_tour(repo_root)
    compile(code, "README.md", "exec")
    names = set(re.findall(r"\bdlomimic\.([A-Za-z_]\w*)", code))
    assert {"execute", "extract_plan", "run_plan", "RobotInterface"} <= names
    assert [name for name in sorted(names) if not hasattr(dlomimic, name)] == []
    (shown,) = re.findall(r"print\(plan\)\s+# (Plan\(.*)$", code, flags=re.MULTILINE)
    prefix = shown.split("...", 1)[0]
    plan = dlomimic.extract_plan(dlomimic.Demonstration.load(demo_path))
    assert repr(plan).startswith(prefix), (repr(plan), shown)
