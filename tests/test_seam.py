"""The component seam: declared parameters, functions by identity, a kernel cache that is never stale."""
import enum
import math
import os
import subprocess
import sys
import textwrap
import warnings
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pytest
from numba import njit

import robustctl as rc
from robustctl.component import enum_value
from robustctl.controllers.state_feedback import StateFeedback
from robustctl.engine import kernels, loop
from robustctl.engine.linker import KernelBuildError
from robustctl.plants.linear import LinearPlant
from robustctl.plants.quadrotor import QuadrotorParams

ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture(autouse=True, scope="module")
def _numba_scalar_build():
    """These tests are about the numba kernels and their cache (the step API, the blocked kernel and the
    scalar kernel where no C compiler is found): the scalar kernel runs its numba build here, in this
    process and the ones it starts (its C build: tests/test_cloop.py)."""
    with pytest.MonkeyPatch.context() as mp:
        mp.setenv("ROBUSTCTL_SCALAR", "numba")
        yield


DI = LinearPlant(A=[[0, 1], [0, 0]], B=[[0], [1]])


def _run(code: str, cache: Path, cwd: Path, stdin: str | None = None) -> subprocess.CompletedProcess:
    path = os.pathsep.join(p for p in (str(cwd), os.environ.get("PYTHONPATH", "")) if p)    # this checkout too
    env = {**os.environ, "ROBUSTCTL_CACHE_DIR": str(cache), "PYTHONPATH": path}
    return subprocess.run([sys.executable, "-c", code] if stdin is None else [sys.executable, "-"],
                          input=stdin, capture_output=True, text=True, cwd=cwd, env=env, timeout=300)


USER_PACKAGE = {
    "userpkg/__init__.py": "",
    "userpkg/helpers.py": """
        from numba import njit
        GAIN = 2.0

        @njit(cache=True)
        def scaled(e):
            return GAIN * e
        """,
    "userpkg/law.py": """
        from dataclasses import dataclass
        import robustctl as rc
        from userpkg.helpers import scaled

        def step(t, Ts, y, r, c, z, u, znew):
            u[0] = -scaled(y[0]) * c.k - y[1]

        @dataclass(frozen=True)
        class P(rc.Controller):
            k: float = 1.0
            nu, ny, nr = 1, 2, None
            step = staticmethod(step)
        """,
}
RUN_USER = """
import numpy as np, robustctl as rc
from robustctl.plants.linear import LinearPlant
from robustctl.plants.quadrotor import QuadrotorParams
from userpkg.law import P
res = rc.simulate(LinearPlant(A=[[0, 1], [0, 0]], B=[[0], [1]]), P(), [1.0, 0.0], t_final=1.0, Ts=0.01)
u, _ = P().step_once(np.zeros(0), 0.0, [1.0, 0.0], None, 0.01)
print(repr(float(res.x[0, -1, 0])), repr(float(u[0])))
"""


def _write(root: Path, files: dict):
    for name, text in files.items():
        p = root / name
        p.parent.mkdir(parents=True, exist_ok=True)
        p.write_text(textwrap.dedent(text))


def test_editing_a_helper_in_another_file_gives_new_numbers_in_a_new_process(tmp_path):
    _write(tmp_path, USER_PACKAGE)
    cache = tmp_path / "cache"
    first = _run(RUN_USER, cache, tmp_path)
    assert first.returncode == 0, first.stderr
    again = _run(RUN_USER, cache, tmp_path)          # warm cache: same numbers
    assert again.stdout == first.stdout
    helpers = tmp_path / "userpkg" / "helpers.py"
    helpers.write_text(helpers.read_text().replace("return GAIN * e", "return GAIN * e * 1.5"))
    edited = _run(RUN_USER, cache, tmp_path)
    assert edited.returncode == 0, edited.stderr
    assert edited.stdout != first.stdout
    _, u_first = first.stdout.split()
    _, u_edit = edited.stdout.split()
    assert float(u_first) == -2.0 and float(u_edit) == -3.0     # simulate and step_once both see the edit
    # a compile-time global is part of the key too
    helpers.write_text(helpers.read_text().replace("GAIN = 2.0", "GAIN = 4.0"))
    glob = _run(RUN_USER, cache, tmp_path)
    assert float(glob.stdout.split()[1]) == -6.0


