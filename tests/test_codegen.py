"""Golden vectors: the generated C, compiled with gcc, replays recorded closed-loop runs of each
chapter's controller; float64 matches the Python step to 1e-12 relative, float32 to a measured bound."""
import shutil

import numpy as np
import pytest

from robustctl.codegen.examples import CASES, record
from robustctl.codegen.harness import build, parameter_layout, replay

pytestmark = pytest.mark.skipif(shutil.which("gcc") is None, reason="gcc not installed")

#: float32 bound on max |u_C - u_py| / max |u_py| over the run; switching laws (sgn of a surface
#: near zero) may take the other branch at a few samples, so for them the bound is on the
#: fraction of samples that differ by more than 1e-3 relative
FLOAT32_REL = 2e-3
SWITCHING = {"sliding mode (Ch. 2)", "sequential SMC (Ch. 3)", "sign SMC (Ch. 4 baseline)", "SR-SMC (Ch. 6)", "monitoring switch (Ch. 6 baseline)"}


@pytest.mark.parametrize("name", list(CASES))
def test_generated_c_replays_the_run(name, tmp_path):
    case, res, r = record(name)
    ctrl, n = case["controller"], res.t.size - 1
    Y, R, U = res.x[0, :n], r[:n], res.u[0, :n]
    scale = np.max(np.abs(U))
    b64 = build(ctrl, tmp_path / "f64", Ts=res.Ts, ny=Y.shape[1], nr=R.shape[1], precision="float64")
    U64 = replay(b64, Y, R)
    assert np.max(np.abs(U64 - U)) <= 1e-12 * max(scale, 1e-300), np.max(np.abs(U64 - U))
    b32 = build(ctrl, tmp_path / "f32", Ts=res.Ts, ny=Y.shape[1], nr=R.shape[1], precision="float32")
    U32 = replay(b32, Y, R)
    rel = np.abs(U32 - U) / scale
    if name in SWITCHING:
        assert np.mean(rel > 1e-3) < 0.05
    else:
        assert np.max(rel) < FLOAT32_REL, np.max(rel)


@pytest.mark.parametrize("name", list(CASES))
def test_parameter_struct_has_the_record_layout(name, tmp_path):
    """float64: the generated struct is the record (same size, every offset) and holds pack()'s values."""
    ctrl = CASES[name]()["controller"]
    b = build(ctrl, tmp_path, Ts=1e-3)
    rec = ctrl.pack()
    size, offsets, data = parameter_layout(b)
    assert size == rec.dtype.itemsize
    assert offsets == [o for _, o, _ in b.leaves]
    raw = rec.tobytes()
    assert [data[o:o + k] for _, o, k in b.leaves] == [raw[o:o + k] for _, o, k in b.leaves]


def test_generated_struct_names_the_parameters():
    from robustctl.codegen.c import generate
    from robustctl.controllers.rise_quadrotor import RiseQuadrotor
    from robustctl.controllers.smc_quadrotor import SmcQuadrotor
    from robustctl.controllers.state_feedback import StateFeedback
    h, c = generate(RiseQuadrotor(k1=(1.0, 2.0, 3.0, 4.0)), Ts=1e-3, name="q")
    assert "} q_quadrotor_params;" in h and "q_quadrotor_params nominal;" in h and "double k1[4];" in h
    assert ".k1 = {1.0, 2.0, 3.0, 4.0}" in c and "c->nominal" in c and "c->k1" in c
    assert "#define Q_NY 8" in h and "#define Q_NR 8" in h
    h, c = generate(SmcQuadrotor(switching="sat"), Ts=1e-3, name="s")
    assert "S_SWITCHING_SAT = 1" in h and ".switching = S_SWITCHING_SAT" in c
    h, c = generate(StateFeedback(K=((1.0, 2.0, 3.0), (4.0, 5.0, 6.0))), Ts=1e-2, name="k")
    assert "double K[2][3];" in h and "c->K[i][j]" in c and "#define K_NR 0" in h
    assert ".K = {{1.0, 2.0, 3.0}, {4.0, 5.0, 6.0}}" in c


