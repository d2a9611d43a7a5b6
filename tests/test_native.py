"""Compiled CasADi functions: machine code from the C source, cached, equal to the VM's."""

import casadi as ca
import numpy as np
import pytest

from ssto_cli.numerics.compiled import Compiled, native


def _function() -> ca.Function:
    x, y = ca.SX.sym("x"), ca.SX.sym("y")
    z = x
    for _ in range(6):  # a few Newton steps of z^3 = y, as the slow control unrolls its solve
        z = z - (z**3 - y) / (3 * z**2)
    return ca.Function("cube_root", [x, y], [ca.vertcat(z, ca.sin(x) * ca.exp(-y))])


def test_native_is_the_virtual_machine_in_c(tmp_path):
    fn = _function()
    compiled = native(fn, tmp_path)
    if compiled is fn:
        pytest.skip("no C compiler")
    (library,) = tmp_path.iterdir()
    assert library.suffix == ".so"
    rng = np.random.default_rng(1)
    x, y = rng.uniform(0.5, 3.0, 200), rng.uniform(0.1, 20.0, 200)
    vm, c = Compiled(fn.map(200)), Compiled(compiled.map(200))
    assert np.array_equal(vm.first(x, y), c.first(x, y))
    stamp = library.stat().st_mtime_ns
    again = native(_function(), tmp_path)  # a later process: the same library, not rebuilt
    assert again is not fn and [p.name for p in tmp_path.iterdir()] == [library.name]
    assert library.stat().st_mtime_ns == stamp


def test_native_without_directory_or_compiler_is_the_function(tmp_path, monkeypatch):
    fn = _function()
    assert native(fn, None) is fn
    monkeypatch.setenv("CC", "no-such-compiler-here")
    assert native(fn, tmp_path) is fn
    assert not any(tmp_path.iterdir())


def test_slow_control_in_c_is_the_slow_control_in_the_vm(paper_case, paper_model, tmp_path,
                                                          monkeypatch):
    from ssto_cli.reduced import cache, slow

    model, cons = paper_model, paper_case.constraints
    v = 12.0 * float(model.atmosphere.speed_of_sound(32e3))
    energy = float(model.specific_energy(v, model.earth_radius + 32e3))
    found = {}
    for where in ("off", str(tmp_path)):
        monkeypatch.setenv(cache.CACHE_ENV, where)
        slow._COMPILED.clear()
        found[where] = slow.slow_control(model, cons, energy, 1.0e5, (10e3, 100e3))
    slow._COMPILED.clear()
    vm, c = found.values()
    assert vm == c and vm.flight == c.flight
    if any(tmp_path.iterdir()):
        assert [p.name for p in (tmp_path / "native").iterdir()][0].startswith("slow_objective")