def _corrupt_cases():
    return ["truncate-nbi", "garbage-nbc", "garbage-manifest", "edit-kernel", "foreign-file", "delete-nbc"]


@pytest.fixture(scope="module")
def built_user_cache(tmp_path_factory):
    """The user package and a warm cache for it, built once; each damage case works on a copy."""
    root = tmp_path_factory.mktemp("built")
    _write(root, USER_PACKAGE)
    good = _run(RUN_USER, root / "cache", root)
    assert good.returncode == 0, good.stderr
    return root, good.stdout


@pytest.mark.parametrize("how", _corrupt_cases())
def test_a_damaged_cache_is_rebuilt_with_a_warning(tmp_path, built_user_cache, how):
    import shutil
    src, good = built_user_cache
    shutil.copytree(src, tmp_path / "w")
    root = tmp_path / "w"
    cache = root / "cache"
    folders = [d for d in (cache / "kernels").iterdir() if d.name.startswith("loop-")]
    assert len(folders) == 1
    pc = folders[0] / "__pycache__"
    nbi = sorted(pc.glob("*run_range*.nbi"))[0]
    nbc = sorted(pc.glob("*run_range*.nbc"))[0]
    if how == "truncate-nbi":
        nbi.write_bytes(nbi.read_bytes()[:20])
    elif how == "garbage-nbc":
        nbc.write_bytes(b"\x00garbage" * 100)
    elif how == "garbage-manifest":
        (folders[0] / "manifest.json").write_text("{not json")
    elif how == "edit-kernel":
        k = folders[0] / "kernel.py"
        k.write_text(k.read_text() + "\n# edited\n")
    elif how == "foreign-file":
        (pc / "kernel.run_range-999.py311.nbi").write_bytes(b"foreign")
    elif how == "delete-nbc":
        nbc.unlink()
    again = _run(RUN_USER, cache, root)
    assert again.returncode == 0, again.stderr
    assert again.stdout == good
    assert "Traceback" not in again.stderr
    assert "CacheWarning" in again.stderr and "rebuild" in again.stderr
    clean = _run(RUN_USER, cache, root)        # and the rebuilt cache is trusted again
    assert clean.stdout == good and "CacheWarning" not in clean.stderr


def _engine_files(cache: Path) -> dict:
    [folder] = [d for d in (cache / "kernels").iterdir() if d.name.startswith("engine-")]
    return {p.name: (p.stat().st_mtime_ns, p.read_bytes()) for p in sorted((folder / "__pycache__").iterdir())}


def test_a_new_pair_in_a_new_process_loads_the_engine_functions_and_compiles_none(tmp_path, built_user_cache):
    import shutil
    src, good = built_user_cache
    shutil.copytree(src, tmp_path / "w")
    cache = tmp_path / "w" / "cache"
    before = _engine_files(cache)
    assert any(n.startswith("rng.normals__e") and n.endswith(".nbi") for n in before)   # the noise generator
    for d in (cache / "kernels").iterdir():
        if not d.name.startswith("engine-"):
            shutil.rmtree(d)                     # no kernel left: this run compiles its loop again
    again = _run(RUN_USER, cache, tmp_path / "w")
    assert again.returncode == 0, again.stderr
    assert again.stdout == good and "CacheWarning" not in again.stderr
    assert _engine_files(cache) == before        # loaded, not compiled and written again


