"""The root finders behind one interface: convergence on closed-form functions, the
accelerated variants, Newton's start points, plane-slab brackets, and the CLI choice."""

import dataclasses

import jax
import jax.numpy as jnp
import numpy as np
import pytest

import jaxbokeh as jb
from jaxbokeh.cli import main
from jaxbokeh.solvers import SOLVERS, UNROLL_MAX, AbstractRootSolver, make_solver


def _solve(solver, f, a, b):
    fn = lambda s: f(s)  # noqa: E731
    dfn = lambda s: (f(s), jax.grad(f)(s))  # noqa: E731
    a, b = jnp.float64(a), jnp.float64(b)
    return solver.solve(fn, a, b, f(a), f(b), dfn=dfn, s_vertex=a)


@pytest.mark.parametrize("name", sorted(SOLVERS))
def test_every_solver_finds_a_simple_root(name):
    f = lambda s: s**3 - 2.0  # noqa: E731
    s = _solve(
        make_solver(name, 60 if name in ("bisection", "false_position") else 12), f, 0.5, 2.0
    )
    assert float(s) == pytest.approx(2.0 ** (1 / 3), abs=1e-12)


def _anderson_bjorck_textbook(f, a, b, n):
    """Anderson & Bjorck (1973) in its textbook form: b is the newest point, a the kept one."""
    fa, fb = f(a), f(b)
    for _ in range(n):
        if fb == fa or fb == 0:  # converged to the last bit
            break
        c = b - fb * (b - a) / (fb - fa)
        fc = f(c)
        if fc * fb < 0:
            a, fa = b, fb
        else:
            m = 1 - fc / fb
            fa *= m if m > 0 else 0.5
        b, fb = c, fc
    return b


def test_modified_false_position_beats_the_stalled_plain_method():
    cube = lambda s: s**3 - 2.0  # noqa: E731
    flat = lambda s: s**8 - 0.1  # noqa: E731  convex and flat: plain regula falsi stalls
    for f, a, b, root in ((cube, 0.5, 2.0, 2 ** (1 / 3)), (flat, 0.0, 1.0, 0.1 ** (1 / 8))):
        err = {n: abs(float(_solve(make_solver(n, 10), f, a, b)) - root)
               for n in ("false_position", "illinois", "anderson_bjorck", "bisection")}  # fmt: skip
        assert err["illinois"] < 1e-10 and err["false_position"] > 1e-5
        assert err["bisection"] <= (b - a) * 2.0**-10  # certified: width / 2^k
        # our bracket-keeping Anderson-Bjorck is the textbook recurrence
        ab = _anderson_bjorck_textbook(f, a, b, 10)
        assert err["anderson_bjorck"] == pytest.approx(abs(ab - root), rel=1e-6, abs=1e-15)
    # on the cube A-B is the fastest; on the flat function it overshoots and lags Illinois
    assert (
        abs(float(_solve(make_solver("anderson_bjorck", 6), cube, 0.5, 2.0)) - 2 ** (1 / 3)) < 1e-8
    )


def test_newton_from_the_vertex_plane_can_take_the_wrong_root():
    # two roots in view: f = (s - 1)(s - 3); from s = 2.9 Newton goes to 3, the bracket
    # [0, 2] holds 1: the bracketed methods cannot leave it
    f = lambda s: (s - 1.0) * (s - 3.0)  # noqa: E731
    dfn = lambda s: (f(s), jax.grad(f)(s))  # noqa: E731
    s = jb.Newton(8, start="vertex").solve(f, 0.0, 2.0, f(0.0), f(2.0), dfn=dfn, s_vertex=2.9)
    assert float(s) == pytest.approx(3.0, abs=1e-12)
    sb = _solve(jb.Newton(8, start="bracket"), f, 0.0, 2.0)
    assert float(sb) == pytest.approx(1.0, abs=1e-12)
    assert float(_solve(jb.AndersonBjorck(12), f, 0.0, 2.0)) == pytest.approx(1.0, abs=1e-12)