def test_cli_codegen_writes_compilable_c(tmp_path):
    import subprocess
    from robustctl.cli import main
    assert main(["codegen", "quadrotor-rise", "--precision", "float32", "--set", "beta=[2.0, 2.0, 2.0, 2.0]",
                 "--out", str(tmp_path)]) == 0
    src = (tmp_path / "quadrotor_rise.c").read_text()
    assert "2.0f" in src and "malloc" not in src and "#include <math.h>" in src
    r = subprocess.run(["gcc", "-std=c99", "-Wall", "-Wextra", "-Werror", "-c", str(tmp_path / "quadrotor_rise.c"),
                        "-o", str(tmp_path / "q.o")], capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    assert main(["codegen", "no-such-law", "--out", str(tmp_path)]) == 2


def test_untranslatable_construct_is_named():
    from numba import njit
    from robustctl.codegen.c import CodegenError, Translator, REAL

    @njit
    def bad(x):
        return [x]
    with pytest.raises(CodegenError, match="bad, line"):
        Translator().function(bad, (REAL,))


def test_writes_into_parameters_and_unknown_fields_are_refused():
    from robustctl.codegen.c import ARRAY, REAL, Arr, CodegenError, Rec, Translator
    rec = Rec("law_params", (("k1", Arr((4,))), ("m", REAL)))

    def writes(t, y, c):
        c.k1[0] = t

    def unknown(t, y, c):
        y[0] = c.k2[0]
    with pytest.raises(CodegenError, match="writes, line .*read-only"):
        Translator().function(writes, (REAL, ARRAY, rec))
    with pytest.raises(CodegenError, match="unknown, line .*'k2'"):
        Translator().function(unknown, (REAL, ARRAY, rec))


def test_examples_run():
    import subprocess
    import sys
    from pathlib import Path
    root = Path(__file__).resolve().parent.parent
    out = subprocess.run([sys.executable, str(root / "examples" / "step_over_pipe.py"), "--seconds", "0.2",
                          "--rate", "100"], capture_output=True, text=True, timeout=300)
    assert out.returncode == 0 and "20 periods at 100 Hz" in out.stdout, out.stderr


def _mymotor():
    import sys
    from pathlib import Path
    root = str(Path(__file__).resolve().parent.parent / "examples")
    if root not in sys.path:
        sys.path.insert(0, root)
    import mymotor
    return mymotor


def test_own_law_generates_c_that_replays_a_recorded_run(tmp_path):
    """examples/mymotor's SuperTwisting (a law outside src/): the C (gcc -Wall -Wextra -Werror) reproduces the
    engine's controls of a recorded closed-loop run and the step API's, float64, to 1e-12 relative."""
    import robustctl as rc
    from robustctl.references.ramp_sine import RampSine
    mm = _mymotor()
    law = mm.SuperTwisting(k1=35.0)
    res = rc.simulate(mm.DCMotor(J=0.012), law, [0.2, 0.0], t_final=0.5, Ts=1e-3,
                      reference=RampSine(offset=(0.0,), amplitude=(1.0,), omega=(2.0,)))
    n = res.t.size - 1
    Y, R, U = res.x[0, :n], res.r[0, :n], res.u[0, :n]
    b = build(law, tmp_path, Ts=res.Ts, name="st")               # compiles with -Wall -Wextra -Werror
    assert (b.ny, b.nr, b.nu) == (2, 2, 1)
    Uc = replay(b, Y, R)
    assert np.max(np.abs(Uc - U)) <= 1e-12 * np.max(np.abs(U)), np.max(np.abs(Uc - U))
    st = law.stepper(Ts=res.Ts)
    st.init(0.0, Y[0], R[0])
    Us = np.array([st.step(k * res.Ts, Y[k], R[k]).copy() for k in range(n)])
    assert np.max(np.abs(Uc - Us)) <= 1e-12 * np.max(np.abs(Us))


def test_public_generate_and_cli_for_an_import_path(tmp_path, monkeypatch):
    import subprocess
    from robustctl.cli import main
    from robustctl.codegen import generate
    mm = _mymotor()
    h, c = generate(mm.SuperTwisting(), 1e-3, name="st")
    assert "#define ST_NR 2" in h and "#define ST_NY 2" in h and ".k1 = 30.0" in c
    assert main(["codegen", "mymotor.laws:SuperTwisting", "--Ts", "0.002", "--set", "k2=250.0",
                 "--out", str(tmp_path)]) == 0
    src = (tmp_path / "super_twisting.c").read_text()
    assert ".k2 = 250.0" in src and "#define SUPER_TWISTING_TS 0.002" in (tmp_path / "super_twisting.h").read_text()
    r = subprocess.run(["gcc", "-std=c99", "-Wall", "-Wextra", "-Werror", "-c", str(tmp_path / "super_twisting.c"),
                        "-o", str(tmp_path / "s.o")], capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    assert main(["codegen", "mymotor.laws:SuperTwisting", "--out", str(tmp_path)]) == 2          # no --Ts
    assert main(["codegen", "mymotor.laws:SuperTwisting", "--Ts", "1e-3", "--set", "kk=1", "--out",
                 str(tmp_path)]) == 2                                                           # no such field
    assert main(["codegen", "mymotor.motor:DCMotor", "--Ts", "1e-3", "--out", str(tmp_path)]) == 2   # not a law


def test_set_reaches_the_nominal_model_of_a_scenario_law(tmp_path):
    """docs/hardware.md: --set reaches every declared field of the law, the nominal model included."""
    from robustctl.cli import main
    assert main(["codegen", "quadrotor-rise", "--set", "nominal.m=0.5", "--set", "k1=[2.0, 6.0, 3.0, 3.0]",
                 "--out", str(tmp_path)]) == 0
    src = (tmp_path / "quadrotor_rise.c").read_text()
    assert ".m = 0.5," in src and ".k1 = {2.0, 6.0, 3.0, 3.0}" in src
    assert main(["codegen", "quadrotor-rise", "--set", "nominal.mass=0.5", "--out", str(tmp_path)]) == 2


def _p_step(t, Ts, y, r, c, z, u, znew):
    u[0] = -c.k * y[0]


def test_law_without_reference_gets_nr_0():
    """A law that declares no reference (``nr`` left unset) reads none: NR 0 and r may be NULL."""
    from dataclasses import dataclass

    import robustctl as rc
    from robustctl.codegen import generate

    @dataclass(frozen=True)
    class P(rc.Controller):
        k: float = 2.0
        nu, ny = 1, 1
        step = staticmethod(_p_step)
    h, c = generate(P(), 1e-3, name="p")
    assert "#define P_NR 0" in h and "r may be NULL" in h and "#define P_NY 1" in h and ".k = 2.0" in c


from dataclasses import dataclass  # noqa: E402

import robustctl as rc  # noqa: E402
from robustctl.codegen.c import CodegenError, generate  # noqa: E402
from robustctl.errors import ParameterError  # noqa: E402


def _int_step(t, Ts, y, r, c, z, u, znew):
    m = c.n
    u[0] = -y[0] + 1e-12 * (m - 1000)


@dataclass(frozen=True)
class _IntLaw(rc.Controller):
    n: int = 3000000000
    step = staticmethod(_int_step)
    nu, ny = 1, 2


def _big_literal_step(t, Ts, y, r, c, z, u, znew):
    big = 3000000000
    u[0] = -y[0] + 1e-12 * big


@dataclass(frozen=True)
class _BigLiteral(rc.Controller):
    step = staticmethod(_big_literal_step)
    nu, ny = 1, 2


def test_integers_beyond_the_generated_codes_c_int_are_refused_not_wrapped():
    """The hardware code's integers are C int: a parameter or literal beyond 32 bits, which would wrap, is
    refused; 2**31 - 1 is taken."""
    with pytest.raises(CodegenError, match=r"`n` = 3000000000: an integer parameter beyond"):
        generate(_IntLaw(), Ts=1e-3)
    generate(_IntLaw(n=2**31 - 1), Ts=1e-3)
    with pytest.raises(CodegenError, match="3000000000 beyond the generated code's C int"):
        generate(_BigLiteral(), Ts=1e-3)


@pytest.mark.parametrize("kw, field", [({"name": "my-law"}, "name"), ({"name": 5}, "name"), ({"Ts": True}, "Ts"),
                                        ({"Ts": "0.01"}, "Ts"), ({"ny": 3.5}, "ny"), ({"ny": -3}, "ny"),
                                        ({"nr": "x"}, "nr")])
def test_generate_refuses_bad_names_periods_and_sizes_naming_the_field(kw, field):
    from robustctl.controllers.state_feedback import StateFeedback
    args = {"Ts": 1e-2, **kw}
    with pytest.raises(ParameterError, match=f"`{field}`"):
        generate(StateFeedback(K=[[1.0, 2.0]]), **args)


def test_the_default_c_name_of_a_class_with_non_ascii_letters_is_an_ascii_identifier():
    from robustctl.codegen.targets import c_name
    got = c_name("laws:Régulateur")
    assert got.isascii() and got.isidentifier() and got.startswith("r") and got.endswith("gulateur")