@pytest.mark.parametrize("how", ["garbage-nbc", "truncate-nbi", "garbage-manifest", "unreadable-but-listed"])
def test_damaged_engine_functions_are_rebuilt_with_a_warning(tmp_path, built_user_cache, how):
    import json
    import shutil
    src, good = built_user_cache
    shutil.copytree(src, tmp_path / "w")
    cache = tmp_path / "w" / "cache"
    for d in (cache / "kernels").iterdir():
        if not d.name.startswith("engine-"):
            shutil.rmtree(d)                     # the loop compiles again, so it reads the engine's files
    [folder] = [d for d in (cache / "kernels").iterdir() if d.name.startswith("engine-")]
    pc = folder / "__pycache__"
    nbi = sorted(pc.glob("rng.normals__e*.nbi"))[0]
    nbc = sorted(pc.glob("rng.normals__e*.nbc"))[0]
    if how == "garbage-nbc":
        nbc.write_bytes(b"\x00garbage" * 100)
    elif how == "truncate-nbi":
        nbi.write_bytes(nbi.read_bytes()[:20])
    elif how == "garbage-manifest":
        (folder / "manifest.json").write_text("{not json")
    else:                                        # a file numba cannot read, with a manifest that lists it
        nbc.write_bytes(b"\x00garbage" * 100)
        man = json.loads((folder / "manifest.json").read_text())
        man["files"][nbc.name] = kernels._sha(nbc)
        (folder / "manifest.json").write_text(json.dumps(man))
    again = _run(RUN_USER, cache, tmp_path / "w")
    assert again.returncode == 0, again.stderr
    assert again.stdout == good
    assert "Traceback" not in again.stderr
    assert "CacheWarning" in again.stderr and "rebuild" in again.stderr
    for d in (cache / "kernels").iterdir():
        if not d.name.startswith("engine-"):
            shutil.rmtree(d)
    clean = _run(RUN_USER, cache, tmp_path / "w")    # and the rebuilt engine files are trusted again
    assert clean.stdout == good and "CacheWarning" not in clean.stderr


def test_a_subclass_with_the_same_functions_shares_the_cached_kernel_quietly(tmp_path, monkeypatch):
    @dataclass(frozen=True)
    class Child(StateFeedback):              # another name, the same functions: the same kernel
        pass
    monkeypatch.setenv("ROBUSTCTL_CACHE_DIR", str(tmp_path))
    with warnings.catch_warnings():
        warnings.simplefilter("error", kernels.CacheWarning)
        for law in (StateFeedback(K=[[2.0, 3.0]]), Child(K=[[2.0, 3.0]])):
            kernels._BUILT.clear()
            kernels._BY_IDENTITY.clear()     # as in a new process: the folder on disk is what it finds
            rc.simulate(DI, law, [1.0, 0.0], t_final=0.1, Ts=0.01, kernel="scalar")
    assert len([d for d in (tmp_path / "kernels").iterdir() if d.name.startswith("loop-")]) == 1


def test_kernels_of_one_process_share_the_engine_functions(tmp_path, monkeypatch):
    from robustctl.controllers.composed_smc import ComposedSMC
    from robustctl.references.ramp_sine import RampSine
    monkeypatch.setenv("ROBUSTCTL_CACHE_DIR", str(tmp_path))
    kernels._BUILT.clear()
    kernels._BY_IDENTITY.clear()                 # both kernels are built here, for this cache
    rc.simulate(DI, StateFeedback(K=[[2.0, 3.0]]), [1.0, 0.0], t_final=0.1, Ts=0.01, kernel="scalar")
    eng = kernels.engine_linker()
    shared, built = dict(eng._linker._done), len(kernels._BUILT)
    rc.simulate(DI, ComposedSMC(n=1, lam=5.0, k=10.0), [0.0, 0.0], t_final=0.1, Ts=0.01, kernel="scalar",
                reference=RampSine(offset=(1.0,)), noise=rc.GaussianNoise(std=0.1))
    assert len(kernels._BUILT) > built                       # another law: another kernel ...
    assert dict(eng._linker._done) == shared and shared      # ... with the same engine copies, none added
    assert all("__e" + eng.key in d.py_func.__qualname__ for d in shared.values())


def test_an_unwritable_cache_folder_builds_in_memory_with_a_warning(tmp_path):
    _write(tmp_path, USER_PACKAGE)
    blocker = tmp_path / "not-a-folder"
    blocker.write_text("a file where the cache folder should be")
    out = _run(RUN_USER, blocker / "cache", tmp_path)
    assert out.returncode == 0, out.stderr
    assert "not writable" in out.stderr and "in memory" in out.stderr
    assert blocker.is_file()