def test_make_solver_and_with_iterations():
    assert make_solver("illinois", 3) == jb.Illinois(3)
    assert make_solver("false_position", 2).with_iterations(5) == jb.FalsePosition(5)
    assert not make_solver("newton_vertex", 2).needs_bracket
    assert make_solver("newton_bracket", 2).needs_bracket
    with pytest.raises(ValueError, match="unknown solver 'regula' \\(known: false_position"):
        make_solver("regula", 2)
    with pytest.raises(ValueError, match="iterations must be an integer >= 0, got -1"):
        make_solver("bisection", -1)
    with pytest.raises(ValueError, match="Newton start must be 'vertex' or 'bracket'"):
        jb.Newton(3, start="middle")


def test_solvers_are_final_subclasses_of_the_abstract_root_solver():
    with pytest.raises(TypeError):
        AbstractRootSolver()  # abstract: init, step, point, needs_bracket
    for name in SOLVERS:
        cls = type(make_solver(name, 2))
        parents = [c for c in cls.__mro__[1:] if issubclass(c, AbstractRootSolver)]
        assert parents == [AbstractRootSolver], (name, parents)


@pytest.mark.parametrize("dtype", [jnp.float32, jnp.float64], ids=["float32", "float64"])
@pytest.mark.parametrize("name", sorted(SOLVERS))
def test_a_rolled_loop_gives_the_unrolled_numbers(name, dtype):
    """The same iterations as straight-line code and in a lax.scan (1 or 4 steps a trip):
    the same numbers to the last bit, on rays of different brackets at once."""
    f = lambda s: s**3 - dtype(2.0)  # noqa: E731
    fn = jax.vmap(f)
    dfn = lambda s: (f(s), jax.vmap(jax.grad(f))(s))  # noqa: E731
    a = jnp.linspace(0.2, 1.2, 7, dtype=dtype)
    b = jnp.linspace(1.3, 3.0, 7, dtype=dtype)
    out = {}
    for unroll in (True, 1, 4):
        s = make_solver(name, 9)
        s = dataclasses.replace(s, unroll=unroll)
        out[unroll] = np.asarray(
            jax.jit(lambda a, b, s=s: s.solve(fn, a, b, fn(a), fn(b), dfn=dfn, s_vertex=b))(a, b)
        )
    assert np.array_equal(out[True], out[1]) and np.array_equal(out[True], out[4])
    assert np.all(np.abs(out[True] - 2 ** (1 / 3)) < 0.05)


@pytest.mark.parametrize("unroll", [None, 1])
def test_iterates_are_the_answers_of_each_count(unroll):
    f = lambda s: s**8 - 0.1  # noqa: E731
    a, b = jnp.float64(0.0), jnp.float64(1.0)
    for name in ("false_position", "illinois", "bisection"):
        solver = dataclasses.replace(make_solver(name, 6), unroll=unroll)
        seen = solver.iterates(f, a, b, f(a), f(b))
        assert seen.shape == (6,)
        each = [solver.with_iterations(k).solve(f, a, b, f(a), f(b)) for k in range(1, 7)]
        np.testing.assert_array_equal(np.asarray(seen), np.asarray(each))


def test_default_unroll_unrolls_small_counts_only():
    assert jb.FalsePosition(UNROLL_MAX)._unrolled()
    assert not jb.Bisection(UNROLL_MAX + 1)._unrolled()
    assert jb.Bisection(60, unroll=True)._unrolled()
    assert not jb.FalsePosition(2, unroll=1)._unrolled()


@pytest.fixture(scope="module")
def nikon(lens_dir):
    lens = jb.load_lens(lens_dir / "nikon_z14-30_f4_JP2019008031_ex1.yaml", jnp.float64)
    rays = jb.collimated_grid(lens, 16, 30.0, dtype=jnp.float64)
    ref = jb.trace(lens, rays, jb.Bisection(60), record_path=True)
    return lens, rays, ref