def test_main_and_stdin_components_build_in_memory_and_agree_with_a_module(tmp_path):
    cache = tmp_path / "cache"
    script = (ROOT / "examples" / "own_components.py").read_text()
    mod = subprocess.run([sys.executable, str(ROOT / "examples" / "own_components.py")], capture_output=True,
                         text=True, env={**os.environ, "ROBUSTCTL_CACHE_DIR": str(cache)}, timeout=600)
    main = subprocess.run([sys.executable, str(ROOT / "examples" / "own_components.py"), "--main"],
                          capture_output=True, text=True, env={**os.environ, "ROBUSTCTL_CACHE_DIR": str(cache)},
                          timeout=600)
    stdin = _run("", cache, tmp_path, stdin=script)
    for r in (mod, main, stdin):
        assert r.returncode == 0, r.stderr
    assert mod.stdout.startswith("module mymotor: 1000 motors, status ok 1000")
    assert main.stdout.startswith("__main__:") and stdin.stdout.startswith("__main__:")
    strip = lambda s: s.split(":", 1)[1]
    assert strip(mod.stdout) == strip(main.stdout) == strip(stdin.stdout)
    built = sorted(d.name.split("-")[0] for d in (cache / "kernels").iterdir())
    # only the module run wrote a closed-loop kernel; the library reference's own kernel (its tabulation)
    # is cached once and shared by the three runs
    assert built == ["calls", "engine", "loop"]


# ------------------------------------------------------------------ identity, not names
def _gain_law(gain):
    def step(t, Ts, y, r, c, z, u, znew):        # a closure: same name and code, different constant
        u[0] = -gain * y[0] - 2.0 * y[1]

    @dataclass(frozen=True)
    class Law(rc.Controller):
        nu, ny = 1, 2
    Law.step = staticmethod(step)
    return Law()


COLLIDE = textwrap.dedent("""
    import sys
    import robustctl as rc
    from robustctl.controllers.composed_smc import ComposedSMC
    from robustctl.plants.dc_motor import DCMotorFriction
    from robustctl.plants.two_link_arm import TwoLinkArm
    from robustctl.references.ramp_sine import RampSine
    arm = TwoLinkArm()
    if sys.argv[1] == "motor-first":
        rc.simulate(DCMotorFriction(), ComposedSMC(n=1, lam=5.0, k=10.0), [0.0, 0.0], t_final=0.1, Ts=1e-3,
                    reference=RampSine(offset=(1.0,)))
    r = rc.simulate(arm, ComposedSMC(n=2, lam=5.0, k=40.0, reaching="saturation", phi=0.1, **arm.channel_model()),
                    [0.0, 0.0, 0.0, 0.0], t_final=0.1, Ts=1e-3, reference=RampSine(offset=(0.5, -0.5)))
    print(repr(r.u[0, 1:3].tolist()))
""")


def test_kernels_sharing_a_law_compiled_in_two_processes_run_their_own_code_in_a_third(tmp_path):
    """numba names a compiled function by qualname and a per-process counter: the law's functions compiled
    into the arm's kernel in one process and into the motor's in another got the same symbols, and a process
    that built the motor's kernel and then loaded the arm's from the cache ran the motor's body (u ~ 1e-322).
    Every relinked function now carries its kernel's key in its name."""
    script = tmp_path / "collide.py"
    script.write_text(COLLIDE)
    env = {**os.environ, "ROBUSTCTL_CACHE_DIR": str(tmp_path / "cache")}

    def run(mode):
        r = subprocess.run([sys.executable, str(script), mode], capture_output=True, text=True, env=env, timeout=600)
        assert r.returncode == 0, r.stderr
        return r.stdout.strip()
    alone = run("arm-only")                      # compiles and caches the arm's kernel
    assert run("motor-first") == alone           # compiles the motor's, then loads the arm's from the cache
    assert float(alone.split(",")[0].strip("[ ")) > 100.0


def test_two_functions_with_the_same_name_are_two_functions():
    a = rc.simulate(DI, _gain_law(1.0), [1.0, 0.0], t_final=2.0, Ts=0.01)
    b = rc.simulate(DI, _gain_law(4.0), [1.0, 0.0], t_final=2.0, Ts=0.01)
    assert not np.allclose(a.x, b.x)
    assert a.u[0, 0, 0] == -1.0 and b.u[0, 0, 0] == -4.0


def _undecorated(t, Ts, y, r, c, z, u, znew):
    u[0] = -3.0 * y[0]


@dataclass(frozen=True)
class _Wrapped(rc.Controller):
    nu, ny = 1, 2
    step = staticmethod(njit(cache=True)(_undecorated))      # the module-level name is the plain function


def _fill(out, v):                      # plain Python: compiled by the library when a slot calls it
    for j in range(out.shape[0]):
        out[j] = v


def test_a_numba_wrapped_function_and_a_lambda_are_taken_as_objects():
    res = rc.simulate(DI, _Wrapped(), [1.0, 0.0], t_final=0.1, Ts=0.01)
    assert res.u[0, 0, 0] == -3.0

    @dataclass(frozen=True)
    class Lam(rc.Reference):
        nr = 2
    Lam.ref = staticmethod(lambda t, p, out: _fill(out, 0.5))
    res = rc.simulate(DI, StateFeedback(K=[[1.0, 2.0]]), [1.0, 0.0], t_final=0.1, Ts=0.01, reference=Lam())
    assert res.r[0, 0, 0] == 0.5


def test_a_function_numba_cannot_compile_is_one_sentence_naming_it():
    @dataclass(frozen=True)
    class Broken(rc.Plant):
        state_names = ("x1", "x2")
        input_names = ("u",)

        @staticmethod
        def deriv(t, x, u, d, p, dx):
            dx[0] = x[1]
            dx[1] = {"a": u}["a"][0] + p.missing_field

    with pytest.raises(KernelBuildError) as e:
        rc.simulate(Broken(), StateFeedback(K=[[1.0, 2.0]]), [1.0, 0.0], t_final=0.1, Ts=0.01)
    msg = str(e.value)
    assert "Broken.deriv" in msg and "cannot be compiled" in msg and "Fix:" in msg
    assert "kernel.py" not in msg and "\n" not in msg


# ------------------------------------------------------------------ shapes before compiled code
def test_a_gain_wider_than_the_state_is_refused_naming_both_shapes():
    with pytest.raises(rc.ParameterError, match=r"ny = 3 .* nx = 2 states"):
        rc.simulate(DI, StateFeedback(K=[[1.0, 2.0, 3.0]]), [1.0, 0.0], t_final=0.1, Ts=0.01)
    with pytest.raises(rc.ParameterError, match=r"nr = 3 channels .* reads a reference of 0 or 2"):
        rc.simulate(DI, StateFeedback(K=[[1.0, 2.0]]), [1.0, 0.0], t_final=0.1, Ts=0.01, reference=_Ref3())


@dataclass(frozen=True)
class _Ref3(rc.Reference):
    nr = 3

    @staticmethod
    def ref(t, p, out):
        for j in range(3):
            out[j] = 0.0


def test_the_step_api_refuses_a_short_measurement_and_converts_other_dtypes():
    law = StateFeedback(K=[[1.0, 2.0]])
    st = law.stepper(0.01)
    with pytest.raises(rc.ParameterError, match=r"has 1 values but StateFeedback reads ny = 2"):
        st.init(0.0, [1.0])
    st.init(0.0, [1.0, 0.0])
    with pytest.raises(rc.ParameterError, match=r"shape \(1,\) but init fixed \(2,\)"):
        st.step(0.0, np.array([1.0]))
    u_list = st.step(0.0, [1.0, 0.5]).copy()
    u_f32 = st.step(0.0, np.array([1.0, 0.5], dtype=np.float32)).copy()
    assert u_list[0] == u_f32[0] == -2.0
    assert len(law.compiled().call_step.signatures) == 1     # no silent recompilation for lists or float32
    with pytest.raises(rc.ParameterError, match="reads ny = 2"):
        law.step_once(np.zeros(0), 0.0, [1.0], None, 0.01)


@dataclass(frozen=True)
class _OnlyHere(rc.Plant):                  # a plant no other test uses: its kernel starts with no signature
    a: float = 1.0
    state_names = ("x1", "x2")
    input_names = ("u",)

    @staticmethod
    def deriv(t, x, u, d, p, dx):
        dx[0] = x[1]
        dx[1] = p.a * u[0] + d[1]