@pytest.mark.parametrize("name", sorted(SOLVERS))
def test_every_solver_in_the_tracer_reaches_the_float64_root(nikon, name):
    """The steep first asphere of the Nikon Z 14-30 at 30 deg, 256 rays."""
    lens, rays, ref = nikon
    k = 60 if name == "bisection" else 10
    res = jb.trace(lens, rays, make_solver(name, k), record_path=True)
    assert np.array_equal(np.asarray(res.status), np.asarray(ref.status))
    ok = np.asarray(ref.valid)
    assert ok.sum() > 100
    err = np.abs(np.asarray(res.path - ref.path))[:, ok].max()
    assert err < 1e-12, (name, err)


def test_plane_slab_brackets_hold_every_ray_and_are_wider(nikon):
    lens, rays, ref = nikon
    slab = jb.rebuild_proxies(lens, "plane")
    asph = np.asarray(lens.aspheric)
    w_sphere = np.asarray(lens.proxy_hi - lens.proxy_lo)[asph]
    w_plane = np.asarray(slab.proxy_hi - slab.proxy_lo)[asph]
    assert np.all(np.asarray(slab.proxy_curvature)[asph] == 0)
    assert np.all(w_plane >= w_sphere) and w_plane.max() > 5 * w_sphere.max()
    res = jb.trace(slab, rays, jb.Bisection(60), record_path=True)
    assert np.array_equal(np.asarray(res.status), np.asarray(ref.status))
    ok = np.asarray(ref.valid)
    assert np.abs(np.asarray(res.path - ref.path))[:, ok].max() < 1e-12
    with pytest.raises(ValueError, match="proxy kind must be one of"):
        jb.rebuild_proxies(lens, "cube")


def test_cli_trace_solver_choice(tmp_path, lens_dir, capsys):
    lens = lens_dir / "us8427765_ex1_compact_f2.1.yaml"
    outs = {}
    for name in ("newton_vertex", "anderson_bjorck"):
        out = tmp_path / f"{name}.npz"
        argv = ["trace", str(lens), "--grid", "16", "--out", str(out), "--x64"]
        assert main(argv + ["--solver", name, "--iterations", "8"]) == 0
        outs[name] = np.load(out)
    a, b = outs["newton_vertex"], outs["anderson_bjorck"]
    ok = (a["status"] == 0) & (b["status"] == 0)
    assert ok.sum() > 100
    np.testing.assert_allclose(a["positions"][ok], b["positions"][ok], rtol=0, atol=1e-12)
    capsys.readouterr()
    assert main(["trace", str(lens), "--grid", "4", "--out", str(tmp_path / "x.npz"),
                 "--iterations", "-1"]) == 2  # fmt: skip
    assert "--iterations must lie in 0..64, got -1" in capsys.readouterr().err


def test_a_lens_file_can_name_its_solver(tmp_path, lens_dir, capsys):
    import yaml

    data = yaml.safe_load((lens_dir / "us8427765_ex1_compact_f2.1.yaml").read_text())
    data["solver"] = {"method": "anderson_bjorck", "iterations": 3}
    path = tmp_path / "lens.yaml"
    path.write_text(yaml.safe_dump(data))
    assert jb.load_prescription(path).solver == ("anderson_bjorck", 3)
    out = tmp_path / "t.npz"
    assert main(["trace", str(path), "--grid", "8", "--out", str(out)]) == 0
    assert "solver from the lens file: anderson_bjorck, 3 iterations" in capsys.readouterr().out
    # the command line wins over the file
    assert (
        main(["trace", str(path), "--grid", "8", "--out", str(out), "--solver", "bisection"]) == 0
    )
    assert "from the lens file" not in capsys.readouterr().out
    data["solver"] = {"method": "secant", "iterations": -2}
    path.write_text(yaml.safe_dump(data))
    with pytest.raises(jb.PrescriptionError) as e:
        jb.load_prescription(path)
    assert e.value.problems == [
        "solver.method: unknown solver (known: false_position, illinois, anderson_bjorck, "
        "bisection, newton_vertex, newton_bracket), got str 'secant'",
        "solver.iterations: expected an integer in 0..64, got int -2",
    ]