def test_one_compile_per_combination():
    law = StateFeedback(K=[[1.0, 2.0]])
    plant = _OnlyHere()
    rc.simulate(plant, law, [1.0, 0.0], t_final=0.1, Ts=0.01)                       # N = 1, broadcast x0
    rc.simulate(plant, law, [[1.0, 0.0]] * 3, t_final=0.1, Ts=0.01, seeds=[1, 2, 3])  # explicit seeds
    rc.simulate([plant, _OnlyHere(a=2.0)], law, [1.0, 0.0], t_final=0.1, Ts=0.01, seeds=[5])  # one seed, broadcast
    k = kernels.build(loop, *_slots(plant, law))
    assert len(k.run_range.signatures) == 1               # any batch size, one thread or several
    from robustctl.references import Zero
    assert len(kernels.component_calls(Zero).tabulate.signatures) == 1    # the reference's own kernel


def _slots(*components):
    from robustctl.actuators import Identity
    from robustctl.disturbances import NoDisturbance
    from robustctl.references import Zero
    slots, desc = {}, {}
    for cls in (type(components[0]), type(components[1]), Zero, NoDisturbance, Identity):
        s, d = kernels.component_slots(cls)
        slots.update(s)
        desc.update(d)
    return slots, desc


# ------------------------------------------------------------------ declarations
class _Mode(enum.IntEnum):
    SIGN = 0
    SAT = 1


def test_declared_fields_give_the_record_and_are_checked_at_construction():
    @dataclass(frozen=True)
    class Law(rc.Controller):
        nominal: QuadrotorParams = QuadrotorParams()
        k: rc.Vec["n"] = (1.0, 2.0)
        M: rc.Mat[2, "n"] = ((1.0, 0.0), (0.0, 1.0))
        mode: _Mode = _Mode.SIGN
        note: str = "not compiled"
        n = 2
        nu, ny = 1, 2

    law = Law(mode="sat")
    assert law.mode is _Mode.SAT and law.describe()["mode"] == "sat"
    rec = law.pack()[0]
    assert rec["nominal"]["m"] == 6.804 and list(rec["k"]) == [1.0, 2.0] and rec["mode"] == 1
    assert "note" not in law.record_dtype().names
    with pytest.raises(rc.ParameterError, match=r"`k` .* expects Vec\['n'\] \(n = 2\)"):
        Law(k=(1.0, 2.0, 3.0))
    with pytest.raises(rc.UnknownNameError, match="did you mean 'sat'"):
        Law(mode="sta")
    assert enum_value(_Mode, "mode", 1) is _Mode.SAT


def test_a_component_pickles_after_its_functions_ran():
    import pickle
    law = StateFeedback(K=[[1.0, 2.0]])
    u, _ = law.step_once(np.zeros(0), 0.0, [1.0, 0.0], None, 0.01)
    back = pickle.loads(pickle.dumps(law))           # e.g. sent to a Dask worker
    assert back == law and back.step_once(np.zeros(0), 0.0, [1.0, 0.0], None, 0.01)[0][0] == u[0]


def test_an_inherited_string_annotation_is_resolved_where_it_was_written(tmp_path, monkeypatch):
    """A field declared (as a string annotation) in one module and inherited by a class in a module that
    does not import the annotation's name stays a compiled parameter."""
    (tmp_path / "basemod.py").write_text(textwrap.dedent('''
        from __future__ import annotations
        from dataclasses import dataclass
        import robustctl as rc
        from robustctl.plants.quadrotor import QuadrotorParams

        @dataclass(frozen=True)
        class Base(rc.Controller):
            nominal: QuadrotorParams = QuadrotorParams()
            gain: float = 2.0
    '''))
    (tmp_path / "childmod.py").write_text(textwrap.dedent('''
        from __future__ import annotations
        from dataclasses import dataclass
        from basemod import Base

        @dataclass(frozen=True)
        class Child(Base):
            extra: float = 1.0
    '''))
    monkeypatch.syspath_prepend(str(tmp_path))
    import childmod
    names = childmod.Child().record_dtype().names
    assert names[:3] == ("nominal", "gain", "extra")
